"""The nonlinear aircraft's run: fixed-step RK4 through the one run loop, compiled.

:func:`run_fixed_step` flies an :class:`~bmfcp.motion.aircraft.Aircraft` from the state vector
c0: it wraps it as the System of its environment's Earth (:func:`system_for`: an
:class:`~bmfcp.motion.system.AircraftSystem` on the flat Earth, a
:class:`~bmfcp.motion.round_earth.RoundEarthSystem` on a round one, c0 then the local state of
that module) and runs
:func:`bmfcp.motion.system.run` (the loop, its stop reasons :class:`~bmfcp.motion.system.Stop`,
the surface contact, the data-range records: see that module). :func:`run_fixed_step_cached` is
the same run through :mod:`bmfcp.motion.program_cache`. Also here: the output grid of a run
(:func:`output_grid`); the events (:class:`Event` and its actions) are
:mod:`bmfcp.motion.events`, re-exported here.

The names ``STOP_NONE``, ``STOP_EVENT``, ``STOP_DIVERGED``, ``STOP_SURFACE`` and ``STOP_NAMES``
are the members of :class:`~bmfcp.motion.system.Stop` and its short names.
"""
from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from bmfcp.environment import ConstantWind
from bmfcp.motion import program_cache
from bmfcp.motion.aircraft import Aircraft
from bmfcp.motion.inputs import ControlSchedule, Controller
from bmfcp.motion.system import (DATA_RANGE_PREFIX, STOP_NAMES, AircraftSystem, Stop, _contact_fraction,  # noqa: F401
                                 data_range_channels, data_range_models, rk4_step, run, split_unit)
from bmfcp.motion.round_earth import RoundEarthSystem, is_round

STOP_NONE, STOP_EVENT, STOP_DIVERGED, STOP_SURFACE = Stop.NONE, Stop.EVENT, Stop.DIVERGED, Stop.SURFACE


def output_grid(duration, dt, output_dt=None):
    """Check a run's timing and return ``(output_dt, steps_per_output, n_outputs)``: positive
    finite seconds, ``output_dt`` a whole multiple of ``dt``, at most 2^53 steps in the run and
    per output (float64 counts whole steps exactly up to there; a subnormal ``dt`` would make
    ``output_dt / dt`` infinite), each refused with an InputError naming the argument."""
    import math
    from bmfcp.params.errors import InputError
    max_steps = 2.0 ** 53
    output_dt = dt if output_dt is None else output_dt
    for nm, v in (("duration", duration), ("dt", dt), ("output_dt", output_dt)):
        try:
            x = float(v)
        except (TypeError, ValueError):
            x = math.nan
        if not (math.isfinite(x) and x > 0.0):
            raise InputError("must be a positive finite number of seconds", field=nm, value=v, allowed="> 0 s")
    longest = max(float(duration), float(output_dt))
    if not longest / float(dt) <= max_steps:
        raise InputError("too many integration steps", field="dt", value=dt,
                         allowed=f"dt >= max(duration, output_dt) / 2^53 ({longest / max_steps:.3g} s)")
    spo = int(round(output_dt / dt))
    if spo < 1 or abs(spo * dt - output_dt) > 1e-9 * max(1.0, output_dt):
        raise InputError("output interval must be a whole multiple of the step", field="output_dt",
                         value=output_dt, allowed=f"k * {dt}")
    return output_dt, spo, int(math.ceil(float(duration) / output_dt - 1e-9))

from bmfcp.motion.events import Event, SetControl, StopRun, SwitchController  # noqa: E402,F401  (Event lives in events.py)


def _run_fixed_step(aircraft: Aircraft, c0, schedule: ControlSchedule, wind=None,
                   controller: Controller | None = None, *, t0=0.0, dt, n_outputs: int,
                   steps_per_output: int, events: tuple = (), max_abs_state=1e7):
    """Integrate from the state vector ``c0`` at ``t0``; return a dict of output arrays (length
    n_outputs + 1, sample 0 is the initial state) plus ``time_s``, ``valid``, the final state
    vector and the stop reason and time (:func:`bmfcp.motion.system.run`)."""
    system = system_for(aircraft, wind)
    if isinstance(system, RoundEarthSystem):
        # (ECI positions are 6.4e6 m and more: a bound of 1e7 would stop a run 3,600 km up)
        max_abs_state = max(max_abs_state, 1e8)
        x0 = system.start(c0, t0)
    else:
        x0 = system.state(c0)
    ys, x_end, stop, t_stop = run(system, x0, schedule, controller, t0=t0, dt=dt, n_outputs=n_outputs,
                                  steps_per_output=steps_per_output, events=events, max_abs_state=max_abs_state)
    if isinstance(system, RoundEarthSystem):
        return ys, system.to_local(t_stop_or_end(ys), system.vector(x_end)), stop, t_stop
    return ys, system.vector(x_end), stop, t_stop


def t_stop_or_end(ys):
    """The time of a run's final state: its last valid sample's."""
    valid = ys["valid"]
    t = ys["time_s"]
    return jnp.max(jnp.where(valid, t, -jnp.inf))


def system_for(aircraft: Aircraft, wind=None):
    """The System that flies ``aircraft`` over its environment's Earth in the wind field ``wind``
    (``(t, position_ltp) -> wind in LTP/NED``; None: calm)."""
    wind = ConstantWind() if wind is None else wind
    if is_round(aircraft):
        return RoundEarthSystem(aircraft, wind)
    return AircraftSystem(aircraft, wind)


run_fixed_step = eqx.filter_jit(_run_fixed_step)   # the compiled run (documented above)


def run_fixed_step_cached(aircraft: Aircraft, c0, schedule: ControlSchedule, wind=None,
                          controller: Controller | None = None, **kwargs):
    """:func:`run_fixed_step` through :mod:`bmfcp.motion.program_cache`: a fresh process loads
    the exported program of an aircraft read from files instead of tracing it again."""
    return program_cache.call("simulate", _run_fixed_step, run_fixed_step,
                              (aircraft, c0, schedule, wind, controller), kwargs)


def preload_fixed_step(aircraft: Aircraft, c0, schedule: ControlSchedule, wind=None,
                       controller: Controller | None = None, **kwargs):
    """Start getting ready, in a thread, the program that :func:`run_fixed_step_cached` with
    these arguments will take (``program_cache.preload``: loaded from disk, or exported and
    compiled on a first run); ``c0`` and array values may be placeholders of the right shape.
    Returns the thread, or None when there is nothing to do."""
    return program_cache.preload("simulate", (aircraft, c0, schedule, wind, controller), kwargs,
                                 fun=_run_fixed_step)

