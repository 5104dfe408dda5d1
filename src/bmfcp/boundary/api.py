"""The Python actor's interface: load an aircraft, trim it, simulate it (SI units, radians)."""
from __future__ import annotations

import math
from pathlib import Path

import equinox as eqx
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
from bmfcp.motion.trim import trim_at_rest as _trim_at_rest
from bmfcp.params.aircraft_file import list_builtin, load_spec
from bmfcp.params.arguments import (check_array, check_callable, check_flag, check_instance, check_mapping,
                                    check_number, check_sequence, shown)
from bmfcp.params.errors import InputError
from bmfcp.boundary import value_checks
from bmfcp.boundary.assembly import load_aircraft, set_cg_mac  # noqa: F401 (part of the API)
from bmfcp.boundary.results import SimulationResult
from bmfcp.boundary.scenario import MAX_WIND_MPS  # noqa: F401 (the wind-speed limit, shared with scenario files)

_CACHE: dict = {}
_NAMES: dict = {}         # aircraft pytree structure -> output channel names
_RANGE_NAMES: dict = {}   # aircraft pytree structure -> the data-range record channels

#: The output of a run is held about three times over at its end (the compiled program's
#: buffers, the numpy channels, the table written to CSV or netCDF; measured: an F-18 run with
#: 179 MiB of output peaked 550 MiB above its start once its table was made), so a run whose
#: output alone would take more than this fraction of the physical memory is refused before it starts.
MEMORY_FRACTION = 0.25


def list_aircraft() -> list[str]:
    return list_builtin()


def physical_memory_bytes() -> int | None:
    """This machine's physical memory (``os.sysconf``), None where it cannot be read."""
    import os
    try:
        n = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None
    return int(n) if n > 0 else None


def memory_limit_bytes() -> int | None:
    """The most output a run (or a batch) may keep: :data:`MEMORY_FRACTION` of the physical memory."""
    m = physical_memory_bytes()
    return None if m is None else int(MEMORY_FRACTION * m)


def _gib(n) -> str:
    return f"{n / 2**30:.3g} GiB"


def check_output_memory(n_samples: int, n_channels: int, n_runs: int = 1, *, file=None, field="dt/output_dt",
                        value=None, allowed=None):
    """Refuse (InputError) a run whose kept output, ``n_runs x n_samples x n_channels x 8`` bytes
    (float64), is over :func:`memory_limit_bytes`; the message gives both figures in GiB."""
    need = int(n_runs) * int(n_samples) * int(n_channels) * 8
    limit = memory_limit_bytes()
    if limit is not None and need > limit:
        runs = f"{int(n_runs):,} runs x " if n_runs != 1 else ""
        raise InputError(f"the output would need {_gib(need)} of memory ({runs}{int(n_samples):,} samples x "
                         f"{int(n_channels)} channels x 8 bytes), more than the limit of {_gib(limit)} "
                         f"({MEMORY_FRACTION:g} of this machine's {_gib(physical_memory_bytes())})",
                         file=file, field=field, value=value,
                         allowed=allowed or "a larger output interval, a shorter duration or fewer runs")
    return need


def output_names(aircraft: Aircraft, data_range: bool = False) -> tuple:
    """The SI names of a run's output channels (``time_s`` first), found without a simulation:
    the output map h traced once for its structure (``jax.eval_shape``, no numbers computed).
    A controller's own channels (added after the run) are not among them.

    ``data_range=True``: also the data-range records the run loop adds for every model that
    states the range of its data (``outside_data.<model>.<input>.{first_s, excursion<unit>,
    worst_time_s}``, :func:`bmfcp.motion.integrate.data_range_channels`), so the names are all
    the channels the run will have: what its output takes in memory (the count to give
    :func:`check_output_memory`). They are records of the run loop, not outputs of h: no event
    can watch them and no plot draws them, so the names events and plots may use leave them out
    (the default)."""
    names = _output_map_names(aircraft)
    if data_range:
        names += _data_range_names(aircraft)
    return names


