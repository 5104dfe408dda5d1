"""Aircraft parameter files (TOML): reading and validating everything but the force tables.

Switching aircraft is switching a file. A file holds the mass properties, the controls with
their limits, named body points and an array of ``[[forces]]`` tables; each force table is
validated by the force model it names (``forces/registry.py``). SI units; each number carries
its source in a ``source`` field or a comment.

Paths (``docs/aircraft_files.md``): ``extends`` names a built-in aircraft (``"f18harv"``) or a
``.toml`` path; every ``*_file`` value is a path relative to the file that declares it, an
absolute path, or ``"bmfcp:<path>"`` inside the package data folder (``params/data``). Each one
is made absolute when its declaring file is read, so a file works wherever it is copied to and
a derived file never reinterprets its base file's paths.
"""
from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bmfcp.params import ranges
from bmfcp.params.errors import InputError
from bmfcp.params.schema import (DATA_DIR, DATA_PREFIX, Table, resolve_data_path, resolve_named_file,
                                 expand_user, toml_key)

BUILTIN_DIR = Path(__file__).parent / "aircraft"
#: what ``[reference]`` may hold (for reports and the trim's angle-of-attack range)
REFERENCE_KEYS = ("alpha_min_deg", "alpha_max_deg", "wing_area_m2", "span_m", "chord_m")

#: the axes a control may trim (``[controls.<name>] trim``; motion/aircraft.py TRIM_AXES)
TRIM_AXES = ("pitch", "thrust", "roll", "yaw")


@dataclass
class ControlSpec:
    """One control of the aircraft file (``[controls.<name>]``), SI units."""
    name: str
    lower: float     # rad (an angle) or the setting's own unit (1)
    upper: float
    unit: str        # "rad" (min_deg/max_deg given) or "1" (min/max given)
    drives: dict = field(default_factory=dict)   # force-model input -> gain (the mixer); {} = {name: 1}
    trim_axis: str = ""                           # one of TRIM_AXES, "none" (held at its default in a
                                                  # trim), or "" (not given: the driven input's axis)
    trim_gain: float = 1.0                        # deflection per unit of the axis's trim unknown
    default: float = 0.0                          # the value where nothing sets it (SI)


def _control(ct: Table, cname: str, fname: str) -> ControlSpec:
    """One ``[controls.<name>]`` table: ``min_deg``/``max_deg`` (an angle) or ``min``/``max`` (a
    dimensionless setting), ``default_deg``/``default``, ``drives``, ``trim``, ``trim_gain``."""
    if not cname.isidentifier():
        raise InputError("a control name is a word of letters, digits and _", file=fname, field=ct.path,
                         allowed="e.g. elevator, throttle_1, flap_te")
    angle = ct.has("min_deg") or ct.has("max_deg")
    setting = ct.has("min") or ct.has("max")
    if angle == setting:
        raise InputError("give the limits in degrees (min_deg, max_deg: an angle) or without unit (min, max: a "
                         "setting such as a throttle), one pair", file=fname, field=ct.path,
                         allowed="min_deg and max_deg, or min and max")
    if angle:
        lim = ranges.CONTROL_ANGLE_DEG
        lo, hi = math.radians(ct.number("min_deg", range=lim)), math.radians(ct.number("max_deg", range=lim))
        default = math.radians(ct.number("default_deg", default=0.0, range=lim))
        unit, dkey = "rad", "default_deg"
    else:
        lim = ranges.CONTROL_SETTING
        lo, hi = ct.number("min", range=lim), ct.number("max", range=lim)
        default = ct.number("default", default=lo if lo > 0.0 or hi < 0.0 else 0.0, range=lim)
        unit, dkey = "1", "default"
    if not lo < hi:
        raise InputError("control lower limit must be below the upper limit", file=fname, field=ct.path,
                         value=[lo, hi])
    if not lo - 1e-12 <= default <= hi + 1e-12:
        raise InputError("the default value lies outside the control's limits", file=fname, field=ct._field(dkey),
                         value=math.degrees(default) if unit == "rad" else default,
                         allowed=f"{math.degrees(lo) if unit == 'rad' else lo:g} .. "
                                 f"{math.degrees(hi) if unit == 'rad' else hi:g}")
    drives = {}
    if ct.has("drives"):
        dt = ct.table("drives")
        for inp in list(dt.data):
            if inp in ("source", "note"):
                continue
            if not inp.isidentifier():
                raise InputError("a force-model input name is a word of letters, digits and _", file=fname,
                                 field=dt._field(inp))
            drives[inp] = dt.number(inp, range=ranges.MIXER_GAIN)
            if drives[inp] == 0.0:
                raise InputError("a gain of 0 drives nothing (leave the input out)", file=fname,
                                 field=dt._field(inp), value=0.0)
        dt.finish()
        if not drives:
            raise InputError("drives names no force-model input", file=fname, field=dt.path,
                             allowed="e.g. drives = { elevator = 0.5, elevator_differential = 0.5 }")
    axis = ct.string("trim", default="", choices=set(TRIM_AXES) | {"none", ""})
    gain = ct.number("trim_gain", default=1.0, range=ranges.MIXER_GAIN)
    if gain == 0.0:
        raise InputError("a trim gain of 0 moves nothing", file=fname, field=ct._field("trim_gain"), value=0.0,
                         allowed="a nonzero number (the deflection per unit of the axis's trim unknown)")
    if ct.has("trim_gain") and axis in ("", "none"):
        raise InputError("trim_gain without trim", file=fname, field=ct._field("trim_gain"),
                         allowed=f"give trim = one of {', '.join(TRIM_AXES)}")
    ct.finish()
    return ControlSpec(cname, lo, hi, unit, drives, axis, gain, default)


