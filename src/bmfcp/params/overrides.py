"""``--set PATH=VALUE``: a field of a scenario or aircraft file replaced before the file is read,
so the value is checked exactly as if the file said it.

A PATH is dotted keys into the file's tables (``duration_s``, ``initial.speed_mps``,
``wind.north_mps``), ``[k]`` for the k-th table of an array of tables (``events[0].value``,
``inputs[1].amplitude_deg``), and, in an aircraft file, a force table by its label
(``forces.engines.power_max_w``). A missing last key is added (the file's reader then refuses it if
it is not a field); a missing table or index is refused here. VALUE is a TOML value (``31.5``,
``"wgs84"``, ``[1, 2]``, ``true``); anything that is not valid TOML is taken as a string.
"""
from __future__ import annotations

import re
import tomllib

from bmfcp.params.errors import InputError

#: the help text of the commands' ``--set`` option (run, batch)
SET_HELP = ("replace a field of the scenario file (initial.speed_mps=31, events[0].value=2) or, as aircraft.PATH, of "
            "its aircraft file (aircraft.mass.mass_kg=13000, aircraft.forces.engines.power_max_w=3.2e5), checked "
            "as the file is; repeatable")

_SEG = re.compile(r"([A-Za-z_][\w-]*)((?:\[\d+\])*)")


def parse_assignment(text: str, flag: str = "--set") -> tuple[str, object]:
    """``"initial.speed_mps=31.5"`` -> ``("initial.speed_mps", 31.5)``."""
    path, eq, raw = text.partition("=")
    path = path.strip()
    if not eq or not path:
        raise InputError("expected PATH=VALUE", field=flag, value=text,
                         allowed="e.g. initial.speed_mps=31.5 or aircraft.mass.mass_kg=13000")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    _segments(path, flag)          # the path's form, checked now
    return path, value


def _segments(path: str, flag: str) -> list:
    out = []
    for part in path.split("."):
        m = _SEG.fullmatch(part)
        if m is None:
            raise InputError("not a path of dotted keys with optional [index]", field=flag, value=path,
                             allowed="e.g. events[0].value, forces.engines.power_max_w")
        out.append(m.group(1))
        out += [int(k) for k in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


def apply(data: dict, assignments, *, file: str, flag: str = "--set") -> dict:
    """``data`` (a parsed TOML file) with each ``(path, value)`` of ``assignments`` set in place."""
    for path, value in assignments:
        segs = _segments(path, flag)
        node = data
        for i, seg in enumerate(segs[:-1]):
            node = _step(node, seg, segs[i + 1], path, file, flag)
        last = segs[-1]
        if isinstance(last, int):
            if not isinstance(node, list) or not 0 <= last < len(node):
                raise InputError("no such element to set", file=file, field=path, value=value,
                                 allowed=f"an index below {len(node) if isinstance(node, list) else 0}")
            node[last] = value
        elif isinstance(node, dict):
            node[last] = value
        else:
            raise InputError("the path leads into a value, not a table", file=file, field=path, value=value)
    return data


def _step(node, seg, nxt, path, file, flag):
    if isinstance(seg, int):
        if not isinstance(node, list) or not 0 <= seg < len(node):
            raise InputError("no such element", file=file, field=path,
                             allowed=f"an index below {len(node) if isinstance(node, list) else 0}")
        return node[seg]
    if not isinstance(node, dict):
        raise InputError("the path leads into a value, not a table", file=file, field=path)
    child = node.get(seg)
    if isinstance(child, list) and child and all(isinstance(e, dict) for e in child) and isinstance(nxt, str) \
            and any(e.get("label") == nxt for e in child):
        return _Labelled(child)          # forces.<label>...
    if child is None:
        child = node[seg] = {}
    return child


class _Labelled(dict):
    """An array of tables addressed by their ``label`` (an aircraft file's [[forces]])."""

    def __init__(self, tables):
        super().__init__({t.get("label"): t for t in tables})

    def get(self, key, default=None):
        return super().get(key, default)


__all__ = ["parse_assignment", "apply"]
