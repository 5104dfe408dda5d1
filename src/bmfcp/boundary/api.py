"""The Python actor's interface: load an aircraft, trim it, simulate it (SI units, radians)."""
from __future__ import annotations

import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from bmfcp.environment import ATMOSPHERE_MODELS, CalmWater, ConstantWind, Environment, StandardAtmosphere1976
from bmfcp.forces.registry import build_resultant
from bmfcp.motion.aircraft import Aircraft
from bmfcp.motion.inputs import ControlSchedule, Controller, Hold, Signal, Sum
from bmfcp.motion.integrate import output_grid, Event, run_fixed_step_cached
from bmfcp.motion.trim import TrimError, TrimPoint
from bmfcp.motion.trim import trim as _trim
from bmfcp.motion.trim import trim_at_rest
from bmfcp.params.aircraft_file import list_builtin, load_spec
from bmfcp.params.errors import InputError
from bmfcp.boundary.assembly import load_aircraft, set_cg_mac  # noqa: F401 (part of the API)
from bmfcp.boundary.results import SimulationResult

_CACHE: dict = {}


def list_aircraft() -> list[str]:
    return list_builtin()


def trim(aircraft: Aircraft, speed, gamma=0.0, altitude=0.0, heading=0.0, throttle=None, **kw) -> TrimPoint:
    """Steady straight flight; see :func:`bmfcp.motion.trim.trim`."""
    return _trim(aircraft, speed=speed, gamma=gamma, altitude=altitude, heading=heading, throttle=throttle, **kw)


def _check_finite_controls(aircraft: Aircraft, u, where="controls"):
    u = np.asarray(u, dtype=float)
    for k, n in enumerate(aircraft.control_names):
        if not np.isfinite(u[k]):
            raise InputError("control value must be finite", field=f"{where}.{n}", value=float(u[k]))


def make_schedule(aircraft: Aircraft, base_u, inputs=None) -> ControlSchedule:
    """Controls over time: the base values (trim) plus ``inputs``.

    ``inputs`` is None (hold the base), a :class:`ControlSchedule` (used as is), or a dict
    ``control name -> Signal`` whose signal is *added* to that control's base value
    (a float means 'hold this value instead of the base').

    ``base_u`` of shape (N, n_controls) gives N runs' schedules at once, stacked along a
    leading run axis (what ``simulate_batch`` maps over); the ``inputs`` are then the same for
    every run.
    """
    if isinstance(inputs, ControlSchedule):
        return inputs
    base_u = np.asarray(base_u, dtype=float)
    runs = base_u.shape[0] if base_u.ndim == 2 else None
    for row in (base_u if runs else base_u[None]):
        _check_finite_controls(aircraft, row)
    column = (lambda k: base_u[:, k]) if runs else (lambda k: base_u[k])
    shared = (lambda sig: jax.tree_util.tree_map(lambda x: jnp.broadcast_to(x, (runs,) + jnp.shape(x)), sig)) \
        if runs else (lambda sig: sig)
    inputs = dict(inputs or {})
    sig = []
    for k, n in enumerate(aircraft.control_names):
        s = inputs.pop(n, None)
        if s is None:
            sig.append(Hold(column(k)))
        elif isinstance(s, Signal):
            sig.append(Sum(Hold(column(k)), shared(s)))
        else:
            v = float(s)
            if not math.isfinite(v):
                raise InputError("control value must be finite", field=f"inputs.{n}", value=v)
            sig.append(Hold(np.full(runs, v) if runs else v))
    if inputs:
        raise InputError("unknown control", field="inputs", value=sorted(inputs), allowed=", ".join(aircraft.control_names))
    return ControlSchedule(sig)


def simulate(aircraft: Aircraft, initial, duration, dt=0.01, inputs=None, wind=None, controller=None,
             output_dt=None, events=(), controls=None, t0=0.0) -> SimulationResult:
    """Fly ``aircraft`` from ``initial`` for ``duration`` seconds with fixed-step RK4 at ``dt``.

    ``initial``: a :class:`TrimPoint` (its state, its controls held unless ``inputs`` say
    otherwise) or an explicit state vector (then ``controls`` gives the base control vector).
    ``wind``: None, an LTP vector [m/s], or a wind model ``(t, position) -> wind_ltp``.
    ``controller``: a :class:`bmfcp.motion.inputs.Controller` run at every step.
    ``output_dt``: output interval (a multiple of dt; default dt). ``events``: stop conditions.
    """
    if isinstance(initial, TrimPoint):
        c0 = np.asarray(initial.state, dtype=float)
        base_u = initial.controls if controls is None else controls
    else:
        c0 = np.asarray(initial, dtype=float)
        if controls is None:
            raise InputError("an explicit initial state needs the base controls", field="controls")
        base_u = controls
    if c0.shape != (aircraft.n_states,):
        raise InputError("initial state has the wrong length", field="initial", value=c0.shape,
                         allowed=f"{aircraft.n_states} ({', '.join(aircraft.state_names)})")
    if not np.all(np.isfinite(c0)):
        raise InputError("initial state must be finite", field="initial", value=c0.tolist())
    output_dt, spo, n_out = output_grid(duration, dt, output_dt)
    schedule = make_schedule(aircraft, base_u, inputs)
    if wind is None:
        wind = ConstantWind()
    elif not callable(wind):
        w = np.asarray(wind, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)):
            raise InputError("wind must be three finite numbers (north, east, down) m/s", field="wind", value=w.tolist())
        wind = ConstantWind(w)
    ys, c_end, stop, t_stop = run_fixed_step_cached(aircraft, jnp.asarray(c0), schedule, wind, controller, t0=t0, dt=dt,
                                                    n_outputs=n_out, steps_per_output=spo, events=tuple(events))
    return SimulationResult.from_run(aircraft, ys, np.asarray(c_end), int(stop), float(t_stop), events)


__all__ = ["load_aircraft", "list_aircraft", "trim", "trim_at_rest", "simulate", "make_schedule", "TrimError", "TrimPoint", "Controller",
           "Event", "InputError"]
