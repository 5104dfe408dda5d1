"""Builders for the DAVE-ML force types (the NESC F-16 and any model with the same outputs).

``bmfcp.forces.registry`` registers them, as it does every built-in force type:

* ``type = "aero_daveml_body"`` (:func:`build_daveml_body_aero`) ->
  :class:`~bmfcp.forces.aero.daveml_aero.BodyAxisCoefficientAero` with
  :class:`~bmfcp.forces.aero.daveml_aero.DaveMLBodyCoefficients`
* ``type = "engine_daveml"`` (:func:`build_daveml_engine`) ->
  :class:`~bmfcp.forces.propulsion_daveml.DaveMLEngine`

Both take ``model_file`` (relative to the aircraft file), an optional ``[forces.inputs]`` table
``file input name = "source"`` (``docs/aircraft/f16.md`` lists the sources; AIAA standard
names such as ``trueAirspeed`` bind by default) and ``atmosphere = "environment"`` (default) or
``"stevens_lewis"``.
"""
from __future__ import annotations

from pathlib import Path

from bmfcp.forces.aero.daveml_aero import (ATMOSPHERES, STANDARD_INPUTS, SLUG, FT, BindingError,
                                           BodyAxisCoefficientAero, DaveMLBodyCoefficients, DaveMLInputs,
                                           reference_geometry)
from bmfcp.forces.base import Force
from bmfcp.forces.propulsion_daveml import GEARINGS, POWER_LAGS, DaveMLEngine, DaveMLEngineNoLag
from bmfcp.params import daveml
from bmfcp.params.errors import InputError
from bmfcp.params import ranges
from bmfcp.params.schema import Table, data_path

# slug ft^2 / s -> kg m^2 / s
SLUGFT2 = SLUG * FT * FT

ENGINE_DEFAULT_INPUTS = {"powerLeverAngle": "power", "altitudeMSL": "altitude", "mach": "mach"}


def _load_model(t: Table, base: Path) -> daveml.Model:
    path = data_path(t, "model_file", base, "DAVE-ML model file")
    try:
        return daveml.load(path)
    except daveml.DaveMLError as e:
        raise InputError(f"cannot read the DAVE-ML model: {e}", file=t.file, field=t._field("model_file"),
                         value=str(path)) from None


def _inputs(t: Table, model: daveml.Model, defaults: dict) -> DaveMLInputs:
    specs = {k: v for k, v in defaults.items() if k in model.inputs}
    it = t.table("inputs", required=False)
    if it is not None:
        for name in list(it.data):
            if name in ("source", "note"):
                continue
            if name not in model.inputs:
                raise InputError("not an input of the DAVE-ML model", file=t.file, field=it._field(name),
                                 allowed=", ".join(model.inputs))
            specs[name] = it.string(name)
        it.finish()
    try:
        return DaveMLInputs.build(model, specs)
    except BindingError as e:
        raise InputError(f"DAVE-ML input binding: {e}", file=t.file, field=t._field("inputs")) from None


def _atmosphere(t: Table):
    kind = t.string("atmosphere", default="environment", choices=ATMOSPHERES)
    cls = ATMOSPHERES[kind]
    return None if cls is None else cls()


def _geometry(t: Table, model) -> dict:
    """The reference geometry (``wing_area``, ``span``, ``chord`` [m, m^2]) of a DAVE-ML aero
    table: the file's ``wing_area_m2``/``span_m``/``chord_m``, or the model file's own values
    (``reference_geometry``); each must be given somewhere, and both, where both give it, alike."""
    geo_file = reference_geometry(model)
    geo = {}
    for key, field, lim in (("wing_area", "wing_area_m2", ranges.AREA_M2), ("span", "span_m", ranges.LENGTH_M),
                            ("chord", "chord_m", ranges.LENGTH_M)):
        v = t.number(field, required=False, range=lim)
        f = geo_file[key]
        if v is None and f is None:
            raise InputError("missing required field (the model file does not give it either)", file=t.file,
                             field=t._field(field))
        if v is not None and f is not None and abs(v - f) > 1e-6 * f:
            raise InputError(f"differs from the model file's value {f:.9g}", file=t.file, field=t._field(field),
                             value=v)
        geo[key] = v if v is not None else f
    return geo