@dataclass
class AircraftSpec:
    name: str
    description: str
    file: Path
    mass_kg: float
    inertia_kgm2: np.ndarray
    controls: list[ControlSpec]
    points_m: dict[str, list[float]]
    forces: list[Table]
    reference: dict = field(default_factory=dict)   # wing area, span, chord (for reports)
    environment: dict = field(default_factory=dict)  # atmosphere model and its options, terrain, gravity
    cg_mac: float | None = None                      # CM along the MAC (fraction, + aft); None: not declared


def list_builtin() -> list[str]:
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


def resolve(name_or_path) -> Path:
    """A built-in name or a path to an aircraft ``.toml`` file; anything else is an InputError
    (``None``, an empty string, a directory, a file that does not exist)."""
    return resolve_named_file(name_or_path, BUILTIN_DIR, "aircraft")


def _absolute_paths(node, declaring_file: Path, where: str = ""):
    """Every string under a key ending in ``_file``, anywhere in the tables, made absolute
    (in place) against the file that declares it; a path that names no file is refused here,
    naming that file."""
    if isinstance(node, dict):
        for k, v in node.items():
            here = f"{where}.{toml_key(k)}" if where else toml_key(k)
            if isinstance(k, str) and k.endswith("_file") and isinstance(v, str):
                path = resolve_data_path(v, Path(declaring_file).resolve().parent, file=str(declaring_file), field=here)
                if not path.is_file():
                    raise InputError("data file not found" + (" (is a directory)" if path.is_dir() else ""),
                                     file=str(declaring_file), field=here, value=f"{v} -> {path}",
                                     allowed=f"an existing file: relative to {Path(declaring_file).resolve().parent}, "
                                             f"absolute, or {DATA_PREFIX}<path in {DATA_DIR}>")
                node[k] = str(path)
            else:
                _absolute_paths(v, declaring_file, here)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            _absolute_paths(v, declaring_file, f"{where}[{i}]")


def _inertia(t: Table) -> np.ndarray:
    f = t.file
    if t.has("tensor_kgm2"):
        M = t.raw("tensor_kgm2")
        ok = isinstance(M, list) and len(M) == 3 and all(isinstance(r, list) and len(r) == 3 for r in M)
        if not ok or any(isinstance(x, bool) or not isinstance(x, (int, float)) for r in M for x in r):
            raise InputError("must be a 3x3 array of numbers", file=f, field=t._field("tensor_kgm2"), value=M)
        try:
            J = np.array(M, dtype=float)
        except OverflowError:        # an integer beyond float64
            raise InputError("must be finite", file=f, field=t._field("tensor_kgm2"), value=M) from None
        if not np.all(np.isfinite(J)):
            raise InputError("must be finite", file=f, field=t._field("tensor_kgm2"), value=M)
        for i, j in zip(*np.nonzero(~ranges.PRODUCT_OF_INERTIA_KGM2.contains(J))):
            ranges.PRODUCT_OF_INERTIA_KGM2.check(J[i, j], file=f, field=f"{t._field('tensor_kgm2')}[{i}][{j}]",
                                                 name="J[i][j]")
        if not np.allclose(J, J.T, rtol=1e-9, atol=1e-12 * np.max(np.abs(J))):
            raise InputError("inertia tensor is not symmetric", file=f, field=t._field("tensor_kgm2"),
                             value=M, allowed="J[i][j] == J[j][i]")
    else:
        Ixx = t.number("Ixx_kgm2", range=ranges.INERTIA_KGM2)
        Iyy = t.number("Iyy_kgm2", range=ranges.INERTIA_KGM2)
        Izz = t.number("Izz_kgm2", range=ranges.INERTIA_KGM2)
        # products of inertia as integrals (Ixz = int x z dm), the tensor carries them negated
        Ixz = t.number("Ixz_kgm2", default=0.0, range=ranges.PRODUCT_OF_INERTIA_KGM2)
        Ixy = t.number("Ixy_kgm2", default=0.0, range=ranges.PRODUCT_OF_INERTIA_KGM2)
        Iyz = t.number("Iyz_kgm2", default=0.0, range=ranges.PRODUCT_OF_INERTIA_KGM2)
        J = np.array([[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]])
    check_inertia_tensor(J, file=f, field=t.path)
    return J


