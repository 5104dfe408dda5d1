"""From an aircraft file's ``[[forces]]`` tables to force models.

``FORCE_TYPES`` is the one registry of force types: it maps the ``type`` string of a table to
a builder ``builder(table, folder) -> Force`` that reads and validates that table. Every force
type is registered the same way, by :func:`register` (the built-in ones in one block at the end
of this module, a user's from their own code). A new force model becomes available to
parameter files by its builder and one ``register`` line; nothing in the motion layer changes.
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Callable

from bmfcp.forces.aero import (Aerodynamics, ChakrabortyF18Coefficients, StabilityDerivativeCoefficients)
from bmfcp.forces.aero.derivatives import NAMES as DERIV_NAMES
from bmfcp.forces.aero.f18_polynomial import TERMS as F18_TERMS, read_polynomial_csv
from bmfcp.forces.base import Force, ResultantForce
from bmfcp.forces.gravity import UniformGravity
from bmfcp.forces.propulsion import Engine
from bmfcp.params.errors import InputError
from bmfcp.params import ranges
from bmfcp.params.schema import Table, data_path

import jax.numpy as jnp

#: what a force label may look like: it names the force's states (``<label>.<state>``), its
#: channels where two forces publish the same name (``<label>.<channel>``) and its parameters in
#: batch paths (``forces.<label>.<field>``), so it holds no dots or spaces
LABEL_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def _gravity(t: Table, base: Path) -> Force:
    """Builder for ``type = "gravity"``: the weight, with g from the environment (no keys)."""
    if t.has("g_mps2"):
        raise InputError("g is the environment's, no longer the gravity force's: declare it as [environment] "
                         "gravity_mps2 (the gravity force and the trim read it from there)", file=t.file,
                         field=t._field("g_mps2"), value=t.raw("g_mps2"),
                         allowed="[environment] gravity_mps2 = <g in m/s^2> (default 9.80665)")
    return UniformGravity()


def _reference(t: Table):
    return dict(wing_area=t.number("wing_area_m2", range=ranges.AREA_M2), span=t.number("span_m", range=ranges.LENGTH_M),
                chord=t.number("chord_m", range=ranges.LENGTH_M),
                r_ref_b=t.vector("reference_point_m", default=[0.0, 0.0, 0.0], range=ranges.BODY_POSITION_M))


def _f18_aero(t: Table, base: Path) -> Force:
    ref = _reference(t)
    path = data_path(t, "coefficients_file", base, "coefficient file")
    poly = read_polynomial_csv(path)
    missing = [k for k in F18_TERMS if k not in poly]
    if missing:
        raise InputError(f"coefficient file lacks terms {missing}", file=str(path), field="coefficient")
    cfg = t.table("configuration", required=False)
    inc = dict(delta_CL=0.0, delta_CD=0.0, delta_Cm=0.0)
    if cfg is not None:
        inc = {k: cfg.number(k, default=0.0, range=ranges.COEFFICIENT) for k in ("delta_CL", "delta_CD", "delta_Cm")}
        cfg.string("name", default="clean")
        cfg.finish()
    from bmfcp.forces.aero.f18_polynomial import configuration_inputs   # flaps, gear as control inputs
    coeffs = ChakrabortyF18Coefficients(
        poly={k: [jnp.asarray(c) for c in v] for k, v in poly.items() if k in F18_TERMS},
        Cl_dd=t.number("Cl_differential_elevator_per_rad", range=ranges.COEFFICIENT), **inc,
        **configuration_inputs(t.table("configuration_inputs", required=False)))
    return Aerodynamics(coeffs, **ref)


def _derivative_aero(t: Table, base: Path) -> Force:
    ref = _reference(t)
    d = t.table("derivatives")
    vals = {}
    for name in DERIV_NAMES:
        if d.has(name):
            vals[name] = d.number(name, range=ranges.COEFFICIENT)
    d.finish()
    return Aerodynamics(StabilityDerivativeCoefficients(**vals), **ref)


def _engine(t: Table, base: Path) -> Force:
    tmax = t.number("thrust_max_n", min_exclusive=0.0, range=ranges.THRUST_N)
    tidle = t.number("thrust_idle_n", default=0.0, max=tmax, range=ranges.THRUST_N)
    return Engine(thrust_max_n=tmax, thrust_idle_n=tidle,
                  lapse_exponent=t.number("lapse_exponent", default=0.7, range=ranges.LAPSE_EXPONENT),
                  r_eng_b=t.vector("position_m", default=[0.0, 0.0, 0.0], range=ranges.BODY_POSITION_M),
                  installation_angle=math.radians(t.number("installation_angle_deg", default=0.0,
                                                           range=ranges.INSTALLATION_ANGLE_DEG)),
                  throttle_control=t.string("throttle_control", default="throttle"),
                  label=t.string("label", default="engine") or "engine")


def _hydro(cls):
    """Builder for a hydro force: ``hull_file`` (TOML with the hull's ``[[segments]]``, relative to
    the aircraft file) plus the model's own keys, validated by its ``from_params``. An error in
    the hull file names the hull file and its field; an error in the force's own keys names the
    aircraft file's force table."""
    import tomllib

    from bmfcp.forces.hydro.hull import HullError, HullGeometry

    def build(t: Table, base: Path) -> Force:
        path = data_path(t, "hull_file", base, "hull file")
        try:
            raw = tomllib.loads(path.read_bytes().decode("utf-8"))
        except UnicodeDecodeError as e:
            raise InputError(f"not a UTF-8 text file ({e.reason})", file=str(path)) from None
        except tomllib.TOMLDecodeError as e:
            raise InputError(f"not valid TOML: {e}", file=str(path)) from None
        try:
            hull = HullGeometry.from_params(raw)
        except HullError as e:
            raise InputError(e.text, file=str(path), field=e.field, value=e.value, allowed=e.allowed) from None
        except ValueError as e:  # pragma: no cover - every hull check raises HullError
            raise InputError(str(e), file=str(path)) from None
        d = {k: v for k, v in t.data.items() if k not in ("label", "type", "hull_file", "source", "note")}
        t.ignore(*d)
        d["hull"] = hull
        try:
            return cls.from_params(d)
        except ValueError as e:
            raise InputError(str(e), file=t.file, field=t.path) from None
    return build
