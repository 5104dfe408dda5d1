"""Assembling an aircraft from its parameter file: data (params) -> force models (forces) ->
the motion layer's Aircraft. Shared by every actor's interface (Python API, FMU, CLI)."""
from __future__ import annotations

import math

import jax.numpy as jnp

from bmfcp.environment import (ATMOSPHERE_MODELS, STANDARD_GRAVITY, CalmWater, Environment, StandardAtmosphere1976,
                               UniformGravityField)
from bmfcp.forces.registry import build_resultant
from bmfcp.motion.aircraft import Aircraft, Controls
from bmfcp.params.aircraft_file import EARTH_KEYS, load_spec
from bmfcp.params.arguments import check_overrides
from bmfcp.params.errors import InputError


def load_aircraft(name_or_path, overrides=()) -> Aircraft:
    """Build an aircraft from a built-in name (``bmfcp aircraft list``) or a TOML file path;
    ``overrides``: ``(path, value)`` pairs that replace fields of the file before it is read."""
    overrides = check_overrides("overrides", overrides)
    spec = load_spec(name_or_path, overrides)
    forces = build_resultant(spec.forces, spec.file.parent)
    alpha_limits = None
    if "alpha_min_deg" in spec.reference and "alpha_max_deg" in spec.reference:
        alpha_limits = (math.radians(spec.reference["alpha_min_deg"]), math.radians(spec.reference["alpha_max_deg"]))
    aircraft = Aircraft(
        name=spec.name, mass=jnp.asarray(spec.mass_kg), inertia_b=jnp.asarray(spec.inertia_kgm2), forces=forces,
        controls=build_controls(spec, forces), alpha_limits=alpha_limits, points_b={k: jnp.asarray(v) for k, v in spec.points_m.items()},
        environment=_environment(spec.environment), description=spec.description,
        x_cg_mac=_cg_mac(spec, forces),
    )
    aircraft = with_earth(aircraft, spec.environment, file=str(spec.file))
    terrain = spec.environment.get("terrain_elevation_m")
    if terrain is not None:
        aircraft = with_terrain(aircraft, terrain, file=str(spec.file), field="environment.terrain_elevation_m")
    if "waves" in spec.environment:
        aircraft = with_waves(aircraft, spec.environment["waves"], file=str(spec.file))
    return aircraft


def build_controls(spec, forces) -> Controls:
    """The aircraft's :class:`Controls` from its file's ``[controls]``: each control drives the
    force-model inputs its ``drives`` names (by default the input of its own name); a driven
    input that no force model reads is an InputError naming the file and the field. A control
    without a declared ``trim`` trims the axis of the input it drives with the largest gain, as
    the force models state it (``Force.control_axes``: an elevator pitch, a throttle thrust),
    or nothing (``trim = "none"`` says so explicitly)."""
    reads = forces.control_inputs()
    drives = []
    for c in spec.controls:
        d = c.drives or {c.name: 1.0}
        for inp in d:
            if inp not in reads:
                field = f"controls.{c.name}.drives.{inp}" if c.drives else f"controls.{c.name}"
                why = ("drives a force-model input that no force model of the aircraft reads" if c.drives else
                       "drives no force-model input: no force model reads an input of this name (say what it "
                       "drives with drives = { <input> = <gain>, ... })")
                raise InputError(why, file=str(spec.file), field=field, value=inp,
                                 allowed=", ".join(reads) if reads else "(the force models read no control input)")
        drives.append(tuple(d.items()))
    axes_of = forces.control_axes()
    trim_axis = []
    for c, d in zip(spec.controls, drives):
        if c.trim_axis:                                  # declared: an axis or "none"
            trim_axis.append("" if c.trim_axis == "none" else c.trim_axis)
            continue
        # not declared: the axis of the input it drives with the largest gain (the first such)
        ranked = sorted(((abs(g), i) for i, g in d if i in axes_of), key=lambda p: -p[0])
        trim_axis.append(axes_of[ranked[0][1]] if ranked else "")
    n = len(spec.controls)
    return Controls(names=tuple(c.name for c in spec.controls), units=tuple(c.unit for c in spec.controls),
                    lower=[c.lower for c in spec.controls] if n else jnp.zeros(0),
                    upper=[c.upper for c in spec.controls] if n else jnp.zeros(0),
                    default=[c.default for c in spec.controls] if n else jnp.zeros(0),
                    drives=tuple(drives), inputs=tuple(reads),
                    trim_axis=tuple(trim_axis),
                    trim_gain=tuple(float(c.trim_gain) for c in spec.controls))