def check_inertia_tensor(J, *, file=None, field="inertia"):
    """Refuse an inertia tensor [kg m^2] no real body has: not positive definite, principal
    moments that violate the triangle inequality, or outside :data:`ranges.INERTIA_KGM2`
    (the file's tensor, and a batch's dispersed one: ``inertia_scale``, ``inertia_b``)."""
    ev = np.linalg.eigvalsh(np.asarray(J, dtype=float))
    if ev[0] <= 0:
        raise InputError("inertia tensor is not positive definite", file=file, field=field,
                         value=[float(x) for x in ev], allowed="all principal moments > 0")
    a, b, c = ev
    if a + b < c * (1 - 1e-9):
        raise InputError("principal moments violate the triangle inequality (no real body has them)",
                         file=file, field=field, value=[float(x) for x in ev], allowed="I1 + I2 >= I3")
    if not np.all(ranges.INERTIA_KGM2.contains(ev)):
        raise InputError("a principal moment of inertia out of range", file=file, field=field,
                         value=[float(x) for x in ev], allowed=ranges.INERTIA_KGM2.allowed("I"))


def _merge(base, over, file, path=""):
    """Deep merge for ``extends``: tables merge key by key, ``[[forces]]`` merge by ``label``
    (a derived table with a new label is appended), every other value is replaced."""
    out = dict(base)
    for k, v in over.items():
        here = f"{path}.{k}" if path else k
        if k == "forces" and isinstance(v, list) and isinstance(base.get(k), list):
            merged = [dict(x) for x in base[k]]
            labels = [x.get("label") for x in merged]
            for i, t in enumerate(v):
                lab = t.get("label") if isinstance(t, dict) else None
                if lab is None:
                    raise InputError("a force table in a file that extends another needs a 'label'", file=file,
                                     field=f"forces[{i}].label")
                if lab in labels:
                    j = labels.index(lab)
                    merged[j] = _merge(merged[j], t, file, f"forces[{j}]")
                else:
                    merged.append(dict(t))
                    labels.append(lab)
            out[k] = merged
        elif isinstance(v, dict) and isinstance(base.get(k), dict):
            out[k] = _merge(base[k], v, file, here)
        else:
            out[k] = v
    return out


def _resolve_base(ext, path: Path) -> Path:
    """The file ``extends = ext`` in ``path`` names: a built-in aircraft (a bare name such as
    ``"f18harv"``) or a ``.toml`` path relative to ``path``'s folder (or absolute)."""
    fname = str(path)
    allowed = ("a built-in aircraft (" + ", ".join(list_builtin()) + ") or a path to a .toml file, relative to "
               "this file or absolute")
    if not isinstance(ext, str) or not ext.strip():
        raise InputError("must be a built-in aircraft name or a path to a .toml file", file=fname, field="extends",
                         value=ext, allowed=allowed)
    is_path = ext.endswith(".toml") or "/" in ext or "\\" in ext or ext.startswith((".", "~"))
    if not is_path:
        cand = BUILTIN_DIR / f"{ext}.toml"
        if not cand.is_file():
            raise InputError("unknown built-in aircraft", file=fname, field="extends", value=ext, allowed=allowed)
        return cand.resolve()
    p = expand_user(ext, file=fname, field="extends")
    bpath = (p if p.is_absolute() else path.resolve().parent / p).resolve()
    if not bpath.is_file():
        raise InputError("base file not found" + (" (is a directory)" if bpath.is_dir() else ""), file=fname,
                         field="extends", value=f"{ext} -> {bpath}", allowed=allowed)
    return bpath


