"""Compiled programs that a fresh process loads instead of tracing them again.

JAX's persistent compilation cache (turned on in ``bmfcp/__init__.py``) keeps the XLA
*compilation*, but a new process must still trace the Python code and lower it to find the
cache key: about 2 s for the F-16 trim, more than the trim itself. ``call`` skips both: the
first time a program is needed it is exported with ``jax.export`` and serialised next to the
compilation cache; a later process with the same program deserialises it (milliseconds) and
gets its compiled code from the compilation cache.

The rule (``docs/program_cache.md``): a program is kept on disk only when everything that
shapes it, apart from array values, has **value identity**, so that equal keys mean the same
program. :func:`value_token` writes that identity down by walking the call's arguments:

- array leaves (NumPy or JAX) contribute their shape, dtype and weak type, never their
  values: the values are the program's arguments, so other numbers reuse the program;
- ``None``, booleans, numbers, strings and bytes contribute their type and exact value;
  tuples, lists and dicts their items;
- instances of bmfcp's own classes (Equinox modules and dataclasses defined in the installed
  ``bmfcp`` package, found by name in their module) contribute their class and every field;
  objects that define ``__cache_token__`` (a parsed DAVE-ML file: the SHA-256 of its bytes)
  contribute that;
- functions defined in bmfcp's own modules contribute their name, their compiled code, their
  default arguments and the values their closures hold (each walked by the same rule); the
  module-level functions of jax, NumPy, ``math`` and ``operator`` their name;
- anything else (a user's function, lambda or closure, a user's class or subclass, an object
  of another library) has no value identity here: the call is compiled the ordinary way
  (``jitted``, i.e. ``eqx.filter_jit``), and nothing is written.

The key is a SHA-256 over that token, the bmfcp source files, the jax and jaxlib versions,
the backend and the x64 flag, and the program's name. Two calls with equal keys therefore
have the same classes, the same code, the same static values and the same argument shapes:
the program traced for one is the program of the other.

Within one process a memo keyed on the call's pytree structure, its static leaves (compared
as ``jax.jit`` compares them, with Python numbers also compared by type and exact bits) and
its argument shapes avoids recomputing the token; it only ever maps to a program for which
a token was computed, so it returns what the ordinary ``eqx.filter_jit`` call would.

Not covered: editing bmfcp's modules' globals at run time (monkeypatching); a program's
behaviour is then outside any cache's guarantee, JAX's own included.

``BMFCP_JAX_CACHE=off`` turns this off with the compilation cache. Anything that goes wrong
on the way (no ``flatbuffers``, an unreadable or stale file, a full disk) falls back to the
ordinary compiled call.
"""
from __future__ import annotations

import dataclasses
import enum
import functools
import hashlib
import marshal
import os
import sys
import threading
import types
from pathlib import Path

import equinox as eqx
import jax
import numpy as np

_PROGRAMS: dict = {}        # key -> jitted call of the exported program, for this process
_PENDING: dict = {}         # key -> thread loading that program (:func:`preload`)
_FAST: dict = {}            # (name, treedef, typed static leaves, avals) -> program, or _ORDINARY
_FAST_LIMIT = 4096          # the memo is cleared when it grows past this (only a speed-up)
_ORDINARY = object()        # memo entry: no value identity, compile the ordinary way
_SOURCE_HASH: list = []     # computed once per process
_ROOT = Path(__file__).resolve().parents[1]          # the installed bmfcp package
#: how programs were obtained in this process: exported afresh, loaded from disk, or the
#: ordinary compiled call used instead (no cache folder, no value identity, or a failure)
STATS = {"exported": 0, "loaded": 0, "fallback": 0}
_LIBRARY_MODULES = ("jax", "jaxlib", "numpy", "math", "operator", "builtins", "equinox")


_STATS_LOCK = threading.Lock()


def _count(kind: str):
    with _STATS_LOCK:                  # (a preload counts from its thread)
        STATS[kind] += 1


class NoValueIdentity(TypeError):
    """An argument of a call whose program cannot be identified by value (see the module doc)."""


def forget():
    """Drop the programs held in memory (the next call loads them as a fresh process would),
    after any preload still loading (:func:`preload`) has ended."""
    for thread in list(_PENDING.values()):
        thread.join()
    _PENDING.clear()
    _PROGRAMS.clear()
    _FAST.clear()


def directory() -> Path | None:
    """Where exported programs are kept: ``<compilation cache>/exported``; None when off."""
    cache = jax.config.jax_compilation_cache_dir
    if not cache:
        return None
    return Path(cache) / "exported"


