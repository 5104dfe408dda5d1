"""A small validator for TOML tables: types, ranges, required and unknown keys.

Each reader takes the table, the file name and the dotted path of the table, so that an error
names the file and the field. Force models use it to read their own tables.
"""
from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path
from typing import Any

from bmfcp.params.errors import InputError

#: the package data folder that ``"bmfcp:<path>"`` names (``bmfcp:f16/F16_aero.dml``)
DATA_DIR = Path(__file__).parent / "data"
DATA_PREFIX = "bmfcp:"


def resolve_data_path(value: str, folder, *, file=None, field=None) -> Path:
    """The absolute path a ``*_file`` value names: ``bmfcp:<path>`` inside the package data
    folder, an absolute path, or a path relative to ``folder`` (the declaring file's folder)."""
    allowed = (f"a path relative to {folder}, an absolute path, or {DATA_PREFIX}<path in {DATA_DIR}>, e.g. "
               f"{DATA_PREFIX}f16/F16_aero.dml")
    if not value.strip():
        raise InputError("empty file name", file=file, field=field, value=value, allowed=allowed)
    if value.startswith(DATA_PREFIX):
        rel = Path(value[len(DATA_PREFIX):])
        if not rel.parts or rel.is_absolute() or ".." in rel.parts:
            raise InputError("a bmfcp: path names a file inside the package data folder", file=file, field=field,
                             value=value, allowed=allowed)
        return (DATA_DIR / rel).resolve()
    p = expand_user(value, file=file, field=field)
    return (p if p.is_absolute() else Path(folder) / p).resolve()


def expand_user(value: str, *, file=None, field=None) -> Path:
    """``Path(value)`` with a leading ``~`` or ``~user`` expanded (an unknown user is an InputError)."""
    try:
        return Path(value).expanduser()
    except RuntimeError as e:
        raise InputError(f"cannot expand the home folder ({e})", file=file, field=field, value=value,
                         allowed="a path without ~, or ~ / ~user of an existing user") from None


def resolve_named_file(name_or_path, builtin_dir, what: str) -> Path:
    """A built-in name (``<builtin_dir>/<name>.toml``) or a path to a ``.toml`` file; anything
    else (``None``, a number, an empty string, a directory, a missing file) is an InputError."""
    names = sorted(q.stem for q in Path(builtin_dir).glob("*.toml"))
    a = "an" if what[:1] in "aeiou" else "a"
    choices = ", ".join(names) + f", or a path to {a} {what} .toml file"
    if isinstance(name_or_path, bytes) or not isinstance(name_or_path, (str, os.PathLike)):
        raise InputError(f"must be a built-in {what} name or a path to {a} {what} .toml file, not "
                         f"{type(name_or_path).__name__}", field=what, value=name_or_path, allowed=choices)
    text = os.fspath(name_or_path)
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"empty {what} name", field=what, value=text, allowed=choices)
    p = Path(text)
    if p.is_dir():
        raise InputError(f"is a directory, not {a} {what} file", file=str(p), field=what, value=text, allowed=choices)
    if p.suffix == ".toml" or p.exists():
        if not p.exists():
            raise InputError(f"{what} file not found", file=str(p))
        return p
    cand = Path(builtin_dir) / f"{text}.toml"
    if cand.is_file():
        return cand
    raise InputError(f"unknown {what}", field=what, value=text, allowed=choices)


def data_path(t: "Table", key: str, base: Path, what: str) -> Path:
    """The file a force table's ``key`` names, as an absolute path (``load_spec`` has already made
    the paths of aircraft files absolute; a table built in code may still hold a path relative
    to ``base`` or a ``bmfcp:`` path). Refuses a missing file, naming the table's field."""
    path = resolve_data_path(t.string(key), Path(base).resolve(), file=t.file, field=t._field(key))
    if not path.is_file():
        raise InputError(f"{what} not found", file=t.file, field=t._field(key), value=str(path))
    return path


def _floats(values) -> list:
    """Numbers as floats; a TOML integer beyond float64 (10**400) as an infinity."""
    out = []
    for x in values:
        try:
            out.append(float(x))
        except OverflowError:
            out.append(math.copysign(math.inf, x))
    return out


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+\Z")


def toml_key(key) -> str:
    """``key`` as TOML writes it in a dotted path: bare, or quoted (``""``, ``"wing area"``)."""
    key = str(key)
    return key if _BARE_KEY.match(key) else json.dumps(key, ensure_ascii=False)


