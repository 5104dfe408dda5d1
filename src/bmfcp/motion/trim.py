"""Trim: steady flight, solved by Newton's method with exact JAX Jacobians.

Unknowns ``alpha, beta, theta, phi, turn rate``, one value per trim axis (``pitch, thrust,
roll, yaw``: the controls the aircraft file declares for each, ``[controls.<name>] trim``, move
together, each by its ``trim_gain`` times the axis's value; an axis no control trims is not
solved) and the sub-model states; equations: the six accelerations ``u' = v' = w' = p' = q' = r' = 0``, the
flight-path angle ``gamma(c) = gamma_target``, and two that fix the manoeuvre:

* straight flight and steady turns: the body rates are the turn rate about the vertical,
  ``omega_b = psi_dot (-sin theta, sin phi cos theta, cos phi cos theta)``; phi obeys the
  coordinated-turn constraint of Stevens & Lewis (Eq. 3.6-5), and the turn rate (or the bank)
  is given. Straight flight is the zero-rate turn: phi = 0 comes out.
* steady pull-up: ``omega_b = (0, q, 0)`` with q given, wings level, no turn.
* ``mode="gamma"`` (throttle fixed, the paper's seaplane climb): the throttle is given and the
  gamma equation is dropped, so the flight-path angle comes out.

Controls that trim no axis, or that the caller holds (``hold={"throttle_4": 0.0}``: an engine
out), stay at their value.

:func:`trim_longitudinal` is the other kind: the state is given (the velocity relative to the
Earth, the heading, wings level, body rates relative to the local frame 0) and only the pitch
attitude and the pitch and thrust axes are solved, from ``u' = w' = q' = 0`` (the NESC F-16
package's trim; over a round Earth in the round Earth's own equations). The solve runs as one
compiled ``lax.while_loop``; the numbers (speed, altitude, ...) are traced arguments, so a trim
at another condition reuses the compiled program.
"""
from __future__ import annotations

import functools
import math
import dataclasses
from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from bmfcp.coords import dcm_from_quat, euler_from_quat, gamma_chi_from_velocity, velocity_body_from_air_data
from bmfcp.motion import program_cache
from bmfcp.motion.aircraft import TRIM_AXES, Aircraft
from bmfcp.motion.equations import derivatives, update_disc_states
from bmfcp.motion.round_earth import (RoundEarthSystem, flat_equivalent, great_circle_rate, is_round,
                                      local_rates_of_change)
from bmfcp.motion.state import N_RIGID, QUAT, RATES, VEL, make_state


class TrimError(RuntimeError):
    """A trim that cannot be reached; the message says which constraint and by how much."""


# ----------------------------------------------------------------------------------------------
# argument checks (bad arguments are an InputError, decided before any compilation or solve)
# ----------------------------------------------------------------------------------------------

#: |bank| must stay below this [rad]: the coordinated-turn constraint (Stevens & Lewis Eq. 3.6-5)
#: is phi = arctan(...), whose values lie strictly inside +-90 deg, and a level turn at bank phi
#: needs a load factor 1/cos(phi); at 90 deg there is no steady turn to solve. (Newton converges
#: up to 89 deg for the F-16 at 153 m/s, 85 deg for the F-18 HARV at 120 m/s; closer to 90 deg an
#: aircraft runs out of lift and the trim fails with a TrimError, exit status 1.)
BANK_LIMIT = math.pi / 2
#: |gamma| <= pi/2: a flight-path angle lies between straight down and straight up.
GAMMA_LIMIT = math.pi / 2
#: |heading| <= 2 pi: more than a full turn is not a heading (most likely a value in degrees).
HEADING_LIMIT = 2 * math.pi

#: the API's argument names, their units and how to show them
_API_FIELDS = {"speed": ("speed", "m/s"), "gamma": ("gamma", "rad"), "altitude": ("altitude", "m"),
               "heading": ("heading", "rad"), "throttle": ("throttle", "1"), "turn_rate": ("turn_rate", "rad/s"),
               "bank": ("bank", "rad"), "pitch_rate": ("pitch_rate", "rad/s"),
               "hold": ("hold", "rad for an angle, the setting's unit otherwise"),
               "velocity_ned": ("velocity_ned", "m/s")}


def _input_error(*a, **kw):
    from bmfcp.params.errors import InputError
    return InputError(*a, **kw)


def _label(name, fields):
    return (fields or {}).get(name, _API_FIELDS[name][0])


def _in_degrees(label: str) -> bool:
    return label.endswith(("deg", "dps"))


def _show(name, x, fields):
    """A value as the caller gave it: degrees where the caller's field is in degrees."""
    return math.degrees(x) if _in_degrees(_label(name, fields)) else x


def _real(name, v, fields, file, required=False):
    """``v`` as a finite float, or an InputError naming the field: None (where required), text,
    booleans, arrays with more than one element and non-finite numbers are refused."""
    label = _label(name, fields)
    unit = "deg" if _in_degrees(label) else _API_FIELDS[name][1]
    if v is None:
        if required:
            raise _input_error("missing required argument", file=file, field=label, allowed=f"a finite number [{unit}]")
        return None
    bad = isinstance(v, (bool, np.bool_, str, bytes))
    if not bad:
        try:
            a = np.asarray(v)
            bad = a.shape != () or a.dtype.kind not in "iuf"
            x = float(a) if not bad else None
        except (TypeError, ValueError):
            bad = True
    if bad:
        raise _input_error("must be a number", file=file, field=label, value=v, allowed=f"a finite number [{unit}]")
    if not math.isfinite(x):
        raise _input_error("must be a finite number", file=file, field=label, value=v)
    return x


def _angle(name, x, limit, fields, file, what, inclusive=True):
    """Refuse an angle [rad] beyond ``limit``; a caller in radians gets the degree value and,
    where the number would make sense in degrees, the hint to convert it."""
    if x is None or (abs(x) <= limit if inclusive else abs(x) < limit):
        return x
    label = _label(name, fields)
    lim_deg = math.degrees(limit)
    rel = "<=" if inclusive else "<"
    if _in_degrees(label):     # (the value as given: 12 digits undo the radian round trip)
        raise _input_error(f"out of range: {what}", file=file, field=label, value=float(f"{math.degrees(x):.12g}"),
                           allowed=f"|{label}| {rel} {lim_deg:g} deg")
    hint = ""
    if 1.05 * limit < abs(x) <= lim_deg:     # clearly not radians, and a sensible value in degrees
        hint = f"; if you meant {x:g} deg, pass math.radians({x:g}) = {math.radians(x):.6g} rad"
    raise _input_error(f"out of range: {what}; {name} is in radians and {x:g} rad is {math.degrees(x):.6g} deg"
                       + hint, file=file, field=label, value=x,
                       allowed=f"|{name}| {rel} {limit:.6g} rad ({lim_deg:g} deg)")


