"""Scenario files (TOML): aircraft, initial condition, inputs, controller, wind, duration,
integration step, output rate, stop events. ``run_scenario`` flies one and writes
``timeseries.csv``, ``summary.json`` and ``plots/*.png``.

A scenario file::

    name = "f18-level"
    aircraft = "f18harv"            # built-in name or a path (relative to this file)
    duration_s = 60.0
    dt_s = 0.01
    output_dt_s = 0.1               # optional, default dt_s

    [initial]                       # a trim ...
    type = "trim"
    speed_mps = 80.0
    gamma_deg = 0.0
    altitude_m = 1000.0
    heading_deg = 0.0               # optional
    throttle = 1.0                  # optional: hold the thrust controls (trim = "thrust") at this
                                    # setting (times their trim gain) and solve gamma instead
    # trim = "longitudinal"         # optional (default "great_circle": every axis, straight flight):
    #                                 # start from the given state, velocity_ned_mps = [n, e, d] (or
    #                                 # speed_mps, gamma_deg, heading_deg), wings level, rates 0, and
    #                                 # solve only pitch, the pitch and thrust controls (NESC F-16 trim)

    # hold = { throttle_4 = 0.0 }     # optional: controls held in the trim (off their trim axis)
    # set_controls = { throttle_4 = 0.0 }   # optional: controls set after the trim (an engine failed
    #                                 # at the start), the others as trimmed

    # ... or an explicit state (type = "state"): position_m, euler_deg, velocity_body_mps (or
    # velocity_ned_mps: north, east, down), rates_dps (relative to the local frame; or
    # inertial_rates_dps: relative to the inertial frame, which differs over a round Earth), and a
    # [initial.controls] table: every control of the aircraft, <name>_deg for an
    # angle (declared with min_deg/max_deg), <name> for a setting (min/max: a throttle)
    # ... or at rest in static equilibrium (type = "rest": a floating seaplane), optional
    # altitude_guess_m, theta_guess_deg, with the controls from [initial.controls] or from a
    # flight trim [initial.controls_trim] (speed_mps, altitude_m, gamma_deg or throttle)

    [[inputs]]                      # added to the initial controls
    control = "elevator_left"
    kind = "doublet"                # hold | step | doublet | ramp | table
    t0_s = 5.0
    width_s = 1.0
    amplitude_deg = 1.0

    [wind]                          # constant, or kind = "table" with times_s and per-axis lists,
                                    # or kind = "altitude_table" with altitude_m and per-axis lists,
                                    # or kind = "turbulence" (MIL-F-8785C: model, seed, wind20_mps or
                                    # severity, span_m, mean wind, shear, gusts; boundary/wind_turbulence.py),
                                    # or kind = "carrier_airwake" (MIL-F-8785C 3.7.5 behind the [ship]:
                                    # [wind.free_air], periodic, [wind.steady], [wind.random]; boundary/carrier_env.py)
    north_mps = 0.0
    east_mps = 0.0
    down_mps = 0.0

    [environment]                   # optional: overrides the aircraft file's [environment] value
    terrain_elevation_m = 250.0     # level ground [m above mean sea level]; the run stops where
                                    # the aircraft's lowest point reaches it
    earth = "wgs84"                 # flat | sphere | wgs84, with latitude_deg, longitude_deg of the
                                    # origin, earth_rotation_radps, sphere_radius_m (docs/round_earth.md)

    [[events]]                      # a condition on an output channel (SI name) or time_s,
    channel = "altitude_m"          # checked after every step; fires once
    op = "<"
    value = 0.0
    # name = "touchdown"            # optional: labels its records (summary.json events_fired)
    # actions = [{ set = "throttle", value = 0.0, ramp_s = 1.0 },   # set/ramp a control (value_deg
    #            { controller = "off" },                          # for an angle); switch the law
    #            { stop = true }]                                 # ("off", "main" or a
    #                                 # [controllers.NAME]); stop. No actions: stop the run.

    [ship]                          # optional: a carrier to land on (speed_mps, heading_deg, sea_state,
                                    # seed, glide_slope_deg, start_range_m, start_lateral_m; it adds the
                                    # deck-relative channels; boundary/carrier_env.py, docs/carrier_landing.md)

    [controller]                    # a gnc law, by type (the law in force at the start: "main")
    type = "..."
    # [controllers.flare]           # more laws an event can switch to (same keys as [controller])

    [plots]
    channels = [["altitude_m"], ["theta_deg"], ["airspeed_mps"]]
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bmfcp.boundary import control_fields
from bmfcp.environment import ConstantWind, ScheduledWind
from bmfcp.motion.inputs import Doublet, Hold, Ramp, Step, Table as TableSignal
from bmfcp.motion.integrate import Event
from bmfcp.motion.state import make_state
from bmfcp.params.aircraft_file import read_earth_keys, read_wave_keys
from bmfcp.params import ranges
from bmfcp.params.errors import InputError
from bmfcp.params.schema import Table, resolve_named_file

BUILTIN_DIR = Path(__file__).parent / "scenarios"
#: The largest wind speed [m/s] accepted: above any wind measured in the atmosphere (the jet
#: stream's fastest, about 110 m/s; the Doppler-radar record in a tornado, Bridge Creek 1999,
#: 135 m/s). A wind of 1e300 m/s is a typo, not weather.
MAX_WIND_MPS = 200.0
#: the most integration steps of a run: 2^53, where float64 stops counting whole numbers exactly
#: (at about 1.5 us per RK4 step of the F-16 that is four centuries of computing)
MAX_STEPS = 2.0 ** 53
#: the longest run [s]: ten hours (a long endurance mission; a longer study is several runs)
MAX_DURATION_S = 36000.0
#: the longest integration step [s]: RK4 on these aircraft models is unstable far below it (the
#: short-period and roll modes, |lambda| of 1-10 rad/s, need |lambda| dt < 2.8); a longer step is a typo
MAX_DT_S = 1.0


def list_builtin() -> list[str]:
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


def check_path_argument(name_or_path, what: str, field: str):
    """Refuse, before anything is read, a name or path that cannot be a file: not text, empty,
    or an existing directory (``""`` would otherwise resolve to the current directory)."""
    if not isinstance(name_or_path, (str, Path)):
        raise InputError(f"expected a built-in {what} name or a path to a {what} .toml", field=field,
                         value=name_or_path)
    text = str(name_or_path)
    if not text.strip():
        raise InputError(f"empty {what} name", field=field, value=text,
                         allowed=f"a built-in {what} name or a path to a {what} .toml file")
    if Path(text).is_dir():
        raise InputError(f"is a directory, not a {what} file", file=text, field=field,
                         allowed=f"a built-in {what} name or a path to a {what} .toml file")


def resolve(name_or_path) -> Path:
    check_path_argument(name_or_path, "scenario", "scenario")
    return resolve_named_file(name_or_path, BUILTIN_DIR, "scenario")


def _read_text(path: Path) -> str:
    try:
        return path.read_text()
    except UnicodeDecodeError as e:
        raise InputError(f"not a text (UTF-8) file: {e.reason} at byte {e.start}", file=str(path)) from None
    except OSError as e:
        raise InputError(f"cannot read the file: {e.strerror or e}", file=str(path)) from None


def _positive_multiple(t: Table, key: str, value: float, dt: float):
    """``value`` must be a whole multiple (>= 1) of the step ``dt`` (to 1e-9 relative)."""
    ratio = value / dt
    if not ratio <= MAX_STEPS:        # (also inf, from a subnormal dt)
        raise InputError("too many integration steps per output interval", file=t.file, field=key, value=value,
                         allowed=f"<= {MAX_STEPS:.4g} steps of dt_s ({dt:g} s)")
    k = round(ratio)
    if k < 1 or abs(k * dt - value) > 1e-9 * max(1.0, value):
        raise InputError("must be a whole multiple of the integration step dt_s", file=t.file, field=key,
                         value=value, allowed=f"k * {dt:g} s, k = 1, 2, ... (e.g. {max(k, 1) * dt:g})")


@dataclass
class Scenario:
    name: str
    description: str
    file: Path
    aircraft: str
    duration: float
    dt: float
    output_dt: float
    initial: Table
    inputs: list
    wind: Table | None
    events: list
    controller: Table | None
    plots: list
    model: str
    extra: dict = field(default_factory=dict)
    #: ``[environment] terrain_elevation_m`` [m above mean sea level] (None: the aircraft's own)
    terrain_elevation_m: float | None = None
    #: ``[environment]`` Earth model keys (``earth``, ``latitude_deg``...; empty: the aircraft's Earth)
    earth: dict = field(default_factory=dict)
    #: ``[controllers.NAME]`` tables: more laws the events can switch to (name -> Table)
    controllers: dict = field(default_factory=dict)
    #: ``--set aircraft.PATH=VALUE``: fields of the aircraft file replaced before it is read
    aircraft_overrides: tuple = ()
    #: ``[ship]``: a carrier to land on (boundary/carrier_env.py ShipOptions), or None
    ship: object = None


def load_scenario(name_or_path, overrides=()) -> Scenario:
    """Read and check a scenario file. ``overrides``: ``(path, value)`` pairs (``--set``) that
    replace fields of the file before it is read (:mod:`bmfcp.params.overrides`); a path that
    starts with ``aircraft.`` replaces a field of the scenario's aircraft file instead."""
    from bmfcp.params.arguments import check_overrides
    overrides = check_overrides("overrides", overrides)
    path = resolve(name_or_path)
    f = str(path)
    try:
        data = tomllib.loads(_read_text(path))
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"not valid TOML: {e}", file=f) from None
    aircraft_overrides = tuple((p[len("aircraft."):], v) for p, v in overrides if p.startswith("aircraft."))
    own = [(p, v) for p, v in overrides if not p.startswith("aircraft.")]
    if own:
        from bmfcp.params.overrides import apply
        apply(data, own, file=f"{f} (--set)")
    t = Table(data, f)
    name = t.string("name")
    if not name.strip():
        raise InputError("must not be empty", file=f, field="name", value=name)
    desc = t.string("description", default="")
    ac = t.string("aircraft")
    if ac.endswith(".toml") and not Path(ac).is_absolute():
        ac = str((path.parent / ac).resolve())
    if not ac.strip() or Path(ac).is_dir():
        raise InputError("empty or a directory" if ac.strip() else "must not be empty", file=f, field="aircraft",
                         value=ac, allowed="a built-in aircraft name or a path to an aircraft .toml file")
    duration = t.number("duration_s", min_exclusive=0.0, max=MAX_DURATION_S)
    dt = t.number("dt_s", min_exclusive=0.0, max=MAX_DT_S)
    if dt > duration:
        raise InputError("the integration step is longer than the run", file=f, field="dt_s", value=dt,
                         allowed=f"<= duration_s ({duration:g} s)")
    if not duration / dt <= MAX_STEPS:
        raise InputError("too many integration steps", file=f, field="dt_s", value=dt,
                         allowed=f">= duration_s / {MAX_STEPS:.4g} ({duration / MAX_STEPS:.3g} s)")
    output_dt = t.number("output_dt_s", default=dt, min_exclusive=0.0)
    if output_dt > duration:
        raise InputError("the output interval is longer than the run", file=f, field="output_dt_s",
                         value=output_dt, allowed=f"<= duration_s ({duration:g} s)")
    if t.has("output_dt_s"):
        _positive_multiple(t, "output_dt_s", output_dt, dt)
    model = t.string("model", default="nonlinear", choices={"nonlinear", "linear"})
    initial = t.table("initial")
    inputs = t.tables("inputs", required=False)
    wind = t.table("wind", required=False)
    events = t.tables("events", required=False)
    controller = t.table("controller", required=False)
    if controller is not None:                 # every option checked here, before any trim
        from bmfcp.gnc.registry import check_controller
        check_controller(controller, initial=initial)
    more_laws = {}
    laws_t = t.table("controllers", required=False)
    if laws_t is not None:
        from bmfcp.gnc.registry import check_controller
        for nm in list(laws_t.data):
            if nm in _RESERVED_LAWS:
                raise InputError("this law name is reserved", file=f, field=laws_t._field(nm), value=nm,
                                 allowed=f"a name other than {', '.join(_RESERVED_LAWS)}")
            lt = laws_t.table(nm)
            check_controller(lt, initial=initial)
            more_laws[nm] = lt
        if controller is None:
            raise InputError("[controllers.*] are laws to switch to from [controller]; there is no [controller]",
                             file=f, field="controllers", value=sorted(more_laws), allowed="a [controller] table too")
    _check_event_tables(f, events, more_laws, controller is not None)
    env_t = t.table("environment", required=False)
    terrain = None
    earth = {}
    if env_t is not None:
        terrain = env_t.number("terrain_elevation_m", required=False)    # finite; the range with the aircraft
        earth = read_earth_keys(env_t)         # the Earth model (checked against the aircraft's when it loads)
        earth.update(read_wave_keys(env_t))    # waves = {...} (docs/waves.md): applied by assembly.with_waves
        env_t.finish()
    plots_t = t.table("plots", required=False)
    plots = []
    if plots_t is not None:
        ch = plots_t.raw("channels", required=True)
        form = "a non-empty list of panels, each a channel name or a non-empty list of channel names"
        if not isinstance(ch, list) or not ch:
            raise InputError("must be " + form, file=f, field="plots.channels", value=ch)
        for i, x in enumerate(ch):
            names = x if isinstance(x, list) else [x]
            if not names or not all(isinstance(n, str) and n for n in names):
                raise InputError("a panel must be a channel name or a non-empty list of channel names", file=f,
                                 field=f"plots.channels[{i}]", value=x, allowed=form)
        plots = ch
        plots_t.finish()
    extra = {}
    st = t.table("summary", required=False)
    if st is not None:
        extra = {"kind": st.string("kind")}       # the post-processing kind (checked by the runner)
        st.finish()
    ship_t = t.table("ship", required=False)      # a carrier (boundary/carrier_env.py)
    from bmfcp.boundary import carrier_env
    ship = None if ship_t is None else carrier_env.read_ship(ship_t)
    t.finish()
    sc = Scenario(name, desc, path, ac, duration, dt, output_dt, initial, inputs, wind, events, controller,
                  plots, model, extra, terrain_elevation_m=terrain, earth=earth, controllers=more_laws,
                  aircraft_overrides=aircraft_overrides, ship=ship)
    carrier_env.check_scenario(sc)
    return sc