def build_daveml_body_aero(t: Table, base: Path) -> Force:
    """Builder for ``type = "aero_daveml_body"`` tables: ``model_file``, ``[forces.inputs]``,
    ``wing_area_m2``/``span_m``/``chord_m`` (where the file gives none, or the same),
    ``moment_reference_mac`` (the MRC along the MAC: the model then reads the aircraft's
    ``[mass] cg_mac``), ``reference_point_m``, ``atmosphere``, ``label``."""
    model = _load_model(t, base)
    if not all(k in model.outputs for k in ("aeroBodyForceCoefficient_X", "aeroBodyMomentCoefficient_Yaw")):
        raise InputError("the DAVE-ML model lacks the AIAA body-axis coefficient outputs "
                         "(aeroBodyForceCoefficient_X..Z, aeroBodyMomentCoefficient_Roll..Yaw)",
                         file=t.file, field=t._field("model_file"))
    inputs = _inputs(t, model, STANDARD_INPUTS)
    if any(src == "power" for _, src, _ in inputs.bindings):
        raise InputError("source \"power\" is an engine's own state; an aero model cannot read it", file=t.file,
                         field=t._field("inputs"))
    geo = _geometry(t, model)
    if t.has("cg_mac"):
        raise InputError("the CM position is the aircraft's, not the aerodynamics': declare it as [mass] cg_mac "
                         "(this table keeps moment_reference_mac, where the model's moments are given)",
                         file=t.file, field=t._field("cg_mac"), value=t.raw("cg_mac"),
                         allowed="[mass] cg_mac = <fraction of the MAC, positive aft>")
    x_mrc = t.number("moment_reference_mac", required=False, range=ranges.MAC_FRACTION)
    return BodyAxisCoefficientAero(
        DaveMLBodyCoefficients(model, inputs), **geo, x_mrc_mac=x_mrc,
        reference_point_b=t.vector("reference_point_m", default=[0.0, 0.0, 0.0], range=ranges.BODY_POSITION_M),
        atmosphere=_atmosphere(t), label=t.string("label", default="aero") or "aero")


def build_daveml_engine(t: Table, base: Path) -> Force:
    """Builder for ``type = "engine_daveml"`` tables: ``model_file``, ``[forces.inputs]`` (one input
    bound to the engine's ``power``), ``position_m``, the angular momentum, ``throttle_gearing``,
    ``power_lag`` (``"stevens_lewis"``, the default: a power state with S&L's lag; ``"none"``: the
    file reads the commanded power, no state), ``throttle_control``, ``atmosphere``, ``label``."""
    model = _load_model(t, base)
    if "thrustBodyForce_X" not in model.outputs:
        raise InputError("the DAVE-ML model lacks the output thrustBodyForce_X", file=t.file,
                         field=t._field("model_file"))
    inputs = _inputs(t, model, ENGINE_DEFAULT_INPUTS)
    if not any(src == "power" for _, src, _ in inputs.bindings):
        raise InputError("no model input is bound to the engine's power state (source \"power\")", file=t.file,
                         field=t._field("inputs"))
    if t.has("angular_momentum_kgm2ps") and t.has("angular_momentum_slugft2ps"):
        raise InputError("give the angular momentum in one unit only", file=t.file,
                         field=t._field("angular_momentum_slugft2ps"))
    h = t.vector("angular_momentum_kgm2ps", default=[0.0, 0.0, 0.0])
    if t.has("angular_momentum_slugft2ps"):
        h = [SLUGFT2 * v for v in t.vector("angular_momentum_slugft2ps")]
    lag = t.string("power_lag", default="stevens_lewis", choices=POWER_LAGS)
    cls = DaveMLEngine if lag == "stevens_lewis" else DaveMLEngineNoLag
    try:
        return cls(model, inputs, r_thrust_b=t.vector("position_m", default=[0.0, 0.0, 0.0], range=ranges.BODY_POSITION_M),
                            angular_momentum_b=h,
                            gearing=t.string("throttle_gearing", default="stevens_lewis", choices=GEARINGS),
                            throttle_control=t.string("throttle_control", default="throttle"),
                            atmosphere=_atmosphere(t), label=t.string("label", default="engine") or "engine")
    except ValueError as e:
        raise InputError(str(e), file=t.file, field=t._field("model_file")) from None


__all__ = ["build_daveml_body_aero", "build_daveml_engine"]
