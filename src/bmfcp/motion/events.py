"""Events of a run and what they do, evaluated inside the compiled run loop.

An :class:`Event` watches one output channel of h (SI name, e.g. ``water_contact``,
``h_cm_m``, or ``time_s``): after every integration step the loop evaluates ``channel op value``
on the outputs at the step's end. The first time it holds the event *fires*, once, at that
time t_f, and its actions take effect from the next step on:

* :class:`SetControl` ``(control, value, ramp_s)``: the control goes from the value it had at
  t_f to ``value``, linearly over ``ramp_s`` seconds (0: at once), and stays there: it
  overrides the schedule and the controller's output for that control for the rest of the run
  (a throttle closed on touchdown, a flap set at a height);
* :class:`SwitchController` ``(mode)``: a :class:`bmfcp.motion.inputs.SwitchedController` goes
  over to its law number ``mode`` (its state re-initialised from the outputs at t_f);
* :class:`StopRun`: the run stops (reason ``event``), its data up to t_f kept.

An event without actions stops the run (the events of earlier versions: stop conditions).
Every number (``value``, ``ramp_s``) is an array: a second run with other thresholds, targets
or ramps reuses the compiled program; the channel, operator, control and mode are structure.

An event with actions other than a stop reports, as run records in the result (like the
data-range records: ``events.<name>.fired`` 0/1 and ``events.<name>.time_s``, 0 until it
fired), when it fired. Events are checked in their order; if two fired events set the same
control, the later one in the list wins.

Controls in :class:`SetControl` are named as the aircraft declares them; the boundary resolves
each name to its index (:func:`resolve`) before the run, so the loop only sees indices.
"""
from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp

from bmfcp.params.arguments import check_array, check_number, check_string, is_traced
from bmfcp.params.errors import InputError

_OPS = {"<": jnp.less, "<=": jnp.less_equal, ">": jnp.greater, ">=": jnp.greater_equal}

#: channel-name prefix of the events' run records
EVENT_PREFIX = "events."


def _number(where: str, v):
    """The number field ``where`` (``"Event.value"``): one finite number, as a float64 array as
    before; anything else an InputError naming the field (a traced value is converted unchecked:
    :func:`bmfcp.params.arguments.is_traced`). The classes here have their own ``__init__`` (not
    the dataclass one), which checks its arguments before anything else looks at them (Equinox
    flattens a dataclass ``__init__``'s arguments first, and a dict with keys of mixed types
    failed there with a bare ValueError)."""
    if not is_traced(v):
        check_array(where, v, shapes=((),), what="a number", allowed="one finite number (SI)")
    return jnp.asarray(v, dtype=float)


def _law_number(where: str, v):
    """A law's or a control's index (static): a whole number >= 0, kept as given."""
    check_number(where, v, integer=True, minimum=0)
    return v


class Action(eqx.Module):
    """What an event does when it fires (abstract; the three kinds below)."""


class SetControl(Action):
    """Set control ``control`` (its declared name) to ``value`` (SI: radians for an angle),
    ramped linearly over ``ramp_s`` seconds from its value when the event fired."""
    control: str = eqx.field(static=True)
    value: jnp.ndarray
    ramp_s: jnp.ndarray
    index: int | None = eqx.field(static=True, default=None)   # resolved by :func:`resolve`

    def __init__(self, control, value, ramp_s=0.0, index=None):
        self.control = check_string("SetControl.control", control, empty_ok=False)
        self.value, self.ramp_s = _number("SetControl.value", value), _number("SetControl.ramp_s", ramp_s)
        self.index = None if index is None else _law_number("SetControl.index", index)


class SwitchController(Action):
    """Switch a :class:`~bmfcp.motion.inputs.SwitchedController` to its law number ``mode``."""
    mode: int = eqx.field(static=True)

    def __init__(self, mode):
        self.mode = _law_number("SwitchController.mode", mode)


class StopRun(Action):
    """Stop the run."""


class Event(eqx.Module):
    """When output ``channel`` (SI name) satisfies ``op value`` (``<``, ``<=``, ``>``, ``>=``) at the
    end of a step: fire once and do ``actions`` (default: stop the run). ``name`` labels the
    event's run records (default ``e<k>``, k its place in the list)."""
    channel: str = eqx.field(static=True)
    op: str = eqx.field(static=True)
    value: jnp.ndarray
    description: str = eqx.field(static=True, default="")
    actions: tuple = ()
    name: str = eqx.field(static=True, default="")

    def __init__(self, channel, op, value, description="", actions=(), name=""):
        self.channel = check_string("Event.channel", channel, empty_ok=False)
        self.op = check_string("Event.op", op, choices=tuple(_OPS))
        self.value = _number("Event.value", value)
        self.description = check_string("Event.description", description)
        if not isinstance(actions, tuple) or not all(isinstance(a, Action) for a in actions):
            raise InputError("event actions must be a tuple of SetControl, SwitchController or StopRun",
                             field="Event.actions", value=type(actions).__name__ if not isinstance(
                                 actions, tuple) else [type(a).__name__ for a in actions],
                             allowed="a tuple of bmfcp.motion.events.SetControl, SwitchController, StopRun")
        self.actions = actions
        self.name = check_string("Event.name", name)

    @property
    def stops(self) -> bool:
        """True if the event stops the run (no actions, or a StopRun among them)."""
        return not self.actions or any(isinstance(a, StopRun) for a in self.actions)

    @property
    def has_records(self) -> bool:
        """True if the event does something besides stopping (it then reports when it fired)."""
        return any(not isinstance(a, StopRun) for a in self.actions)

    def text(self) -> str:
        """How a message names the event."""
        return self.description or f"{self.channel} {self.op} {float(self.value):g}"

    def __call__(self, y: dict):
        if self.channel not in y:
            raise KeyError(f"event channel {self.channel!r} is not an output; outputs are {sorted(y)}")
        return _OPS[self.op](y[self.channel], self.value)