def _source_hash() -> str:
    if not _SOURCE_HASH:
        h = hashlib.sha256()
        for p in sorted(_ROOT.rglob("*.py")):
            h.update(str(p.relative_to(_ROOT)).encode())
            h.update(p.read_bytes())
        h.update(f"jax {jax.__version__} jaxlib {jax.lib.__version__}".encode())
        _SOURCE_HASH.append(h.hexdigest())
    return _SOURCE_HASH[0]


# ---------------------------------------------------------------------------------------------
# value identity
# ---------------------------------------------------------------------------------------------

def _module_is_ours(modname: str | None) -> bool:
    if not modname or not (modname == "bmfcp" or modname.startswith("bmfcp.")):
        return False
    mod = sys.modules.get(modname)
    f = getattr(mod, "__file__", None)
    if f is None:
        return False
    try:
        return Path(f).resolve().is_relative_to(_ROOT)
    except OSError:
        return False


def _resolves_to(obj, modname: str, qualname: str) -> bool:
    """``obj`` is what its module holds under its qualified name (not made at run time)."""
    if "<locals>" in qualname:
        return False
    target = sys.modules.get(modname)
    for part in qualname.split("."):
        target = getattr(target, part, None)
        if target is None:
            return False
    return target is obj


def _own_class(cls) -> bool:
    return _module_is_ours(cls.__module__) and _resolves_to(cls, cls.__module__, cls.__qualname__)


def _library_object(obj) -> bool:
    mod = getattr(obj, "__module__", None) or ""
    top = mod.split(".")[0]
    return top in _LIBRARY_MODULES and _resolves_to(obj, mod, getattr(obj, "__qualname__", ""))


_SCALARS = (type(None), bool, int, str, bytes)


def value_token(obj) -> str:
    """A string that identifies ``obj`` by value as a program's input (module doc); raises
    :class:`NoValueIdentity`, naming the culprit, when it has none."""
    out: list[str] = []
    _token(obj, out, set(), "args")
    return "".join(out)


def _token(obj, out: list, active: set, where: str):  # noqa: C901 - one case per kind of value
    t = type(obj)
    if eqx.is_array(obj):
        out.append(f"A{tuple(np.shape(obj))}{np.asarray(obj).dtype if isinstance(obj, np.generic) else obj.dtype}"
                   f"{bool(getattr(obj, 'weak_type', False))};")
        return
    if t in _SCALARS:
        out.append(f"{t.__name__}:{obj!r};")
        return
    if t is float:
        out.append(f"float:{obj.hex()};")
        return
    if t is complex:
        out.append(f"complex:{obj.real.hex()},{obj.imag.hex()};")
        return
    if isinstance(obj, np.generic):
        out.append(f"np:{obj.dtype}:{obj.tobytes().hex()};")
        return
    if isinstance(obj, np.dtype):
        out.append(f"dtype:{obj.str};")
        return
    key = id(obj)
    if key in active:
        raise NoValueIdentity(f"{where}: a reference cycle")
    active.add(key)
    try:
        if t in (tuple, list):
            out.append(f"{t.__name__}{len(obj)}(")
            for i, x in enumerate(obj):
                _token(x, out, active, f"{where}[{i}]")
            out.append(")")
        elif t is dict:
            out.append(f"dict{len(obj)}(")
            for k, v in obj.items():
                _token(k, out, active, f"{where} key")
                _token(v, out, active, f"{where}[{k!r}]")
            out.append(")")
        elif t is frozenset:
            parts = sorted(value_token(x) for x in obj)
            out.append(f"frozenset({'|'.join(parts)})")
        elif isinstance(obj, type):
            if not (_own_class(obj) or _library_object(obj)):
                raise NoValueIdentity(f"{where}: class {obj.__module__}.{obj.__qualname__} is not bmfcp's own")
            out.append(f"class:{obj.__module__}.{obj.__qualname__};")
        elif isinstance(obj, types.FunctionType):
            _function_token(obj, out, active, where)
        elif isinstance(obj, types.MethodType):
            out.append("method(")
            _token(obj.__func__, out, active, f"{where}.__func__")
            _token(obj.__self__, out, active, f"{where}.__self__")
            out.append(")")
        elif isinstance(obj, functools.partial):
            out.append("partial(")
            _token(obj.func, out, active, f"{where}.func")
            _token(obj.args, out, active, f"{where}.args")
            _token(dict(obj.keywords), out, active, f"{where}.keywords")
            out.append(")")
        elif isinstance(obj, (types.BuiltinFunctionType, np.ufunc)):
            if not _library_object(obj) and not isinstance(obj, np.ufunc):
                raise NoValueIdentity(f"{where}: built-in {obj!r} is not a library function")
            out.append(f"builtin:{getattr(obj, '__module__', None)}.{getattr(obj, '__qualname__', obj.__name__)};")
        elif _own_class(t):
            name = f"{t.__module__}.{t.__qualname__}"
            if hasattr(obj, "__cache_token__"):
                out.append(f"obj:{name}:{obj.__cache_token__()};")
            elif isinstance(obj, enum.Enum):
                out.append(f"enum:{name}.{obj.name};")
            elif dataclasses.is_dataclass(obj):      # Equinox modules are dataclasses too
                out.append(f"obj:{name}(")
                for f in dataclasses.fields(obj):
                    out.append(f"{f.name}=")
                    _token(getattr(obj, f.name, None), out, active, f"{where}.{f.name}")
                out.append(")")
            elif isinstance(obj, tuple) and hasattr(t, "_fields"):   # a bmfcp NamedTuple
                out.append(f"obj:{name}(")
                for i, x in enumerate(obj):
                    _token(x, out, active, f"{where}[{i}]")
                out.append(")")
            else:
                raise NoValueIdentity(f"{where}: {name} has no declared value identity")
        else:
            raise NoValueIdentity(f"{where}: {t.__module__}.{t.__qualname__} is not bmfcp's own "
                                  "(a user's object: compiled without the program cache)")
    finally:
        active.discard(key)