class Table:
    """A view on one TOML table that remembers where it came from and which keys were read."""

    def __init__(self, data: dict, file: str, path: str = ""):
        if not isinstance(data, dict):
            raise InputError("expected a table", file=file, field=path or "<top>", value=data)
        self.data, self.file, self.path = data, file, path
        self._used: set[str] = set()

    def _field(self, key):
        key = toml_key(key)
        return f"{self.path}.{key}" if self.path else key

    def has(self, key) -> bool:
        return key in self.data

    def _get(self, key, default, required):
        self._used.add(key)
        if key not in self.data:
            if required:
                raise InputError("missing required field", file=self.file, field=self._field(key))
            return default
        return self.data[key]

    def number(self, key, *, default=None, required=True, min=None, max=None, min_exclusive=None, range=None):
        """The number at ``key`` as a float: finite, within ``min``/``max``/``min_exclusive`` (the
        field's own domain) and within ``range``, a :class:`bmfcp.params.ranges.Range` (the
        quantity's physical range, with its reason in the message)."""
        if default is not None:
            required = False
        v = self._get(key, default, required)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError("must be a number", file=self.file, field=self._field(key), value=v)
        try:
            v = float(v)
        except OverflowError:        # a TOML integer beyond float64 (10**400)
            v = math.copysign(math.inf, v)
        if not math.isfinite(v):
            raise InputError("must be finite", file=self.file, field=self._field(key), value=v)
        if range is not None:
            range.check(v, file=self.file, field=self._field(key), name=toml_key(key))
        if min is not None and v < min:
            raise InputError("out of range", file=self.file, field=self._field(key), value=v, allowed=f">= {min}")
        if min_exclusive is not None and v <= min_exclusive:
            raise InputError("out of range", file=self.file, field=self._field(key), value=v, allowed=f"> {min_exclusive}")
        if max is not None and v > max:
            raise InputError("out of range", file=self.file, field=self._field(key), value=v, allowed=f"<= {max}")
        return v

    def string(self, key, *, default=None, required=True, choices=None):
        if default is not None:
            required = False
        v = self._get(key, default, required)
        if v is None:
            return None
        if not isinstance(v, str):
            raise InputError("must be a string", file=self.file, field=self._field(key), value=v)
        if choices is not None and v not in choices:
            raise InputError("unknown value", file=self.file, field=self._field(key), value=v, allowed=", ".join(sorted(choices)))
        return v

    def vector(self, key, n=3, *, default=None, required=True, range=None):
        """A list of ``n`` finite numbers, each within ``range`` (a
        :class:`bmfcp.params.ranges.Range`) where one is given."""
        if default is not None:
            required = False
        v = self._get(key, default, required)
        if v is None:
            return None
        if (not isinstance(v, (list, tuple)) or len(v) != n
                or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v)):
            raise InputError(f"must be a list of {n} numbers", file=self.file, field=self._field(key), value=v)
        out = _floats(v)
        if not all(math.isfinite(x) for x in out):
            raise InputError("must be finite", file=self.file, field=self._field(key), value=v)
        self._in_range(key, out, range)
        return out

    def numbers(self, key, *, required=True, default=None, range=None):
        """A list of numbers of any length (each within ``range`` where one is given: then
        finite too)."""
        if default is not None:
            required = False
        v = self._get(key, default, required)
        if v is None:
            return None
        if not isinstance(v, (list, tuple)) or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v):
            raise InputError("must be a list of numbers", file=self.file, field=self._field(key), value=v)
        out = _floats(v)
        self._in_range(key, out, range)
        return out

    def _in_range(self, key, values, range):
        if range is None:
            return
        for i, x in enumerate(values):
            range.check(x, file=self.file, field=f"{self._field(key)}[{i}]", name=f"{toml_key(key)}[{i}]")

    def table(self, key, *, required=True) -> "Table | None":
        v = self._get(key, None, required)
        if v is None:
            return None
        return Table(v, self.file, self._field(key))

    def tables(self, key, *, required=True) -> list["Table"]:
        v = self._get(key, None, required)
        if v is None:
            return []
        if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
            raise InputError("must be an array of tables", file=self.file, field=self._field(key), value=type(v).__name__)
        return [Table(x, self.file, f"{self._field(key)}[{i}]") for i, x in enumerate(v)]

    def raw(self, key, *, default=None, required=False) -> Any:
        return self._get(key, default, required)

    def ignore(self, *keys):
        """Documentation-only keys (``source``, ``note``) that may appear anywhere."""
        self._used.update(keys)

    def finish(self):
        """Reject keys nobody read (a typo in a parameter name must not pass silently)."""
        self.ignore("source", "sources", "note", "notes")
        unknown = sorted(set(self.data) - self._used)
        if unknown:
            raise InputError("unknown key", file=self.file, field=self._field(unknown[0]),
                             allowed=", ".join(sorted(self._used - {"source", "sources", "note", "notes"})) or "(none)")
