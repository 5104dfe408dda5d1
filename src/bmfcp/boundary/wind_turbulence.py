"""A scenario's atmospheric disturbance: the ``[wind]`` table of ``kind = "turbulence"``.

    [wind]
    kind = "turbulence"
    model = "dryden"                 # or "von_karman" (MIL-F-8785C 3.7, docs/turbulence.md)
    seed = 7                         # whole number >= 0: the same seed gives the same gusts
    wind20_mps = 15.4                # low altitude (< 1000 ft): the wind speed at 20 ft, or ...
    # severity = "moderate"          # ... light | moderate | severe (W20 15/30/45 kt and the
    #                                #     medium/high-altitude exceedance 1e-2/1e-3/1e-5), or
    # exceedance = 1e-3              # ... the medium/high-altitude probability of exceedance
    span_m = 11.405616               # wing span b [m] (the rotary gusts)
    # altitude_m = 300.0             # optional: the height the statistics are taken at [m above
    #                                #     mean sea level]; default the [initial] altitude_m, or
    # heights_m = [20.0, 40.0, 80.0, 160.0, 320.0]   # statistics that follow the height: one layer
    #                                #     per height above the surface, interpolated in height
    #                                #     (environment/turbulence.py LayeredTurbulence)
    # airspeed_mps = 70.0            # optional: the frozen-field airspeed; default [initial] speed_mps
    # heading_deg = 0.0              # optional: the turbulence axes' x; default [initial] heading_deg
    # dt_s = 0.01                    # optional: the gust grid's step; default the run's dt_s
    # intensity_scale = 1.0          # optional: every intensity times this (0: calm air)
    # north_mps = 0.0                # optional mean wind (NED), added
    # east_mps = 0.0
    # down_mps = 0.0
    # [wind.shear]                   # optional: the logarithmic profile near the surface, added
    # wind20_mps = 15.4              #   the mean wind at 20 ft
    # from_deg = 0.0                 #   the direction it blows from (clockwise from north)
    # z0_m = 0.04572                 #   optional: roughness height (default 0.15 ft, Category C)
    # [[wind.gusts]]                 # optional 1-cosine gusts, added (environment/turbulence.py)
    # t0_s = 5.0                     #   start [s]
    # length_m = 50.0                #   d_m, the distance over which it builds up
    # north_mps = 0.0                #   V_m as NED components
    # east_mps = 0.0
    # down_mps = -5.0                #   (an updraft)
    # hold_m = 0.0                   #   optional plateau before it decays (default: it stays)

The height above the surface for the standard's altitude rules is ``altitude_m`` less the
scenario's ``[environment] terrain_elevation_m`` (0: the sea). ``boundary/scenario.py:
wind_model`` reads ``kind`` and hands the rest of the table to :func:`turbulence_wind`.
"""
from __future__ import annotations

import math

from bmfcp.environment.turbulence import (EXCEEDANCES, FT, HIGH_ALTITUDE_BOTTOM_M, LOW_ALTITUDE_TOP_M, MODELS,
                                          SEVERITIES, LogarithmicShear, OneMinusCosineGust, WindSum,
                                          layered_turbulence_spec, turbulence_parameters, turbulence_spec)
from bmfcp.environment.wind import ConstantWind
from bmfcp.params.errors import InputError
from bmfcp.params.schema import Table

KIND = "turbulence"
MAX_SEED = 2 ** 63 - 1
#: the largest gust grid (points): 2^22 points of six float64 channels is 200 MB
MAX_GRID_POINTS = 2 ** 22
MAX_HEIGHT_M = 80000.0 * FT          # the top of MIL-F-8785C Figure 7
#: the airspeed of the frozen field's traversal [m/s]: a trim speed's range (params/ranges.py
#: TRIM_SPEED_MPS: > 0, below 4 km/s, above the fastest air-breathing flight)
from bmfcp.params.ranges import LENGTH_M, TRIM_SPEED_MPS  # noqa: E402

MAX_AIRSPEED_MPS = TRIM_SPEED_MPS.hi
#: the wing span of the rotary gusts [m]: a size's range (params/ranges.py LENGTH_M: 1 mm .. 1 km)
MIN_SPAN_M, MAX_SPAN_M = LENGTH_M.lo, LENGTH_M.hi
#: the grid covers this many travel times L / V of the largest scale length (TurbulenceSpec.grid_points)
_SCALE_LENGTHS = 256.0