def load_scenario_aircraft(sc: Scenario):
    """The scenario's aircraft, over the scenario's terrain where it gives one (``[environment]
    terrain_elevation_m``, checked against the aircraft's atmosphere range; it replaces the
    aircraft file's), with the scenario's controller checked against it (a tailhook for the
    carrier approach), before any trim. An error that names no file (an unknown built-in
    name) is reported against the scenario file's ``aircraft`` field."""
    from bmfcp.boundary.assembly import load_aircraft, with_earth, with_terrain   # (not via api: the FMU reads scenarios too)
    try:
        aircraft = load_aircraft(sc.aircraft, sc.aircraft_overrides)
    except InputError as e:
        if e.file is not None:
            raise
        text = str(e)
        head = f"field '{e.field}': " if e.field is not None else ""
        raise InputError(text[len(head):] if text.startswith(head) else text, file=str(sc.file),
                         field="aircraft") from None
    if sc.earth:
        aircraft = with_earth(aircraft, sc.earth, file=str(sc.file))
    if sc.terrain_elevation_m is not None:
        aircraft = with_terrain(aircraft, sc.terrain_elevation_m, file=str(sc.file),
                                field="environment.terrain_elevation_m")
    if "waves" in sc.earth:                   # the scenario's sea replaces the aircraft file's water surface
        from bmfcp.boundary.assembly import with_waves
        aircraft = with_waves(aircraft, sc.earth["waves"], file=str(sc.file))
    if sc.ship is not None:                   # the deck-relative channels (boundary/carrier_env.py)
        from bmfcp.boundary.carrier_env import scenario_aircraft
        aircraft = scenario_aircraft(aircraft, sc)
    if sc.controller is not None:             # what the controller needs of this aircraft
        from bmfcp.gnc.registry import check_controller
        check_controller(sc.controller, aircraft, sc.initial)
    return aircraft


