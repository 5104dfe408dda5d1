"""Checks of the Python API's arguments (``bmfcp.*``, the signals, events and controllers users
build): a wrong type, a wrong length or shape, an unknown name, or nan/inf where a finite number
is needed is an :class:`~bmfcp.params.errors.InputError` naming the argument, showing the bad
value (its ``repr``, shortened) and saying what is allowed, raised before any work.

These are checks of *form* only (is it a number, a name the aircraft has, an array of the right
shape); the physical ranges of values (a speed, a mass, a control's limits) are checked where the
files' values are (``params/schema.py`` and the trim's and the run's own checks).

Every check runs in Python on concrete values, before anything is traced or compiled: a value
that is a JAX tracer (an argument built inside a transformed function) is passed through
unchecked, never made concrete (:func:`is_traced`), so no check adds a trace, a compilation or a
host transfer inside a compiled program. The checks return the value converted (a float, a
tuple of names, a float64 array) exactly as the code after them converted it before, so no
result changes.
"""
from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping

import numpy as np

from bmfcp.params.errors import InputError

#: the longest ``repr`` of a bad value a message shows (longer ones are cut in the middle)
MAX_SHOWN = 80


class Shown:
    """A bad value as a message shows it: its ``repr``, cut to :data:`MAX_SHOWN` characters
    (a 10,000-element list or a 300-digit number must not fill the terminal). ``value``: the
    value itself."""

    __slots__ = ("value", "text")

    def __init__(self, value):
        self.value = value
        try:
            text = repr(value)
        except Exception:          # noqa: BLE001 - a user object whose repr fails
            text = f"<{type(value).__name__}>"
        text = " ".join(text.split())            # (an array's repr spans lines)
        if len(text) > MAX_SHOWN:
            half = (MAX_SHOWN - 5) // 2
            text = f"{text[:half]} ... {text[-half:]}"
        self.text = text

    def __repr__(self):
        return self.text

    def __eq__(self, other):
        return self.value == (other.value if isinstance(other, Shown) else other)

    __hash__ = None


def shown(value) -> Shown:
    """``value`` as a message shows it (:class:`Shown`)."""
    return value if isinstance(value, Shown) else Shown(value)


def is_traced(x) -> bool:
    """True if ``x`` is a JAX tracer (a value inside a transformed function): not checked, so
    that no check turns a traced value concrete."""
    import sys
    jax = sys.modules.get("jax")          # (no tracer exists if JAX was never imported)
    return jax is not None and isinstance(x, jax.core.Tracer)


def _type_name(value) -> str:
    return type(value).__name__


def _fail(message, name, value, allowed):
    raise InputError(message, field=name, value=shown(value), allowed=allowed)


def _is_bool(value) -> bool:
    return isinstance(value, (bool, np.bool_))


def check_number(name: str, value, *, finite: bool = True, integer: bool = False, minimum=None,
                 positive: bool = False, none_ok: bool = False, unit: str = ""):
    """A real number: ``float`` (``int`` with ``integer=True``), or None when ``none_ok``.
    Refused: None, bools, strings, containers, complex numbers, arrays that are not one number;
    nan/inf when ``finite``; a fractional number when ``integer``; below ``minimum`` or not
    above 0 when ``positive`` (for sizes, counts and tolerances, not physical ranges)."""
    if value is None and none_ok:
        return None
    unit_text = f" [{unit}]" if unit else ""
    what = ("a whole number" if integer else ("a finite number" if finite else "a number")) + unit_text
    if minimum is not None:
        what += f" >= {minimum:g}"
    if positive:
        what += " > 0"
    if none_ok:
        what += ", or None"
    if value is None or _is_bool(value) or isinstance(value, (str, bytes)):
        _fail("must be a number", name, value, what)
    if isinstance(value, numbers.Real):
        x = value
    else:
        try:
            a = np.asarray(value)
        except Exception:          # noqa: BLE001 - any object numpy cannot read is not a number
            _fail("must be a number", name, value, what)
        if a.shape != () or a.dtype.kind not in "iuf":
            _fail("must be one number" if a.shape != () else "must be a number", name, value, what)
        x = a.item()
    if integer:
        if not isinstance(x, numbers.Integral):
            if not (math.isfinite(x) and float(x).is_integer()):
                _fail("must be a whole number", name, value, what)
        x = int(x)
    else:
        try:
            x = float(x)
        except OverflowError:      # an int too large for a float64
            x = math.copysign(math.inf, x)
        if finite and not math.isfinite(x):
            _fail("must be finite", name, value, what)
    if minimum is not None and x < minimum or positive and not x > 0:
        _fail("too small", name, value, what)
    return x


