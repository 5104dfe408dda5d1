"""Compiled programs that a fresh process loads instead of tracing them again.

JAX's persistent compilation cache (turned on in ``bmfcp/__init__.py``) keeps the XLA
*compilation*, but a new process must still trace the Python code and lower it to find the
cache key: about 2 s for the F-16 trim, more than the trim itself. ``call`` skips both: the
first time a program is needed it is exported with ``jax.export`` and serialised next to the
compilation cache; a later process with the same program deserialises it (milliseconds) and
gets its compiled code from the compilation cache.

A program is identified by a SHA-256 over everything that shapes it and is not an array value:
the bmfcp source files, the jax and jaxlib versions, the program's name, the static part of
its arguments (the aircraft's pytree structure and static fields, memory addresses removed,
plus the caller's static options), the shapes and dtypes of the array arguments, and the
aircraft's ``fingerprint`` (a hash of the parameter files it was built from, set by
``load_aircraft``; static fields that hold functions, such as the DAVE-ML calculations, are
fixed by those files). An aircraft without a fingerprint (built in code) is never cached.
Array values (mass, a CM position, the flight condition) are arguments of the program, so
other numbers reuse it.

``BMFCP_JAX_CACHE=off`` turns this off with the compilation cache. Anything that goes wrong
on the way (no ``flatbuffers``, an unreadable or stale file, a full disk) falls back to the
ordinary compiled call, so the results never depend on the cache.
"""
from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

import equinox as eqx
import jax

_PROGRAMS: dict = {}        # key -> jitted call of the exported program, for this process
_FAST: dict = {}            # (name, fingerprint, treedef, static leaves, avals) -> the same
_SOURCE_HASH: list = []     # computed once per process
_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+")
#: how programs were obtained in this process: exported afresh, loaded from disk, or the
#: ordinary compiled call used instead (no cache, no fingerprint, or a failure on the way)
STATS = {"exported": 0, "loaded": 0, "fallback": 0}


def forget():
    """Drop the programs held in memory (the next call loads them as a fresh process would)."""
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
        root = Path(__file__).resolve().parents[1]          # the bmfcp package
        for p in sorted(root.rglob("*.py")):
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
        h.update(f"jax {jax.__version__} jaxlib {jax.lib.__version__}".encode())
        _SOURCE_HASH.append(h.hexdigest())
    return _SOURCE_HASH[0]


def program_key(name: str, fingerprint: str, args: tuple, kwargs: dict | None = None):
    """(key, array leaves, their treedef, the static part) of a call ``fun(*args, **kwargs)``."""
    dynamic, static = eqx.partition((tuple(args), dict(kwargs or {})), eqx.is_array)
    leaves, treedef = jax.tree_util.tree_flatten(dynamic)
    h = hashlib.sha256()
    for part in (_source_hash(), name, fingerprint, str(treedef),
                 repr(jax.tree_util.tree_leaves(static)),
                 repr([(tuple(x.shape), str(x.dtype)) for x in leaves])):
        h.update(_ADDRESS.sub("", part).encode())
        h.update(b"\0")
    return h.hexdigest(), leaves, treedef, static


def call(name: str, fun, jitted, args: tuple, fingerprint: str | None, kwargs: dict | None = None):
    """``fun(*args, **kwargs)``, compiled; ``jitted`` is ``eqx.filter_jit(fun)``, used when there
    is no cache (no folder, no fingerprint) or the exported program cannot be made or read."""
    kwargs = kwargs or {}
    folder = directory()
    if folder is None or fingerprint is None:
        STATS["fallback"] += 1
        return jitted(*args, **kwargs)
    key = None
    try:
        # in-process memo first (the SHA-256 over the structure's text costs milliseconds)
        dynamic, static = eqx.partition((tuple(args), dict(kwargs)), eqx.is_array)
        leaves, treedef = jax.tree_util.tree_flatten(dynamic)
        try:
            fast = (name, fingerprint, treedef, tuple(jax.tree_util.tree_leaves(static)),
                    tuple((x.shape, x.dtype) for x in leaves))
            prog = _FAST.get(fast)
        except TypeError:              # an unhashable static value: only the full key
            fast, prog = None, None
        if prog is not None:
            return prog(*leaves)
        key, leaves, treedef, static = program_key(name, fingerprint, args, kwargs)
        prog = _PROGRAMS.get(key)
        if prog is not None:
            if fast is not None:
                _FAST[fast] = prog
            return prog(*leaves)
        prog = _load_or_export(folder / f"{name}-{key[:40]}.jaxexport", fun, leaves, treedef, static)
        out = prog(*leaves)
        _PROGRAMS[key] = prog
        if fast is not None:
            _FAST[fast] = prog
        return out
    except Exception:          # noqa: BLE001 - the cache is an optimisation, never a failure
        _PROGRAMS.pop(key, None)
        STATS["fallback"] += 1
        return jitted(*args, **kwargs)


def _load_or_export(path: Path, fun, leaves, treedef, static):
    from jax import export
    if path.exists():
        try:
            prog = jax.jit(export.deserialize(bytearray(path.read_bytes())).call)
            STATS["loaded"] += 1
            return prog
        except Exception:      # noqa: BLE001 - written by another version, or damaged: redo it
            pass

    def flat(*lv):
        a, kw = eqx.combine(jax.tree_util.tree_unflatten(treedef, lv), static)
        return fun(*a, **kw)

    exported = export.export(jax.jit(flat))(*leaves)
    STATS["exported"] += 1
    try:
        blob = exported.serialize()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_bytes(blob)
        os.replace(tmp, path)          # atomic: a parallel process never reads half a file
    except Exception:          # noqa: BLE001 - read-only or full disk: just not kept
        pass
    return jax.jit(exported.call)
