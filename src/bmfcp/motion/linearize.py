"""The linearized motion model (paper section 2.3, Eq. 14-17), with exact Jacobians.

The Euler-angle form of the equations of motion, X' = F(X, U), is differentiated with
``jax.jacfwd`` at a trim point. The full state is

    north, east, altitude, phi, theta, psi, u, v, w, p, q, r, <sub-model states>

and the full input vector is the aircraft's controls followed by ``wind_north, wind_east,
wind_down`` (LTP, m/s). The paper's model picks dX = (phi, theta, psi, u, v, w, p, q, r)
(the default states) and dU = the aircraft's controls and the three winds (the default inputs:
for the F-18, its five controls elevator_left, elevator_right, aileron, rudder, throttle as its
file declares them, and the winds: the paper's 8 inputs); any other choice is a selection by
name. Outputs Y = X (Eq. 16).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, final

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg

from bmfcp.coords import euler_kinematic_matrix, dcm_from_euler
from bmfcp.motion.aircraft import Aircraft
from bmfcp.motion.equations import (derivatives, lowest_point_clearance, outputs, surfaces_to_stop_at, wind_inputs,
                                    update_disc_states)
from bmfcp.motion.state import N_RIGID, make_state
from bmfcp.motion import program_cache
from bmfcp.motion.system import System, run
from bmfcp.motion.trim import TrimPoint
from bmfcp.params.arguments import check_array, check_instance, check_names, check_number

PAPER_STATES = ("phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
RIGID_EULER_NAMES = ("north", "east", "altitude", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
WIND_NAMES = ("wind_north", "wind_east", "wind_down")


def full_state_names(aircraft: Aircraft) -> tuple:
    return RIGID_EULER_NAMES + tuple(aircraft.forces.state_names)


def full_input_names(aircraft: Aircraft) -> tuple:
    return tuple(aircraft.control_names) + WIND_NAMES


def euler_state_from_c(c):
    """Full Euler-form state X from the quaternion state vector c."""
    from bmfcp.coords import euler_from_quat
    e = euler_from_quat(c[3:7])
    return jnp.concatenate([jnp.stack([c[0], c[1], -c[2]]), e, c[7:13], c[N_RIGID:]])


def c_from_euler_state(X):
    return make_state(jnp.stack([X[0], X[1], -X[2]]), (X[3], X[4], X[5]), X[6:9], X[9:12], X[12:])


def euler_form_derivatives(aircraft: Aircraft, X, U, t=0.0):
    """X' = F(X, U): Eq. 7 with the Euler-angle kinematics (D_f^-1) in place of the quaternion."""
    nu = aircraft.n_controls
    c = c_from_euler_state(X)
    cdot = derivatives(aircraft, t, c, U[:nu], U[nu:nu + 3])
    euler_dot = euler_kinematic_matrix(X[3], X[4]) @ X[9:12]
    pos_dot = cdot[0:3]
    return jnp.concatenate([jnp.stack([pos_dot[0], pos_dot[1], -pos_dot[2]]), euler_dot, cdot[7:13], cdot[N_RIGID:]])


def _jacobians_program(aircraft, X0, U0):
    F = lambda X, U: euler_form_derivatives(aircraft, X, U)
    return F(X0, U0), jax.jacfwd(F, argnums=0)(X0, U0), jax.jacfwd(F, argnums=1)(X0, U0)


_jacobians_jitted = eqx.filter_jit(_jacobians_program)


def _jacobians(aircraft, X0, U0):
    """F(X0, U0) and its exact Jacobians, one compiled program (kept by the program cache)."""
    return program_cache.call("jacobians", _jacobians_program, _jacobians_jitted, (aircraft, X0, U0))


def _select(names_all, wanted, what):
    idx = []
    for n in wanted:
        if n not in names_all:
            raise KeyError(f"unknown {what} {n!r}; available: {', '.join(names_all)}")
        idx.append(names_all.index(n))
    return idx