def check_altitude(aircraft, altitude: float, *, field="altitude", file=None):
    """Refuse an altitude [m] outside the range of the aircraft's atmosphere model(s)
    (:func:`bmfcp.environment.atmosphere.altitude_range`)."""
    from bmfcp.environment.atmosphere import altitude_range
    lo, hi, src = altitude_range(aircraft)
    if not lo <= altitude <= hi:
        raise _input_error("altitude outside the atmosphere model's range", file=file, field=field, value=altitude,
                           allowed=f"{lo:g} .. {hi:g} m ({src})")


def check_trim_arguments(aircraft: Aircraft, *, speed, gamma=0.0, altitude=0.0, heading=0.0, throttle=None,
                         turn_rate=None, bank=None, pitch_rate=None, hold=None, fields=None, file=None) -> dict:
    """Check the arguments of :func:`trim` (SI units, radians) before any work and return them
    as floats; raise :class:`bmfcp.params.errors.InputError` naming the field, the value and what
    is allowed. ``fields`` maps argument names to the caller's names (``{"speed": "--speed-mps",
    "gamma": "--gamma-deg"}``: a name ending in ``deg``/``dps`` shows the value in degrees) and
    ``file`` names the file they came from."""
    out = {"speed": _real("speed", speed, fields, file, required=True)}
    for nm, v in (("gamma", gamma), ("altitude", altitude), ("heading", heading)):
        out[nm] = _real(nm, v, fields, file, required=True)
    for nm, v in (("throttle", throttle), ("turn_rate", turn_rate), ("bank", bank), ("pitch_rate", pitch_rate)):
        out[nm] = _real(nm, v, fields, file)
    if out["speed"] <= 0.0:
        raise _input_error("the trim speed must be positive", file=file, field=_label("speed", fields),
                           value=out["speed"], allowed="> 0 m/s")
    from bmfcp.params import ranges      # the quantities' ranges, one table (params/ranges.py)
    ranges.TRIM_SPEED_MPS.check(out["speed"], file=file, field=_label("speed", fields), name=_label("speed", fields))
    for nm in ("turn_rate", "pitch_rate"):
        if out[nm] is not None and not ranges.RATE_RADPS.contains(out[nm]):
            label = _label(nm, fields)
            rng = ranges.RATE_DPS if _in_degrees(label) else ranges.RATE_RADPS
            raise _input_error("out of range", file=file, field=label, value=_show(nm, out[nm], fields),
                               allowed=rng.allowed(label))
    if out["turn_rate"] is not None and out["bank"] is not None:
        raise _input_error("give a turn rate or a bank angle, not both", file=file,
                           field=f"{_label('turn_rate', fields)}/{_label('bank', fields)}")
    if out["pitch_rate"] is not None and (out["turn_rate"] is not None or out["bank"] is not None):
        raise _input_error("a pull-up (pitch rate) and a turn cannot be combined", file=file,
                           field=f"{_label('pitch_rate', fields)}/{_label('turn_rate', fields)}/{_label('bank', fields)}")
    _angle("gamma", out["gamma"], GAMMA_LIMIT, fields, file, "a flight-path angle lies within +-90 deg")
    _angle("heading", out["heading"], HEADING_LIMIT, fields, file, "a heading needs at most one full turn")
    _angle("bank", out["bank"], BANK_LIMIT, fields, file,
           "a steady coordinated turn has |bank| < 90 deg (the load factor 1/cos(bank) is infinite at 90 deg)",
           inclusive=False)
    out["hold"] = check_held_controls(aircraft, hold, fields=fields, file=file)
    if out["throttle"] is not None:
        members = dict(TrimLayout.of(aircraft, out["hold"]).axes).get("thrust", ())
        if not members:
            raise _input_error("the aircraft has no control that trims thrust", file=file,
                               field=_label("throttle", fields), value=out["throttle"],
                               allowed="no throttle for this aircraft: its trim solves the flight-path angle")
        lo, hi = -math.inf, math.inf
        lower, upper = np.asarray(aircraft.control_lower), np.asarray(aircraft.control_upper)   # (no JAX indexing)
        for k, g in members:        # the thrust value that keeps every thrust control within its limits
            a_, b_ = float(lower[k]) / g, float(upper[k]) / g
            lo, hi = max(lo, min(a_, b_)), min(hi, max(a_, b_))
        if not lo <= out["throttle"] <= hi:
            names = ", ".join(aircraft.control_names[k] for k, _ in members)
            raise _input_error(f"throttle outside the limits of the aircraft's thrust controls ({names})", file=file,
                               field=_label("throttle", fields), value=out["throttle"], allowed=f"{lo:g} .. {hi:g}")
    check_altitude(aircraft, out["altitude"], field=_label("altitude", fields), file=file)
    return out


def check_held_controls(aircraft: Aircraft, hold, *, fields=None, file=None) -> dict:
    """``hold`` (control name -> value, SI) checked: known controls, finite numbers within the
    control's limits; returns it as a dict of floats (empty for None). ``fields`` may map
    ``"hold"`` to the caller's name for it."""
    label = (fields or {}).get("hold", "hold")
    if hold is None:
        return {}
    if not isinstance(hold, dict):
        raise _input_error("must be a mapping of control names to values", file=file, field=label,
                           value=type(hold).__name__, allowed="{control name: value}")
    out = {}
    for name, v in hold.items():
        if name not in aircraft.control_names:
            raise _input_error("the aircraft has no such control", file=file, field=f"{label}.{name}", value=name,
                               allowed=", ".join(aircraft.control_names) or "(none: the aircraft has no controls)")
        k = aircraft.control_index(name)
        is_angle = aircraft.control_units[k] == "rad"
        fld = f"{label}.{name}"
        x = _real("hold", v, {"hold": fld}, file, required=True)
        lo, hi = float(np.asarray(aircraft.control_lower)[k]), float(np.asarray(aircraft.control_upper)[k])
        if not lo - 1e-12 <= x <= hi + 1e-12:
            show = math.degrees if is_angle else (lambda y: y)
            raise _input_error(f"outside the limits of the aircraft's {name}", file=file, field=fld,
                               value=show(x), allowed=f"{show(lo):g} .. {show(hi):g}" + (" deg" if is_angle else ""))
        out[name] = x
    return out