def flight_trim_arguments(t: Table, aircraft) -> dict:
    """The trim arguments of a flight-trim table (SI, radians), checked against the aircraft
    (speed > 0, |gamma| <= 90 deg, heading within one turn, throttle within its limits, altitude
    within the atmosphere model's range) before any trim starts."""
    from bmfcp.motion.trim import check_trim_arguments
    speed = t.number("speed_mps", range=ranges.TRIM_SPEED_MPS)
    gamma = math.radians(t.number("gamma_deg", default=0.0, min=-90.0, max=90.0))
    alt = t.number("altitude_m", default=0.0)
    heading = math.radians(t.number("heading_deg", default=0.0, min=-360.0, max=360.0))
    thr = t.number("throttle", required=False)
    hold = _control_values(t.table("hold"), aircraft, partial=True) if t.has("hold") else None
    t.finish()
    names = {k: t._field(v) for k, v in (("speed", "speed_mps"), ("gamma", "gamma_deg"), ("altitude", "altitude_m"),
                                         ("heading", "heading_deg"), ("throttle", "throttle"), ("hold", "hold"))}
    return check_trim_arguments(aircraft, speed=speed, gamma=gamma, altitude=alt, heading=heading, throttle=thr,
                                hold=hold, fields=names, file=t.file)