@dataclass
class Mode:
    name: str
    eigenvalue: complex
    frequency: float          # natural frequency |lambda| [rad/s]
    damping: float            # damping ratio -Re/|lambda|
    time_constant: float | None   # 1/|Re| for a real stable root [s]
    time_to_double: float | None  # ln 2 / Re for an unstable root [s]

    def to_dict(self):
        return {"name": self.name, "real": float(self.eigenvalue.real), "imag": float(self.eigenvalue.imag),
                "frequency_radps": self.frequency, "damping": self.damping,
                "time_constant_s": self.time_constant, "time_to_double_s": self.time_to_double}


class LinearModel:
    """dX' = A dX + B dU, Y = dX, about a trim point; names travel with the matrices."""

    def __init__(self, aircraft, trim_point, A, B, state_names, input_names, X0, U0, A_full, B_full):
        self.aircraft, self.trim_point = aircraft, trim_point
        self.A, self.B = np.asarray(A), np.asarray(B)
        self.state_names, self.input_names = tuple(state_names), tuple(input_names)
        self.X0, self.U0 = np.asarray(X0), np.asarray(U0)   # full operating point
        self.A_full, self.B_full = np.asarray(A_full), np.asarray(B_full)

    @property
    def C(self):
        return np.eye(len(self.state_names))

    @property
    def D(self):
        return np.zeros((len(self.state_names), len(self.input_names)))

    def to_control(self):
        """A named python-control ``StateSpace`` (outputs = states)."""
        import control
        return control.ss(self.A, self.B, self.C, self.D, states=list(self.state_names),
                          inputs=list(self.input_names), outputs=list(self.state_names),
                          name=f"{self.aircraft.name}_linear")

    def discretize(self, dt):
        """Exact zero-order-hold discretisation (matrix exponential of [[A, B], [0, 0]] dt)."""
        dt = check_number("dt", dt, positive=True, unit="s")
        n, m = self.B.shape
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:] = self.A, self.B
        E = scipy.linalg.expm(M * dt)
        return E[:n, :n], E[:n, n:]

    def modes(self) -> list[Mode]:
        """Eigenvalues grouped into the classic modes (longitudinal / lateral by eigenvector)."""
        A = self.A
        names = self.state_names
        long_set = {"u", "w", "q", "theta", "altitude", "north"}
        lat_set = {"v", "p", "r", "phi", "psi", "east"}
        li = [k for k, n in enumerate(names) if n not in lat_set]       # sub-model states go with the longitudinal
        ti = [k for k, n in enumerate(names) if n in lat_set]
        groups = {"long": [], "lat": [], "other": []}

        # Classify by the decoupled blocks (exactly decoupled in symmetric flight; weakly coupled
        # by engine gyroscopics, asymmetric trims...), report the eigenvalues of the full A: each
        # full eigenvalue takes the tag of the block eigenvalue it is matched to.
        from scipy.optimize import linear_sum_assignment
        full = np.linalg.eigvals(A)
        tags = []
        blk = []
        for tag, ix in (("long", li), ("lat", ti)):
            if ix:
                ev = np.linalg.eigvals(A[np.ix_(ix, ix)])
                blk += list(ev)
                tags += [tag] * len(ev)
        rows, cols = linear_sum_assignment(np.abs(full[:, None] - np.asarray(blk)[None, :]))
        for r_, c_ in zip(rows, cols):
            lam = full[r_]
            if lam.imag < -1e-12 * max(1.0, abs(lam)):
                continue
            groups[tags[c_]].append(complex(lam))
        modes = []

        def mk(name, lam):
            r = abs(lam)
            zeta = -lam.real / r if r > 0 else 0.0
            tc = 1.0 / -lam.real if (abs(lam.imag) < 1e-9 and lam.real < -1e-12) else None
            t2 = math.log(2) / lam.real if lam.real > 1e-12 else None
            return Mode(name, lam, float(r), float(zeta), tc, t2)

        lng = groups["long"]
        cplx = sorted([l for l in lng if abs(l.imag) > 1e-9], key=abs)
        real = sorted([l for l in lng if abs(l.imag) <= 1e-9], key=lambda l: -abs(l))
        if len(cplx) >= 2:
            modes += [mk("short period", cplx[-1]), mk("phugoid", cplx[0])] + [mk("longitudinal", l) for l in cplx[1:-1]]
        elif len(cplx) == 1:
            # the short period has split into two real roots (an unstable airframe); the pair left is the phugoid
            modes.append(mk("phugoid", cplx[0]))
            for l in real[:2]:
                modes.append(mk("short period (real root)", l))
            real = real[2:]
        for l in real:
            if abs(l) < 1e-7:
                name = "longitudinal (neutral)"
            elif "altitude" in names and abs(l) < 0.01:
                name = "height mode (density gradient)"
            else:
                name = "longitudinal real"
            modes.append(mk(name, l))
        lat = groups["lat"]
        cplx = [l for l in lat if abs(l.imag) > 1e-9]
        real = sorted([l for l in lat if abs(l.imag) <= 1e-9], key=lambda l: -abs(l))
        for l in cplx:
            modes.append(mk("Dutch roll", l))
        neutral = [l for l in real if abs(l) < 1e-7]
        real = [l for l in real if abs(l) >= 1e-7]
        if real:
            modes.append(mk("roll", real[0]))
        if len(real) > 1:
            modes.append(mk("spiral", real[1]))
        for l in real[2:]:
            modes.append(mk("lateral real", l))
        for l in neutral:
            modes.append(mk("heading (neutral)", l))
        for l in groups["other"]:
            modes.append(mk("coupled", l))
        return modes

    def simulate(self, duration, dt, du=None, dx0=None):
        """Integrate dX' = A dX + B dU exactly for inputs held over each step (ZOH).

        ``du``: None, an array (n_steps, n_inputs), or a function t -> dU. Returns time and dX
        (n_steps + 1, n_states)."""
        duration = check_number("duration", duration, positive=True, unit="s")
        dt = check_number("dt", dt, positive=True, unit="s")
        if not duration / dt <= 2.0 ** 53:
            from bmfcp.params.errors import InputError
            raise InputError("too many steps", field="dt", value=dt, allowed="dt >= duration / 2^53")
        if dx0 is not None:
            check_array("dx0", dx0, shapes=((len(self.state_names),),))
        if du is not None and not callable(du):
            check_array("du", du, shapes=((int(round(duration / dt)), len(self.input_names)),),
                        allowed=f"None, a function t -> dU, or an array (n_steps, {len(self.input_names)})")
        Ad, Bd = self.discretize(dt)
        n = int(round(duration / dt))
        x = np.zeros(len(self.state_names)) if dx0 is None else np.asarray(dx0, dtype=float)
        t = np.arange(n + 1) * dt
        if du is None:
            U = np.zeros((n, len(self.input_names)))
        elif callable(du):
            U = np.stack([np.asarray(du(tk), dtype=float) for tk in t[:-1]])
        else:
            U = np.asarray(du, dtype=float)

        def step(x, u):
            xn = Ad @ x + Bd @ u
            return xn, xn
        _, xs = jax.lax.scan(step, jnp.asarray(x), jnp.asarray(U))
        return t, np.vstack([x[None], np.asarray(xs)])