@dataclass
class TrimPoint:
    aircraft: str
    state: np.ndarray            # full state vector c
    controls: np.ndarray         # control vector u, aircraft order
    control_names: tuple
    speed: float                 # m/s (track speed = airspeed, still air)
    altitude: float              # m
    alpha: float
    beta: float
    phi: float
    theta: float
    psi: float
    gamma: float
    residual: np.ndarray
    residual_names: tuple
    residual_norm: float
    converged: bool
    iterations: int
    mode: str
    extra: dict = field(default_factory=dict)
    control_units: tuple = ()   # per control: "rad" or "1" (the aircraft's declaration)

    def control(self, name):
        return float(self.controls[self.control_names.index(name)])

    def to_dict(self) -> dict:
        """JSON-ready report (degrees for angles, SI otherwise)."""
        d = {
            "aircraft": self.aircraft, "converged": bool(self.converged), "residual_norm": float(self.residual_norm),
            "iterations": int(self.iterations), "mode": self.mode,
            "speed_mps": self.speed, "altitude_m": self.altitude,
            "alpha_deg": math.degrees(self.alpha), "beta_deg": math.degrees(self.beta),
            "theta_deg": math.degrees(self.theta), "phi_deg": math.degrees(self.phi),
            "psi_deg": math.degrees(self.psi), "gamma_deg": math.degrees(self.gamma),
        }
        units = self.control_units or ("rad",) * len(self.control_names)
        for k, n in enumerate(self.control_names):
            if units[k] == "rad":
                d[f"{n}_deg"] = math.degrees(float(self.controls[k]))
            else:
                d[n] = float(self.controls[k])
        d["residuals"] = {n: float(r) for n, r in zip(self.residual_names, self.residual)}
        d.update(self.extra)
        return d


def _gravity(aircraft: Aircraft) -> float:
    """The environment's gravitational acceleration [m/s^2] (the gravity force reads the same)."""
    return aircraft.environment.gravity.g


class TrimLayout(eqx.Module):
    """Which controls a trim moves and how (static: fixed by the aircraft's declared controls and
    the controls held, not by the numbers). ``axes``: the axes solved, in the order
    pitch, thrust, roll, yaw, each ``(axis, ((control index, gain), ...))``; every other control
    stays at its value in the trim target's ``u_base``."""
    axes: tuple = eqx.field(static=True)

    @classmethod
    def of(cls, aircraft: Aircraft, held=()) -> "TrimLayout":
        ctl = aircraft.controls
        return _layout(ctl.names, ctl.trim_axis, ctl.trim_gain, tuple(sorted(held)))

    @property
    def names(self) -> tuple:
        return tuple(a for a, _ in self.axes)

    def has(self, axis: str) -> bool:
        return axis in self.names

    def controls(self, u_base, deltas: dict):
        """The control vector: ``gain * delta_axis`` for the axes' controls, ``u_base`` elsewhere."""
        set_by = {k: (axis, g) for axis, members in self.axes for k, g in members}
        parts = []
        for k in range(u_base.shape[0]):
            if k in set_by:
                axis, g = set_by[k]
                parts.append(deltas[axis] if g == 1.0 else g * deltas[axis])
            else:
                parts.append(u_base[k])
        return jnp.stack(parts) if parts else jnp.zeros((0,))


@functools.lru_cache(maxsize=256)
def _layout(names, trim_axis, trim_gain, held) -> TrimLayout:
    """The layout of a declaration (all static, hashable; memoised: a module costs 0.1 ms)."""
    axes = []
    for axis in TRIM_AXES:
        members = tuple((k, trim_gain[k]) for k, a in enumerate(trim_axis) if a == axis and names[k] not in held)
        if members:
            axes.append((axis, members))
    return TrimLayout(tuple(axes))


class TrimTarget(eqx.Module):
    """What a flight trim is asked for (numbers: traced, so another condition reuses the program;
    the rest static). ``thrust``: the thrust axis's fixed value where the throttle is given
    (mode ``gamma``); ``spec_value``: the turn rate or the bank; ``u_base``: the controls that no
    axis moves (their defaults, or the values held)."""
    speed: jnp.ndarray
    gamma: jnp.ndarray
    altitude: jnp.ndarray
    heading: jnp.ndarray
    thrust: jnp.ndarray
    spec_value: jnp.ndarray
    pitch_rate: jnp.ndarray
    u_base: jnp.ndarray
    layout: TrimLayout
    mode: str = eqx.field(static=True)        # "throttle" (thrust solved, gamma given) or "gamma"
    maneuver: str = eqx.field(static=True)    # "turn" (straight = zero-rate turn) or "pullup"
    spec: str = eqx.field(static=True)        # "rate" or "bank"

    @property
    def solved_axes(self) -> tuple:
        """The axes whose value is an unknown (thrust only in mode ``throttle``)."""
        return tuple(a for a in self.layout.names if a != "thrust" or self.mode == "throttle")


def _unpack(aircraft, z, tg: TrimTarget):
    """(alpha, beta, theta, phi, turn rate, {axis: value}, sub-model states) from the unknowns
    ``z = [alpha, beta, theta, phi, psidot, <solved axes>, <sub-model states>]``."""
    ns = aircraft.forces.n_states
    axes = tg.solved_axes
    deltas = {a: z[5 + i] for i, a in enumerate(axes)}
    if tg.layout.has("thrust") and "thrust" not in deltas:
        deltas["thrust"] = tg.thrust
    sub = z[5 + len(axes):5 + len(axes) + ns]
    return z[0], z[1], z[2], z[3], z[4], deltas, sub


def _assemble(aircraft: Aircraft, z, tg: TrimTarget):
    alpha, beta, theta, phi, psidot, deltas, sub = _unpack(aircraft, z, tg)
    v_b = velocity_body_from_air_data(tg.speed, alpha, beta)
    if tg.maneuver == "pullup":
        omega = jnp.stack([0.0 * tg.pitch_rate, tg.pitch_rate, 0.0 * tg.pitch_rate])
    else:   # steady turn (straight flight is the zero-rate turn): omega = psidot * (LTP z in body axes)
        omega = psidot * jnp.stack([-jnp.sin(theta), jnp.sin(phi) * jnp.cos(theta), jnp.cos(phi) * jnp.cos(theta)])
    c = make_state(jnp.stack([0.0, 0.0, -tg.altitude]), (phi, theta, tg.heading), v_b, omega, sub)
    return c, tg.layout.controls(tg.u_base, deltas)


def coordinated_bank(alpha, beta, gamma, G):
    """Bank angle of a coordinated turn (Stevens, Lewis & Johnson, Aircraft Control and
    Simulation, 3rd ed., Eq. 3.6-5), G = turn rate x V / g; zero for straight flight."""
    a = 1.0 - G * jnp.tan(alpha) * jnp.sin(beta)
    b = jnp.sin(gamma) / jnp.cos(beta)
    c = 1.0 + G * G * jnp.cos(beta) ** 2
    num = (a - b * b) + b * jnp.tan(alpha) * jnp.sqrt(c * (1.0 - b * b) + G * G * jnp.sin(beta) ** 2)
    den = a * a - b * b * (1.0 + c * jnp.tan(alpha) ** 2)
    return jnp.arctan(G * jnp.cos(beta) / jnp.cos(alpha) * num / den)