def _flight_trim(t: Table, aircraft, trim_fn):
    a = flight_trim_arguments(t, aircraft)
    return trim_fn(aircraft, speed=a["speed"], gamma=a["gamma"], altitude=a["altitude"], heading=a["heading"],
                   throttle=a["throttle"], **({"hold": a["hold"]} if a["hold"] else {}))


def control_limits(aircraft):
    """(lower, upper) arrays of the aircraft's control limits (SI)."""
    n = len(aircraft.control_names)
    return (np.asarray(aircraft.control_lower, dtype=float).reshape(n),
            np.asarray(aircraft.control_upper, dtype=float).reshape(n))


def check_control_value(aircraft, name: str, value: float, *, file=None, field=None, given=None):
    """Refuse a control value (SI) outside the aircraft's limits (the message in the file's
    units, degrees for an angle; ``given``: the number as the file gave it)."""
    lo, hi = control_limits(aircraft)
    k = aircraft.control_names.index(name)
    if not lo[k] <= value <= hi[k]:
        raise InputError(f"outside the limits of the aircraft's {name}", file=file, field=field,
                         value=control_fields.from_si(aircraft, name, value) if given is None else given,
                         allowed=control_fields.limits_text(aircraft, name))


def _control_values(ct: Table, aircraft, partial=False) -> dict:
    """Control name -> SI value from a table keyed ``<name>_deg`` (an angle) or ``<name>`` (a
    setting): every control of the aircraft, or (``partial``) those the table names."""
    out = {}
    for n in aircraft.control_names:
        key = control_fields.key(aircraft, n)
        if partial and not ct.has(key):
            if ct.has(n if key != n else f"{n}_deg"):
                other = n if key != n else f"{n}_deg"
                raise InputError(f"wrong unit for control {n}", file=ct.file, field=ct._field(other),
                                 allowed=f"{key} ({'degrees' if key != n else 'no unit'})")
            continue
        x = ct.number(key)
        v = control_fields.to_si(aircraft, n, x)
        check_control_value(aircraft, n, v, file=ct.file, field=ct._field(key), given=x)
        out[n] = v
    ct.finish()
    return out