def check_flag(name: str, value) -> bool:
    """``True`` or ``False`` (a numpy bool too)."""
    if not _is_bool(value):
        _fail("must be True or False", name, value, "True or False")
    return bool(value)


def check_string(name: str, value, *, choices=None, empty_ok: bool = True, none_ok: bool = False):
    """A ``str`` (one of ``choices`` if given; not empty unless ``empty_ok``), or None when ``none_ok``."""
    if value is None and none_ok:
        return None
    allowed = (", ".join(repr(c) for c in choices) if choices is not None else
               "a text" + ("" if empty_ok else " (not empty)")) + (", or None" if none_ok else "")
    if not isinstance(value, str):
        _fail("must be a text (str)", name, value, allowed)
    if not empty_ok and not value.strip():
        _fail("must not be empty", name, value, allowed)
    if choices is not None and value not in choices:
        _fail("not one of the choices", name, value, allowed)
    return value


def _shape_text(shape) -> str:
    dims = ["N" if d is None else str(d) for d in shape]
    return "(" + ", ".join(dims) + ("," if len(dims) == 1 else "") + ")"


def _matches(shape, pattern) -> bool:
    return len(shape) == len(pattern) and all(p is None or p == s for s, p in zip(shape, pattern))


def check_array(name: str, value, *, shapes=None, finite: bool = True, what: str = "numbers",
                allowed: str | None = None) -> np.ndarray:
    """``value`` as a float64 array (``np.asarray(value, dtype=float)``). ``shapes``: the shapes
    allowed, ``None`` in one standing for any length (``((5,), (None, 5))``: 5 numbers, or N rows
    of 5); ``finite``: no nan/inf. Refused: None, bools, strings, ragged or nested non-numeric
    containers, complex numbers. ``allowed``: how the message describes what is allowed."""
    if allowed is None:
        allowed = (" or ".join(_shape_text(s) for s in shapes) + " " if shapes else "") + \
            ("finite " if finite else "") + what
    if value is None or _is_bool(value) or isinstance(value, (str, bytes, Mapping)):
        _fail(f"must be {what}", name, value, allowed)
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in "iuf":
            raise TypeError
        a = np.asarray(value, dtype=float)
    except Exception:              # noqa: BLE001 - ragged lists, strings, objects: not numbers
        _fail(f"must be {what}", name, value, allowed)
    if shapes is not None and not any(_matches(a.shape, s) for s in shapes):
        _fail(f"has the wrong shape {a.shape}", name, value, allowed)
    if finite and not np.all(np.isfinite(a)):
        _fail("must be finite", name, value, allowed)
    return a


def check_names(name: str, value, allowed_names, *, what: str = "name", unique: bool = True) -> tuple:
    """A list or tuple of names (``str``), each one of ``allowed_names`` (each once when
    ``unique``), as a tuple. A bare string is refused (it is not a sequence of names)."""
    allowed_names = tuple(allowed_names)
    allowed = f"a list or tuple of {what}s" + (", each once" if unique else "") + ", from: " + \
        (", ".join(allowed_names) or "(none)")
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        _fail(f"must be a list or tuple of {what}s", name, value, allowed)
    seen = set()
    for k, n in enumerate(value):
        if not isinstance(n, str):
            _fail(f"a {what} must be a text (str)", f"{name}[{k}]", n, allowed)
        if n not in allowed_names:
            _fail(f"unknown {what}", f"{name}[{k}]", n, allowed)
        if unique and n in seen:
            _fail(f"the {what} is given twice", f"{name}[{k}]", n, allowed)
        seen.add(n)
    return tuple(value)