def _residual(aircraft, z, tg: TrimTarget):
    c, u = _assemble(aircraft, z, tg)
    alpha, beta, theta, phi, psidot = z[0], z[1], z[2], z[3], z[4]
    cdot = derivatives(aircraft, 0.0, c, u, jnp.zeros(3))
    acc = jnp.concatenate([cdot[VEL], cdot[RATES]])
    sub = cdot[N_RIGID:]
    fc = update_disc_states(aircraft, 0.0, c, u, jnp.zeros(3))
    gamma, _ = gamma_chi_from_velocity(fc.R_b_from_ltp.T @ fc.v_b)
    if tg.maneuver == "pullup":
        extra = [phi, psidot]                          # wings level, no turn
    else:
        G = psidot * tg.speed / _gravity(aircraft)
        coord = phi - coordinated_bank(alpha, beta, gamma, G)
        extra = [coord, (psidot - tg.spec_value) if tg.spec == "rate" else (phi - tg.spec_value)]
    head = [gamma - tg.gamma] if tg.mode == "throttle" else []
    return jnp.concatenate([acc, jnp.stack(head + extra), sub])


def _solve_program(aircraft, z0, tg: TrimTarget, guess_substates: bool):
    """The whole trim as one compiled program (so a fresh process dispatches no op by op):
    the sub-model states' first guess, Newton, and the quantities reported from the solution."""
    ns = aircraft.forces.n_states
    if guess_substates and ns:
        c0, u0 = _assemble(aircraft, z0, tg)
        fc0 = update_disc_states(aircraft, 0.0, c0, u0, jnp.zeros(3))
        z0 = z0.at[z0.shape[0] - ns:].set(jnp.reshape(aircraft.forces.initial_state(fc0), (ns,)))
    n_angles = 5 + (1 if "pitch" in tg.solved_axes else 0)     # the angles, and the pitch control
    z, r, k = _newton_loop(lambda zz: _residual(aircraft, zz, tg), z0, 60, 1e-11, n_angles=n_angles,
                           max_angle_step=0.1)
    c, u = _assemble(aircraft, z, tg)
    fc = update_disc_states(aircraft, 0.0, c, u, jnp.zeros(3))
    gam, _ = gamma_chi_from_velocity(fc.R_b_from_ltp.T @ c[VEL])
    return z, r, k, c, u, gam, euler_from_quat(c[QUAT])


_solve = eqx.filter_jit(_solve_program)


def _newton_loop(R, z0, max_iter, tol, n_angles, max_angle_step):
    """Damped Newton (exact Jacobian, step limited on the first ``n_angles`` unknowns, halving
    backtracking on the residual norm) as a traceable ``lax.while_loop``."""
    R = jax.jit(R)        # traced once: its Jacobian and the line search reuse the trace
    Jf = jax.jacfwd(R)

    def cond(s):
        z, r, k = s
        return (k < max_iter) & (jnp.linalg.norm(r) > tol) & jnp.all(jnp.isfinite(r))

    def body(s):
        z, r, k = s
        dz = -jnp.linalg.lstsq(Jf(z), r)[0]
        scale = jnp.minimum(1.0, max_angle_step / jnp.maximum(jnp.max(jnp.abs(dz[:n_angles])), 1e-300))
        dz = dz * scale
        n0 = jnp.linalg.norm(r)

        def bt(st):
            lam, _, _ = st
            lam = lam * 0.5
            zn = z + lam * dz
            return lam, zn, R(zn)

        zn = z + dz
        lam, zn, rn = jax.lax.while_loop(
            lambda st: (st[0] > 1e-4) & ~(jnp.linalg.norm(st[2]) < n0) & (n0 > tol),
            bt, (jnp.asarray(1.0), zn, R(zn)))
        return zn, rn, k + 1

    r0 = R(z0)
    return jax.lax.while_loop(cond, body, (z0, r0, jnp.asarray(0)))


def _rest_state(aircraft, z, heading):
    ns = aircraft.forces.n_states
    return make_state(jnp.stack([0.0 * z[0], 0.0 * z[0], z[0]]), (0.0 * z[1], z[1], heading), jnp.zeros(3),
                      jnp.zeros(3), z[2:2 + ns])


def _rest_program(aircraft, z0, u, heading, max_iter: int = 80, tol: float = 1e-9):
    def R(z):
        c = _rest_state(aircraft, z, heading)
        cdot = derivatives(aircraft, 0.0, c, u, jnp.zeros(3))
        # at rest the body acceleration is the inertial one; its vertical (LTP down) component
        a_down = (dcm_from_quat(c[QUAT]).T @ cdot[VEL])[2]
        return jnp.concatenate([jnp.stack([a_down]), cdot[RATES][1:2], cdot[N_RIGID:]])
    return _newton_loop(R, z0, max_iter, tol, n_angles=2, max_angle_step=0.05)


_rest_newton = eqx.filter_jit(_rest_program)