def _controls_table(ct: Table, aircraft):
    vals = _control_values(ct, aircraft)
    return np.asarray([vals[n] for n in aircraft.control_names], dtype=float)


def _set_controls(t: Table, aircraft, u):
    """``set_controls = { <name>_deg | <name> = value, ... }`` of ``[initial]``: controls set to a
    value after the trim (an engine failed at the start), the others as trimmed. Returns ``u``
    with them set, or (``u`` None) the dict name -> SI value."""
    vals = _control_values(t.table("set_controls"), aircraft, partial=True) if t.has("set_controls") else {}
    if u is None:
        return vals
    u = np.array(u, dtype=float)
    for n, v in vals.items():
        u[aircraft.control_index(n)] = v
    return u


#: ``[initial] trim`` of ``type = "trim"``: "great_circle" (the default) solves every trim axis for
#: straight flight (over a round Earth along a great circle: motion/trim.py's round-Earth trim;
#: over the flat Earth the ordinary straight trim); "longitudinal" starts from the given state
#: (velocity relative to the Earth, heading, wings level, body rates relative to the local frame
#: 0) and solves the pitch attitude and the pitch and thrust controls (motion.trim.trim_longitudinal:
#: the NESC F-16 package's trim; docs/nesc_f16_cases.md)
TRIM_KINDS = ("great_circle", "longitudinal")


def _longitudinal_trim(t: Table, aircraft):
    """``[initial] type = "trim", trim = "longitudinal"``: ``velocity_ned_mps`` (north, east, down,
    relative to the Earth) or ``speed_mps`` with ``gamma_deg`` and ``heading_deg``; ``heading_deg``
    (the yaw; with velocity_ned_mps its default is the velocity's course); ``altitude_m``. The
    thrust and the pitch control are solved, so ``throttle`` and ``hold`` do not apply."""
    from bmfcp.motion.trim import trim_longitudinal
    for key in ("throttle", "hold"):
        if t.has(key):
            raise InputError('not with trim = "longitudinal": it solves the thrust and the pitch control at the '
                             "given velocity", file=t.file, field=t._field(key),
                             allowed='trim = "great_circle" to hold the throttle or a control')
    if t.has("velocity_ned_mps") == t.has("speed_mps"):
        raise InputError("give either velocity_ned_mps or speed_mps", file=t.file, field=t._field("velocity_ned_mps"),
                         allowed="velocity_ned_mps = [north, east, down] (relative to the Earth [m/s]), or "
                                 "speed_mps with gamma_deg and heading_deg")
    heading = t.number("heading_deg", required=False, min=-360.0, max=360.0)
    if t.has("velocity_ned_mps"):
        if t.has("gamma_deg"):
            raise InputError("the flight-path angle comes from velocity_ned_mps", file=t.file,
                             field=t._field("gamma_deg"), allowed="velocity_ned_mps or gamma_deg with speed_mps")
        key = "velocity_ned_mps"
        v = t.vector(key)
    else:
        key = "speed_mps"
        speed = t.number(key, min_exclusive=0.0)
        gamma = math.radians(t.number("gamma_deg", default=0.0, min=-90.0, max=90.0))
        heading = 0.0 if heading is None else heading
        hd = math.radians(heading)
        v = [speed * math.cos(gamma) * math.cos(hd), speed * math.cos(gamma) * math.sin(hd), -speed * math.sin(gamma)]
    alt = t.number("altitude_m", default=0.0)
    t.finish()
    names = {"velocity_ned": t._field(key), "altitude": t._field("altitude_m"), "heading": t._field("heading_deg"),
             "trim": t._field("trim")}
    return trim_longitudinal(aircraft, velocity_ned=v, altitude=alt,
                             heading=None if heading is None else math.radians(heading), fields=names, file=t.file)