#: the one registry: ``type`` string of a ``[[forces]]`` table -> its builder (filled by :func:`register`)
FORCE_TYPES: dict[str, Callable[[Table, Path], Force]] = {}


def register(type_name: str, builder: Callable[[Table, Path], Force]):
    """Make a force model available to parameter files under ``type = "type_name"``:
    ``builder(table, folder)`` reads a :class:`~bmfcp.params.schema.Table` (the force table, its
    paths already absolute; ``folder``: the aircraft file's) and returns the :class:`Force`.
    Registering the same builder again changes nothing; a name taken by another builder is a
    ValueError (a type means one model)."""
    if not isinstance(type_name, str) or not LABEL_PATTERN.match(type_name):
        raise ValueError(f"a force type is a name of letters, digits and underscores, got {type_name!r}")
    if not callable(builder):
        raise ValueError(f"the builder of force type {type_name!r} is not callable: {builder!r}")
    old = FORCE_TYPES.get(type_name)
    if old is not None and old is not builder:
        raise ValueError(f"force type {type_name!r} is registered already (to {getattr(old, '__qualname__', old)})")
    FORCE_TYPES[type_name] = builder


def _default_label(t: Table, i: int, tables: list[Table]) -> str:
    """The label of a table that gives none: its type when no other table has that type or
    label, else ``<type>_<index>``."""
    kind = t.data.get("type") if isinstance(t.data.get("type"), str) else "force"
    taken = {x.data.get("label") for x in tables if isinstance(x.data.get("label"), str)}
    same = [x for x in tables if x.data.get("type") == kind and "label" not in x.data]
    if len(same) == 1 and kind not in taken:
        return kind
    label = f"{kind}_{i}"
    while label in taken:
        label += "_"
    return label