def _read_toml(path: Path, seen=()) -> dict:
    fname = str(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(f"not a UTF-8 text file ({e.reason} at byte {e.start})", file=fname) from None
    except OSError as e:
        raise InputError(f"cannot read the aircraft file: {e.strerror or e}", file=fname) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"not valid TOML: {e}", file=fname) from None
    _absolute_paths(data, path)
    if "extends" not in data:
        return data
    bpath = _resolve_base(data.pop("extends"), path)
    if bpath in seen or bpath == path.resolve():
        raise InputError("files extend each other in a cycle", file=fname, field="extends", value=str(bpath))
    base = _read_toml(bpath, seen + (path.resolve(),))
    _remove(base, data.pop("remove", []), fname)
    return _merge(base, data, fname)


def _remove(base: dict, paths, fname: str):
    """``remove = ["controls.throttle", "forces.engines"]`` in a file that extends another: drop
    those entries of the base before the merge (a table key by its dotted path, a force table
    by its label); a path that names nothing in the base is an InputError."""
    if not isinstance(paths, list) or not all(isinstance(p, str) and p for p in paths):
        raise InputError("must be a list of dotted paths into the base file", file=fname, field="remove",
                         value=paths, allowed='e.g. remove = ["controls.throttle", "forces.engines"]')
    for i, p in enumerate(paths):
        parts = p.split(".")
        if parts[0] == "forces" and len(parts) == 2 and isinstance(base.get("forces"), list):
            labels = [t.get("label") for t in base["forces"]]
            if parts[1] not in labels:
                raise InputError("the base file has no force table with this label", file=fname,
                                 field=f"remove[{i}]", value=p, allowed=", ".join(f"forces.{x}" for x in labels if x))
            del base["forces"][labels.index(parts[1])]
            continue
        node = base
        for k in parts[:-1]:
            node = node.get(k) if isinstance(node, dict) else None
        if not isinstance(node, dict) or parts[-1] not in node:
            raise InputError("names nothing in the base file", file=fname, field=f"remove[{i}]", value=p,
                             allowed="a dotted path of a key the base file has (controls.<name>, points.<name>_m, "
                                     "forces.<label>)")
        del node[parts[-1]]


EARTH_KEYS = ("earth", "latitude_deg", "longitude_deg", "earth_rotation_radps", "sphere_radius_m")


def read_earth_keys(etab) -> dict:
    """The Earth model keys of an ``[environment]`` table (an aircraft file's or a scenario's):
    ``earth`` = ``flat`` (default) | ``sphere`` | ``wgs84``; for a round Earth ``latitude_deg``
    (geodetic, [-90, 90]) and ``longitude_deg`` ([-180, 180]) of the local frame's origin,
    ``earth_rotation_radps`` (default: WGS-84's 7.292115e-5; 0 for a non-rotating Earth) and, for
    the sphere, ``sphere_radius_m`` (default: the NESC sphere's 6,371,007.385 m). Only the keys the
    table gives are returned (degrees kept as given; the assembly converts)."""
    out = {}
    kind = etab.string("earth", required=False, choices={"flat", "sphere", "wgs84"})
    if kind is not None:
        out["earth"] = kind
    round_keys = (("latitude_deg", dict(min=-90.0, max=90.0)), ("longitude_deg", dict(min=-180.0, max=180.0)),
                  ("earth_rotation_radps", dict(min=0.0, max=1e-3)), ("sphere_radius_m", dict(range=ranges.EARTH_RADIUS_M)))
    for key, lim in round_keys:
        v = etab.number(key, required=False, **lim)
        if v is None:
            continue
        if kind == "flat":
            raise InputError(f"{key} applies to a round Earth", file=etab.file, field=etab._field(key), value=v,
                             allowed='earth = "sphere" or "wgs84" in the same table')
        if key == "sphere_radius_m" and kind == "wgs84":
            raise InputError("sphere_radius_m applies to earth = \"sphere\" only", file=etab.file,
                             field=etab._field(key), value=v, allowed='earth = "sphere"')
        out[key] = v
    return out


WAVE_KINDS = ("airy", "jonswap", "pierson_moskowitz")


def _wave_integer(w, key, lo, hi, default=None):
    v = w.raw(key, default=default)
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise InputError("must be a whole number in range", file=w.file, field=w._field(key), value=v,
                         allowed=f"an integer in [{lo}, {hi}]")
    return v


