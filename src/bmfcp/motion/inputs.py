"""The inputs i of Eq. 13 over time: control signals, control schedules, the controller hook.

Signals are small Equinox modules ``s(t) -> value``; their numbers are arrays, so a second run
with other amplitudes or times reuses the compiled program. A :class:`ControlSchedule` holds
one signal per control of the aircraft. A :class:`Controller` (implemented in ``gnc/``) is the
interface an outside control law uses to drive the controls during a run.
"""
from __future__ import annotations

import abc
from typing import final

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from bmfcp.params.arguments import check_array, check_instance, check_number, is_traced, shown
from bmfcp.params.errors import InputError


def _numbers(where: str, x):
    """A signal's number field ``where`` (``"Doublet.t0"``): the value as a float64 array, as
    before; a value that is not finite numbers is an InputError naming the field (a traced value
    is converted unchecked: :func:`bmfcp.params.arguments.is_traced`). The signals have their own
    ``__init__`` (not the dataclass one), which checks its arguments before anything else looks
    at them (Equinox flattens a dataclass ``__init__``'s arguments first, and a dict with keys of
    mixed types failed there with a bare ValueError)."""
    if not is_traced(x):
        check_array(where, x, allowed="finite numbers (SI, rad)")
    return jnp.asarray(x, dtype=float)


class Signal(eqx.Module):
    """A control signal over time (abstract): ``signal(t) -> value`` (SI, rad)."""

    @abc.abstractmethod
    def __call__(self, t):
        """The value at time ``t`` [s]."""


@final
class Hold(Signal):
    value: jnp.ndarray

    def __init__(self, value):
        self.value = _numbers("Hold.value", value)

    def __call__(self, t):
        return self.value + 0.0 * t


@final
class Step(Signal):
    """0 before ``t0``, ``amplitude`` from ``t0`` on."""
    t0: jnp.ndarray
    amplitude: jnp.ndarray

    def __init__(self, t0, amplitude):
        self.t0, self.amplitude = _numbers("Step.t0", t0), _numbers("Step.amplitude", amplitude)

    def __call__(self, t):
        return jnp.where(t >= self.t0, self.amplitude, 0.0)


@final
class Doublet(Signal):
    """+amplitude on [t0, t0 + width), -amplitude on [t0 + width, t0 + 2 width), else 0."""
    t0: jnp.ndarray
    width: jnp.ndarray
    amplitude: jnp.ndarray

    def __init__(self, t0, width, amplitude):
        self.t0, self.width = _numbers("Doublet.t0", t0), _numbers("Doublet.width", width)
        self.amplitude = _numbers("Doublet.amplitude", amplitude)

    def __call__(self, t):
        a = jnp.where((t >= self.t0) & (t < self.t0 + self.width), self.amplitude, 0.0)
        return a - jnp.where((t >= self.t0 + self.width) & (t < self.t0 + 2 * self.width), self.amplitude, 0.0)


@final
class Ramp(Signal):
    """0 before ``t0``, rising linearly to ``amplitude`` at ``t1``, held after."""
    t0: jnp.ndarray
    t1: jnp.ndarray
    amplitude: jnp.ndarray

    def __init__(self, t0, t1, amplitude):
        self.t0, self.t1 = _numbers("Ramp.t0", t0), _numbers("Ramp.t1", t1)
        self.amplitude = _numbers("Ramp.amplitude", amplitude)

    def __call__(self, t):
        frac = jnp.clip((t - self.t0) / jnp.maximum(self.t1 - self.t0, 1e-12), 0.0, 1.0)
        return self.amplitude * frac


@final
class Table(Signal):
    """Linear interpolation in a time table, held constant outside it."""
    times: jnp.ndarray
    values: jnp.ndarray

    def __init__(self, times, values):
        self.times, self.values = _numbers("Table.times", times), _numbers("Table.values", values)

    def __check_init__(self):
        if is_traced(self.times) or is_traced(self.values):
            return
        times = np.asarray(self.times)
        if times.ndim != 1 or times.size < 1 or np.shape(self.values) != times.shape:
            raise InputError("the times and the values must be two lists of the same length (>= 1)",
                             field="Table.times/values", value=(times.shape, np.shape(self.values)),
                             allowed="times (K,) and values (K,), K >= 1")
        if np.any(np.diff(times) < 0.0):
            raise InputError("the times must be non-decreasing", field="Table.times", value=times.tolist(),
                             allowed="t[0] <= t[1] <= ... [s]")

    def __call__(self, t):
        return jnp.interp(t, self.times, self.values)


@final
class Sum(Signal):
    """A base value plus perturbation signals (a trim value with a doublet on top, say)."""
    parts: tuple

    def __init__(self, *parts):
        for k, p in enumerate(parts):
            check_instance(f"Sum.parts[{k}]", p, Signal, "a Signal (Hold, Step, Doublet, Ramp, Table, Sum)")
        self.parts = tuple(parts)

    def __call__(self, t):
        total = 0.0 * t
        for p in self.parts:
            total = total + p(t)
        return total