def initial_condition(sc: Scenario, aircraft, trim_fn):
    """Return (TrimPoint or None, state, base controls) for the scenario's [initial] table."""
    t = sc.initial
    kind = t.string("type", choices={"trim", "state", "rest"})
    if kind == "trim":
        how = t.string("trim", default="great_circle", choices=TRIM_KINDS)
        set_u = _set_controls(t, aircraft, None)
        if how == "longitudinal":
            tp = _longitudinal_trim(t, aircraft)
        else:
            if t.has("velocity_ned_mps"):
                raise InputError("velocity_ned_mps is a field of the longitudinal trim", file=t.file,
                                 field=t._field("velocity_ned_mps"),
                                 allowed='trim = "longitudinal" with velocity_ned_mps, or speed_mps, gamma_deg and '
                                         'heading_deg')
            tp = _flight_trim(t, aircraft, trim_fn)
        u = np.array(tp.controls, dtype=float)
        for n, v in set_u.items():
            u[aircraft.control_index(n)] = v
        return tp, np.asarray(tp.state), u
    if kind == "rest":
        from bmfcp.motion.round_earth import is_round
        if is_round(aircraft):
            raise InputError("the static rest (type = \"rest\") is a flat-Earth equilibrium", file=t.file,
                             field=t._field("type"), value=kind,
                             allowed='"trim" or "state" over a round Earth, or earth = "flat"')
        from bmfcp.motion.trim import trim_at_rest
        h0 = t.number("altitude_guess_m", default=0.5)
        from bmfcp.motion.trim import check_altitude
        check_altitude(aircraft, h0, field=t._field("altitude_guess_m"), file=t.file)
        th0 = math.radians(t.number("theta_guess_deg", default=1.0, min=-30.0, max=30.0))
        heading = math.radians(t.number("heading_deg", default=0.0, min=-360.0, max=360.0))
        if t.has("controls_trim") == t.has("controls") and (aircraft.n_controls or t.has("controls")):
            raise InputError("give either [initial.controls] or [initial.controls_trim]", file=t.file,
                             field="initial.controls")
        flight = None
        if t.has("controls_trim"):
            flight = _flight_trim(t.table("controls_trim"), aircraft, trim_fn)
            u = np.asarray(flight.controls)
        elif t.has("controls"):
            u = _controls_table(t.table("controls"), aircraft)
        else:                                   # a vehicle without controls (a pontoon, a brick)
            u = np.zeros(0)
        u = _set_controls(t, aircraft, u)
        t.finish()
        tp = trim_at_rest(aircraft, u, heading=heading, altitude_guess=h0, theta_guess=th0)
        if flight is not None:
            tp.extra["controls_from_trim"] = flight.to_dict()
        return tp, np.asarray(tp.state), np.asarray(tp.controls)
    pos = t.vector("position_m", range=ranges.POSITION_M)     # (down: the altitude range, below)
    eul_deg = t.vector("euler_deg")
    for k, (nm, lim) in enumerate((("phi", 360.0), ("theta", 90.0), ("psi", 360.0))):
        if abs(eul_deg[k]) > lim:
            raise InputError(f"Euler angle {nm} out of range", file=t.file, field=t._field("euler_deg") + f"[{k}]",
                             value=eul_deg[k], allowed=f"|{nm}| <= {lim:g} deg (phi, theta, psi: +-360, +-90, +-360)")
    eul = [math.radians(x) for x in eul_deg]
    if t.has("velocity_body_mps") == t.has("velocity_ned_mps"):
        raise InputError("give either velocity_body_mps or velocity_ned_mps", file=t.file,
                         field=t._field("velocity_body_mps"),
                         allowed="velocity_body_mps = [u, v, w] (body axes) or velocity_ned_mps = [north, east, down], "
                                 "relative to the Earth [m/s]")
    if t.has("velocity_body_mps"):
        vel = t.vector("velocity_body_mps", range=ranges.SPEED_MPS)
    else:                                    # NED -> body axes with the given attitude
        from bmfcp.coords import dcm_from_euler
        vel = list(np.asarray(dcm_from_euler(*eul)) @ np.asarray(t.vector("velocity_ned_mps", range=ranges.SPEED_MPS),
                                                                 dtype=float))
    if t.has("rates_dps") and t.has("inertial_rates_dps"):
        raise InputError("give either rates_dps or inertial_rates_dps", file=t.file, field=t._field("inertial_rates_dps"),
                         allowed="rates_dps: body rates relative to the local frame; inertial_rates_dps: relative to "
                                 "the inertial frame [deg/s, body axes]")
    inertial_rates = t.has("inertial_rates_dps")
    rates = [math.radians(x) for x in t.vector("inertial_rates_dps" if inertial_rates else "rates_dps",
                                                default=[0.0, 0.0, 0.0], range=ranges.RATE_DPS)]
    sub = t.numbers("substates", default=[0.0] * aircraft.forces.n_states)
    # every control of the aircraft (a table it may leave out when the aircraft has none)
    u = list(_controls_table(t.table("controls", required=bool(aircraft.n_controls)) or Table({}, t.file,
                                                                                              t._field("controls")),
                             aircraft))
    t.finish()
    if len(sub) != aircraft.forces.n_states:
        raise InputError("wrong number of sub-model states", file=t.file, field="initial.substates", value=sub,
                         allowed=f"{aircraft.forces.n_states} values ({', '.join(aircraft.forces.state_names)})")
    from bmfcp.motion.trim import check_altitude
    check_altitude(aircraft, -pos[2], field=t._field("position_m") + "[2] (down: altitude = -down)", file=t.file)
    c = np.asarray(make_state(pos, eul, vel, rates, sub))
    if inertial_rates:
        c = _rates_relative_to_local(aircraft, c)
    return None, c, np.asarray(u)