def read_wave_keys(etab) -> dict:
    """The ``waves`` table of an ``[environment]`` table (an aircraft file's or a scenario's;
    inline ``waves = { kind = ..., ... }`` or a ``[environment.waves]`` sub-table, the same
    TOML), checked key by key (docs/waves.md). Returns ``{"waves": {...}}`` with the numbers
    as given (degrees kept; the assembly converts), or ``{}`` when there is no ``waves`` key.

    - ``kind = "airy"``: ``height_m`` (crest to trough, > 0), ``period_s`` (> 0), optional
      ``from_deg`` (the direction the waves come *from*, degrees true: 0 from the north, 90 from
      the east; default 0), ``phase_deg`` (default 0: a crest at the origin at t = 0).
    - ``kind = "jonswap"`` | ``"pierson_moskowitz"``: ``hs_m`` (> 0), ``tp_s`` (> 0), optional
      ``from_deg`` (mean direction, as above), ``seed`` (integer >= 0, default 0), ``gamma``
      (JONSWAP only, [1, 10], default 3.3), ``components`` (16..4096, default 200), ``cutoff``
      (the highest frequency over the peak frequency, [2, 20], default 5), ``spreading_n``
      (cos^n directional spreading, [1, 50]; default: long-crested).
    - any kind: ``depth_m`` (> 0; default deep water).
    Wave steepness and depth limits are checked where the sea is built (they need the
    dispersion relation): boundary/assembly.py ``water_from_keys``."""
    w = etab.table("waves", required=False)
    if w is None:
        return {}
    kind = w.string("kind", choices=set(WAVE_KINDS))
    if w.has("direction_deg"):
        raise InputError("ambiguous direction key", file=w.file, field=w._field("direction_deg"),
                         value=w.data["direction_deg"],
                         allowed="from_deg: the direction the waves come from, degrees true (0 = from the north, "
                                 "90 = from the east; they travel toward from_deg + 180)")
    out = {"kind": kind}
    if kind == "airy":
        out["height_m"] = w.number("height_m", min_exclusive=0.0, max=50.0)
        out["period_s"] = w.number("period_s", min_exclusive=0.0, max=60.0)
        out["phase_deg"] = w.number("phase_deg", default=0.0, min=-360.0, max=360.0)
    else:
        out["hs_m"] = w.number("hs_m", min_exclusive=0.0, max=30.0)
        out["tp_s"] = w.number("tp_s", min_exclusive=0.0, max=60.0)
        out["seed"] = _wave_integer(w, "seed", 0, 2 ** 31 - 1, default=0)
        if kind == "jonswap":
            out["gamma"] = w.number("gamma", default=3.3, min=1.0, max=10.0)
        elif w.has("gamma"):
            raise InputError("gamma is the JONSWAP peak enhancement; the Pierson-Moskowitz spectrum has none",
                             file=w.file, field=w._field("gamma"), value=w.data["gamma"],
                             allowed='kind = "jonswap" with gamma, or no gamma')
        out["components"] = _wave_integer(w, "components", 16, 4096, default=200)
        out["cutoff"] = w.number("cutoff", default=5.0, min=2.0, max=20.0)
        sn = w.number("spreading_n", required=False, min=1.0, max=50.0)
        if sn is not None:
            out["spreading_n"] = sn
    out["from_deg"] = w.number("from_deg", default=0.0, min=-360.0, max=360.0)
    depth = w.number("depth_m", required=False, range=ranges.WATER_DEPTH_M)
    if depth is not None:
        out["depth_m"] = depth
    w.finish()
    return {"waves": out}