def check_grid(params, *, airspeed_mps, duration_s, dt_s, layers=1, file=None, fields, max_dt_s=math.inf):
    """Refuse, before the gusts are drawn, a gust grid of more than :data:`MAX_GRID_POINTS`
    points (all ``layers``), naming what makes it large: the record (``duration_s / dt_s``) or
    the 256 travel times ``L / V`` of the largest scale length it must also cover (a slow
    airspeed); ``params``: the TurbulenceParameters of each layer; ``fields``: the names of
    "airspeed", "dt" and "duration" to report; ``max_dt_s``: the longest step allowed (a longer
    one is not offered as the way out). Returns the grid's size (the power of two of
    :meth:`~bmfcp.environment.turbulence.TurbulenceSpec.grid_points`), computed in floating point
    so that no size overflows."""
    L = max(max(p.L_u_m, p.L_v_m, p.L_w_m) for p in params)
    t_scale = _SCALE_LENGTHS * L / airspeed_mps
    T = max(duration_s, t_scale)
    steps = T / dt_s + 1.0
    k = math.ceil(math.log2(steps)) if math.isfinite(steps) and steps < 2.0 ** 1000 else math.inf
    n = 2.0 ** max(k, 4) if math.isfinite(k) else math.inf
    if n * layers <= MAX_GRID_POINTS:
        return int(n)
    per_layer = MAX_GRID_POINTS // layers
    most = float(1 << (per_layer.bit_length() - 1)) - 1.0        # T / dt + 1 <= the largest power of two
    asked = (f"{n * layers:.3g}" if n * layers < 1e300 else "over 1e300") + " points asked" \
        + (f" over {layers} heights" if layers > 1 else "")
    longer_dt = t_scale / most
    if t_scale >= duration_s:
        raise InputError(f"the gust grid would be too large: it must cover {_SCALE_LENGTHS:g} travel times of the "
                         f"largest scale length, {_SCALE_LENGTHS:g} L / V = {t_scale:.3g} s (L = {L:.4g} m)",
                         file=file, field=f"{fields['airspeed']}/{fields['dt']}", value=airspeed_mps,
                         allowed=f"at most {MAX_GRID_POINTS} grid points ({asked}): {fields['airspeed']} >= "
                                 f"{_SCALE_LENGTHS * L / (dt_s * most):.3g} m/s at this {fields['dt']} "
                                 f"({dt_s:g} s)" + (f", or {fields['dt']} >= {longer_dt:.3g} s"
                                                    if longer_dt <= max_dt_s else ""))
    raise InputError("the gust grid would be too large: too many steps in the record", file=file,
                     field=fields["dt"], value=dt_s,
                     allowed=f"at most {MAX_GRID_POINTS} grid points ({asked}): {fields['dt']} >= "
                             f"{duration_s / most:.3g} s, or a shorter {fields['duration']} ({duration_s:g} s)")


def statistics_source(*, height_m, wind20_mps, severity, exceedance, file, fields: dict):
    """The (wind20_mps, exceedance) the standard's altitude band at ``height_m`` needs, from
    the given W20, severity or exceedance; an InputError naming the field when one is missing or
    they conflict. ``fields`` maps "wind20", "severity", "exceedance", "height" to the names to
    report (flags or scenario fields)."""
    if severity is not None and (wind20_mps is not None or exceedance is not None):
        raise InputError("give a severity or a wind speed at 20 ft / a probability of exceedance, not both",
                         file=file, field=fields["severity"], value=severity)
    if severity is not None:
        if severity not in SEVERITIES:
            raise InputError("unknown severity", file=file, field=fields["severity"], value=severity,
                             allowed=", ".join(SEVERITIES))
        exceedance, wind20_mps = SEVERITIES[severity]
    if wind20_mps is not None and not (math.isfinite(wind20_mps) and wind20_mps >= 0.0):
        raise InputError("must be a finite number >= 0", file=file, field=fields["wind20"], value=wind20_mps)
    if exceedance is not None and not any(abs(exceedance - p) <= 1e-9 * p for p in EXCEEDANCES):
        raise InputError("not a probability of MIL-F-8785C Figure 7", file=file, field=fields["exceedance"],
                         value=exceedance, allowed=", ".join(f"{p:g}" for p in EXCEEDANCES))
    if height_m < HIGH_ALTITUDE_BOTTOM_M and wind20_mps is None:
        raise InputError(f"below 2000 ft ({HIGH_ALTITUDE_BOTTOM_M:g} m) the low-altitude model needs the wind "
                         "speed at 20 ft", file=file, field=fields["wind20"],
                         allowed=f"{fields['wind20']} or {fields['severity']}")
    if height_m >= LOW_ALTITUDE_TOP_M and exceedance is None:
        raise InputError(f"above 1000 ft ({LOW_ALTITUDE_TOP_M:g} m) the medium/high-altitude model needs a "
                         "probability of exceedance", file=file, field=fields["exceedance"],
                         allowed=f"{fields['exceedance']} or {fields['severity']}")
    return wind20_mps, exceedance