def check_mapping(name: str, value, *, allowed_keys=None, what: str = "key", values: str = "values",
                  none_ok: bool = True) -> dict:
    """A mapping (``dict``) whose keys are names (``str``), each one of ``allowed_keys`` if given;
    None gives ``{}`` when ``none_ok``. Returns a new dict (the caller's is never changed)."""
    if value is None and none_ok:
        return {}
    keys_text = ("one of: " + (", ".join(allowed_keys) or "(none)")) if allowed_keys is not None else "a name"
    allowed = f"a dict {what} -> {values} ({what}: {keys_text})" + (", or None" if none_ok else "")
    if not isinstance(value, Mapping):
        _fail(f"must be a dict of {what}s to {values}", name, value, allowed)
    for key in value:
        if not isinstance(key, str):
            _fail(f"a {what} must be a text (str)", name, key, allowed)
        if allowed_keys is not None and key not in allowed_keys:
            _fail(f"unknown {what}", f"{name}.{key}", key, allowed)
    return dict(value)


def check_instance(name: str, value, types, allowed: str, *, none_ok: bool = False):
    """``value`` must be an instance of ``types`` (or None when ``none_ok``)."""
    if value is None and none_ok:
        return None
    if not isinstance(value, types):
        _fail(f"wrong type: {_type_name(value)}", name, value, allowed + (", or None" if none_ok else ""))
    return value


def check_sequence(name: str, value, types, allowed: str, *, none_ok: bool = False) -> tuple:
    """A list or tuple whose every element is an instance of ``types``, as a tuple."""
    if value is None and none_ok:
        return ()
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        _fail(f"must be a list or tuple, not {_type_name(value)}", name, value, allowed)
    for k, x in enumerate(value):
        if not isinstance(x, types):
            _fail(f"wrong type: {_type_name(x)}", f"{name}[{k}]", x, allowed)
    return tuple(value)


def check_callable(name: str, value, allowed: str, *, none_ok: bool = True):
    """A function (anything callable), or None when ``none_ok``."""
    if value is None and none_ok:
        return None
    if not callable(value):
        _fail(f"must be callable, not {_type_name(value)}", name, value, allowed + (", or None" if none_ok else ""))
    return value


def check_path(name: str, value, *, none_ok: bool = True):
    """A file or folder path (``str`` or ``os.PathLike``), or None when ``none_ok``."""
    if value is None and none_ok:
        return None
    if isinstance(value, bytes) or not isinstance(value, (str, os.PathLike)):
        _fail("must be a path", name, value, "a str or pathlib.Path" + (", or None" if none_ok else ""))
    return value


#: what an ``overrides`` argument may be (``load_aircraft``, ``load_scenario``)
OVERRIDES_ALLOWED = ('a list of (path, value) pairs, e.g. [("mass.mass_kg", 13000.0)] '
                     '(bmfcp.params.overrides.parse_assignment("mass.mass_kg=13000") makes one from a --set text)')


def check_overrides(name: str, value) -> tuple:
    """``overrides`` of ``load_aircraft``/``load_scenario``: None or a list/tuple of ``(path,
    value)`` pairs with ``path`` a non-empty ``str``; returned as a tuple of pairs. (The path's
    form and the value are checked where they are applied, as a file's field is.)"""
    if value is None:
        return ()
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        _fail("must be a list of (path, value) pairs", name, value, OVERRIDES_ALLOWED)
    out = []
    for k, pair in enumerate(value):
        if isinstance(pair, (str, bytes)) or not isinstance(pair, (list, tuple)) or len(pair) != 2:
            _fail("must be a (path, value) pair", f"{name}[{k}]", pair, OVERRIDES_ALLOWED)
        path, v = pair
        if not isinstance(path, str) or not path.strip():
            _fail("the path must be a non-empty text (str)", f"{name}[{k}]", path, OVERRIDES_ALLOWED)
        out.append((path, v))
    return tuple(out)


__all__ = ["Shown", "shown", "is_traced", "check_number", "check_flag", "check_string", "check_array",
           "check_names", "check_mapping", "check_instance", "check_sequence", "check_callable", "check_path",
           "check_overrides", "OVERRIDES_ALLOWED", "MAX_SHOWN"]