def load_spec(name_or_path, overrides=()) -> AircraftSpec:
    """Read and validate an aircraft file. A file may start with ``extends = "base.toml"`` and
    give only what differs (a configuration, a loading): tables merge key by key and force
    tables merge by their ``label``. ``overrides``: ``(path, value)`` pairs set in the file's
    data before it is read (``--set aircraft.PATH=VALUE``, :mod:`bmfcp.params.overrides`)."""
    path = resolve(name_or_path)
    fname = str(path)
    data = _read_toml(path)
    if overrides:
        from bmfcp.params.overrides import apply
        apply(data, overrides, file=f"{fname} (--set)")
    top = Table(data, fname)
    name = top.string("name")
    if not name.strip() or not name.isprintable():
        raise InputError("must be a non-empty name of printable characters", file=fname, field="name", value=name,
                         allowed="a name such as \"f18harv\"")
    description = top.string("description", default="")
    mass = top.table("mass")
    mass_kg = mass.number("mass_kg", range=ranges.MASS_KG)
    # the CM along the MAC, a fraction of it from its leading edge, positive aft (read by force
    # models whose moment reference is placed along the MAC: the F-16's DAVE-ML aerodynamics)
    cg_mac = mass.number("cg_mac", required=False, range=ranges.MAC_FRACTION)
    mass.finish()
    J = _inertia(inertia := top.table("inertia"))
    inertia.finish()

    controls = []
    ctab = top.table("controls", required=False)      # an aircraft may have none (a brick)
    if ctab is not None:
        for cname in list(ctab.data):
            if cname in ("source", "note"):
                continue
            controls.append(_control(ctab.table(cname), cname, fname))
        ctab.finish()

    points = {}
    ptab = top.table("points", required=False)
    if ptab is not None:
        for pname in list(ptab.data):
            if pname in ("source", "note"):
                continue
            if not pname.endswith("_m"):
                raise InputError("point names end in _m (body axes from the CM, metres)", file=fname,
                                 field=f"points.{pname}")
            points[pname[:-2]] = ptab.vector(pname, range=ranges.BODY_POSITION_M)
        ptab.finish()

    ref = {}
    rtab = top.table("reference", required=False)
    if rtab is not None:
        for key, lim in (("wing_area_m2", ranges.AREA_M2), ("span_m", ranges.LENGTH_M), ("chord_m", ranges.LENGTH_M)):
            if rtab.has(key):
                ref[key] = rtab.number(key, range=lim)
        for key in ("alpha_min_deg", "alpha_max_deg"):
            if rtab.has(key):
                ref[key] = rtab.number(key, min=-180.0, max=180.0)
        if ("alpha_min_deg" in ref) != ("alpha_max_deg" in ref):
            missing = "alpha_max_deg" if "alpha_min_deg" in ref else "alpha_min_deg"
            raise InputError("give both ends of the angle-of-attack range, or neither", file=fname,
                             field=f"reference.{missing}", allowed="alpha_min_deg < alpha_max_deg, in degrees")
        if "alpha_min_deg" in ref and not ref["alpha_min_deg"] < ref["alpha_max_deg"]:
            raise InputError("the angle-of-attack range is empty", file=fname, field="reference.alpha_min_deg",
                             value=[ref["alpha_min_deg"], ref["alpha_max_deg"]],
                             allowed="alpha_min_deg < alpha_max_deg")
        rtab.finish()

    env = {}
    etab = top.table("environment", required=False)
    if etab is not None:
        env["atmosphere"] = etab.string("atmosphere", default="us1976", choices={"us1976", "stevens_lewis"})
        env["delta_temperature_k"] = etab.number("delta_temperature_k", default=0.0, range=ranges.DELTA_TEMPERATURE_K)
        if env["atmosphere"] != "us1976" and env["delta_temperature_k"] != 0.0:
            raise InputError("a temperature offset applies to the us1976 atmosphere only", file=fname,
                             field="environment.delta_temperature_k", value=env["delta_temperature_k"])
        env["water_density_kgm3"] = etab.number("water_density_kgm3", default=1025.0, range=ranges.WATER_DENSITY_KGM3)
        # level ground [m above mean sea level]; finite here, within the atmosphere models' altitude
        # range where the aircraft is assembled (boundary/assembly.py: the models live there)
        terrain = etab.number("terrain_elevation_m", required=False)
        if terrain is not None:
            env["terrain_elevation_m"] = terrain
        # the uniform gravitational acceleration [m/s^2] (default: standard gravity, 9.80665)
        g = etab.number("gravity_mps2", required=False, range=ranges.GRAVITY_MPS2)
        if g is not None:
            env["gravity_mps2"] = g
        env.update(read_earth_keys(etab))
        env.update(read_wave_keys(etab))       # waves = { kind = ..., ... } (docs/waves.md)
        if g is not None and env.get("earth", "flat") != "flat":
            raise InputError("a round Earth's gravitation follows from its position (J2); gravity_mps2 is the flat "
                             "Earth's uniform gravity", file=fname, field="environment.gravity_mps2", value=g,
                             allowed="no gravity_mps2 with earth = \"sphere\" or \"wgs84\"")
        etab.finish()

    forces = top.tables("forces")
    if not forces:
        raise InputError("an aircraft needs at least one [[forces]] table", file=fname, field="forces")
    top.finish()
    return AircraftSpec(name, description, path, mass_kg, J, controls, points, forces, ref, env, cg_mac)