def _integer(t: Table, key, *, lo, hi):
    v = t.raw(key, required=True)
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise InputError("must be a whole number", file=t.file, field=t._field(key), value=v,
                         allowed=f"{lo} .. {hi}")
    return v


def _initial(sc, key):
    """A number of the scenario's [initial] table, if it has one (not marking it read)."""
    v = sc.initial.data.get(key) if sc.initial is not None else None
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def turbulence_wind(t: Table, sc, max_wind_mps: float):
    """The wind field of a ``[wind]`` table of kind ``turbulence`` (its ``kind`` already read)
    for the scenario ``sc``: the turbulence (:class:`~bmfcp.environment.turbulence.Turbulence`, or a
    :class:`~bmfcp.environment.turbulence.LayeredTurbulence` with ``heights_m``)
    plus the optional mean wind, shear and gusts (a :class:`WindSum`). Every value is checked
    before the gusts are drawn; finishes the table (an unknown key is refused)."""
    f = t.file
    model = t.string("model", choices=set(MODELS))
    seed = _integer(t, "seed", lo=0, hi=MAX_SEED)
    surface = sc.terrain_elevation_m or 0.0
    heights = t.numbers("heights_m", required=False)
    alt = t.number("altitude_m", required=False)
    form = f"0 .. {MAX_HEIGHT_M:g} m (80,000 ft) above the surface"
    if heights is not None:
        if alt is not None:
            raise InputError("give altitude_m (one height) or heights_m (statistics that follow the height), not "
                             "both", file=f, field=t._field("heights_m"))
        if (len(heights) < 2 or not all(math.isfinite(h) and 0.0 <= h <= MAX_HEIGHT_M for h in heights)
                or any(b <= a for a, b in zip(heights, heights[1:]))):
            raise InputError("the reference heights must be at least two, increasing, within the standard's range",
                             file=f, field=t._field("heights_m"), value=heights, allowed=f"h0 < h1 < ... in {form}")
        height = None
    else:
        if alt is None:
            alt = _initial(sc, "altitude_m")
            if alt is None:
                raise InputError("missing: the [initial] table gives no altitude_m to take it from", file=f,
                                 field=t._field("altitude_m"))
        height = alt - surface
        if not 0.0 <= height <= MAX_HEIGHT_M:
            raise InputError("the height above the surface is outside the standard's range", file=f,
                             field=t._field("altitude_m"), value=alt,
                             allowed=f"{surface:g} .. {surface + MAX_HEIGHT_M:g} m ({form})")
    V = t.number("airspeed_mps", required=False, min_exclusive=0.0, max=MAX_AIRSPEED_MPS)
    if V is None:
        V = _initial(sc, "speed_mps")
        if V is None or not 0 < V <= MAX_AIRSPEED_MPS:
            raise InputError(f"missing: the [initial] table gives no speed_mps in 0 .. {MAX_AIRSPEED_MPS:g} m/s to "
                             "take it from", file=f, field=t._field("airspeed_mps"), value=V)
    heading = t.number("heading_deg", required=False)
    if heading is None:
        heading = _initial(sc, "heading_deg") or 0.0
    span = t.number("span_m", min_exclusive=0.0, min=MIN_SPAN_M, max=MAX_SPAN_M)
    from bmfcp.boundary.scenario import MAX_DT_S
    dt = t.number("dt_s", default=sc.dt, min_exclusive=0.0, max=MAX_DT_S)
    scale = t.number("intensity_scale", default=1.0, min=0.0, max=10.0)
    w20 = t.number("wind20_mps", required=False, min=0.0, max=max_wind_mps)
    sev = t.string("severity", required=False, choices=set(SEVERITIES))
    exc = t.number("exceedance", required=False)
    names = {"wind20": t._field("wind20_mps"), "severity": t._field("severity"),
             "exceedance": t._field("exceedance")}
    for h in ([height] if heights is None else [heights[0], heights[-1]]):   # the bands the heights need
        w20, exc = statistics_source(height_m=h, wind20_mps=w20, severity=sev, exceedance=exc, file=f, fields=names)
        sev = None
    rotary = t.raw("rotary", default=True)
    if not isinstance(rotary, bool):
        raise InputError("must be true or false", file=f, field=t._field("rotary"), value=rotary,
                         allowed="true (the rotary gusts p_g, q_g, r_g too; the default) or false (linear gusts only)")
    mean = [t.number(k, default=0.0) for k in ("north_mps", "east_mps", "down_mps")]
    if math.hypot(*mean) > max_wind_mps:
        raise InputError("wind faster than any measured in the atmosphere", file=f, field=t.path,
                         value=math.hypot(*mean), allowed=f"a wind speed <= {max_wind_mps:g} m/s")
    fields = []
    sh = t.table("shear", required=False)
    if sh is not None:
        fields.append(LogarithmicShear(sh.number("wind20_mps", min=0.0, max=max_wind_mps),
                                       math.radians(sh.number("from_deg", default=0.0)),
                                       sh.number("z0_m", default=0.15 * FT, min_exclusive=0.0, max=20.0 * FT - 1e-9),
                                       surface))
        sh.finish()
    for g in t.tables("gusts", required=False):
        amp = [g.number(k, default=0.0) for k in ("north_mps", "east_mps", "down_mps")]
        if math.hypot(*amp) > max_wind_mps:
            raise InputError("gust faster than any measured in the atmosphere", file=f, field=g.path,
                             value=math.hypot(*amp), allowed=f"<= {max_wind_mps:g} m/s")
        hold = g.number("hold_m", required=False, min=0.0)       # absent: the gust stays (the standard's ramp)
        fields.append(OneMinusCosineGust(g.number("t0_s", min=0.0), amp, g.number("length_m", min_exclusive=0.0),
                                         V, math.inf if hold is None else hold))
        g.finish()
    t.finish()
    layers = [turbulence_parameters(model, h, w20, exc).scaled(scale) for h in ([height] if heights is None else heights)]
    check_grid(layers, airspeed_mps=V, duration_s=sc.duration, dt_s=dt, layers=len(layers), file=f,
               fields={"airspeed": t._field("airspeed_mps"), "dt": t._field("dt_s"), "duration": "duration_s"},
               max_dt_s=MAX_DT_S)
    if heights is None:
        spec = turbulence_spec(model, turbulence_parameters(model, height, w20, exc).scaled(scale), airspeed_mps=V,
                               span_m=span, duration_s=sc.duration, dt_s=dt, heading_rad=math.radians(heading))
        points = spec.n
    else:
        spec = layered_turbulence_spec(model, heights, lambda h: turbulence_parameters(model, h, w20, exc).scaled(scale),
                                       airspeed_mps=V, span_m=span, duration_s=sc.duration, dt_s=dt,
                                       heading_rad=math.radians(heading), surface_m=surface)
        points = spec.layers[0].n * len(heights)
    if points > MAX_GRID_POINTS:
        raise InputError("the gust grid would be too large", file=f, field=t._field("dt_s"), value=dt,
                         allowed=f"a step giving at most {MAX_GRID_POINTS} grid points in all ({points} asked: "
                                 "fewer heights_m or a longer dt_s)")
    turb = spec.field(seed)
    if not rotary:
        import dataclasses
        turb = dataclasses.replace(turb, rotary=False)
    if not fields and not any(mean):
        return turb
    return WindSum(*([ConstantWind(mean)] if any(mean) else []), turb, *fields)


__all__ = ["KIND", "turbulence_wind", "statistics_source"]