def _rates_relative_to_local(aircraft, c):
    """The local state ``c`` whose rates were given relative to the inertial frame, with them
    relative to the local frame (on a round Earth: less the local frame's turn at the start,
    the Earth's spin and the transport rate; on the flat Earth the two are the same)."""
    from bmfcp.motion.round_earth import RoundEarthSystem, is_round
    if not is_round(aircraft):
        return c
    c0 = c.copy()
    c0[10:13] = 0.0
    frame = np.asarray(RoundEarthSystem(aircraft, ConstantWind()).from_local(c0, 0.0))[10:13]
    out = c.copy()
    out[10:13] = c[10:13] - frame
    return out


def input_signals(sc: Scenario, aircraft) -> dict:
    """The [[inputs]] tables as control name -> Signal (added to the base controls)."""
    out: dict = {}
    for t in sc.inputs:
        name = t.string("control", choices=set(aircraft.control_names))
        kind = t.string("kind", choices={"hold", "step", "doublet", "ramp", "table"})
        unit = control_fields.suffix(aircraft, name)         # "_deg" for an angle, "" for a setting
        amp_key = "amplitude" + unit
        conv = lambda x, _n=name: control_fields.to_si(aircraft, _n, x)
        if kind == "hold":
            key = "value" + unit
            x = t.number(key)
            s = Hold(conv(x))
            check_control_value(aircraft, name, float(s.value), file=t.file, field=t._field(key), given=x)
            t.finish()
            out[name] = float(s.value)
            continue
        travel = _travel(aircraft, name)        # an input swings the control by at most its full travel
        if kind == "step":
            s = Step(t.number("t0_s", min=0.0), conv(t.number(amp_key, range=travel)))
        elif kind == "doublet":
            s = Doublet(t.number("t0_s", min=0.0), t.number("width_s", min_exclusive=0.0),
                        conv(t.number(amp_key, range=travel)))
        elif kind == "ramp":
            t0 = t.number("t0_s", min=0.0)
            s = Ramp(t0, t.number("t1_s", min_exclusive=t0), conv(t.number(amp_key, range=travel)))
        else:
            times = t.numbers("times_s")
            vals = t.numbers("values" + unit, range=travel)
            if len(times) != len(vals) or len(times) < 1 or any(b < a for a, b in zip(times, times[1:])):
                raise InputError("times_s must be non-decreasing and as long as the values", file=t.file,
                                 field=t._field("times_s"), value=times)
            s = TableSignal(times, [conv(v) for v in vals])
        t.finish()
        prev = out.get(name)
        if prev is not None and not isinstance(prev, float):
            from bmfcp.motion.inputs import Sum
            s = Sum(prev, s)
        out[name] = s
    return out


def _travel(aircraft, name: str):
    """The range of an input's amplitude on control ``name``, in the file's unit (degrees for an
    angle): at most the control's full travel either way (a larger swing leaves the limits from
    any base value; the run then checks the base plus the input against them, api.make_schedule)."""
    lo, hi = control_limits(aircraft)
    k = aircraft.control_names.index(name)
    span = float(hi[k] - lo[k])
    if control_fields.is_angle(aircraft, name):
        span = math.degrees(span)
    unit = control_fields.suffix(aircraft, name).lstrip("_") or "1"
    return ranges.Range(-span, span, unit, f"an input swings {name} by at most its full travel", symmetric=True)


def wind_model(sc: Scenario):
    t = sc.wind
    if t is None:
        return ConstantWind()
    from bmfcp.boundary import carrier_env, wind_tables, wind_turbulence
    kind = t.string("kind", default="constant", choices={"constant", "table", wind_tables.KIND, wind_turbulence.KIND,
                                                         carrier_env.KIND})
    if kind == carrier_env.KIND:              # MIL-F-8785C 3.7.5 carrier airwake (needs a [ship])
        return carrier_env.airwake_wind(t, sc, MAX_WIND_MPS)
    if kind == wind_tables.KIND:              # wind over altitude (NESC case 8's shear)
        return wind_tables.altitude_wind(t, MAX_WIND_MPS)
    if kind == wind_turbulence.KIND:          # MIL-F-8785C turbulence (+ mean wind, shear, gusts)
        return wind_turbulence.turbulence_wind(t, sc, MAX_WIND_MPS)
    keys = ("north_mps", "east_mps", "down_mps")
    if kind == "constant":
        vals = np.array([[t.number(k, default=0.0) for k in keys]])
        times = None
    else:
        times = t.numbers("times_s")
        if not times or not all(math.isfinite(x) for x in times) or any(b <= a for a, b in zip(times, times[1:])):
            raise InputError("the wind table's times must be finite and strictly increasing", file=t.file,
                             field=t._field("times_s"), value=times, allowed="t0 < t1 < t2 ... [s], at least one")
        cols = [t.numbers(k) for k in keys]
        for k, c in zip(keys, cols):
            if len(c) != len(times):
                raise InputError("wind table columns must be as long as times_s", file=t.file, field=t._field(k),
                                 value=len(c), allowed=f"{len(times)} values (as times_s)")
            if not all(math.isfinite(x) for x in c):
                raise InputError("must be finite", file=t.file, field=t._field(k), value=c)
        vals = np.stack([np.asarray(c, dtype=float) for c in cols], axis=1)
    speed = np.hypot(np.hypot(vals[:, 0], vals[:, 1]), vals[:, 2])
    if np.any(speed > MAX_WIND_MPS):
        i = int(np.argmax(speed))
        raise InputError("wind faster than any measured in the atmosphere", file=t.file,
                         field=t.path + (f" (sample {i})" if times is not None else ""),
                         value=float(speed[i]), allowed=f"a wind speed <= {MAX_WIND_MPS:g} m/s")
    t.finish()
    return ConstantWind(vals[0]) if times is None else ScheduledWind(times, vals)