def with_terrain(aircraft: Aircraft, elevation_m: float, *, file=None, field="terrain_elevation_m") -> Aircraft:
    """The aircraft over level ground at ``elevation_m`` above mean sea level [m]
    (``Environment.with_terrain``): a run stops where its lowest point reaches that ground
    unless a force model handles it. The elevation must be finite and within the altitude range
    of every atmosphere model of the aircraft (``environment.atmosphere.altitude_range``), or it
    is an InputError naming ``file`` and ``field``."""
    import dataclasses
    from bmfcp.environment.atmosphere import altitude_range
    if isinstance(elevation_m, bool) or not isinstance(elevation_m, (int, float)):
        raise InputError("must be a number", file=file, field=field, value=elevation_m,
                         allowed="a terrain elevation in metres above mean sea level")
    x = float(elevation_m)
    lo, hi, src = altitude_range(aircraft)
    if not (math.isfinite(x) and lo <= x <= hi):
        raise InputError("terrain elevation outside the atmosphere model's altitude range", file=file, field=field,
                         value=x, allowed=f"{lo:g} .. {hi:g} m" + (f" ({src})" if src else ""))
    return dataclasses.replace(aircraft, environment=aircraft.environment.with_terrain(x))


def _wave_steepness_limit(period_s: float) -> float:
    """The limiting average steepness 2 pi Hs / (g Tp^2) of DNV-RP-C205 (2010) Sec. 3.5.5 (as recalled, see docs/waves.md):
    1/15 for Tp <= 8 s, 1/25 for Tp >= 15 s, linear in Tp between."""
    if period_s <= 8.0:
        return 1.0 / 15.0
    if period_s >= 15.0:
        return 1.0 / 25.0
    return 1.0 / 15.0 + (period_s - 8.0) / 7.0 * (1.0 / 25.0 - 1.0 / 15.0)


def water_from_keys(waves: dict, *, density=1025.0, g=STANDARD_GRAVITY, file=None, field="environment.waves"):
    """The wavy water surface of validated ``waves`` keys (:func:`~bmfcp.params.aircraft_file.
    read_wave_keys`), after the checks that need the dispersion relation: a regular wave no
    steeper than Michell's (1893) limit H / lambda = 0.142 and, in finite depth, no higher than
    McCowan's (1894) breaking height 0.78 h; an irregular sea no steeper than DNV-RP-C205's
    limiting average steepness (:func:`_wave_steepness_limit`) and Hs <= 0.78 h. An InputError
    names ``file`` and the field."""
    from bmfcp.environment.waves import wavenumber, wavy_water_from_keys
    depth = waves.get("depth_m", math.inf)
    if waves["kind"] == "airy":
        H, T = waves["height_m"], waves["period_s"]
        lam = 2.0 * math.pi / float(wavenumber(2.0 * math.pi / T, depth, g))
        if H / lam > 0.142:
            raise InputError("the wave is steeper than a wave can be (it would break)", file=file,
                             field=f"{field}.height_m", value=H,
                             allowed=f"height_m <= 0.142 x the wavelength, {0.142 * lam:.4g} m at period_s = {T:g} s "
                                     "(Michell's limiting steepness)")
        hkey, h_val = "height_m", H
    else:
        Hs, Tp = waves["hs_m"], waves["tp_s"]
        s_lim = _wave_steepness_limit(Tp)
        s_p = 2.0 * math.pi * Hs / (g * Tp * Tp)
        if s_p > s_lim:
            raise InputError("the sea is steeper than real seas are", file=file, field=f"{field}.hs_m", value=Hs,
                             allowed=f"2 pi hs_m / (g tp_s^2) <= {s_lim:.4g} (DNV-RP-C205 Sec. 3.5.5): hs_m <= "
                                     f"{s_lim * g * Tp * Tp / (2.0 * math.pi):.4g} m at tp_s = {Tp:g} s")
        hkey, h_val = "hs_m", Hs
    if math.isfinite(depth) and h_val > 0.78 * depth:
        raise InputError("the waves are higher than the water depth allows (they break: McCowan)", file=file,
                         field=f"{field}.{hkey}", value=h_val, allowed=f"<= 0.78 x depth_m = {0.78 * depth:.4g} m")
    return wavy_water_from_keys(waves, g=g, density=density)


def with_waves(aircraft: Aircraft, waves: dict, *, file=None, field="environment.waves") -> Aircraft:
    """The aircraft on a sea with the waves of validated ``waves`` keys (docs/waves.md), the
    water's density kept; gravity in the dispersion relation is the environment's."""
    import dataclasses
    env = aircraft.environment
    g = float(getattr(env.gravity, "g", STANDARD_GRAVITY))
    water = water_from_keys(waves, density=env.water.density, g=g, file=file, field=field)
    return dataclasses.replace(aircraft, environment=dataclasses.replace(env, water=water))


