"""The carrier in scenario files: the ``[ship]`` table, ``[wind] kind = "carrier_airwake"``, the
deck-relative navigation channels and the ``touchdown`` summary (docs/carrier_landing.md).

    [ship]
    speed_mps = 15.0              # the ship's speed through the water, 0 .. 25 m/s
    # heading_deg = 9.0           # optional: the ship's course [deg]; default the course whose
    #                             #   landing-area centreline the trimmed aircraft tracks without a
    #                             #   correction (its heading less the deck angle less the drift angle
    #                             #   asin(V_s sin(9 deg) / V))
    sea_state = 4                 # 0 (a still deck), 4, 5 or 6 (environment/ship.py SEA_STATE_MOTION)
    seed = 1                      # whole number >= 0: the deck motion's phases and the periodic airwake's
    glide_slope_deg = 3.5         # the lens's basic angle (default 3.5: LSO NATOPS 4.2.7 as quoted)
    start_range_m = 3500.0        # the CM's horizontal distance aft of the ideal touchdown point along
                                  #   the landing-area centreline at t = 0 (the ship is placed there)
    start_lateral_m = 0.0         # optional: the CM's offset to starboard of the centreline at t = 0
    # deck_height_m = 20.0        # optional: the deck above the waterline (DeckGeometry's default)
    # stabilised = true           # optional: the glide path follows the ship's track, not its deck motion

    [wind]
    kind = "carrier_airwake"      # MIL-F-8785C 3.7.5 (environment/airwake.py)
    # north_mps, east_mps, down_mps   optional mean (natural) wind, added; with the ship's speed it
    #                             #   gives the wind over deck along the ship's heading
    periodic = true               # optional (default true): the periodic component (3.7.5.3), with
                                  #   deck motion only (it scales with the ship's pitch amplitude)
    # applies_from_m = 926.0      # optional: parts 2-4 act from this range aft to the ship (half a
                                  #   nautical mile: airwake.py HALF_MILE_M)
    [wind.free_air]               # optional: the free-air part, the keys of kind = "turbulence"
    model = "dryden"              #   (boundary/wind_turbulence.py)
    seed = 7
    severity = "light"
    span_m = 11.405616
    # [wind.steady]               # optional: the burble (3.7.5.2) as a table from a cited source:
    # range_m = [...]             #   X [m], negative aft of the ship's reference point, increasing
    # u_over_wod = [...]          #   u_2 / V_wod and w_2 / V_wod at those ranges
    # w_over_wod = [...]
    # source = "..."              #   required: where the numbers come from
    # [wind.random]               # optional: the random component (3.7.5.4), tables from a cited source:
    # range_m = [...]; sigma_u_mps, sigma_v_mps, sigma_w_mps = [...]; tau_u_s, tau_v_s, tau_w_s = [...]
    # seed = 3; dt_s = 0.02; source = "..."

The deck-relative channels (:class:`DeckObserver`): the motion layer's outputs h are what the
run loop's events and the control law read inside the compiled loop, and a wind field cannot
publish channels; the moving deck is therefore a sensor on the aircraft: a force model of zero
wrench (its force, moment and Jacobians are exactly zero, so trims, runs and linearizations are
those of the aircraft without it) whose ``outputs`` publish the hook's place relative to the
deck and the glide path, as a ship-relative navigation system (the carrier's precision approach
radar) measures them. :func:`with_deck_observer` adds it under the label ``deck``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from bmfcp.environment.airwake import HALF_MILE_M, CarrierAirwake, RangeTable, periodic_from_carrier, ship_induced_random
from bmfcp.environment.ship import SEA_STATE_MOTION, Carrier, DeckGeometry, DeckMotion, sea_state_motion, wind_over_deck
from bmfcp.forces.base import Force, FlightCondition, ResultantForce, Wrench
from bmfcp.params.errors import InputError
from bmfcp.params import ranges
from bmfcp.params.schema import Table

KIND = "carrier_airwake"
LABEL = "deck"
MAX_SHIP_SPEED_MPS = ranges.SHIP_SPEED_MPS.hi      # 48.6 kt: above any carrier's speed (params/ranges.py)
MAX_START_RANGE_M = 20000.0    # 10.8 nautical miles: beyond the final approach
MAX_SEED = 2 ** 63 - 1
SEA_STATES = (0,) + tuple(sorted(SEA_STATE_MOTION))
#: the channels DeckObserver publishes
CHANNELS = ("hook_deck_x_m", "hook_deck_y_m", "hook_height_above_deck_m", "glide_path_height_error_m",
            "glide_path_lateral_error_m", "glide_path_distance_m", "glide_path_height_error_rate_mps",
            "glide_path_lateral_error_rate_mps", "glide_path_descent_rate_mps", "deck_touchdown_point_height_m")


@dataclass(frozen=True)
class ShipOptions:
    """The ``[ship]`` table, checked (SI, rad)."""
    speed_mps: float
    heading_rad: float | None
    sea_state: int
    seed: int
    glide_slope_rad: float
    start_range_m: float
    start_lateral_m: float
    deck_height_m: float
    stabilised: bool


def _integer(t: Table, key, lo, hi, default=None):
    v = t.raw(key, required=default is None)
    if v is None:
        return default
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise InputError("must be a whole number", file=t.file, field=t._field(key), value=v, allowed=f"{lo} .. {hi}")
    return v


def read_ship(t: Table) -> ShipOptions:
    """Read and check a ``[ship]`` table (before anything is loaded or trimmed)."""
    from bmfcp.gnc.registry import GLIDE_SLOPE_RANGE_DEG
    speed = t.number("speed_mps", min=0.0, max=MAX_SHIP_SPEED_MPS)
    heading = t.number("heading_deg", required=False, min=-360.0, max=360.0)
    ss = t.raw("sea_state", required=False)
    ss = 0 if ss is None else ss
    if isinstance(ss, bool) or ss not in SEA_STATES:
        raise InputError("unknown sea state", file=t.file, field=t._field("sea_state"), value=ss,
                         allowed=", ".join(str(s) for s in SEA_STATES) + " (0: a still deck)")
    seed = _integer(t, "seed", 0, MAX_SEED, default=0)
    lo, hi = GLIDE_SLOPE_RANGE_DEG
    gs = t.number("glide_slope_deg", default=3.5, min=lo, max=hi)
    rng = t.number("start_range_m", min_exclusive=0.0, max=MAX_START_RANGE_M)
    lat = t.number("start_lateral_m", default=0.0, min=-1000.0, max=1000.0)
    deck_h = t.number("deck_height_m", default=20.0, min=0.0, max=100.0)
    stab = t.raw("stabilised", required=False)
    if stab is not None and not isinstance(stab, bool):
        raise InputError("must be true or false", file=t.file, field=t._field("stabilised"), value=stab)
    t.finish()
    return ShipOptions(speed, None if heading is None else math.radians(heading), int(ss), int(seed), math.radians(gs),
                       rng, lat, deck_h, True if stab is None else stab)


def _initial_number(sc, key, default=None):
    v = sc.initial.data.get(key) if sc.initial is not None else None
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else default


def check_scenario(sc):
    """What the ship, the controller, the wind and the summary need of each other (before the
    aircraft is loaded): a ``[ship]`` needs a trimmed start with a speed; the ship guidance, the
    carrier airwake and the touchdown summary need a ``[ship]``."""
    f = str(sc.file)
    guidance = sc.controller.data.get("guidance") if sc.controller is not None else None
    if sc.ship is None:
        if guidance == "ship":
            raise InputError("the ship guidance needs a [ship] table", file=f, field="controller.guidance",
                             value="ship", allowed='a [ship] table, or guidance = "schedule"')
        if sc.wind is not None and sc.wind.data.get("kind") == KIND:
            raise InputError("the carrier airwake needs a [ship] table", file=f, field="wind.kind", value=KIND,
                             allowed="a [ship] table")
        if sc.extra.get("kind") == "touchdown":
            raise InputError("the touchdown summary needs a [ship] table", file=f, field="summary.kind",
                             value="touchdown", allowed="a [ship] table")
        return
    if sc.initial.data.get("type") != "trim" or _initial_number(sc, "speed_mps") is None:
        raise InputError("a [ship] scenario starts from a trim with a speed (the ship is placed from it)", file=f,
                         field="initial.type", value=sc.initial.data.get("type"), allowed='"trim" with speed_mps')
    if _initial_number(sc, "speed_mps") <= sc.ship.speed_mps:
        raise InputError("the aircraft must be faster than the ship to reach it", file=f, field="ship.speed_mps",
                         value=sc.ship.speed_mps, allowed=f"< initial.speed_mps ({_initial_number(sc, 'speed_mps'):g})")


def _motion(o: ShipOptions):
    if o.sea_state == 0:
        return DeckMotion()
    return sea_state_motion(o.sea_state, jax.random.fold_in(jax.random.PRNGKey(o.seed), 0))


def place_carrier(o: ShipOptions, *, aircraft_heading_rad, aircraft_speed_mps, cm_ne=(0.0, 0.0),
                  motion=None) -> Carrier:
    """The carrier of the options (``aircraft_speed_mps``: the aircraft's horizontal speed),
    placed so that the CM (at ``cm_ne`` [m, north, east] at t = 0)
    is ``start_range_m`` aft of the (mean) ideal touchdown point along the landing-area
    centreline and ``start_lateral_m`` to starboard of it. Its heading, unless given: the course
    whose centreline the aircraft, flying ``aircraft_heading_rad`` at ``aircraft_speed_mps``,
    tracks with no lateral drift: ``chi_L = heading - asin(V_s sin(a) / V)``, ship = ``chi_L + a``."""
    deck = DeckGeometry(deck_height_m=o.deck_height_m)
    a = float(deck.angle_rad)
    if o.heading_rad is None:
        chi_l = aircraft_heading_rad - math.asin(o.speed_mps * math.sin(a) / aircraft_speed_mps)
        psi = chi_l + a
    else:
        psi = o.heading_rad
        chi_l = psi - a
    e = np.array([math.cos(chi_l), math.sin(chi_l)])
    e_stbd = np.array([-math.sin(chi_l), math.cos(chi_l)])
    tdp = np.asarray(cm_ne, dtype=float) + o.start_range_m * e - o.start_lateral_m * e_stbd
    p = np.asarray(deck.deck_to_ship(jnp.stack([deck.touchdown_x_m, 0.0, 0.0])))
    c, s = math.cos(psi), math.sin(psi)
    o0 = tdp - np.array([c * p[0] - s * p[1], s * p[0] + c * p[1]])
    return Carrier(position0_ltp=(o0[0], o0[1], 0.0), speed_mps=o.speed_mps, heading_rad=psi,
                   motion=_motion(o) if motion is None else motion, deck=deck)


def scenario_carrier(sc) -> Carrier:
    """The carrier of a scenario with a ``[ship]`` (placed from its ``[initial]`` heading and speed,
    the trim's CM at north = east = 0)."""
    gamma = math.radians(_initial_number(sc, "gamma_deg", 0.0))
    return place_carrier(sc.ship, aircraft_heading_rad=math.radians(_initial_number(sc, "heading_deg", 0.0)),
                         aircraft_speed_mps=_initial_number(sc, "speed_mps") * math.cos(gamma))


class DeckObserver(Force):
    """The aircraft's position relative to a moving carrier as output channels, with zero force
    and moment (a sensor; see the module doc). ``hook_b``: the tailhook in body axes [m]."""

    carrier: Carrier
    hook_b: jnp.ndarray
    glide_slope_rad: jnp.ndarray
    stabilised: bool = eqx.field(static=True, default=True)

    def wrench(self, fc: FlightCondition) -> Wrench:
        return Wrench.zero()

    def outputs(self, fc: FlightCondition, x) -> dict:
        c = self.carrier
        R = fc.R_b_from_ltp
        hook = fc.position_ltp + R.T @ self.hook_b
        xyh = c.to_deck_axes(fc.t, hook)
        gp = c.glide_path_error(fc.t, hook, self.glide_slope_rad, stabilised=self.stabilised)
        chi = c.landing_heading_rad()
        v_cm = R.T @ fc.v_b
        rel = v_cm - c.track_velocity_ltp()
        d_rate = -(rel[0] * jnp.cos(chi) + rel[1] * jnp.sin(chi))       # d(distance)/dt (negative closing)
        lat_rate = -rel[0] * jnp.sin(chi) + rel[1] * jnp.cos(chi)
        tan_gs = jnp.tan(self.glide_slope_rad)
        tdp = c.touchdown_point_ltp(fc.t)
        # the anchor's vertical velocity: none for the stabilised path (it moves with the track);
        # the touchdown point's heave and pitch/roll motion for the unstabilised one (its
        # horizontal motion from the deck motion is left out: centimetres per second)
        v_anchor_down = 0.0 if self.stabilised else c.touchdown_point_velocity_ltp(fc.t)[2]
        return {"hook_deck_x_m": xyh[0], "hook_deck_y_m": xyh[1], "hook_height_above_deck_m": xyh[2],
                "glide_path_height_error_m": gp[0], "glide_path_lateral_error_m": gp[1],
                "glide_path_distance_m": gp[2],
                # with the CM's velocity relative to the ship's track: d/dt (height - d tan gs) =
                # -(v_down - v_anchor_down) - tan(gs) d'
                "glide_path_height_error_rate_mps": -(v_cm[2] - v_anchor_down) - tan_gs * d_rate,
                "glide_path_lateral_error_rate_mps": lat_rate,
                "glide_path_descent_rate_mps": tan_gs * d_rate,
                "deck_touchdown_point_height_m": -tdp[2]}


def with_deck_observer(aircraft, carrier: Carrier, glide_slope_rad, stabilised=True, *, file=None):
    """The aircraft with a :class:`DeckObserver` of ``carrier`` added to its forces (label ``deck``)."""
    import dataclasses
    if "tailhook" not in aircraft.points_b:
        raise InputError("the aircraft has no 'tailhook_m' point (a [ship] scenario lands on the hook)", file=file,
                         field="ship", allowed="an aircraft with a [points] tailhook_m")
    rf = aircraft.forces
    if LABEL in rf.labels:
        raise InputError(f"the aircraft already has a force labelled {LABEL!r}", file=file, field="ship")
    obs = DeckObserver(carrier, jnp.asarray(aircraft.points_b["tailhook"], dtype=float),
                       jnp.asarray(glide_slope_rad, dtype=float), stabilised)
    omit = (rf.omit_channels or ((),) * len(rf.forces)) + ((),)
    forces = ResultantForce(rf.forces + (obs,), rf.labels + (LABEL,), omit)
    return dataclasses.replace(aircraft, forces=forces)


def scenario_aircraft(aircraft, sc):
    """The scenario's aircraft with its ship's deck observer (:func:`load_scenario_aircraft`'s hook)."""
    if sc.ship is None:
        return aircraft
    return with_deck_observer(aircraft, scenario_carrier(sc), sc.ship.glide_slope_rad, sc.ship.stabilised,
                              file=str(sc.file))


# ----------------------------------------------------------------------------------------------
# [wind] kind = "carrier_airwake"
# ----------------------------------------------------------------------------------------------

def _table_columns(t: Table, keys, what):
    rng = t.numbers("range_m")
    if len(rng) < 2 or any(b <= a for a, b in zip(rng, rng[1:])):
        raise InputError("the ranges must be strictly increasing, at least two", file=t.file,
                         field=t._field("range_m"), value=rng, allowed="X [m], negative aft of the ship, increasing")
    cols = []
    for k in keys:
        c = t.numbers(k)
        if len(c) != len(rng):
            raise InputError(f"{what}: a column as long as range_m", file=t.file, field=t._field(k), value=len(c),
                             allowed=f"{len(rng)} values")
        cols.append(c)
    src = t.string("source")
    if not src.strip():
        raise InputError("the table's source must be named", file=t.file, field=t._field("source"), value=src,
                         allowed="a citation of the numbers (document, figure, page)")
    return np.asarray(rng, dtype=float), np.stack([np.asarray(c, dtype=float) for c in cols], axis=1), src


def airwake_wind(t: Table, sc, max_wind_mps: float, *, free_air_seed=None, carrier=None):
    """The wind field of a ``[wind]`` table of kind ``carrier_airwake`` (its ``kind`` read), for
    the scenario ``sc`` (which has a ``[ship]``). ``free_air_seed``: replaces the free-air
    turbulence's seed (a batch's per-run seed; a traced integer is fine); ``carrier``: replaces the
    scenario's carrier (a batch's dispersed ship)."""
    from bmfcp.boundary import wind_turbulence
    from bmfcp.environment.wind import ConstantWind
    from bmfcp.environment.turbulence import WindSum
    f = t.file
    if sc.ship is None:
        raise InputError("the carrier airwake needs a [ship] table", file=f, field=t._field("kind"), value=KIND)
    c = scenario_carrier(sc) if carrier is None else carrier
    mean = [t.number(k, default=0.0) for k in ("north_mps", "east_mps", "down_mps")]
    if math.hypot(*mean) > max_wind_mps:
        raise InputError("wind faster than any measured in the atmosphere", file=f, field=t.path,
                         value=math.hypot(*mean), allowed=f"a wind speed <= {max_wind_mps:g} m/s")
    periodic_on = t.raw("periodic", required=False)
    if periodic_on is not None and not isinstance(periodic_on, bool):
        raise InputError("must be true or false", file=f, field=t._field("periodic"), value=periodic_on)
    applies = t.number("applies_from_m", default=HALF_MILE_M, min=0.0, max=MAX_START_RANGE_M)
    V = _initial_number(sc, "speed_mps")
    fields = []
    if any(mean):
        fields.append(ConstantWind(mean))
    fa = t.table("free_air", required=False)
    if fa is not None:
        if fa.has("kind"):
            fa.string("kind", choices={wind_turbulence.KIND})
        if free_air_seed is not None:           # (t is a copy: see batch_winds)
            fa.data["seed"] = int(free_air_seed)
        fields.append(wind_turbulence.turbulence_wind(fa, sc, max_wind_mps))
    steady = None
    st = t.table("steady", required=False)
    if st is not None:
        r, v, _ = _table_columns(st, ("u_over_wod", "w_over_wod"), "the steady airwake")
        if np.any(np.abs(v) > 2.0):
            raise InputError("a burble beyond twice the wind over deck", file=f, field=st._field("u_over_wod"),
                             allowed="|u_2/V_wod|, |w_2/V_wod| <= 2")
        steady = RangeTable(r, v)
        st.finish()
    random = None
    rt = t.table("random", required=False)
    if rt is not None:
        r, sig, _ = _table_columns(rt, ("sigma_u_mps", "sigma_v_mps", "sigma_w_mps"), "the random airwake")
        _, tau, _ = _table_columns(rt, ("tau_u_s", "tau_v_s", "tau_w_s"), "the random airwake")
        if np.any(sig < 0) or np.any(tau <= 0):
            raise InputError("intensities must be >= 0 and time constants > 0", file=f, field=rt.path)
        dt_r = rt.number("dt_s", default=0.02, min_exclusive=0.0, max=1.0)
        if np.min(tau) < 5 * dt_r:
            raise InputError("the grid step must be well below the shortest time constant", file=f,
                             field=rt._field("dt_s"), value=dt_r, allowed=f"<= {np.min(tau) / 5:g} s (tau_min / 5)")
        key = jax.random.PRNGKey(_integer(rt, "seed", 0, MAX_SEED, default=0))
        # the nominal range history: the CM (at north = east = 0) flying the trim's heading at V
        psi, chi_a = float(c.heading_rad), math.radians(_initial_number(sc, "heading_deg", 0.0))
        x0 = -float(c.position0_ltp[0]) * math.cos(psi) - float(c.position0_ltp[1]) * math.sin(psi)
        closure = V * math.cos(chi_a - psi) - float(c.speed_mps)
        random = ship_induced_random(key, RangeTable(r, sig), RangeTable(r, tau), start_range_m=-x0,
                                     closure_speed_mps=closure, duration_s=sc.duration, dt_s=dt_r)
        rt.finish()
    t.finish()
    wod = float(wind_over_deck(c, jnp.asarray(mean, dtype=float), along="ship"))
    # (with a given carrier of another speed, the wind over deck is its own; the checks above used
    # the scenario's ship)
    periodic = None
    if (periodic_on is None or periodic_on) and sc.ship.sea_state > 0:
        phase = float(jax.random.uniform(jax.random.fold_in(jax.random.PRNGKey(sc.ship.seed), 1), (),
                                         maxval=2 * math.pi))
        periodic = periodic_from_carrier(c, V, phase)
    if wod <= 0.0 and (steady is not None or periodic is not None):
        raise InputError("the airwake's components scale with the wind over deck, which is not positive here",
                         file=f, field="ship.speed_mps", value=sc.ship.speed_mps,
                         allowed="a ship speed and mean wind giving a headwind over the deck")
    free = None if not fields else (fields[0] if len(fields) == 1 else WindSum(*fields))
    return CarrierAirwake(c, max(wod, 1e-9), free_air=free, steady=steady, periodic=periodic, random=random,
                          applies_from_m=applies)


#: the batch's dotted path of the ship's speed (in the aircraft's deck observer): dispersing it
#: disperses the wind over deck; :func:`seeded_winds` gives each run's airwake the same ship
SHIP_SPEED_PATH = f"forces.{LABEL}.carrier.speed_mps"


def seeded_winds(sc, drawn: dict):
    """One wind field per run of a batch, from the batch's drawn values (``{name: (n,)}``): the
    scenario's ``[wind]`` (kind ``carrier_airwake``, its ``[wind.free_air]`` turbulence, or kind
    ``turbulence``) with the turbulence drawn from each run's ``turbulence_seed`` (whole numbers;
    absent: the scenario's seed) and, for the airwake, the ship's speed of each run's
    :data:`SHIP_SPEED_PATH` (the same ship the run's deck observer has: the scenario's placement and
    heading, that speed). A list of fields of one structure (``simulate_batch(wind=[...])`` stacks
    them)."""
    import copy
    from bmfcp.boundary import wind_turbulence
    from bmfcp.boundary.scenario import MAX_WIND_MPS
    kind = sc.wind.data.get("kind")
    seeds = drawn.get("turbulence_seed")
    speeds = drawn.get(SHIP_SPEED_PATH)
    if seeds is not None and kind == KIND and "free_air" not in sc.wind.data:
        raise InputError("turbulence_seed: the airwake has no [wind.free_air] turbulence", file=str(sc.file),
                         field="wind.free_air")
    n = len(next(iter(drawn.values())))
    base = scenario_carrier(sc) if kind == KIND else None
    out = []
    for j in range(n):
        data = copy.deepcopy(sc.wind.data)
        t = Table(data, sc.wind.file, sc.wind.path)
        t.string("kind")
        seed = None if seeds is None else int(seeds[j])
        if kind == KIND:
            c = base if speeds is None else eqx.tree_at(lambda m: m.speed_mps, base, jnp.asarray(float(speeds[j])))
            out.append(airwake_wind(t, sc, MAX_WIND_MPS, free_air_seed=seed, carrier=c))
        else:
            if seed is not None:
                data["seed"] = seed
            out.append(wind_turbulence.turbulence_wind(t, sc, MAX_WIND_MPS))
    return out


# ----------------------------------------------------------------------------------------------
# the touchdown summary
# ----------------------------------------------------------------------------------------------

def touchdown_summary(result, scenario, trim_point):
    """``[summary] kind = "touchdown"``: where and how the hook met the deck (deck_geometry.touchdown
    on the hook's deck-axes path), the attitude then, and the outcome."""
    from bmfcp.environment.deck_geometry import touchdown
    need = ("hook_deck_x_m", "hook_deck_y_m", "hook_height_above_deck_m")
    if any(n not in result.channels for n in need):
        raise InputError("the touchdown summary reads the deck channels of a [ship] scenario", file=str(scenario.file),
                         field="summary.kind", value="touchdown")
    valid = np.asarray(result.channels.get("valid", np.ones(len(result.time))), dtype=bool) \
        if "valid" in result.channels else np.ones(len(result.time), dtype=bool)
    t = _stopped_times(np.asarray(result.time)[valid], result.stop_code, result.stop_time)
    xyh = np.stack([np.asarray(result[n])[valid] for n in need], axis=1)
    wires = np.asarray(scenario_carrier(scenario).deck.wires_x_m)
    out = touchdown_from_path(t, xyh, wires, {k: np.asarray(result[k])[valid] for k in ("theta_rad", "phi_rad")
                                              if k in result.channels})
    marks = {"touchdown": out["touchdown_time_s"]} if out.get("touchdown_time_s") is not None else {}
    return out, marks


def _stopped_times(t, stop_code, stop_time):
    """The sample times of a run that an event stopped: the run loop keeps the state at the stop
    in the sample that follows it, which is labelled with that sample's time on the output grid
    (later than the stop when the output interval is longer than the step); the stop's own time
    replaces that label, so a sink rate over the last interval divides by the time it took."""
    from bmfcp.motion.system import Stop
    t = np.array(t, dtype=float)
    if int(stop_code) == int(Stop.EVENT) and len(t) >= 2 and t[-2] < stop_time <= t[-1]:
        t[-1] = stop_time
    return t


def touchdown_from_path(t, xyh, wires, attitude: dict) -> dict:
    """:func:`deck_geometry.touchdown` of a deck-axes hook path, plus the attitude (``theta_rad``,
    ``phi_rad`` arrays, reported in degrees) interpolated at the touchdown time."""
    from bmfcp.environment.deck_geometry import touchdown
    out = touchdown(t, hook_deck=xyh, wires_x_m=wires)
    tt = out["touchdown_time_s"]
    for k, v in attitude.items():
        name = k.replace("_rad", "_deg")
        out[f"touchdown_{name}"] = None if tt is None else float(np.degrees(np.interp(tt, t, v)))
    return out


__all__ = ["KIND", "CHANNELS", "ShipOptions", "read_ship", "check_scenario", "place_carrier", "scenario_carrier",
           "DeckObserver", "with_deck_observer", "scenario_aircraft", "airwake_wind", "seeded_winds", "touchdown_summary",
           "touchdown_from_path", "batch_landing_statistics", "landing_statistics"]


# ----------------------------------------------------------------------------------------------
# a batch of approaches: the landing statistics
# ----------------------------------------------------------------------------------------------

TOUCHDOWN_COLUMNS = ("outcome", "wire", "touchdown_time_s", "touchdown_x_m", "touchdown_y_m", "sink_rate_mps",
                     "hook_ramp_clearance_m", "touchdown_theta_deg", "touchdown_phi_deg")


def landing_statistics(rows: list) -> dict:
    """Statistics of a list of touchdown dicts (:func:`touchdown_from_path`): counts of each
    outcome, mean and standard deviation (ddof 1) of the touchdown point, sink rate and ramp
    clearance over the runs that touched down on the deck, their percentiles (5, 50, 95)."""
    from bmfcp.environment.deck_geometry import OUTCOMES
    n = len(rows)
    counts = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    out = {"runs": n, "counts": counts}
    on_deck = [r for r in rows if r["touchdown_x_m"] is not None]
    for k in ("touchdown_x_m", "touchdown_y_m", "sink_rate_mps", "hook_ramp_clearance_m", "touchdown_theta_deg"):
        v = np.asarray([r[k] for r in (on_deck if k != "hook_ramp_clearance_m" else rows) if r.get(k) is not None],
                       dtype=float)
        out[k] = ({"n": int(v.size), "mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else None,
                   "min": float(v.min()), "max": float(v.max()),
                   "p05": float(np.percentile(v, 5)), "p50": float(np.percentile(v, 50)),
                   "p95": float(np.percentile(v, 95))} if v.size else {"n": 0})
    return out


def batch_landing_statistics(ds, table, sc, out_dir):
    """The touchdown of every run of a batch of a ``[summary] kind = "touchdown"`` scenario:
    the columns of :data:`TOUCHDOWN_COLUMNS` added to the batch's summary table, the statistics
    (:func:`landing_statistics`) written to ``DIR/landing_summary.json``, the touchdown scatter
    over the deck (wires drawn) and the histograms to ``DIR/plots/landing.png``. Returns
    (table, text to print). ``ds`` may also be a batch read back from its files (degrees), such
    as a campaign's store (``bmfcp batch --workers`` calls this at its end, ``campaign.finish``)::

        ds = xarray.open_zarr("DIR/batch.zarr")          # or xarray.open_dataset("DIR/batch.nc")
        table, text = batch_landing_statistics(ds, pandas.read_csv("DIR/summary.csv"),
                                               load_scenario("scenario.toml"), "DIR")
    """
    import json
    from pathlib import Path
    wires = np.asarray(scenario_carrier(sc).deck.wires_x_m)
    # each array read once (a campaign's store is read lazily from disk: run by run would read
    # every array once per run)
    t_all = np.asarray(ds["time"].values)
    valid = np.asarray(ds["valid"].values, dtype=bool)
    hook = [np.asarray(ds[n].values) for n in ("hook_deck_x_m", "hook_deck_y_m", "hook_height_above_deck_m")]
    attitude = {}
    for n in ("theta", "phi"):        # SI in memory, degrees in the files (batch.nc, batch.zarr)
        if f"{n}_rad" in ds:
            attitude[f"{n}_rad"] = np.asarray(ds[f"{n}_rad"].values)
        elif f"{n}_deg" in ds:
            attitude[f"{n}_rad"] = np.radians(np.asarray(ds[f"{n}_deg"].values))
    stop_code, stop_time = np.asarray(ds["stop_code"].values), np.asarray(ds["stop_time_s"].values)
    rows = []
    for k in range(ds.sizes["run"]):
        m = valid[k]
        xyh = np.stack([a[k][m] for a in hook], axis=1)
        att = {n: a[k][m] for n, a in attitude.items()}
        tk = _stopped_times(t_all[m], int(stop_code[k]), float(stop_time[k]))
        rows.append(touchdown_from_path(tk, xyh, wires, att) if m.sum() >= 2 else
                    {"outcome": "no_touchdown", **{c: None for c in TOUCHDOWN_COLUMNS[1:]}})
    table = table.copy()
    for c in TOUCHDOWN_COLUMNS:
        table[c] = [r.get(c) for r in rows]
    stats = landing_statistics(rows)
    stats.update(scenario=sc.name, wires_x_m=[float(w) for w in wires],
                 aim_x_m=float(DeckGeometry().touchdown_x_m), dispersions=ds.attrs.get("dispersions"),
                 seed=ds.attrs.get("seed"))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "landing_summary.json").write_text(json.dumps(stats, indent=2, default=lambda o: o.item() if hasattr(o, "item") else str(o)))
    plot_landing(rows, wires, out_dir / "plots" / "landing.png", title=f"{sc.name}: {len(rows)} approaches")
    c = stats["counts"]
    x, y, s = stats["touchdown_x_m"], stats["touchdown_y_m"], stats["sink_rate_mps"]
    fmt = lambda d: "-" if not d.get("n") else f"mean {d['mean']:.2f}, std {d['std'] or 0:.2f}"  # noqa: E731
    text = (f"landing: {len(rows)} approaches: " + ", ".join(f"{k} {v}" for k, v in c.items() if v) + "\n"
            f"  touchdown x from the ramp [m]: {fmt(x)} (aim {stats['aim_x_m']:.2f}); lateral y [m]: {fmt(y)}\n"
            f"  sink rate [m/s]: {fmt(s)}" + (f", 95th percentile {s['p95']:.2f}" if s.get("n") else "") + "\n"
            f"  written: {out_dir / 'landing_summary.json'}, {out_dir / 'plots' / 'landing.png'}")
    return table, text


def plot_landing(rows, wires, path, title=""):
    """Touchdown points over the deck (the wires drawn, the aim point marked) and histograms of
    the touchdown point, the sink rate and the wires."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pathlib import Path
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    on = [r for r in rows if r["touchdown_x_m"] is not None]
    x = np.asarray([r["touchdown_x_m"] for r in on], dtype=float)
    y = np.asarray([r["touchdown_y_m"] for r in on], dtype=float)
    s = np.asarray([r["sink_rate_mps"] for r in on], dtype=float)
    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    a = ax[0, 0]
    for i, w in enumerate(wires):
        a.axvline(w, color="k", lw=1)
        a.text(w, 1.0, f"wire {i + 1}", rotation=90, va="top", ha="right", transform=a.get_xaxis_transform())
    a.axvline(float(DeckGeometry().touchdown_x_m), color="g", ls="--", lw=1, label="aim point")
    a.scatter(x, y, s=6, alpha=0.6)
    a.set_xlabel("touchdown x from the ramp along the centreline [m]")
    a.set_ylabel("lateral offset y, starboard [m]")
    a.legend(loc="lower right")
    a.set_title("touchdown points over the deck")
    ax[0, 1].hist(x, bins=40)
    for w in wires:
        ax[0, 1].axvline(w, color="k", lw=1)
    ax[0, 1].set_xlabel("touchdown x [m]")
    ax[1, 0].hist(s, bins=40)
    ax[1, 0].set_xlabel("sink rate relative to the deck [m/s]")
    names = ["wire_1", "wire_2", "wire_3", "wire_4", "bolter", "ramp_strike", "no_touchdown"]
    ax[1, 1].bar(names, [sum(r["outcome"] == n for r in rows) for n in names])
    ax[1, 1].set_ylabel("approaches")
    ax[1, 1].tick_params(axis="x", rotation=30)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