def trim_at_rest(aircraft: Aircraft, controls=None, *, heading=0.0, altitude_guess=0.5, theta_guess=0.02,
                 tol=1e-9) -> TrimPoint:
    """Static equilibrium at rest (zero velocity and rates), wings level: the CM height and the
    pitch angle where the vertical force and the pitching moment vanish (w_dot = q_dot = 0), with
    the controls held at ``controls`` (default all zero). A floating seaplane's equilibrium is this
    trim; the horizontal acceleration is left free (thrust, if any, starts the run). The residual
    tolerance is an acceleration of 1e-9 m/s^2 and an angular acceleration of 1e-9 rad/s^2."""
    allowed = f"{aircraft.n_controls} finite numbers ({', '.join(aircraft.control_names)})"
    try:
        u = (np.array(aircraft.controls.default, dtype=float).reshape(aircraft.n_controls) if controls is None
             else np.asarray(controls, dtype=float))
    except (TypeError, ValueError):
        raise _input_error("trim at rest: controls must be numbers", field="controls", value=controls,
                           allowed=allowed) from None
    if u.shape != (aircraft.n_controls,) or not np.all(np.isfinite(u)):
        raise _input_error("trim at rest: bad controls", field="controls", value=u.tolist(), allowed=allowed)
    u = jnp.asarray(u)
    heading = _real("heading", heading, None, None, required=True)
    _angle("heading", heading, HEADING_LIMIT, None, None, "a heading needs at most one full turn")
    _real("altitude", altitude_guess, {"altitude": "altitude_guess"}, None, required=True)
    _real("gamma", theta_guess, {"gamma": "theta_guess"}, None, required=True)
    ns = aircraft.forces.n_states
    z0 = jnp.concatenate([jnp.asarray([-float(altitude_guess), float(theta_guess)]), jnp.zeros(ns)])
    if ns:
        c0 = _rest_state(aircraft, z0, float(heading))
        fc = update_disc_states(aircraft, 0.0, c0, u, jnp.zeros(3))
        z0 = z0.at[2:].set(aircraft.forces.initial_state(fc))
    z, r, k = program_cache.call("trim_at_rest", _rest_program, _rest_newton,
                                 (aircraft, z0, u, jnp.asarray(float(heading))))
    z, r = np.asarray(z), np.asarray(r)
    rn = float(np.linalg.norm(r))
    converged = bool(np.all(np.isfinite(r)) and rn <= tol)
    c = np.asarray(_rest_state(aircraft, jnp.asarray(z), float(heading)))
    names = ("vertical_acceleration", "q_dot") + tuple(f"{n}_dot" for n in aircraft.forces.state_names)
    tp = TrimPoint(aircraft=aircraft.name, state=c, controls=np.asarray(u), control_names=aircraft.control_names,
                   control_units=aircraft.control_units, speed=0.0, altitude=float(-z[0]), alpha=0.0, beta=0.0,
                   phi=0.0, theta=float(z[1]), psi=float(heading), gamma=0.0, residual=r, residual_names=names,
                   residual_norm=rn, converged=converged, iterations=int(k), mode="rest",
                   extra={"maneuver": "rest", "cm_height_m": float(-z[0])})
    if not converged:
        raise TrimError(f"trim at rest of {aircraft.name} did not converge after {int(k)} iterations: residual "
                        f"norm {rn:.3g}; the vehicle may have no static equilibrium (nothing holds it up)")
    return tp


def trim(aircraft: Aircraft, *, speed, gamma=0.0, altitude=0.0, heading=0.0, throttle=None, turn_rate=None,
         bank=None, pitch_rate=None, hold=None, initial_guess=None, tol=1e-10, check_limits=True) -> TrimPoint:
    """Steady flight in still air: straight, a steady coordinated turn, or a steady pull-up.

    ``speed`` [m/s] is the track speed (= airspeed in still air), ``gamma`` the flight-path
    angle [rad], ``altitude`` [m above MSL], ``heading`` [rad]. The controls that trim each axis
    are the aircraft's (``[controls.<name>] trim = "pitch" | "thrust" | "roll" | "yaw"``: the
    controls of an axis move together, each by its ``trim_gain`` times the axis's unknown); every
    other control stays at its default. ``hold``: control name -> value (SI) for controls held
    at a value and taken off their axis (an engine out: ``{"throttle_4": 0.0}``).
    With ``throttle`` given the thrust axis is held at it (each thrust control at its gain times
    ``throttle``) and ``gamma`` is solved instead (the argument is then only a first guess); an
    aircraft with no thrust control always solves gamma (a glide).
    ``turn_rate`` [rad/s] or ``bank`` [rad]: a steady coordinated turn (bank from Stevens &
    Lewis's coordination constraint; with ``bank`` given the turn rate is solved).
    ``pitch_rate`` [rad/s]: a steady wings-level pull-up (the instant the flight path passes
    ``gamma``). Raises :class:`bmfcp.params.errors.InputError` for bad arguments, before any
    work (:func:`check_trim_arguments`: numbers, speed > 0, |gamma| <= pi/2, |bank| < pi/2,
    |heading| <= 2 pi, the throttle within its limits, the altitude within the atmosphere
    model's range, held controls that exist and lie within their limits), and
    :class:`TrimError` when the equations cannot be solved or the solution violates a control
    or angle-of-attack limit.
    """
    a = check_trim_arguments(aircraft, speed=speed, gamma=gamma, altitude=altitude, heading=heading,
                             throttle=throttle, turn_rate=turn_rate, bank=bank, pitch_rate=pitch_rate, hold=hold)
    if is_round(aircraft):
        return _round_earth_trim(aircraft, a, initial_guess=initial_guess, tol=tol, check_limits=check_limits)
    speed, gamma, altitude, heading = a["speed"], a["gamma"], a["altitude"], a["heading"]
    throttle, turn_rate, bank, pitch_rate = a["throttle"], a["turn_rate"], a["bank"], a["pitch_rate"]
    held = a["hold"]
    layout = TrimLayout.of(aircraft, held)
    mode = "throttle" if throttle is None and layout.has("thrust") else "gamma"
    maneuver = "pullup" if pitch_rate is not None else "turn"
    spec = "bank" if bank is not None else "rate"
    spec_value = float(bank) if bank is not None else float(turn_rate or 0.0)
    g0 = float(_gravity(aircraft))
    if spec == "bank":
        phi0, psidot0 = spec_value, g0 * math.tan(spec_value) / float(speed)
    else:
        psidot0 = spec_value
        phi0 = math.atan(psidot0 * float(speed) / g0)
    ns = aircraft.forces.n_states
    a0 = 0.08
    f = lambda x: jnp.asarray(float(x))
    u_base = np.array(aircraft.controls.default, dtype=float).reshape(aircraft.n_controls)
    for name, v in held.items():
        u_base[aircraft.control_index(name)] = v
    tg = TrimTarget(speed=f(speed), gamma=f(gamma), altitude=f(altitude), heading=f(heading),
                    thrust=f(throttle if throttle is not None else 0.0), spec_value=f(spec_value),
                    pitch_rate=f(pitch_rate or 0.0), u_base=jnp.asarray(u_base), layout=layout, mode=mode,
                    maneuver=maneuver, spec=spec)
    if initial_guess is None:
        guess = {"thrust": _thrust_guess(aircraft, layout)}
        z0 = jnp.asarray([a0, 0.0, float(gamma) + a0 * math.cos(phi0), phi0, psidot0]
                         + [guess.get(ax, 0.0) for ax in tg.solved_axes] + [0.0] * ns, dtype=float)
    else:
        z0 = jnp.asarray(initial_guess, dtype=float)
        n_z = 5 + len(tg.solved_axes) + ns
        if z0.shape != (n_z,):
            raise _input_error("the initial guess has the wrong length", field="initial_guess", value=z0.shape,
                               allowed=f"{n_z}: alpha, beta, theta, phi, turn rate, "
                                       + "".join(f"{ax}, " for ax in tg.solved_axes) + "the sub-model states")
    z, r, k, c, u, gam, eul = program_cache.call("trim", _solve_program, _solve,
                                                 (aircraft, z0, tg, initial_guess is None))
    z, r, c, u, eul = (np.asarray(a) for a in (z, r, c, u, eul))
    res_names = ("u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot") + \
        (("gamma_error",) if mode == "throttle" else ()) + \
        (("phi (wings level)", "turn_rate") if maneuver == "pullup" else
         ("phi - coordinated bank", "turn_rate_error" if spec == "rate" else "bank_error")) + \
        tuple(f"{n}_dot" for n in aircraft.forces.state_names)
    rn = float(np.linalg.norm(r))
    converged = bool(np.all(np.isfinite(r)) and rn <= tol)
    v_b, w_b = c[VEL], c[RATES]
    extra = {"u_mps": float(v_b[0]), "v_mps": float(v_b[1]), "w_mps": float(v_b[2]),
             "p_dps": math.degrees(w_b[0]), "q_dps": math.degrees(w_b[1]), "r_dps": math.degrees(w_b[2]),
             "turn_rate_dps": math.degrees(float(z[4])) if maneuver == "turn" else 0.0,
             "maneuver": "pull-up" if maneuver == "pullup" else ("straight" if abs(float(z[4])) < 1e-12 else "turn"),
             "trim_axes": {ax: [aircraft.control_names[k] for k, _ in m] for ax, m in layout.axes}}
    if held:
        extra["held"] = {n: _human(aircraft, n, v) for n, v in held.items()}
    for name, val in zip(aircraft.forces.state_names, c[N_RIGID:]):
        extra[name] = float(val)
        short = name.split(".", 1)[-1]
        if sum(n.split(".", 1)[-1] == short for n in aircraft.forces.state_names) == 1:
            extra[short] = float(val)
    tp = TrimPoint(aircraft=aircraft.name, state=c, controls=u, control_names=aircraft.control_names,
                   control_units=aircraft.control_units, speed=float(speed), altitude=float(altitude),
                   alpha=float(z[0]), beta=float(z[1]), phi=float(eul[0]), theta=float(eul[1]), psi=float(eul[2]),
                   gamma=float(gam), residual=r, residual_names=res_names, residual_norm=rn, converged=converged,
                   iterations=int(k), mode=mode, extra=extra)
    if not converged:
        worst = int(np.nanargmax(np.abs(r))) if np.any(np.isfinite(r)) else 0
        raise TrimError(f"trim of {aircraft.name} at {speed:g} m/s, gamma {math.degrees(float(gamma)):g} deg, "
                        f"{altitude:g} m did not converge after {int(k)} iterations: residual norm {rn:.3g} "
                        f"(worst: {res_names[worst]} = {r[worst]:.3g}); the condition may be outside the "
                        f"aircraft's envelope" + _missing_axes_hint(layout))
    if check_limits:
        _check_limits(aircraft, tp)
    return tp