def linearize(aircraft: Aircraft, trim_point: TrimPoint, states=PAPER_STATES, inputs=None) -> LinearModel:
    """Exact Jacobians A = dX'/dX, B = dX'/dU at the trim point (Eq. 17), for the named states
    and inputs (default: the paper's 9 states; the aircraft's controls, in the order its file
    declares them, followed by the three wind components). Flat-Earth equations only: an
    aircraft over a round Earth is an InputError."""
    from bmfcp.motion.round_earth import is_round
    from bmfcp.params.errors import InputError
    check_instance("aircraft", aircraft, Aircraft, "an Aircraft from bmfcp.load_aircraft")
    check_instance("trim_point", trim_point, TrimPoint, "a TrimPoint from bmfcp.trim or bmfcp.trim_at_rest")
    for nm, n in (("state", aircraft.n_states), ("controls", aircraft.n_controls)):   # (a trim of another aircraft)
        check_array(f"trim_point.{nm}", getattr(trim_point, nm), shapes=((n,),),
                    allowed=f"{n} finite numbers: a trim point of {aircraft.name}, not of {trim_point.aircraft}")
    states = check_names("states", states, full_state_names(aircraft), what="state")
    if inputs is not None:
        inputs = check_names("inputs", inputs, full_input_names(aircraft), what="input")
    if is_round(aircraft):
        raise InputError("the linearization is of the flat-Earth equations", field="aircraft.environment.earth",
                         value=aircraft.environment.earth.kind, allowed='an aircraft over the flat Earth (earth = "flat")')
    if inputs is None:
        inputs = full_input_names(aircraft)
    X0 = euler_state_from_c(jnp.asarray(trim_point.state))
    U0 = jnp.concatenate([jnp.asarray(trim_point.controls), jnp.zeros(3)])
    _, A_full, B_full = _jacobians(aircraft, X0, U0)
    sn, inn = full_state_names(aircraft), full_input_names(aircraft)
    si = _select(sn, states, "state")
    ii = _select(inn, inputs, "input")
    A = np.asarray(A_full)[np.ix_(si, si)]
    B = np.asarray(B_full)[np.ix_(si, ii)]
    return LinearModel(aircraft, trim_point, A, B, states, inputs, X0, U0, A_full, B_full)