#: law names an event's ``controller`` action may give besides ``[controllers.NAME]``
_RESERVED_LAWS = ("main", "off")
_ACTION_FORM = ('{ set = "<control>", value = <setting> | value_deg = <angle>, ramp_s = <s> }, '
                '{ controller = "main" | "off" | "<name of a [controllers.NAME]>" }, or { stop = true }')


def _check_event_tables(f, events, laws: dict, has_controller: bool):
    """What can be checked of the events without the aircraft: the action kinds and law names."""
    for k, t in enumerate(events):
        for j, a in enumerate(t.tables("actions", required=False)):
            kinds = [x for x in ("set", "controller", "stop") if a.has(x)]
            if len(kinds) != 1:
                raise InputError("an action does exactly one thing", file=f, field=f"events[{k}].actions[{j}]",
                                 value=sorted(a.data), allowed=_ACTION_FORM)
            if kinds == ["controller"]:
                law = a.string("controller")
                names = list(_RESERVED_LAWS) + sorted(laws)
                if not has_controller:
                    raise InputError("the scenario has no [controller] to switch", file=f,
                                     field=a._field("controller"), value=law, allowed="a [controller] table first")
                if law not in names:
                    raise InputError("unknown law", file=f, field=a._field("controller"), value=law,
                                     allowed=", ".join(names))
            if kinds == ["stop"]:
                if a.raw("stop") is not True:
                    raise InputError("must be true", file=f, field=a._field("stop"), value=a.raw("stop"),
                                     allowed="stop = true")


def law_names(sc: Scenario) -> list:
    """The laws of a scenario's SwitchedController, in its order: main, the [controllers.*], off;
    empty when no event switches the law (the [controller] then flies alone)."""
    switches = any(a.has("controller") for t in sc.events for a in t.tables("actions", required=False))
    if not switches or sc.controller is None:
        return []
    return ["main"] + sorted(sc.controllers) + ["off"]


def events(sc: Scenario, aircraft=None) -> list:
    """The scenario's events (:class:`bmfcp.motion.events.Event`), with their actions: set-action
    values in SI (``value_deg`` of an angle in radians; with ``aircraft`` given, the key is checked
    against the control's kind: ``value_deg`` for an angle, ``value`` for a setting)."""
    from bmfcp.motion.events import SetControl, StopRun, SwitchController
    laws = law_names(sc)
    out = []
    for k, t in enumerate(sc.events):
        acts = []
        for a in t.tables("actions", required=False):
            if a.has("set"):
                ctrl = a.string("set")
                if aircraft is not None and ctrl in aircraft.control_names:
                    key = control_fields.key(aircraft, ctrl).removeprefix(ctrl)   # "_deg" or ""
                    other = "value" if key == "_deg" else "value_deg"
                    if a.has(other):
                        raise InputError(f"control {ctrl!r} is {'an angle' if key else 'a setting'}: give "
                                         f"value{key}", file=sc.file, field=a._field(other), value=a.raw(other),
                                         allowed=f"value{key}")
                if a.has("value_deg"):
                    v = math.radians(a.number("value_deg"))
                else:
                    v = a.number("value")
                acts.append(SetControl(ctrl, v, a.number("ramp_s", default=0.0, min=0.0)))
            elif a.has("controller"):
                acts.append(SwitchController(laws.index(a.string("controller"))))
            else:
                a.raw("stop")
                acts.append(StopRun())
            a.finish()
        out.append(Event(t.string("channel"), t.string("op", choices={"<", "<=", ">", ">="}), t.number("value"),
                         t.string("description", default=""), tuple(acts), t.string("name", default="")))
        t.ignore("actions")
        t.finish()
    return out
