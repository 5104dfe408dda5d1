"""Range checks of the numbers a run starts from, shared by the CLI and the Python API.

A state vector, a base control vector and a control schedule are checked here, against the
ranges of :mod:`bmfcp.params.ranges` and the aircraft's control limits, before any trim or
run: ``bmfcp.simulate`` and ``simulate_batch`` (the API) and the scenario runner and ``bmfcp
batch`` (the CLI, through the same functions) refuse the same values with the same words. An
error is an :class:`~bmfcp.params.errors.InputError` naming the argument (``initial.u``,
``controls.throttle``, ``inputs.rudder``, ``initials[3].p``), the value (SI, radians, as the API
takes it) and what is allowed.
"""
from __future__ import annotations

import math

import numpy as np

from bmfcp.params import ranges
from bmfcp.params.errors import InputError

#: how far past a limit a control may be [SI] (the trim's own tolerance, motion/trim.py _check_limits)
LIMIT_TOLERANCE = 1e-9


def _limits_text(aircraft, k: int) -> str:
    """The control's limits in SI (the API's unit), with degrees beside for an angle."""
    lo, hi = float(np.asarray(aircraft.control_lower)[k]), float(np.asarray(aircraft.control_upper)[k])
    name = aircraft.control_names[k]
    if aircraft.control_units[k] == "rad":
        return (f"{lo:.6g} .. {hi:.6g} rad ({math.degrees(lo):g} .. {math.degrees(hi):g} deg, the aircraft's "
                f"{name} limits)")
    return f"{lo:g} .. {hi:g} (the aircraft's {name} limits)"


def check_state(aircraft, c, *, file=None, field="initial"):
    """Refuse a state (``(n_states,)``, or ``(N, n_states)``: then ``field[k]`` names the run)
    that no flight has: horizontal position beyond :data:`ranges.POSITION_M`, an attitude
    quaternion far from unit norm, a velocity component beyond :data:`ranges.SPEED_MPS`, a body
    rate beyond :data:`ranges.RATE_RADPS` (finiteness and the altitude range are checked by the
    callers before)."""
    c = np.asarray(c, dtype=float)
    rows = c[None] if c.ndim == 1 else c
    names = list(aircraft.state_names)
    q = rows[:, 3:7]
    qn = np.hypot(np.hypot(q[:, 0], q[:, 1]), np.hypot(q[:, 2], q[:, 3]))      # (no overflow at 1e300)
    checks = ((slice(0, 2), ranges.POSITION_M, "position"), (slice(7, 10), ranges.SPEED_MPS, "velocity"),
              (slice(10, 13), ranges.RATE_RADPS, "body rate"))
    bad_rows = np.zeros(len(rows), dtype=bool)
    masks = []
    for sl, rng, _ in checks:
        m = ~np.asarray(rng.contains(rows[:, sl])).reshape(len(rows), -1)
        masks.append(m)
        bad_rows |= m.any(axis=1)
    bad_q = ~np.asarray(ranges.QUATERNION_NORM.contains(qn)).reshape(-1)
    bad_rows |= bad_q
    if not bad_rows.any():
        return
    r = int(np.argmax(bad_rows))
    where = field if c.ndim == 1 else f"{field}[{r}]"
    for (sl, rng, what), m in zip(checks, masks):
        if m[r].any():
            j = sl.start + int(np.argmax(m[r]))
            raise InputError(f"{what} out of range", file=file, field=f"{where}.{names[j]}", value=float(rows[r, j]),
                             allowed=rng.allowed(names[j]))
    raise InputError("the attitude quaternion is not a rotation", file=file, field=f"{where}.q0..q3",
                     value=rows[r, 3:7].tolist(), allowed=ranges.QUATERNION_NORM.allowed("|q|"))


def check_controls(aircraft, u, *, file=None, field="controls"):
    """Refuse base controls (``(n_controls,)`` or ``(N, n_controls)``) outside the aircraft's
    limits (:data:`LIMIT_TOLERANCE`), naming ``field.<control>`` (and the run)."""
    u = np.asarray(u, dtype=float)
    rows = u[None] if u.ndim == 1 else u
    lo = np.asarray(aircraft.control_lower, dtype=float).reshape(-1)
    hi = np.asarray(aircraft.control_upper, dtype=float).reshape(-1)
    with np.errstate(invalid="ignore"):
        bad = ~((rows >= lo - LIMIT_TOLERANCE) & (rows <= hi + LIMIT_TOLERANCE))
    if not bad.any():
        return
    r, k = (int(x) for x in np.argwhere(bad)[0])
    where = field if u.ndim == 1 else f"{field}[{r}]"
    raise InputError("outside the aircraft's control limits", file=file, field=f"{where}.{aircraft.control_names[k]}",
                     value=float(rows[r, k]), allowed=_limits_text(aircraft, k))


def _concrete(x):
    """``x`` as a numpy array, or None for a traced value (a schedule built inside a jit)."""
    try:
        return np.asarray(x, dtype=float)
    except Exception:          # noqa: BLE001 - a JAX tracer: nothing to check on the host
        return None


def signal_bounds(sig):
    """(lowest, highest) value of a signal over all time, as arrays (one per run where the
    numbers are stacked), for the built-in kinds (Hold, Step, Doublet, Ramp, Table, Sum); None
    for another kind (a user's own signal: its values are not known without running it)."""
    from bmfcp.motion import inputs as si
    if isinstance(sig, si.Hold):
        v = _concrete(sig.value)
        return None if v is None else (v, v)
    if isinstance(sig, (si.Step, si.Ramp)):
        a = _concrete(sig.amplitude)
        return None if a is None else (np.minimum(a, 0.0), np.maximum(a, 0.0))
    if isinstance(sig, si.Doublet):
        a = _concrete(sig.amplitude)
        return None if a is None else (-np.abs(a), np.abs(a))
    if isinstance(sig, si.Table):
        v = _concrete(sig.values)
        return None if v is None else (np.min(v, axis=-1), np.max(v, axis=-1))
    if isinstance(sig, si.Sum):
        lo, hi = 0.0, 0.0
        for p in sig.parts:
            b = signal_bounds(p)
            if b is None:
                return None
            lo, hi = lo + b[0], hi + b[1]
        return np.asarray(lo), np.asarray(hi)
    return None


def check_schedule(aircraft, schedule, *, file=None, field="inputs"):
    """Refuse a control schedule that drives a control outside the aircraft's limits at some
    time (its built-in signals' bounds, :func:`signal_bounds`: the base value plus the input's
    extremes), naming ``field.<control>``, the extreme value and the limits. A signal of a kind
    this does not know is not checked."""
    lo = np.asarray(aircraft.control_lower, dtype=float).reshape(-1)
    hi = np.asarray(aircraft.control_upper, dtype=float).reshape(-1)
    for k, (name, sig) in enumerate(zip(aircraft.control_names, schedule.signals)):
        b = signal_bounds(sig)
        if b is None:
            continue
        s_lo, s_hi = (np.ravel(x) for x in b)
        for x, bad in ((s_lo, s_lo < lo[k] - LIMIT_TOLERANCE), (s_hi, s_hi > hi[k] + LIMIT_TOLERANCE)):
            with np.errstate(invalid="ignore"):
                bad = np.asarray(bad) | ~np.isfinite(x)
            if bad.any():
                r = int(np.argmax(bad))
                run = f" (run {r})" if x.size > 1 else ""
                raise InputError(f"the input drives the control outside its limits{run}: base value plus the "
                                 "input's extreme", file=file, field=f"{field}.{name}",
                                 value=float(x[r]),
                                 allowed=_limits_text(aircraft, k))