# ----------------------------------------------------------------------------------------------
# the linear model as a System, flown by the one run loop
# ----------------------------------------------------------------------------------------------

class LinearState(eqx.Module):
    """The state of the linear model in a run: ``dx``, the deviations of the model's states
    from the trim point (the model's order, ``LinearModel.state_names``), and ``position``,
    north, east, altitude [m] of the CM, integrated from the velocity. (A model that has
    north, east or altitude among its states holds their deviations from the trim's straight
    path, which moves at the trim's velocity: they enter its dynamics, the density gradient,
    not the position.)"""
    dx: jnp.ndarray
    position: jnp.ndarray


@final
class LinearSystem(System):
    """dX' = A dX + B dU about a trim point (:class:`LinearModel`), stepped exactly with its
    zero-order-hold discretisation ``Ad, Bd`` at the run's step (:meth:`LinearModel.discretize`;
    :meth:`advance` must be called with that step). The outputs (alpha, hook height, ...) come
    from the nonlinear output map h at the reconstructed full state; the wind enters dU.

    Built by :meth:`from_model`. ``sel_states``/``sel_inputs``: the model's states and inputs
    as indices into the full Euler state and input vectors."""
    aircraft: Aircraft
    A: jnp.ndarray
    B: jnp.ndarray
    Ad: jnp.ndarray
    Bd: jnp.ndarray
    X0: jnp.ndarray                # the full operating point (Euler form)
    U0: jnp.ndarray
    sel_states: tuple = eqx.field(static=True)
    sel_inputs: tuple = eqx.field(static=True)
    wind: object                   # wind(t, position_ltp) -> wind velocity in LTP [m/s]
    holds_inputs: ClassVar[bool] = True

    @classmethod
    def from_model(cls, lm: "LinearModel", dt, wind) -> "LinearSystem":
        """The linear model ``lm`` discretised at step ``dt`` [s], in the wind field ``wind``."""
        Ad, Bd = lm.discretize(dt)
        sn, inn = full_state_names(lm.aircraft), full_input_names(lm.aircraft)
        sel_s = tuple(_select(sn, lm.state_names, "state"))
        sel_i = tuple(_select(inn, lm.input_names, "input"))
        return cls(lm.aircraft, jnp.asarray(lm.A), jnp.asarray(lm.B), jnp.asarray(Ad), jnp.asarray(Bd),
                   jnp.asarray(lm.X0), jnp.asarray(lm.U0), sel_s, sel_i, wind)

    def full_state(self, x: LinearState):
        """The full Euler-form state X at ``x`` (operating point plus deviations, the position)."""
        X = self.X0.at[jnp.asarray(self.sel_states)].add(x.dx) if len(self.sel_states) else self.X0
        return X.at[0].set(x.position[0]).at[1].set(x.position[1]).at[2].set(x.position[2])

    def _dU(self, t, X, u):
        w = self.wind(t, jnp.stack([X[0], X[1], -X[2]]))
        U_full = jnp.concatenate([u, w])
        return (U_full - self.U0)[jnp.asarray(self.sel_inputs)] if len(self.sel_inputs) else jnp.zeros(0)

    @staticmethod
    def _v_ltp(X):
        R = dcm_from_euler(X[3], X[4], X[5])
        v = R.T @ X[6:9]
        return jnp.stack([v[0], v[1], -v[2]])   # north, east, up rates

    def f(self, t, x, u):
        X = self.full_state(x)
        return LinearState(self.A @ x.dx + self.B @ self._dU(t, X, u), self._v_ltp(X))

    def h(self, t, x, u) -> dict:
        c = c_from_euler_state(self.full_state(x))
        fc = update_disc_states(self.aircraft, t, c, u, *wind_inputs(self.wind, t, c))
        return outputs(self.aircraft, fc, c, u)

    def advance(self, t, x, u, dt):
        """dX(t + dt) = Ad dX + Bd dU with dU held at its value at t (exact ZOH); the position by
        the trapezoidal rule on the LTP velocity."""
        X = self.full_state(x)
        dXn = self.Ad @ x.dx + self.Bd @ self._dU(t, X, u(t))
        Xn = self.full_state(LinearState(dXn, x.position))
        return LinearState(dXn, x.position + 0.5 * dt * (self._v_ltp(X) + self._v_ltp(Xn)))

    def clearance(self, t, x):
        kinds = surfaces_to_stop_at(self.aircraft)
        if not kinds:
            return None
        return lowest_point_clearance(self.aircraft, t, c_from_euler_state(self.full_state(x)), kinds)