#: the round-Earth rates of change at a trim, compiled as one program (op by op, a fresh process
#: spent 4 s compiling each operation alone)
_local_rates = eqx.filter_jit(local_rates_of_change)


def _round_earth_trim(aircraft: Aircraft, a: dict, **kw) -> TrimPoint:
    """The trim over a round Earth (straight and level relative to the air, which turns with the
    Earth: a great circle at constant height): the flat-Earth trim of the same aircraft under the
    apparent gravity of that flight
    (:func:`bmfcp.motion.round_earth.trim_gravity`: J2 gravitation, the spin's centripetal
    term, the Coriolis and transport-rate terms at the trimmed velocity), at the Earth's
    origin. Its state is the local state the round-Earth run starts from; ``extra`` reports the
    apparent gravity and the local rates of change the round-Earth equations give at the trim
    (:func:`~bmfcp.motion.round_earth.local_rates_of_change`)."""
    speed, gamma, heading = float(a["speed"]), float(a["gamma"]), float(a["heading"])
    v_ned = speed * np.array([math.cos(gamma) * math.cos(heading), math.cos(gamma) * math.sin(heading),
                              -math.sin(gamma)])
    flat = flat_equivalent(aircraft, a["altitude"], v_ned)
    tp = trim(flat, speed=a["speed"], gamma=a["gamma"], altitude=a["altitude"], heading=a["heading"],
              throttle=a["throttle"], turn_rate=a["turn_rate"], bank=a["bank"], pitch_rate=a["pitch_rate"],
              hold=a["hold"] or None, **kw)
    # a great circle: the body turns relative to NED about its vertical as the great circle's
    # heading changes (round_earth.great_circle_rate), the trim's other rates relative to NED 0
    earth = aircraft.environment.earth
    rho_d = float(great_circle_rate(earth, a["altitude"], v_ned))
    R_bn = np.asarray(dcm_from_quat(jnp.asarray(tp.state[3:7])))
    state = np.array(tp.state, dtype=float)
    state[10:13] = state[10:13] + R_bn @ np.array([0.0, 0.0, -rho_d])
    tp = dataclasses.replace(tp, state=state)
    from bmfcp.environment import ConstantWind
    system = RoundEarthSystem(aircraft, ConstantWind())
    d = np.asarray(_local_rates(system, jnp.asarray(0.0), jnp.asarray(tp.state), jnp.asarray(tp.controls)))
    tp.extra["earth"] = {
        "model": earth.kind, "latitude_deg": math.degrees(float(earth.latitude)),
        "longitude_deg": math.degrees(float(earth.longitude)),
        "apparent_gravity_ned_mps2": [float(x) for x in np.asarray(flat.environment.gravity.vector)],
        "great_circle_heading_rate_dps": math.degrees(-rho_d),
        "round_earth_rates_of_change": {"u_dot": float(d[7]), "v_dot": float(d[8]), "w_dot": float(d[9]),
                                        "p_dot": float(d[10]), "q_dot": float(d[11]), "r_dot": float(d[12]),
                                        "altitude_rate": float(-d[2])},
    }
    return tp


# ----------------------------------------------------------------------------------------------
# the longitudinal trim at a given state (the NESC F-16 package's trim)
# ----------------------------------------------------------------------------------------------

#: the axes a longitudinal trim solves, with the pitch attitude
LONGITUDINAL_AXES = ("pitch", "thrust")