def _function_token(fn, out: list, active: set, where: str):
    mod, qual = fn.__module__, fn.__qualname__
    if _module_is_ours(mod):
        code = hashlib.sha256(marshal.dumps(fn.__code__)).hexdigest()
        out.append(f"fn:{mod}.{qual}:{code}(")
        _token(fn.__defaults__, out, active, f"{where}.__defaults__")
        _token(dict(fn.__kwdefaults__ or {}), out, active, f"{where}.__kwdefaults__")
        cells = tuple(c.cell_contents for c in (fn.__closure__ or ()))
        _token(cells, out, active, f"{where} closure of {qual}")
        out.append(")")
    elif _library_object(fn):
        out.append(f"libfn:{mod}.{qual};")
    else:
        raise NoValueIdentity(f"{where}: function {mod}.{qual} is not bmfcp's own "
                              "(a user's function: compiled without the program cache)")


# ---------------------------------------------------------------------------------------------
# keys and calls
# ---------------------------------------------------------------------------------------------

def program_key(name: str, args: tuple, kwargs: dict | None = None) -> str:
    """The SHA-256 that identifies the program of ``fun(*args, **kwargs)``; raises
    :class:`NoValueIdentity` when the call has no value identity (module doc)."""
    token = value_token((tuple(args), dict(kwargs or {})))
    h = hashlib.sha256()
    for part in (_source_hash(), name, jax.default_backend(), str(bool(jax.config.jax_enable_x64)), token):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()


def _typed(leaf):
    """A static leaf for the in-process memo: Python numbers compared by type and exact bits
    (``jax.jit`` alone would take 1, 1.0 and True, or 0.0 and -0.0, for one another)."""
    t = type(leaf)
    if t is float:
        return (t, leaf.hex())
    if t in (int, bool, complex):
        return (t, repr(leaf))
    return leaf


def call(name: str, fun, jitted, args: tuple, kwargs: dict | None = None):
    """``fun(*args, **kwargs)``, compiled; ``jitted`` is ``eqx.filter_jit(fun)``, used when there
    is no cache folder, when the call has no value identity, or when the exported program
    cannot be made or read."""
    kwargs = kwargs or {}
    folder = directory()
    if folder is None:
        _count("fallback")
        return jitted(*args, **kwargs)
    key = None
    try:
        dynamic, static = eqx.partition((tuple(args), dict(kwargs)), eqx.is_array)
        leaves, treedef = jax.tree_util.tree_flatten(dynamic)
        try:
            fast = (name, treedef, tuple(_typed(x) for x in jax.tree_util.tree_leaves(static)),
                    tuple((x.shape, x.dtype, bool(getattr(x, "weak_type", False))) for x in leaves))
            prog = _FAST.get(fast)
        except TypeError:              # an unhashable static value: only the full key
            fast, prog = None, None
        if prog is _ORDINARY:
            _count("fallback")
            return jitted(*args, **kwargs)
        if prog is not None:
            return prog(*leaves)
        if len(_FAST) > _FAST_LIMIT:
            _FAST.clear()
        try:
            key = program_key(name, args, kwargs)
        except NoValueIdentity:
            if fast is not None:
                _FAST[fast] = _ORDINARY
            _count("fallback")
            return jitted(*args, **kwargs)
        pending = _PENDING.pop(key, None)
        if pending is not None:
            pending.join()             # a preload of this very program: its result, or nothing
        prog = _PROGRAMS.get(key)
        if prog is None:
            prog = _load_or_export(folder / f"{name}-{key[:40]}.jaxexport", fun, leaves, treedef, static)
        out = prog(*leaves)
        _PROGRAMS[key] = prog
        if fast is not None:
            _FAST[fast] = prog
        return out
    except Exception:          # noqa: BLE001 - the cache is an optimisation, never a failure
        if key is not None:
            _PROGRAMS.pop(key, None)
        _count("fallback")
        return jitted(*args, **kwargs)