def _shared_contact_channels(forces: list, tables: list[Table]) -> list[tuple[str, ...]]:
    """Water-contact channels that two hydro forces on the same hull publish with the same value
    by construction (``water_contact``: any part of the hull wetted; ``hull_depth_m``: its deepest
    point's depth; ``draft_m``: keel depth at the same step segment): the aircraft publishes them
    once, from the first such force."""
    from bmfcp.forces.hydro import Buoyancy, PlaningHydrodynamics
    seen: set = set()
    omit = []
    for f, t in zip(forces, tables):
        drop = []
        if isinstance(f, (Buoyancy, PlaningHydrodynamics)):
            hull_file = str(t.data.get("hull_file"))
            step = f.step_segment if isinstance(f, Buoyancy) else f.surfaces[0]
            for name, key in (("water_contact", (hull_file,)), ("hull_depth_m", (hull_file,)),
                              ("draft_m", (hull_file, step))):
                if (name, key) in seen:
                    drop.append(name)
                seen.add((name, key))
        omit.append(tuple(drop))
    return omit


def build_resultant(tables: list[Table], base: Path) -> ResultantForce:
    """The force models of an aircraft file's ``[[forces]]`` tables, labelled.

    A label is unique and a name (letters, digits, underscores; ``LABEL_PATTERN``): it names the
    force's states and, where two forces publish a channel of the same name, that force's
    channel (``<label>.<channel>``, see :class:`ResultantForce`). A table without a label is
    labelled by its type. An aircraft has at most one ``gravity`` force."""
    forces, labels = [], []
    gravity_at = None
    for i, t in enumerate(tables):
        if t.has("label"):
            label = t.string("label")
            if not LABEL_PATTERN.match(label):
                raise InputError("not a valid force label", file=t.file, field=t._field("label"), value=label,
                                 allowed="a letter, then letters, digits or underscores (no dots, no spaces)")
        else:
            label = _default_label(t, i, tables)
        if label in labels:
            j = labels.index(label)
            raise InputError(f"force labels must be unique (forces[{j}] has the same label)", file=t.file,
                             field=t._field("label"), value=label)
        kind = t.string("type", choices=FORCE_TYPES)
        if kind == "gravity":
            if gravity_at is not None:
                raise InputError(f"an aircraft has one gravity force; forces[{gravity_at[0]}] (label "
                                 f"'{gravity_at[1]}') is one already", file=t.file, field=t._field("type"),
                                 value=kind, allowed="one [[forces]] table of type gravity (g itself is "
                                                     "[environment] gravity_mps2)")
            gravity_at = (i, label)
        # the builder reads the label the resultant uses (engines name their channels with it)
        view = Table(dict(t.data, label=label), t.file, t.path)
        view.ignore("label", "type")
        f = FORCE_TYPES[kind](view, base)
        view.finish()
        forces.append(f)
        labels.append(label)
    return ResultantForce(forces, labels, omit_channels=_shared_contact_channels(forces, tables))