def _environment(env: dict) -> Environment:
    kind = env.get("atmosphere", "us1976")
    atm = (StandardAtmosphere1976(env.get("delta_temperature_k", 0.0)) if kind == "us1976"
           else ATMOSPHERE_MODELS[kind]())
    return Environment(atmosphere=atm, water=CalmWater(density=env.get("water_density_kgm3", 1025.0)),
                       gravity=UniformGravityField(env.get("gravity_mps2", STANDARD_GRAVITY)))


def with_earth(aircraft: Aircraft, keys: dict, *, file=None, field_prefix="environment.") -> Aircraft:
    """The aircraft over the Earth the ``[environment]`` keys describe (:func:`~bmfcp.params.
    aircraft_file.read_earth_keys`: ``earth``, ``latitude_deg``, ``longitude_deg``,
    ``earth_rotation_radps``, ``sphere_radius_m``). Without ``earth`` the keys change the
    aircraft's own round Earth (a scenario moving the origin); on a flat Earth that is an
    InputError naming ``file`` and the field. No keys: the aircraft unchanged."""
    import dataclasses
    import math as _m
    from bmfcp.environment import FlatEarth, RoundEarth
    present = {k: v for k, v in keys.items() if k in EARTH_KEYS}
    if not present:
        return aircraft
    current = aircraft.environment.earth
    kind = present.get("earth", current.kind)
    if kind == "flat":
        if len(present) > 1 or "earth" not in present:
            k = next(k for k in present if k != "earth")
            raise InputError(f"{k} applies to a round Earth; this aircraft flies over the flat Earth", file=file,
                             field=field_prefix + k, value=present[k],
                             allowed='earth = "sphere" or "wgs84" in the same [environment] table')
        earth = FlatEarth()
    else:
        base = current if isinstance(current, RoundEarth) and current.kind == kind else None
        lat = _m.radians(present["latitude_deg"]) if "latitude_deg" in present else (
            float(base.latitude) if base is not None else 0.0)
        lon = _m.radians(present["longitude_deg"]) if "longitude_deg" in present else (
            float(base.longitude) if base is not None else 0.0)
        omega = present.get("earth_rotation_radps", float(base.omega) if base is not None else None)
        kw = {} if omega is None else {"omega": omega}
        if kind == "wgs84":
            earth = RoundEarth.wgs84(lat, lon, **kw)
        else:
            if "sphere_radius_m" in present:
                kw["radius"] = present["sphere_radius_m"]
            elif base is not None:
                kw["radius"] = float(base.a)
            earth = RoundEarth.sphere(lat, lon, **kw)
    return dataclasses.replace(aircraft, environment=dataclasses.replace(aircraft.environment, earth=earth))


def _cg_mac(spec, forces) -> float:
    """The file's ``[mass] cg_mac`` (NaN where it declares none); an InputError where a force model
    reads the CM position along the MAC and the file declares none."""
    if spec.cg_mac is not None:
        return spec.cg_mac
    readers = [lab for lab, f in zip(forces.labels, forces.forces) if f.reads_cg_mac()]
    if readers:
        raise InputError(f"missing: the force model '{readers[0]}' gives its moments about a reference along the "
                         "MAC (moment_reference_mac), so the aircraft declares where its CM lies along the MAC",
                         file=str(spec.file), field="mass.cg_mac",
                         allowed="[mass] cg_mac = <fraction of the MAC from its leading edge, positive aft>")
    return math.nan


def set_cg_mac(aircraft: Aircraft, x_cg_mac: float) -> Aircraft:
    """The same aircraft with its CM at ``x_cg_mac`` (fraction of the MAC, positive aft): its
    declared CM position (``Aircraft.x_cg_mac``, the file's ``[mass] cg_mac``), which the force
    models that place their moment reference along the MAC read (the DAVE-ML aero)."""
    import equinox as eqx
    if not aircraft.forces.reads_cg_mac():
        raise InputError("this aircraft has no force model that reads the CM position along the MAC", field="--xcg-mac",
                         value=x_cg_mac)
    from bmfcp.params import ranges      # the file's [mass] cg_mac range (params/ranges.py)
    ranges.MAC_FRACTION.check(x_cg_mac, field="--xcg-mac", name="xcg_mac")
    return eqx.tree_at(lambda a: a.x_cg_mac, aircraft, jnp.asarray(float(x_cg_mac)))