def _run_linear_program(system: LinearSystem, x0: LinearState, schedule, controller, dt, n_outputs: int,
                        steps_per_output: int, events: tuple):
    ys, x_end, stop, t_stop = run(system, x0, schedule, controller, dt=dt, n_outputs=n_outputs,
                                  steps_per_output=steps_per_output, events=events)
    return ys, x_end.dx, stop, t_stop


_run_linear_jitted = eqx.filter_jit(_run_linear_program)


def _run_linear(*args):
    """The compiled linear run, kept by the program cache (a fresh process loads it)."""
    return program_cache.call("run_linear", _run_linear_program, _run_linear_jitted, args)


def run_linear(lm: LinearModel, schedule, wind, controller, *, duration, dt, output_dt, events=(), dx0=None,
               position0=None):
    """Fly the linear model (exact ZOH discretisation at ``dt``) in closed loop through the one
    run loop (:func:`bmfcp.motion.system.run`, :class:`LinearSystem`); the position is
    integrated from the velocity as the paper says, and the outputs (alpha, hook height, ...)
    come from the nonlinear output map at the reconstructed state. Returns the same
    (outputs, final dX, stop code, stop time) as the nonlinear integrator."""
    system = LinearSystem.from_model(lm, dt, wind)
    spo = int(round(output_dt / dt))
    n_out = int(math.ceil(duration / output_dt - 1e-9))
    dx0 = jnp.zeros(len(system.sel_states)) if dx0 is None else jnp.asarray(dx0, dtype=float)
    p0 = jnp.asarray(lm.X0[0:3]) if position0 is None else jnp.asarray(position0, dtype=float)
    return _run_linear(system, LinearState(dx0, p0), schedule, controller, jnp.asarray(dt), n_out, spo, tuple(events))