def labels(events) -> list[str]:
    """The record label of each event: its name, or ``e<k>``."""
    return [e.name or f"e{k}" for k, e in enumerate(events)]


def record_channels(label: str) -> tuple[str, str]:
    """The two run-record channels of an event: (``events.<label>.fired``, ``events.<label>.time_s``)."""
    return f"{EVENT_PREFIX}{label}.fired", f"{EVENT_PREFIX}{label}.time_s"


def resolve(events, control_names) -> tuple:
    """The events with every :class:`SetControl` given the index of its control in
    ``control_names``; raises ValueError naming the unknown control."""
    names = list(control_names)
    out = []
    for e in events:
        acts = []
        for a in e.actions:
            if isinstance(a, SetControl):
                if a.control not in names:
                    raise ValueError(f"unknown control {a.control!r}; the controls are {', '.join(names) or 'none'}")
                a = SetControl(a.control, a.value, a.ramp_s, index=names.index(a.control))
            acts.append(a)
        out.append(Event(e.channel, e.op, e.value, e.description, tuple(acts), e.name))
    return tuple(out)


class EventPlan:
    """The events of one run as the loop uses them (built at trace time; static structure)."""

    def __init__(self, events, n_controls: int):
        self.events = tuple(events)
        self.sets = [(i, a) for i, e in enumerate(self.events) for a in e.actions if isinstance(a, SetControl)]
        self.switches = [(i, a.mode) for i, e in enumerate(self.events) for a in e.actions
                         if isinstance(a, SwitchController)]
        self.stopping = [i for i, e in enumerate(self.events) if e.stops]
        self.recorded = [(i, lab) for i, (e, lab) in enumerate(zip(self.events, labels(self.events))) if e.has_records]
        for _, a in self.sets:
            if a.index is None:
                raise ValueError(f"SetControl({a.control!r}) has no control index: resolve the events "
                                 "against the aircraft's controls first (bmfcp.motion.events.resolve)")
            if not 0 <= a.index < n_controls:
                raise ValueError(f"SetControl({a.control!r}): index {a.index} outside 0..{n_controls - 1}")

    @property
    def acts(self) -> bool:
        """True if some event does something other than stop (the loop then carries their state)."""
        return bool(self.sets or self.switches or self.recorded)

    def init(self, t0):
        """The events' state at the start: (fired, fire times, controls' start values of the sets)."""
        n = len(self.events)
        return (jnp.zeros((n,), dtype=bool), jnp.full((n,), jnp.inf) + 0.0 * t0, jnp.zeros((len(self.sets),)))

    def override(self, state, t, u):
        """The controls ``u`` at time ``t`` with the fired set-actions applied."""
        if not self.sets:
            return u
        fired, t_fire, u_from = state
        for j, (i, a) in enumerate(self.sets):
            ramp = jnp.maximum(a.ramp_s, 1e-300)
            frac = jnp.where(a.ramp_s > 0.0, jnp.clip((t - jnp.where(fired[i], t_fire[i], t)) / ramp, 0.0, 1.0), 1.0)
            target = u_from[j] + (a.value - u_from[j]) * frac
            u = u.at[a.index].set(jnp.where(fired[i], target, u[a.index]))
        return u

    def update(self, state, t, y, u_now):
        """(new state, newly fired (n,) bool, stop now): the events checked on the outputs ``y``
        at ``t`` (a step's end), ``u_now`` the controls in force at ``t``."""
        fired, t_fire, u_from = state
        cond = jnp.stack([jnp.asarray(e(y), dtype=bool) for e in self.events])
        new = cond & ~fired
        t_fire = jnp.where(new, t, t_fire)
        if self.sets:
            u_from = jnp.stack([jnp.where(new[i], u_now[a.index], u_from[j]) for j, (i, a) in enumerate(self.sets)])
        stop = jnp.array(False)
        for i in self.stopping:
            stop = stop | cond[i]
        return (fired | cond, t_fire, u_from), new, stop

    def records(self, state) -> dict:
        """The run-record channels of the events that act: fired (0/1) and the time (0 until then)."""
        fired, t_fire, _ = state
        out = {}
        for i, lab in self.recorded:
            c_fired, c_time = record_channels(lab)
            out[c_fired] = jnp.where(fired[i], 1.0, 0.0)
            out[c_time] = jnp.where(fired[i], t_fire[i], 0.0)
        return out


def select(keep, a, b):
    return jax.tree_util.tree_map(lambda p, q: jnp.where(keep, p, q), a, b)


__all__ = ["Event", "Action", "SetControl", "SwitchController", "StopRun", "EventPlan", "resolve", "labels",
           "record_channels", "EVENT_PREFIX"]