def check_longitudinal_arguments(aircraft: Aircraft, *, velocity_ned, altitude, heading=None, fields=None,
                                 file=None) -> dict:
    """Check the arguments of :func:`trim_longitudinal` (SI, radians) before any work and return
    them as floats (``heading`` filled in with the velocity's course where it is None); raise
    :class:`bmfcp.params.errors.InputError` naming the field, the value and what is allowed.
    ``fields`` maps ``velocity_ned``, ``altitude``, ``heading`` and ``trim`` (what names the
    trim itself: the aircraft's lack of a pitch or thrust control) to the caller's names."""
    label = _label("velocity_ned", fields)
    allowed = "three finite numbers: north, east, down [m/s], relative to the Earth"
    bad = velocity_ned is None or isinstance(velocity_ned, (str, bytes, bool, np.bool_))
    if not bad:
        try:
            a = np.asarray(velocity_ned)
            bad = a.shape != (3,) or a.dtype.kind not in "iuf"
        except (TypeError, ValueError):
            bad = True
    if bad:
        raise _input_error("must be a list of three numbers", file=file, field=label, value=velocity_ned,
                           allowed=allowed)
    v = np.asarray(velocity_ned, dtype=float)
    if not np.all(np.isfinite(v)):
        raise _input_error("must be finite", file=file, field=label, value=v.tolist(), allowed=allowed)
    from bmfcp.params import ranges      # the quantities' ranges, one table (params/ranges.py)
    for i, x in enumerate(v):            # each component first: no overflow in the norm
        ranges.SPEED_MPS.check(x, file=file, field=label, name=f"{label}[{i}]", shown=v.tolist())
    speed = float(np.linalg.norm(v))
    if speed <= 0.0:
        raise _input_error("the trim speed must be positive", file=file, field=label, value=v.tolist(),
                           allowed="|v| > 0 m/s")
    ranges.TRIM_SPEED_MPS.check(speed, file=file, field=label, name=f"|{label}|", shown=v.tolist())
    horizontal = math.hypot(v[0], v[1])
    if heading is None:
        if horizontal <= 1e-9 * speed:
            raise _input_error("the velocity is vertical: give a heading", file=file,
                               field=_label("heading", fields), allowed="a heading [rad]")
        heading = math.atan2(v[1], v[0])
    else:
        heading = _real("heading", heading, fields, file, required=True)
        _angle("heading", heading, HEADING_LIMIT, fields, file, "a heading needs at most one full turn")
    altitude = _real("altitude", altitude, fields, file, required=True)
    check_altitude(aircraft, altitude, field=_label("altitude", fields), file=file)
    layout = TrimLayout.of(aircraft)
    missing = [ax for ax in LONGITUDINAL_AXES if not layout.has(ax)]
    if missing:
        raise _input_error(f"a longitudinal trim needs a control that trims {' and one that trims '.join(missing)}",
                           file=file, field=(fields or {}).get("trim", "trim_longitudinal"),
                           allowed="an aircraft with [controls.<name>] trim = \"pitch\" and trim = \"thrust\"")
    return {"velocity_ned": v, "speed": speed, "gamma": math.asin(max(-1.0, min(1.0, -v[2] / speed))),
            "heading": float(heading), "altitude": altitude}


class LongitudinalTarget(eqx.Module):
    """What a longitudinal trim is asked for (numbers traced: another state reuses the program)."""
    velocity_ned: jnp.ndarray     # (3,) relative to the Earth, local NED [m/s]
    altitude: jnp.ndarray
    heading: jnp.ndarray
    u_base: jnp.ndarray           # the controls no axis moves (their defaults)
    layout: TrimLayout            # the pitch and thrust axes only


def _longitudinal_assemble(aircraft: Aircraft, z, tg: LongitudinalTarget):
    """The local state and controls of the unknowns ``z = [theta, pitch, thrust, <sub-model
    states>]``: wings level at the heading, the given velocity, body rates relative to the local
    frame 0."""
    from bmfcp.coords import dcm_from_euler
    theta = z[0]
    phi = 0.0 * theta
    v_b = dcm_from_euler(phi, theta, tg.heading) @ tg.velocity_ned
    c = make_state(jnp.stack([0.0 * theta, 0.0 * theta, -tg.altitude]), (phi, theta, tg.heading), v_b,
                   jnp.zeros(3), z[3:])
    return c, tg.layout.controls(tg.u_base, {"pitch": z[1], "thrust": z[2]})


def _local_rates_at(aircraft: Aircraft, c, u):
    """How fast the local state changes at ``c`` (module doc of :mod:`bmfcp.motion.round_earth`):
    the round Earth's equations seen from the turning local frame, or the flat Earth's."""
    if is_round(aircraft):
        from bmfcp.environment import ConstantWind
        return local_rates_of_change(RoundEarthSystem(aircraft, ConstantWind()), jnp.asarray(0.0), c, u)
    return derivatives(aircraft, 0.0, c, u, jnp.zeros(3))


def _longitudinal_residual(aircraft, z, tg):
    c, u = _longitudinal_assemble(aircraft, z, tg)
    d = _local_rates_at(aircraft, c, u)
    return jnp.concatenate([jnp.stack([d[VEL][0], d[VEL][2], d[RATES][1]]), d[N_RIGID:]])


def _longitudinal_program(aircraft, z0, tg: LongitudinalTarget, guess_substates: bool):
    ns = aircraft.forces.n_states
    if guess_substates and ns:
        c0, u0 = _longitudinal_assemble(aircraft, z0, tg)
        fc0 = update_disc_states(aircraft, 0.0, c0, u0, jnp.zeros(3))
        z0 = z0.at[3:].set(jnp.reshape(aircraft.forces.initial_state(fc0), (ns,)))
    z, r, k = _newton_loop(lambda zz: _longitudinal_residual(aircraft, zz, tg), z0, 60, 1e-11, n_angles=2,
                           max_angle_step=0.1)
    c, u = _longitudinal_assemble(aircraft, z, tg)
    return z, r, k, c, u, _local_rates_at(aircraft, c, u)


_longitudinal_solve = eqx.filter_jit(_longitudinal_program)