def _data_range_names(aircraft: Aircraft) -> tuple:
    try:
        key = jax.tree_util.tree_structure(aircraft)     # the names depend on the structure only
        hit = _RANGE_NAMES.get(key)
    except TypeError:
        key = hit = None
    if hit is None:
        from bmfcp.motion.integrate import data_range_channels, data_range_models
        hit = tuple(ch for label, _, _, dr in data_range_models(aircraft) for nm in dr.names
                    for ch in data_range_channels(label, nm))
        if key is not None:
            _RANGE_NAMES[key] = hit
    return hit


def _output_map_names(aircraft: Aircraft) -> tuple:
    try:
        key = jax.tree_util.tree_structure(aircraft)     # the names depend on the structure only
        hit = _NAMES.get(key)
    except TypeError:                                    # a static field that cannot be hashed
        key = hit = None
    if hit is not None:
        return hit
    from bmfcp.motion import program_cache

    def trace():
        from bmfcp.motion.equations import outputs, update_disc_states
        from bmfcp.motion.state import make_state
        c = make_state(np.zeros(3), (0.0, 0.0, 0.0), np.array([1.0, 0.0, 0.0]), np.zeros(3),
                       np.zeros(aircraft.forces.n_states))
        u = jnp.zeros(aircraft.n_controls)
        from bmfcp.motion.round_earth import RoundEarthSystem, is_round
        if is_round(aircraft):                  # the round Earth's h: more channels (latitude, ...)
            system = RoundEarthSystem(aircraft, ConstantWind())
            return list(jax.eval_shape(lambda cc, uu: system.h(0.0, system.start(cc, 0.0), uu), jnp.asarray(c), u))
        shapes = jax.eval_shape(lambda cc, uu: outputs(aircraft, update_disc_states(aircraft, 0.0, cc, uu,
                                                                                    jnp.zeros(3)), cc, uu),
                                jnp.asarray(c), u)
        return list(shapes)

    # a fresh process reads them from the program cache (the trace takes 0.5 s for the F-18),
    # under the same value-identity rule as the compiled programs (docs/program_cache.md)
    names = ("time_s",) + tuple(program_cache.cached_json("output-names", (aircraft,), trace))
    if key is not None:
        if len(_NAMES) > 64:
            _NAMES.clear()
        _NAMES[key] = names
    return names


def _seconds(name, v, required=True, positive=True):
    """A time argument [s] as a float, or an InputError naming it (wrong type, not finite, <= 0)."""
    if v is None and not required:
        return None
    bad = v is None or isinstance(v, (bool, np.bool_, str, bytes))
    if not bad:
        try:
            a = np.asarray(v)
            bad = a.shape != () or a.dtype.kind not in "iuf"
        except (TypeError, ValueError):
            bad = True
    if bad:
        raise InputError("must be a number of seconds", field=name, value=v,
                         allowed="a positive finite number [s]" if positive else "a finite number [s]")
    x = float(a)
    if not math.isfinite(x) or (positive and x <= 0.0):
        raise InputError("must be a positive finite number of seconds" if positive else "must be finite",
                         field=name, value=x, allowed="> 0 s" if positive else "a finite number [s]")
    return x


def check_timing(duration, dt, output_dt=None, t0=0.0):
    """(duration, dt, output_dt or None, t0) as floats, checked before a run: numbers of seconds,
    positive (t0 any finite), dt and output_dt no longer than the run, and at most 2^53 steps
    (float64 counts whole steps exactly up to there; a subnormal dt gives infinitely many)."""
    duration, dt = _seconds("duration", duration), _seconds("dt", dt)
    output_dt = _seconds("output_dt", output_dt, required=False)
    t0 = _seconds("t0", t0, positive=False)
    for nm, v in (("dt", dt), ("output_dt", output_dt)):
        if v is not None and v > duration:
            raise InputError(f"the {'step' if nm == 'dt' else 'output interval'} is longer than the run",
                             field=nm, value=v, allowed=f"<= duration ({duration:g} s)")
    if not duration / dt <= 2.0 ** 53:
        raise InputError("too many integration steps", field="dt", value=dt, allowed="dt >= duration / 2^53")
    return duration, dt, output_dt, t0