def _daveml_wind_aero(t: Table, base: Path) -> Force:
    """Builder for ``type = "aero_daveml_wind"``: a DAVE-ML model that gives wind-axis drag (and
    lift) coefficients (``forces/aero/daveml_aero.py: DaveMLWindCoefficients``): the NESC sphere,
    cannonball and brick. Keys as ``aero_daveml_body`` (``model_file``, ``[forces.inputs]``,
    ``wing_area_m2``/``span_m``/``chord_m`` where the file gives none, ``moment_reference_mac``,
    ``reference_point_m``, ``atmosphere``, ``label``) plus ``[forces.set_outputs]``: output name =
    value, the outputs a case sets (the NESC "C_D set to zero")."""
    from bmfcp.forces.aero.daveml_aero import (DRAG_OUTPUT, STANDARD_INPUTS, WIND_MODEL_OUTPUTS,
                                               BodyAxisCoefficientAero, DaveMLWindCoefficients)
    from bmfcp.forces.f16_registry import _atmosphere, _geometry, _inputs, _load_model
    model = _load_model(t, base)
    if DRAG_OUTPUT not in model.outputs:
        raise InputError(f"the DAVE-ML model lacks the AIAA drag coefficient output {DRAG_OUTPUT}", file=t.file,
                         field=t._field("model_file"), allowed="a model with totalCoefficientOfDrag (a model "
                         "with body-axis coefficients is type aero_daveml_body)")
    body = [k for k in ("aeroBodyForceCoefficient_X", "aeroBodyForceCoefficient_Z") if k in model.outputs]
    if body:
        raise InputError(f"the DAVE-ML model gives body-axis force coefficients {body} besides the drag: "
                         "which is meant is not clear", file=t.file, field=t._field("model_file"),
                         allowed="a lift/drag model (type aero_daveml_wind) or a body-axis one (aero_daveml_body)")
    inputs = _inputs(t, model, STANDARD_INPUTS)
    if any(src == "power" for _, src, _ in inputs.bindings):
        raise InputError("source \"power\" is an engine's own state; an aero model cannot read it", file=t.file,
                         field=t._field("inputs"))
    fixed = {}
    st = t.table("set_outputs", required=False)
    if st is not None:
        for name in list(st.data):
            if name in ("source", "note"):
                continue
            if name not in model.outputs or name not in WIND_MODEL_OUTPUTS:
                raise InputError("not a coefficient output of the DAVE-ML model that this force reads",
                                 file=t.file, field=st._field(name),
                                 allowed=", ".join(k for k in WIND_MODEL_OUTPUTS if k in model.outputs))
            fixed[name] = st.number(name, range=ranges.COEFFICIENT)
        st.ignore("source", "note")
        st.finish()
    geo = _geometry(t, model)
    return BodyAxisCoefficientAero(
        DaveMLWindCoefficients(model, inputs, fixed), **geo,
        x_mrc_mac=t.number("moment_reference_mac", required=False, range=ranges.MAC_FRACTION),
        reference_point_b=t.vector("reference_point_m", default=[0.0, 0.0, 0.0], range=ranges.BODY_POSITION_M),
        atmosphere=_atmosphere(t), label=t.string("label", default="aero") or "aero")


# ----------------------------------------------------------------------------------------------
# the built-in force types (docs/architecture.md, "Adding a force type")
# ----------------------------------------------------------------------------------------------
def _register_builtin():
    from bmfcp.forces.f16_registry import build_daveml_body_aero, build_daveml_engine
    from bmfcp.forces.hydro import Buoyancy, PlaningHydrodynamics
    from bmfcp.forces.propeller import build_propeller
    register("gravity", _gravity)                                  # forces/gravity.py
    register("aero_f18_polynomial", _f18_aero)                     # forces/aero/f18_polynomial.py
    register("aero_stability_derivatives", _derivative_aero)       # forces/aero/derivatives.py
    register("engine", _engine)                                    # forces/propulsion.py
    register("aero_daveml_body", build_daveml_body_aero)           # forces/aero/daveml_aero.py
    register("engine_daveml", build_daveml_engine)                 # forces/propulsion_daveml.py
    register("aero_daveml_wind", _daveml_wind_aero)                # forces/aero/daveml_aero.py
    register("hydro_buoyancy", _hydro(Buoyancy))                   # forces/hydro/buoyancy.py
    register("hydro_planing", _hydro(PlaningHydrodynamics))        # forces/hydro/planing.py
    register("engine_propeller", build_propeller)                  # forces/propeller.py


_register_builtin()