def preload(name: str, args: tuple, kwargs: dict | None = None, fun=None):
    """Start getting ready, in a thread, the program that ``call(name, fun, ..., args, kwargs)``
    would take, so that loading it (seconds for a large program: the seaplane's run), or on a
    first run compiling it (tens of seconds), overlaps with other work (its trim). ``args`` may
    hold placeholder arrays: only their shapes, dtypes and weak types and the static values
    enter the key (the value-identity rule), so a later :func:`call` with the real arrays finds
    the same key and takes this program, and with another key simply does not. With the
    program on disk, it is loaded; without it and with ``fun`` (the function :func:`call` would
    export), it is exported, written to disk and compiled here exactly as :func:`call` would do
    it (the same export of the same traced function, for these argument shapes); without it and
    without ``fun``, nothing is done. Returns the thread (join it before the process ends) or
    None when there is nothing to do."""
    folder = directory()
    if folder is None:
        return None
    kwargs = kwargs or {}
    try:
        key = program_key(name, args, kwargs)
    except Exception:          # noqa: BLE001 - no value identity, or anything else: nothing to preload
        return None
    path = folder / f"{name}-{key[:40]}.jaxexport"
    on_disk = path.exists()
    if key in _PROGRAMS or key in _PENDING or not (on_disk or fun is not None):
        return None
    dynamic, static = eqx.partition((tuple(args), dict(kwargs)), eqx.is_array)
    leaves, treedef = jax.tree_util.tree_flatten(dynamic)
    specs = [jax.ShapeDtypeStruct(x.shape, x.dtype, weak_type=bool(getattr(x, "weak_type", False)))
             for x in leaves]

    def load():
        from jax import export
        try:
            if on_disk:
                exported = export.deserialize(bytearray(path.read_bytes()))
                prog = jax.jit(exported.call)
                _count("loaded")
            else:
                prog = _load_or_export(path, fun, specs, treedef, static)
            prog.lower(*specs).compile()       # the executable (from JAX's cache) into jit's own
            _PROGRAMS.setdefault(key, prog)
        except Exception:      # noqa: BLE001 - then call() gets it the ordinary way
            pass

    thread = threading.Thread(target=load, name=f"bmfcp-preload-{name}", daemon=True)
    _PENDING[key] = thread
    thread.start()
    return thread


def cached_json(name: str, args: tuple, compute):
    """``compute()`` (a JSON value that depends only on what shapes a program of ``args``, such
    as the names of a model's output channels), kept in the cache folder under the key of
    ``args`` (:func:`program_key`, the same value-identity rule); computed when there is no
    folder, no value identity or no readable file."""
    import json
    folder = directory()
    if folder is None:
        return compute()
    try:
        key = program_key(name, args)
    except NoValueIdentity:
        return compute()
    path = folder / f"{name}-{key[:40]}.json"
    try:
        return json.loads(path.read_text())
    except Exception:          # noqa: BLE001 - absent, or damaged: compute it again
        pass
    value = compute()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(json.dumps(value))
        os.replace(tmp, path)
    except Exception:          # noqa: BLE001 - read-only or full disk: just not kept
        pass
    return value


def _load_or_export(path: Path, fun, leaves, treedef, static):
    from jax import export
    if path.exists():
        try:
            prog = jax.jit(export.deserialize(bytearray(path.read_bytes())).call)
            _count("loaded")
            return prog
        except Exception:      # noqa: BLE001 - written by another version, or damaged: redo it
            pass

    def flat(*lv):
        a, kw = eqx.combine(jax.tree_util.tree_unflatten(treedef, lv), static)
        return fun(*a, **kw)

    exported = export.export(jax.jit(flat))(*leaves)
    _count("exported")
    try:
        blob = exported.serialize()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_bytes(blob)
        os.replace(tmp, path)          # atomic: a parallel process never reads half a file
    except Exception:          # noqa: BLE001 - read-only or full disk: just not kept
        pass
    return jax.jit(exported.call)


__all__ = ["call", "preload", "cached_json", "program_key", "value_token", "NoValueIdentity", "forget", "directory", "STATS"]