def trim_longitudinal(aircraft: Aircraft, *, velocity_ned, altitude, heading=None, tol=1e-10, check_limits=True,
                      fields=None, file=None) -> TrimPoint:
    """The longitudinal trim at a given state: the trim of the NESC F-16 package (its README,
    "Trimmed flight conditions": "trimming for wings-level, horizontal, un-accelerated flight
    using elevator, throttle, and pitch attitude/angle of attack").

    The state is given: the vehicle at ``altitude`` [m] above the Earth's origin (the flat
    Earth's, or the round Earth's ``latitude``/``longitude``), moving at ``velocity_ned``
    (north, east, down [m/s], relative to the Earth: the still air), wings level, yawed to
    ``heading`` [rad] (default: the velocity's course, so no sideslip), with body rates relative
    to the local NED frame of 0. Solved: the pitch attitude and the controls of the aircraft's
    ``pitch`` and ``thrust`` trim axes (each control by its ``trim_gain``; the roll and yaw
    controls stay at their defaults) such that the longitudinal accelerations vanish, the rates
    of change of the body velocity along x and z and of the pitch rate (relative to the Earth
    and the local frame: on a round Earth the equations seen from the turning local frame,
    :func:`bmfcp.motion.round_earth.local_rates_of_change`; the Coriolis and centripetal
    accelerations and the aerodynamic damping of the local frame's turn are in them), and the
    sub-model states are steady. The lateral accelerations are left as they come (reported in
    ``extra["rates_of_change"]``): over a round Earth the Coriolis force and the turn of the
    local frame push sideways, which no wings-level trim at a given heading balances.

    Raises :class:`bmfcp.params.errors.InputError` for bad arguments before any work
    (:func:`check_longitudinal_arguments`) and :class:`TrimError` when the equations cannot be
    solved or the solution violates a control or angle-of-attack limit."""
    a = check_longitudinal_arguments(aircraft, velocity_ned=velocity_ned, altitude=altitude, heading=heading,
                                     fields=fields, file=file)
    full = TrimLayout.of(aircraft)
    layout = TrimLayout(tuple((ax, m) for ax, m in full.axes if ax in LONGITUDINAL_AXES))
    u_base = np.array(aircraft.controls.default, dtype=float).reshape(aircraft.n_controls)
    f = lambda x: jnp.asarray(float(x))      # noqa: E731
    tg = LongitudinalTarget(velocity_ned=jnp.asarray(a["velocity_ned"]), altitude=f(a["altitude"]),
                            heading=f(a["heading"]), u_base=jnp.asarray(u_base), layout=layout)
    ns = aircraft.forces.n_states
    a0 = 0.08                                # the first guess of alpha, as the flight trim's
    z0 = jnp.asarray([a["gamma"] + a0, 0.0, _thrust_guess(aircraft, layout)] + [0.0] * ns, dtype=float)
    z, r, k, c, u, d = program_cache.call("trim_longitudinal", _longitudinal_program, _longitudinal_solve,
                                          (aircraft, z0, tg, True))
    z, r, c, u, d = (np.asarray(x) for x in (z, r, c, u, d))
    names = ("u_dot", "w_dot", "q_dot") + tuple(f"{n}_dot" for n in aircraft.forces.state_names)
    rn = float(np.linalg.norm(r))
    converged = bool(np.all(np.isfinite(r)) and rn <= tol)
    from bmfcp.coords import alpha_beta_from_velocity
    alpha, beta = (float(x) for x in alpha_beta_from_velocity(jnp.asarray(c[VEL])))
    v_b, w_b = c[VEL], c[RATES]
    extra = {"u_mps": float(v_b[0]), "v_mps": float(v_b[1]), "w_mps": float(v_b[2]),
             "p_dps": math.degrees(w_b[0]), "q_dps": math.degrees(w_b[1]), "r_dps": math.degrees(w_b[2]),
             "maneuver": "longitudinal", "velocity_ned_mps": [float(x) for x in a["velocity_ned"]],
             "trim_axes": {ax: [aircraft.control_names[j] for j, _ in m] for ax, m in layout.axes},
             "rates_of_change": {"u_dot": float(d[7]), "v_dot": float(d[8]), "w_dot": float(d[9]),
                                 "p_dot": float(d[10]), "q_dot": float(d[11]), "r_dot": float(d[12]),
                                 "altitude_rate": float(-d[2])}}
    for name, val in zip(aircraft.forces.state_names, c[N_RIGID:]):
        extra[name] = float(val)
    if is_round(aircraft):
        earth = aircraft.environment.earth
        extra["earth"] = {"model": earth.kind, "latitude_deg": math.degrees(float(earth.latitude)),
                          "longitude_deg": math.degrees(float(earth.longitude))}
    tp = TrimPoint(aircraft=aircraft.name, state=c, controls=u, control_names=aircraft.control_names,
                   control_units=aircraft.control_units, speed=a["speed"], altitude=a["altitude"], alpha=alpha,
                   beta=beta, phi=0.0, theta=float(z[0]), psi=a["heading"], gamma=a["gamma"], residual=r,
                   residual_names=names, residual_norm=rn, converged=converged, iterations=int(k),
                   mode="longitudinal", extra=extra)
    if not converged:
        worst = int(np.nanargmax(np.abs(r))) if np.any(np.isfinite(r)) else 0
        raise TrimError(f"longitudinal trim of {aircraft.name} at {a['speed']:g} m/s, {a['altitude']:g} m did not "
                        f"converge after {int(k)} iterations: residual norm {rn:.3g} (worst: {names[worst]} = "
                        f"{r[worst]:.3g}); the condition may be outside the aircraft's envelope")
    if check_limits:
        _check_limits(aircraft, tp)
    return tp


def _thrust_guess(aircraft: Aircraft, layout: TrimLayout) -> float:
    """First guess of the thrust axis: the middle of its first control's range (per unit gain)."""
    for ax, members in layout.axes:
        if ax == "thrust":
            k, g = members[0]
            lower, upper = np.asarray(aircraft.control_lower), np.asarray(aircraft.control_upper)
            return 0.5 * (float(lower[k]) + float(upper[k])) / g
    return 0.0


def _missing_axes_hint(layout: TrimLayout) -> str:
    missing = [ax for ax in TRIM_AXES if not layout.has(ax)]
    if not missing:
        return ""
    return (f"; no control trims {', '.join(missing)} (declare one with [controls.<name>] trim = "
            f"\"{missing[0]}\" in the aircraft file)")


def _human(aircraft: Aircraft, name: str, v: float) -> float:
    """A control value as people read it: degrees for an angle."""
    k = aircraft.control_index(name)
    return math.degrees(v) if aircraft.control_units[k] == "rad" else float(v)


def _check_limits(aircraft: Aircraft, tp: TrimPoint):
    problems = []
    if aircraft.control_lower is not None:
        lo, hi = np.asarray(aircraft.control_lower), np.asarray(aircraft.control_upper)
        for k, n in enumerate(aircraft.control_names):
            v = tp.controls[k]
            is_angle = aircraft.control_units[k] == "rad"
            unit = " deg" if is_angle else ""
            conv = math.degrees if is_angle else (lambda x: x)
            if v > hi[k] + 1e-9:
                problems.append(f"{n} {conv(v):.4g}{unit} exceeds its maximum {conv(hi[k]):.4g}{unit} by {conv(v - hi[k]):.3g}{unit}")
            if v < lo[k] - 1e-9:
                problems.append(f"{n} {conv(v):.4g}{unit} is below its minimum {conv(lo[k]):.4g}{unit} by {conv(lo[k] - v):.3g}{unit}")
    if aircraft.alpha_limits is not None:
        amin, amax = aircraft.alpha_limits
        if tp.alpha > amax or tp.alpha < amin:
            problems.append(f"alpha {math.degrees(tp.alpha):.3f} deg is outside the aerodynamic data "
                            f"[{math.degrees(amin):.1f}, {math.degrees(amax):.1f}] deg")
    if problems:
        raise TrimError(f"trim of {aircraft.name} at {tp.speed:g} m/s, altitude {tp.altitude:g} m cannot be reached: "
                        + "; ".join(problems))