def check_wind_vector(w, *, file=None, field="wind"):
    """Three finite numbers (north, east, down) [m/s] within :data:`MAX_WIND_MPS`, as an array."""
    try:
        w = np.asarray(w, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InputError("wind must be three numbers (north, east, down) m/s", file=file, field=field,
                         value=shown(w)) from None
    if w.shape[-1:] != (3,) or not np.all(np.isfinite(w)):
        raise InputError("wind must be three finite numbers (north, east, down) m/s", file=file, field=field,
                         value=w.tolist())
    speed = np.hypot(np.hypot(w[..., 0], w[..., 1]), w[..., 2])     # (no overflow for huge components)
    if np.any(speed > MAX_WIND_MPS):
        raise InputError("wind faster than any measured in the atmosphere", file=file, field=field,
                         value=float(np.max(speed)), allowed=f"a wind speed <= {MAX_WIND_MPS:g} m/s")
    return w


def check_initial_altitude(aircraft: Aircraft, c0, *, file=None, field="initial"):
    """The altitude of state ``c0`` (-down) must lie in the atmosphere model's range."""
    from bmfcp.motion.trim import check_altitude
    check_altitude(aircraft, float(-np.asarray(c0)[2]), field=field + " (altitude)", file=file)


# ----------------------------------------------------------------------------------------------
# the arguments' form (types, lengths, names, finite numbers), checked at each function's entry
# with the helpers of bmfcp.params.arguments; the values' ranges are the trim's and the run's checks
# ----------------------------------------------------------------------------------------------

AIRCRAFT_ALLOWED = "an Aircraft from bmfcp.load_aircraft"

#: the keyword arguments of :func:`trim` besides speed, gamma, altitude, heading and throttle
TRIM_OPTIONS = ("turn_rate", "bank", "pitch_rate", "hold", "initial_guess", "tol", "check_limits")


def check_aircraft(aircraft, field="aircraft") -> Aircraft:
    return check_instance(field, aircraft, Aircraft, AIRCRAFT_ALLOWED)


def _check_trim_point(aircraft: Aircraft, tp: TrimPoint, field: str):
    """The state and controls of TrimPoint ``tp`` have the aircraft's lengths (a trim point of
    another aircraft has not)."""
    for nm, n in (("state", aircraft.n_states), ("controls", aircraft.n_controls)):
        check_array(f"{field}.{nm}", getattr(tp, nm), shapes=((n,),), finite=False,
                    allowed=f"{n} numbers: a trim point of {aircraft.name} (this one is of {tp.aircraft})")


def check_signal(s, field: str):
    """A :class:`Signal` whose value at a time is one number: its call traced once for its
    shape (``jax.eval_shape``, nothing computed); a signal that fails there is an InputError."""
    try:
        out = jax.eval_shape(s, jnp.asarray(0.0))
    except InputError:
        raise
    except Exception as e:          # noqa: BLE001 - a user's Signal: whatever it raises is its input's fault
        raise InputError(f"the signal cannot be evaluated at a time: {type(e).__name__}: {e}", field=field,
                         value=shown(s), allowed="a Signal whose value at a time t [s] is one number") from None
    if getattr(out, "shape", None) != ():
        raise InputError("a signal's value at a time must be one number", field=field,
                         value=getattr(out, "shape", type(out).__name__),
                         allowed="a Signal whose arrays are single numbers (shape ())")


def check_inputs(aircraft: Aircraft, inputs, field="inputs"):
    """The ``inputs`` of a run (:func:`make_schedule`): None; a :class:`ControlSchedule` of one
    signal per control; or a dict control name -> Signal, number or None. Returns a dict (a copy,
    its numbers as floats) or the schedule."""
    if inputs is None:
        return None
    if isinstance(inputs, ControlSchedule):
        if len(inputs.signals) != aircraft.n_controls:
            raise InputError("the schedule must have one signal per control", field=f"{field}.signals",
                             value=len(inputs.signals),
                             allowed=f"{aircraft.n_controls} ({', '.join(aircraft.control_names)})")
        for k, sig in enumerate(inputs.signals):
            check_signal(sig, f"{field}.signals[{k}]")
        return inputs
    out = check_mapping(field, inputs, allowed_keys=aircraft.control_names, what="control",
                        values="Signal or number (SI, rad)")
    for name, v in out.items():
        if isinstance(v, Signal):
            check_signal(v, f"{field}.{name}")
        elif v is not None:
            out[name] = check_number(f"{field}.{name}", v, none_ok=True)
    return out


def check_wind_argument(wind, field="wind"):
    """``wind`` of a run: None, three numbers (north, east, down) [m/s], or a wind model
    ``wind(t, position_ltp) -> (3,)`` (its call traced once for its shape)."""
    if wind is None:
        return None
    if not callable(wind):
        return check_wind_vector(wind, field=field)
    try:
        out = jax.eval_shape(wind, jnp.asarray(0.0), jnp.zeros(3))
    except InputError:
        raise
    except Exception as e:          # noqa: BLE001 - a user's wind model
        raise InputError(f"the wind model cannot be called as wind(t, position): {type(e).__name__}: {e}",
                         field=field, value=shown(wind), allowed="a wind model (t, position_ltp) -> wind_ltp (3,)") from None
    if getattr(out, "shape", None) != (3,):
        raise InputError("a wind model must return three numbers (north, east, down)", field=field,
                         value=getattr(out, "shape", type(out).__name__), allowed="shape (3,)")
    return wind


def check_events_argument(events, field="events") -> tuple:
    return check_sequence(field, events, Event, "a list of bmfcp.motion.integrate.Event(channel, op, value)")


def check_batch_arguments(aircraft, initials, *, inputs=None, params=None, wind=None, controls=None,
                          controller=None, events=(), keep=None, chunk_size=None, coords=None, devices=None,
                          shapes_only=False, on_flown=None):
    """The form of :func:`bmfcp.boundary.batch.simulate_batch`'s arguments (types, lengths,
    names, finite numbers), checked before anything is assembled or traced."""
    check_aircraft(aircraft)
    ns, nc = aircraft.n_states, aircraft.n_controls
    states = f"{ns} numbers ({', '.join(aircraft.state_names)})"
    if isinstance(initials, TrimPoint):
        _check_trim_point(aircraft, initials, "initials")
    elif isinstance(initials, (list, tuple)) and any(isinstance(x, TrimPoint) for x in initials):
        for k, tp in enumerate(check_sequence("initials", initials, TrimPoint, "a list of TrimPoints")):
            _check_trim_point(aircraft, tp, f"initials[{k}]")
    else:
        check_array("initials", initials, shapes=((ns,), (None, ns)), finite=False,
                    allowed=f"a TrimPoint, a list of TrimPoints, or initial states ({ns},) or (N, {ns}): {states}")
    if controls is not None:
        check_array("controls", controls, shapes=((nc,), (None, nc)), finite=False,
                    allowed=f"({nc},) or (N, {nc}) numbers ({', '.join(aircraft.control_names)})")
    if isinstance(inputs, (list, tuple)):
        if not inputs:
            raise InputError("an empty list of inputs", field="inputs", value=inputs,
                             allowed="None, one dict or ControlSchedule for all runs, or a list of one per run")
        for k, inp in enumerate(inputs):
            check_inputs(aircraft, inp, f"inputs[{k}]")
    else:
        check_inputs(aircraft, inputs)
    for name, v in check_mapping("params", params, what="parameter", values="per-run values (N,)").items():
        check_array(f"params.{name}", v)
    if isinstance(wind, (list, tuple)) and any(callable(x) for x in wind):
        for k, w in enumerate(check_sequence("wind", wind, eqx.Module, "a list of N wind models (Equinox modules)")):
            check_wind_argument(w, f"wind[{k}]")
    elif wind is not None and not callable(wind):
        check_array("wind", wind, shapes=((3,), (None, 3)),
                    allowed="three finite numbers (north, east, down) m/s, an (N, 3) array, a wind model or a "
                            "list of N wind models")
    else:
        check_wind_argument(wind)
    check_instance("controller", controller, Controller, "a bmfcp.motion.inputs.Controller", none_ok=True)
    check_events_argument(events)
    if keep is not None and not isinstance(keep, str):
        check_sequence("keep", keep, str, "an output channel name or a list of them")
    check_number("chunk_size", chunk_size, integer=True, minimum=1, none_ok=True)
    for name, v in check_mapping("coords", coords, what="coordinate", values="per-run values (N,)").items():
        try:
            ndim = np.ndim(v)
        except Exception:          # noqa: BLE001 - ragged lists
            ndim = None
        if ndim != 1:
            raise InputError("a coordinate must be one value per run", field=f"coords.{name}", value=shown(v),
                             allowed="an array (N,)")
    if devices is not None:
        if not check_sequence("devices", devices, jax.Device, "a list of JAX devices (jax.devices())"):
            raise InputError("no devices", field="devices", value=devices, allowed="a non-empty list of JAX devices")
    check_flag("shapes_only", shapes_only)
    check_callable("on_flown", on_flown, "a function called without arguments")


def trim(aircraft: Aircraft, speed, gamma=0.0, altitude=0.0, heading=0.0, throttle=None, **kw) -> TrimPoint:
    """Steady straight flight; see :func:`bmfcp.motion.trim.trim` (its keyword arguments
    :data:`TRIM_OPTIONS`). Wrong arguments are an :class:`InputError` naming them."""
    check_aircraft(aircraft)
    for k in kw:
        if k not in TRIM_OPTIONS:
            raise InputError("trim has no such argument", field=k, value=shown(kw[k]),
                             allowed="speed, gamma, altitude, heading, throttle, " + ", ".join(TRIM_OPTIONS))
    if "tol" in kw:
        check_number("tol", kw["tol"], positive=True)
    if kw.get("initial_guess") is not None:
        check_array("initial_guess", kw["initial_guess"], shapes=((None,),),
                    allowed="finite numbers: alpha, beta, theta, phi, turn rate, the solved axes, the sub-model states")
    if "check_limits" in kw:
        check_flag("check_limits", kw["check_limits"])
    return _trim(aircraft, speed=speed, gamma=gamma, altitude=altitude, heading=heading, throttle=throttle, **kw)


def trim_at_rest(aircraft: Aircraft, controls=None, *, heading=0.0, altitude_guess=0.5, theta_guess=0.02,
                 tol=1e-9) -> TrimPoint:
    """Static equilibrium at rest; see :func:`bmfcp.motion.trim.trim_at_rest`. Wrong arguments
    are an :class:`InputError` naming them."""
    check_aircraft(aircraft)
    if controls is not None:
        nc = aircraft.n_controls
        check_array("controls", controls, shapes=((nc,),),
                    allowed=f"{nc} finite numbers ({', '.join(aircraft.control_names)}), or None (the defaults)")
    check_number("tol", tol, positive=True)
    return _trim_at_rest(aircraft, controls, heading=heading, altitude_guess=altitude_guess,
                         theta_guess=theta_guess, tol=tol)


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
    check_aircraft(aircraft)
    inputs = check_inputs(aircraft, inputs)
    if isinstance(inputs, ControlSchedule):
        value_checks.check_schedule(aircraft, inputs, field="inputs")
        return inputs
    nc = aircraft.n_controls
    base_u = check_array("base_u", base_u, shapes=((nc,), (None, nc)), finite=False,
                         allowed=f"{nc} numbers ({', '.join(aircraft.control_names)}) or (N, {nc}) for N runs")
    if base_u.ndim == 2 and base_u.shape[0] == 0:
        raise InputError("no runs", field="base_u", value=base_u.shape, allowed=f"(N, {nc}) with N >= 1")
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
    schedule = ControlSchedule(sig)
    value_checks.check_schedule(aircraft, schedule, field="inputs")   # base + inputs within the control limits
    return schedule


def check_events(events, names, aircraft: Aircraft, controller=None, *, n_laws=None, file=None,
                 field="events") -> tuple:
    """The events checked against the run (every channel an output of ``names`` or ``time_s``, every
    set-action's control one of the aircraft's with a finite value within its limits and a ramp
    >= 0, every switch a law of the run's :class:`~bmfcp.motion.inputs.SwitchedController`, or
    one of ``n_laws`` laws when the controller is not built yet) and
    with the set-actions resolved to control indices; an :class:`InputError` naming
    ``<field>[k]...`` otherwise."""
    from bmfcp.motion.events import SetControl, SwitchController, resolve
    from bmfcp.motion.inputs import SwitchedController
    watchable = ["time_s"] + [n for n in names[1:]]
    for k, e in enumerate(events):
        if e.channel not in watchable:
            raise InputError("unknown event channel", file=file, field=f"{field}[{k}].channel", value=e.channel,
                             allowed=", ".join(watchable))
        if not np.isfinite(float(e.value)):
            raise InputError("the event's value must be finite", file=file, field=f"{field}[{k}].value",
                             value=float(e.value), allowed="a finite number")
        for j, a in enumerate(e.actions):
            where = f"{field}[{k}].actions[{j}]"
            if isinstance(a, SetControl):
                if a.control not in aircraft.control_names:
                    raise InputError("unknown control", file=file, field=f"{where}.set", value=a.control,
                                     allowed=", ".join(aircraft.control_names) or "none (the aircraft has no controls)")
                i = aircraft.control_index(a.control)
                lo, hi = float(aircraft.control_lower[i]), float(aircraft.control_upper[i])
                v = float(a.value)
                if not (np.isfinite(v) and lo <= v <= hi):
                    raise InputError("the control's value is outside its limits", file=file, field=f"{where}.value",
                                     value=v, allowed=f"{lo:g} .. {hi:g} (SI: radians for an angle)")
                r = float(a.ramp_s)
                if not (np.isfinite(r) and r >= 0.0):
                    raise InputError("the ramp time must be finite and >= 0", file=file, field=f"{where}.ramp_s",
                                     value=r, allowed=">= 0 s (0: at once)")
            elif isinstance(a, SwitchController):
                laws = len(controller.laws) if isinstance(controller, SwitchedController) else n_laws
                if laws is None:
                    raise InputError("an event switches the controller, but the run has no SwitchedController",
                                     file=file, field=f"{where}.controller", value=a.mode,
                                     allowed="a run whose controller is a bmfcp.motion.inputs.SwitchedController")
                if not 0 <= a.mode < laws:
                    raise InputError("no such law in the SwitchedController", file=file, field=f"{where}.controller",
                                     value=a.mode, allowed=f"0 .. {laws - 1}")
    labels = [e.name for e in events if e.name]
    dup = sorted({x for x in labels if labels.count(x) > 1})
    if dup:
        raise InputError("two events have the same name", file=file, field=field, value=dup[0],
                         allowed="distinct event names")
    return resolve(events, aircraft.control_names)


def simulate(aircraft: Aircraft, initial, duration, dt=0.01, inputs=None, wind=None, controller=None,
             output_dt=None, events=(), controls=None, t0=0.0) -> SimulationResult:
    """Fly ``aircraft`` from ``initial`` for ``duration`` seconds with fixed-step RK4 at ``dt``.

    ``initial``: a :class:`TrimPoint` (its state, its controls held unless ``inputs`` say
    otherwise) or an explicit state vector (then ``controls`` gives the base control vector).
    ``wind``: None, an LTP vector [m/s], or a wind model ``(t, position) -> wind_ltp``.
    ``controller``: a :class:`bmfcp.motion.inputs.Controller` run at every step.
    ``output_dt``: output interval (a multiple of dt; default dt). ``events``:
    :class:`~bmfcp.motion.events.Event` s, conditions on the output channels (or ``time_s``) that
    stop the run or act on it (set or ramp a control, switch the law of a
    :class:`~bmfcp.motion.inputs.SwitchedController`): see :mod:`bmfcp.motion.events`.
    """
    check_aircraft(aircraft)
    duration, dt, output_dt, t0 = check_timing(duration, dt, output_dt, t0)
    allowed_state = f"{aircraft.n_states} finite numbers ({', '.join(aircraft.state_names)})"
    if isinstance(initial, TrimPoint):
        _check_trim_point(aircraft, initial, "initial")
        c0 = np.asarray(initial.state, dtype=float)
        base_u = initial.controls if controls is None else controls
    else:
        c0 = check_array("initial", initial, finite=False, what="a TrimPoint or a state vector",
                         allowed=f"a TrimPoint, or a state vector of {allowed_state}")
        if controls is None:
            raise InputError("an explicit initial state needs the base controls", field="controls")
        base_u = controls
    if c0.shape != (aircraft.n_states,):
        raise InputError("initial state has the wrong length", field="initial", value=c0.shape,
                         allowed=allowed_state)
    if not np.all(np.isfinite(c0)):
        raise InputError("initial state must be finite", field="initial", value=c0.tolist())
    check_initial_altitude(aircraft, c0)
    value_checks.check_state(aircraft, c0, field="initial")      # speeds, rates, position: params/ranges.py
    base_u = check_array("controls", base_u, finite=False, what="numbers",
                         allowed=f"{aircraft.n_controls} numbers ({', '.join(aircraft.control_names)})")
    if base_u.shape != (aircraft.n_controls,):
        raise InputError("the controls have the wrong length", field="controls", value=base_u.shape,
                         allowed=f"{aircraft.n_controls} ({', '.join(aircraft.control_names)})")
    if not np.all(np.isfinite(base_u)):
        raise InputError("the controls must be finite", field="controls", value=base_u.tolist())
    value_checks.check_controls(aircraft, base_u, field="controls")   # within the aircraft's limits
    if not (inputs is None or isinstance(inputs, (dict, ControlSchedule))):
        raise InputError("inputs must be None, a dict control name -> Signal or number, or a ControlSchedule",
                         field="inputs", value=type(inputs).__name__)
    check_inputs(aircraft, inputs)
    if controller is not None and not isinstance(controller, Controller):
        raise InputError("not a controller", field="controller", value=type(controller).__name__,
                         allowed="None or a bmfcp.motion.inputs.Controller")
    events = check_events_argument(events)
    check_wind_argument(wind)
    args, kwargs = _run_arguments(aircraft, c0, base_u, duration, dt, inputs, wind, controller, output_dt, events, t0)
    ys, c_end, stop, t_stop = run_fixed_step_cached(*args, **kwargs)
    return SimulationResult.from_run(aircraft, ys, np.asarray(c_end), int(stop), float(t_stop), kwargs["events"])


def _run_arguments(aircraft, c0, base_u, duration, dt, inputs, wind, controller, output_dt, events, t0):
    """The arguments of the compiled run (:func:`~bmfcp.motion.integrate.run_fixed_step_cached`)
    for checked inputs: the output grid, the events resolved, the schedule, the wind model."""
    output_dt, spo, n_out = output_grid(duration, dt, output_dt)
    names = output_names(aircraft)                      # events may watch these
    check_output_memory(n_out + 1, len(output_names(aircraft, data_range=True)), field="duration/dt/output_dt",
                        value=(duration, dt, output_dt))
    events = check_events(events, names, aircraft, controller)
    schedule = make_schedule(aircraft, base_u, inputs)
    if wind is None:
        wind = ConstantWind()
    elif not callable(wind):
        w = check_wind_vector(wind)
        if w.shape != (3,):
            raise InputError("wind must be three finite numbers (north, east, down) m/s", field="wind",
                             value=w.shape)
        wind = ConstantWind(w)
    return ((aircraft, jnp.asarray(c0), schedule, wind, controller),
            dict(t0=t0, dt=dt, n_outputs=n_out, steps_per_output=spo, events=tuple(events)))


def preload_simulate(aircraft: Aircraft, duration, dt=0.01, inputs=None, wind=None, controller=None,
                     output_dt=None, events=(), t0=0.0):
    """Start getting ready, in a thread, the compiled run that :func:`simulate` with these
    arguments and *any* initial state and base controls will use (``motion.program_cache.preload``):
    loaded if it is kept on disk, else exported and compiled, so that this happens while the trim
    that gives the initial state runs. Returns the thread (join it before the process ends), or
    None if there is nothing to do or an argument would be refused (:func:`simulate` then says
    so). Only a speed-up: :func:`simulate` computes its program's key again and takes this
    program only for the same key."""
    from bmfcp.motion.integrate import preload_fixed_step
    try:
        duration, dt, output_dt, t0 = check_timing(duration, dt, output_dt, t0)
        c0 = np.zeros(aircraft.n_states)                # placeholders: only shapes enter the key
        u0 = np.zeros(aircraft.n_controls)
        args, kwargs = _run_arguments(aircraft, c0, u0, duration, dt, inputs, wind, controller, output_dt,
                                      tuple(events), t0)
        return preload_fixed_step(*args, **kwargs)
    except Exception:          # noqa: BLE001 - simulate() reports bad input; a preload never fails
        return None


__all__ = ["load_aircraft", "list_aircraft", "trim", "trim_at_rest", "simulate", "preload_simulate", "make_schedule", "TrimError", "TrimPoint", "Controller",
           "Event", "InputError"]