class ControlSchedule(eqx.Module):
    """One signal per control, in the aircraft's control order: ``schedule(t) -> u``."""
    signals: tuple

    def __init__(self, signals):
        if not (isinstance(signals, (list, tuple)) or hasattr(signals, "shape")):     # (or an array of numbers)
            raise InputError("must be a list of signals, one per control", field="ControlSchedule.signals",
                             value=type(signals).__name__, allowed="a list of Signals or numbers (SI, rad)")
        self.signals = tuple(s if isinstance(s, Signal) else Hold(s) for s in signals)

    @classmethod
    def hold(cls, u):
        return cls([Hold(v) for v in jnp.asarray(u, dtype=float)])

    def __call__(self, t):
        if not self.signals:       # an aircraft without controls (a brick)
            return jnp.zeros((0,))
        return jnp.stack([s(t) for s in self.signals])


class Controller(eqx.Module):
    """The interface of a control law that flies the aircraft during a run (abstract).

    Called once per integration step (its output is held over the step, a zero-order hold),
    with the time, its own state, the outputs ``y`` of h(c, d, i) as a dict (SI units, rad),
    and the scheduled controls ``u_ref`` (trim values plus any programmed inputs). Returns the
    controls to apply and its next state. Implementations live in ``gnc/``.

    A law implements :meth:`__call__`; :meth:`init_state` (its state at the start), and the
    boundary's hooks :meth:`channels` (channels it adds to a run's result) and :meth:`summary`
    (entries of a run's summary) have defaults: no state, no channels, nothing to summarise.
    """

    def init_state(self, y: dict, u_ref):
        """The law's state at the start of a run (default: none, shape ``(0,)``)."""
        return jnp.zeros((0,))

    @abc.abstractmethod
    def __call__(self, t, state, y: dict, u_ref, dt):
        """``(u, next_state)``: the controls to apply over the step and the law's next state."""

    def channels(self, result) -> dict:
        """Channels (name -> array over the result's time, SI) the law adds to a finished run's
        result (its commands, its errors); called on the host after the run. Default: none."""
        return {}

    def summary(self, result) -> dict:
        """Entries the law adds to a finished run's summary (JSON values). Default: none."""
        return {}


@final
class OpenLoop(Controller):
    """No law: the scheduled controls as they are (a mode of a :class:`SwitchedController` in
    which the pilot's hands are off the stick: the trim controls and programmed inputs)."""

    def __call__(self, t, state, y: dict, u_ref, dt):
        return u_ref, state


@final
class SwitchedController(Controller):
    """Several control laws of which one flies at a time; an event's
    :class:`~bmfcp.motion.events.SwitchController` action chooses which (an approach law, then a
    flare law; an autopilot, then :class:`OpenLoop`).

    The state is ``(mode, (state of law 0, state of law 1, ...))``. Only the law in force is
    evaluated (``lax.switch``) and only its state advances; a law switched to starts from its
    :meth:`Controller.init_state` at the outputs of the moment of the switch. ``initial``: the
    law in force at the start."""
    laws: tuple
    initial: int = eqx.field(static=True, default=0)

    def __init__(self, laws, initial=0):
        if not isinstance(laws, (list, tuple)):          # (checked before Equinox looks at it)
            raise InputError("SwitchedController needs a non-empty tuple of Controllers",
                             field="SwitchedController.laws", value=shown(laws),
                             allowed="a tuple of bmfcp.motion.inputs.Controller")
        self.laws = laws
        self.initial = check_number("SwitchedController.initial", initial, integer=True)

    def __check_init__(self):
        if not isinstance(self.laws, (list, tuple)) or not self.laws \
                or not all(isinstance(c, Controller) for c in self.laws):
            raise InputError("SwitchedController needs a non-empty tuple of Controllers", field="SwitchedController.laws",
                             value=self.laws if not isinstance(self.laws, (list, tuple)) else
                             [type(c).__name__ for c in self.laws], allowed="a tuple of bmfcp.motion.inputs.Controller")
        if not 0 <= self.initial < len(self.laws):
            raise InputError("no such law", field="SwitchedController.initial", value=self.initial,
                             allowed=f"0 .. {len(self.laws) - 1}")

    def init_state(self, y: dict, u_ref):
        return (jnp.asarray(self.initial), tuple(c.init_state(y, u_ref) for c in self.laws))

    def __call__(self, t, state, y: dict, u_ref, dt):
        import jax
        mode, states = state

        def branch(i):
            def f(_):
                u, s_new = self.laws[i](t, states[i], y, u_ref, dt)
                return jnp.asarray(u, dtype=float), states[:i] + (s_new,) + states[i + 1:]
            return f
        u, states = jax.lax.switch(mode, [branch(i) for i in range(len(self.laws))], None)
        return u, (mode, states)

    def switch(self, state, mode: int, y: dict, u_ref):
        """The state with law ``mode`` in force, its own state started afresh from ``y``."""
        if not 0 <= mode < len(self.laws):
            raise ValueError(f"switch to law {mode}: the SwitchedController has laws 0..{len(self.laws) - 1}")
        _, states = state
        fresh = self.laws[mode].init_state(y, u_ref)
        return (jnp.asarray(mode), states[:mode] + (fresh,) + states[mode + 1:])

    def channels(self, result) -> dict:
        out = {}
        for c in self.laws:
            out.update(c.channels(result))
        return out

    def summary(self, result) -> dict:
        out = {}
        for c in self.laws:
            out.update(c.summary(result))
        return out
