"""The Python API's argument checks (issue 26, class 15): a wrong type, a wrong length, an unknown
name, or nan/inf where a finite number is needed is an ``InputError`` naming the argument, raised
before any work, never a bare ValueError/TypeError/KeyError/AttributeError from inside.

The reproducers found by fuzzing each raise InputError naming their argument; then hypothesis
calls every public function (``bmfcp.*``, ``make_schedule``, ``simulate_batch``,
``load_scenario``, the signals, events and controllers users build) with one argument replaced
by a wrong value, and checks that the call either works or raises InputError. "Works" stops at
the work itself: the trim's and the linearization's compiled programs are replaced by a stub
that raises ``WorkStarted``; ``simulate`` traces its run program for its shapes
(``eqx.filter_eval_shape``: an argument that passes the checks but would break the run fails
here, with nothing compiled) and then stops; ``simulate_batch`` runs with ``shapes_only=True``
(the same trace). So no example compiles or flies anything.
"""
import contextlib
import math

import equinox as eqx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bmfcp
from bmfcp.boundary import api
from bmfcp.boundary.batch import simulate_batch
from bmfcp.boundary.scenario import load_scenario
from bmfcp.environment import ConstantWind
from bmfcp.motion.events import Event, SetControl, StopRun, SwitchController
from bmfcp.motion.inputs import ControlSchedule, Doublet, Hold, OpenLoop, Ramp, Step, Sum, SwitchedController, Table
from bmfcp.motion.linearize import LinearModel, linearize
from bmfcp.motion.state import make_state
from bmfcp.params.errors import InputError

SETTINGS = dict(max_examples=50, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


class WorkStarted(Exception):
    """Raised by the stubs in place of the trim's and the linearization's compiled programs,
    and by simulate's after its run program traced."""


def _boom(*a, **k):
    raise WorkStarted("work started")


def _trace_then_stop(aircraft, c0, schedule, wind=None, controller=None, **kwargs):
    from bmfcp.motion import integrate
    eqx.filter_eval_shape(integrate._run_fixed_step, aircraft, c0, schedule, wind, controller, **kwargs)
    raise WorkStarted("the run program traced")


@contextlib.contextmanager
def no_work():
    from bmfcp.motion import program_cache
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(program_cache, "call", _boom)                  # every trim solve, the Jacobians
        mp.setattr(api, "run_fixed_step_cached", _trace_then_stop)  # bmfcp.simulate
        yield


def brick_state(brick):
    return np.asarray(make_state(np.array([0.0, 0.0, -1000.0]), (0.0, 0.0, 0.0), np.array([10.0, 0.0, 0.0]),
                                 np.zeros(3), np.zeros(brick.forces.n_states)))


def toy_linear_model(f18, tp):
    """A LinearModel with small matrices of our own (its methods' arguments are what is tested)."""
    n, m = 2, 1
    return LinearModel(f18, tp, -np.eye(n), np.ones((n, m)), ("u", "w"), ("throttle",), np.zeros(12), np.zeros(6),
                       -np.eye(12), np.zeros((12, 8)))


# ----------------------------------------------------------------------------------------------
# the reproducers of the fuzzing (issue 26, class 15) and their neighbours
# ----------------------------------------------------------------------------------------------

def reproducers(f18, tp, brick):
    return [
        ("simulate inputs str", lambda: bmfcp.simulate(f18, tp, 0.1, inputs={"throttle": "x"}), r"'inputs\.throttle'.*'x'"),
        ("simulate inputs list", lambda: bmfcp.simulate(f18, tp, 0.1, inputs={"throttle": [1.0]}), r"'inputs\.throttle'.*\[1\.0\]"),
        ("simulate inputs unknown", lambda: bmfcp.simulate(f18, tp, 0.1, inputs={"warp": 1.0}), r"'inputs\.warp'.*unknown control.*aileron"),
        ("simulate inputs key int", lambda: bmfcp.simulate(f18, tp, 0.1, inputs={3: 1.0}), r"'inputs'.*got 3"),
        ("simulate signal vector", lambda: bmfcp.simulate(f18, tp, 0.1, inputs={"aileron": Doublet([1.0, 2.0], 1.0, 0.01)}),
         r"'inputs\.aileron'.*one number"),
        ("simulate schedule length", lambda: bmfcp.simulate(f18, tp, 0.1, inputs=ControlSchedule([0.0])), r"'inputs\.signals'"),
        ("simulate wind model", lambda: bmfcp.simulate(f18, tp, 0.1, wind=lambda t, p: 0.0), r"'wind'.*three numbers"),
        ("simulate wind callable fails", lambda: bmfcp.simulate(f18, tp, 0.1, wind=lambda: 0.0), r"'wind'.*cannot be called"),
        ("simulate trim point of another aircraft", lambda: bmfcp.simulate(brick, tp, 0.1), r"'initial\.(state|controls)'.*of f18harv"),
        ("simulate aircraft", lambda: bmfcp.simulate("f18harv", tp, 0.1), r"'aircraft'.*'f18harv'"),
        ("simulate controls short", lambda: bmfcp.simulate(f18, tp, 0.1, controls=[0.0]), r"'controls'"),
        ("simulate events", lambda: bmfcp.simulate(f18, tp, 0.1, events="altitude_m < 0"), r"'events'"),
        ("simulate events item", lambda: bmfcp.simulate(brick, brick_state(brick), 0.1, controls=[], events=[None]), r"'events\[0\]'"),
        ("make_schedule abc", lambda: api.make_schedule(f18, "abc"), r"'base_u'.*'abc'"),
        ("make_schedule short", lambda: api.make_schedule(f18, [1.0]), r"'base_u'.*\(1,\)"),
        ("make_schedule None", lambda: api.make_schedule(f18, None), r"'base_u'"),
        ("make_schedule inputs list", lambda: api.make_schedule(f18, tp.controls, [1]), r"'inputs'"),
        ("make_schedule aircraft", lambda: api.make_schedule(None, tp.controls), r"'aircraft'"),
        ("load_aircraft text", lambda: bmfcp.load_aircraft("f18harv", "mass=1"), r"'overrides'.*'mass=1'.*\(path, value\)"),
        ("load_aircraft int path", lambda: bmfcp.load_aircraft("f18harv", [(3, 1)]), r"'overrides\[0\]'.*got 3"),
        ("load_aircraft dict", lambda: bmfcp.load_aircraft("brick", {"mass.mass_kg": 1.0}), r"'overrides'"),
        ("load_aircraft triple", lambda: bmfcp.load_aircraft("brick", [("mass.mass_kg", 1.0, 2.0)]), r"'overrides\[0\]'"),
        ("load_scenario None name", lambda: load_scenario(None), r"'scenario'"),
        ("load_scenario text", lambda: load_scenario("f18-level", "mass=1"), r"'overrides'"),
        ("load_scenario int path", lambda: load_scenario("f18-level", [(3, 1)]), r"'overrides\[0\]'"),
        ("linearize unknown state", lambda: linearize(f18, tp, states=("warp",)), r"'states\[0\]'.*'warp'.*phi"),
        ("linearize states text", lambda: linearize(f18, tp, states="phi"), r"'states'.*'phi'"),
        ("linearize states twice", lambda: linearize(f18, tp, states=("phi", "phi")), r"'states\[1\]'.*twice"),
        ("linearize unknown input", lambda: linearize(f18, tp, inputs=("warp",)), r"'inputs\[0\]'.*'warp'"),
        ("linearize None", lambda: linearize(f18, None), r"'trim_point'.*None"),
        ("linearize aircraft", lambda: linearize(None, tp), r"'aircraft'"),
        ("linearize other aircraft", lambda: linearize(brick, tp), r"'trim_point\.(state|controls)'.*not of f18harv"),
        ("Event op", lambda: Event("altitude_m", "==", 0.0), r"'Event\.op'.*'=='.*'<', '<=', '>', '>='"),
        ("Event value", lambda: Event("altitude_m", "<", "x"), r"'Event\.value'.*'x'"),
        ("Event value nan", lambda: Event("altitude_m", "<", math.nan), r"'Event\.value'.*nan"),
        ("Event value vector", lambda: Event("altitude_m", "<", [1.0, 2.0]), r"'Event\.value'"),
        ("Event channel", lambda: Event(3, "<", 0.0), r"'Event\.channel'.*got 3"),
        ("Event actions", lambda: Event("altitude_m", "<", 0.0, actions=[StopRun()]), r"'Event\.actions'"),
        ("SetControl control", lambda: SetControl(None, 0.0), r"'SetControl\.control'"),
        ("SetControl value", lambda: SetControl("throttle", "x"), r"'SetControl\.value'"),
        ("SetControl ramp", lambda: SetControl("throttle", 0.0, math.inf), r"'SetControl\.ramp_s'"),
        ("SwitchController mode", lambda: SwitchController("approach"), r"'SwitchController\.mode'"),
        ("SwitchController mode negative", lambda: SwitchController(-1), r"'SwitchController\.mode'"),
        ("Doublet t0", lambda: Doublet("a", 1.0, 1.0), r"'Doublet\.t0'.*'a'"),
        ("Doublet None", lambda: Doublet(None, 1.0, 1.0), r"'Doublet\.t0'"),
        ("Doublet amplitude inf", lambda: Doublet(1.0, 1.0, math.inf), r"'Doublet\.amplitude'.*inf"),
        ("Step nan", lambda: Step(math.nan, 1.0), r"'Step\.t0'.*nan"),
        ("Ramp t1", lambda: Ramp(0.0, {}, 1.0), r"'Ramp\.t1'"),
        ("Hold text", lambda: Hold("0.1"), r"'Hold\.value'"),
        ("Table lengths", lambda: Table([0.0, 1.0], [0.0, 1.0, 2.0]), r"'Table\.times/values'"),
        ("Table order", lambda: Table([1.0, 0.0], [0.0, 1.0]), r"'Table\.times'.*non-decreasing"),
        ("Table text", lambda: Table("ab", [0.0, 1.0]), r"'Table\.times'"),
        ("Sum part", lambda: Sum(Hold(0.0), "a"), r"'Sum\.parts\[1\]'"),
        ("ControlSchedule text", lambda: ControlSchedule("abc"), r"'ControlSchedule\.signals'"),
        ("SwitchedController empty", lambda: SwitchedController(()), r"'SwitchedController\.laws'"),
        ("SwitchedController initial", lambda: SwitchedController((OpenLoop(),), initial=3), r"'SwitchedController\.initial'"),
        ("simulate_batch params key", lambda: simulate_batch(f18, [tp], params={3: [1.0]}, duration=0.1), r"'params'.*got 3"),
        ("simulate_batch chunk text", lambda: simulate_batch(f18, [tp], chunk_size="x", duration=0.1), r"'chunk_size'.*'x'"),
        ("simulate_batch chunk negative", lambda: simulate_batch(f18, [tp], chunk_size=-1, duration=0.1), r"'chunk_size'"),
        ("simulate_batch params text", lambda: simulate_batch(f18, [tp], params={"mass": "x"}, duration=0.1), r"'params\.mass'"),
        ("simulate_batch params list", lambda: simulate_batch(f18, [tp], params=[1], duration=0.1), r"'params'"),
        ("simulate_batch initials", lambda: simulate_batch(f18, "abc", duration=0.1), r"'initials'"),
        ("simulate_batch mixed initials", lambda: simulate_batch(f18, [tp, 3], duration=0.1), r"'initials\[1\]'"),
        ("simulate_batch keep", lambda: simulate_batch(f18, [tp], keep=3, duration=0.1), r"'keep'"),
        ("simulate_batch events", lambda: simulate_batch(f18, [tp], events="x", duration=0.1), r"'events'"),
        ("simulate_batch inputs", lambda: simulate_batch(f18, [tp], inputs="x", duration=0.1), r"'inputs'"),
        ("simulate_batch inputs list", lambda: simulate_batch(f18, [tp], inputs=[{"warp": 1.0}], duration=0.1),
         r"'inputs\[0\]\.warp'"),
        ("simulate_batch devices", lambda: simulate_batch(f18, [tp], devices="cpu", duration=0.1), r"'devices'"),
        ("simulate_batch coords", lambda: simulate_batch(f18, [tp], coords=3, duration=0.1), r"'coords'"),
        ("simulate_batch wind", lambda: simulate_batch(f18, [tp], wind="north", duration=0.1), r"'wind'"),
        ("simulate_batch wind list", lambda: simulate_batch(f18, [tp], wind=[ConstantWind(), print], duration=0.1),
         r"'wind\[1\]'"),
        ("simulate_batch aircraft", lambda: simulate_batch(None, [tp], duration=0.1), r"'aircraft'"),
        ("simulate_batch on_flown", lambda: simulate_batch(f18, [tp], on_flown=3, duration=0.1), r"'on_flown'"),
        ("simulate_batch shapes_only", lambda: simulate_batch(f18, [tp], shapes_only="yes", duration=0.1), r"'shapes_only'"),
        ("trim aircraft", lambda: bmfcp.trim(None, speed=80.0), r"'aircraft'"),
        ("trim unknown keyword", lambda: bmfcp.trim(f18, speed=80.0, warp=1.0), r"'warp'.*turn_rate"),
        ("trim tol", lambda: bmfcp.trim(f18, speed=80.0, tol="x"), r"'tol'"),
        ("trim initial guess", lambda: bmfcp.trim(f18, speed=80.0, initial_guess="x"), r"'initial_guess'"),
        ("trim check_limits", lambda: bmfcp.trim(f18, speed=80.0, check_limits="no"), r"'check_limits'"),
        ("trim turn_rate", lambda: bmfcp.trim(f18, speed=80.0, turn_rate=[0.1]), r"'turn_rate'"),
        ("trim_at_rest aircraft", lambda: bmfcp.trim_at_rest(None), r"'aircraft'"),
        ("trim_at_rest tol", lambda: bmfcp.trim_at_rest(brick, tol=math.nan), r"'tol'"),
        ("configure cache", lambda: bmfcp.configure(cache=3), r"'cache'"),
        ("configure xla_flags", lambda: bmfcp.configure(xla_flags="yes"), r"'xla_flags'"),
        ("LinearModel.simulate duration", lambda: toy_linear_model(f18, tp).simulate("x", 0.1), r"'duration'"),
        ("LinearModel.simulate du", lambda: toy_linear_model(f18, tp).simulate(1.0, 0.1, du=np.zeros((3, 1))), r"'du'"),
        ("LinearModel.discretize dt", lambda: toy_linear_model(f18, tp).discretize(None), r"'dt'"),
    ]


REPRODUCER_IDS = [r[0] for r in reproducers(None, None, None)]


@pytest.mark.parametrize("case", REPRODUCER_IDS)
def test_reproducer_is_an_input_error_naming_the_argument(f18, f18_level_trim, brick, case):
    _, call, pattern = {r[0]: r for r in reproducers(f18, f18_level_trim, brick)}[case]
    with no_work(), pytest.raises(InputError, match=pattern) as e:
        call()
    assert e.value.field, str(e.value)


def test_a_long_bad_value_is_shown_shortened(f18, f18_level_trim):
    with pytest.raises(InputError) as e:
        bmfcp.simulate(f18, f18_level_trim, 0.1, inputs={"throttle": list(range(10_000))})
    assert len(str(e.value)) < 600 and " ... " in str(e.value)


def test_good_arguments_still_work(f18, f18_level_trim, brick):
    """The checks let through what worked before (each reaches its work), and a signal or an
    event built from numpy or JAX numbers is the same object as from floats."""
    import jax.numpy as jnp
    with no_work():
        for call in (lambda: bmfcp.simulate(f18, f18_level_trim, 0.05, inputs={"aileron": Doublet(0.01, 0.01, 0.01),
                                                                                "throttle": np.float64(0.6)}),
                     lambda: bmfcp.simulate(brick, brick_state(brick), 0.05, controls=[], wind=ConstantWind()),
                     lambda: bmfcp.trim(f18, speed=80.0, tol=1e-10, check_limits=False, hold={"rudder": 0.0}),
                     lambda: linearize(f18, f18_level_trim, states=["u", "w"], inputs=("throttle",))):
            with pytest.raises(WorkStarted):
                call()
    assert api.make_schedule(f18, f18_level_trim.controls, {"throttle": 1}).signals[4].value == 1.0
    assert bmfcp.load_aircraft("brick", [("mass.mass_kg", 2.0)]).mass == 2.0
    for v in (0.5, np.float64(0.5), jnp.asarray(0.5), np.array(0.5)):
        ev = Event("altitude_m", "<", v, actions=(SetControl("throttle", v, ramp_s=v),))
        assert ev.value.dtype == jnp.float64 and ev.value.shape == () and float(ev.value) == 0.5
        assert Doublet(v, v, v).amplitude.dtype == jnp.float64


# ----------------------------------------------------------------------------------------------
# hypothesis: any wrong argument is refused with InputError (or the call works)
# ----------------------------------------------------------------------------------------------

def _oops(*a, **k):
    raise RuntimeError("a user function that fails")


_FIXED_BAD = [None, "", "x", "1.0", "mass=1", True, False, b"1", 1j, object(), print, _oops, (), [], {}, [None],
              ["a"], [[1.0], [1.0, 2.0]], {"a": 1.0}, {3: 1.0}, {"warp": 1.0}, {"throttle": "x"}, [(3, 1)], [("a",)],
              math.nan, math.inf, -math.inf, 0, -1, -0.5, 1e300, -1e300, 1e-300, 10 ** 400, [1.0], [1.0, 2.0],
              [math.nan] * 3, np.zeros(0), np.zeros(3), np.zeros(7), np.zeros((2, 3)), np.full(5, np.nan),
              np.array(["a", "b"]), Hold(0.0), Doublet(0.01, 0.01, 0.01), Doublet([0.0, 1.0], 0.1, 0.1),
              ControlSchedule([0.0, 0.0]), Event("time_s", ">=", 0.02), Event("nosuch", "<", 0.0), OpenLoop(),
              ConstantWind(), [Event("time_s", ">=", 0.02)], [ConstantWind()]]

BAD = st.one_of(
    st.sampled_from(_FIXED_BAD),
    st.integers(-3, 3),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.text(max_size=4),
    st.lists(st.one_of(st.floats(allow_nan=True), st.none(), st.text(max_size=2)), max_size=4),
    st.dictionaries(st.one_of(st.text(max_size=6), st.integers(0, 3)),
                    st.one_of(st.floats(allow_nan=True), st.none(), st.text(max_size=2)), max_size=2),
    st.builds(lambda shape: np.ones(shape), st.lists(st.integers(0, 4), min_size=1, max_size=3).map(tuple)),
)


def call_outcome(fn, kwargs):
    """Call ``fn(**kwargs)`` with no work done: "works" (a result or WorkStarted), or the
    InputError; any other exception fails the test, naming the arguments."""
    try:
        with no_work():
            fn(**kwargs)
    except WorkStarted:
        return "works"
    except InputError as e:
        assert e.field, f"an InputError that names no argument: {e}"
        return "refused"
    except Exception as e:              # noqa: BLE001 - the contract: nothing else may escape
        bad = {k: v for k, v in kwargs.items() if not isinstance(v, bmfcp.motion.aircraft.Aircraft)}
        raise AssertionError(f"{type(e).__name__}: {e}\n from {fn.__qualname__}(..., {bad!r})") from e
    return "works"


def fuzz(fn, base: dict, names):
    @settings(**SETTINGS)
    @given(name=st.sampled_from(list(names)), value=BAD)
    def check(name, value):
        call_outcome(fn, {**base, name: value})
    check()


def test_fuzz_simulate(f18, f18_level_trim):
    fuzz(bmfcp.simulate, dict(aircraft=f18, initial=f18_level_trim, duration=0.05, dt=0.01),
         ["aircraft", "initial", "duration", "dt", "inputs", "wind", "controller", "output_dt", "events", "controls",
          "t0"])


def test_fuzz_simulate_signal_fields(f18, f18_level_trim):
    """The signals a user builds, each field wrong, then flown (as far as the trace)."""
    kinds = {"Step": (Step, dict(t0=0.01, amplitude=0.01)), "Doublet": (Doublet, dict(t0=0.01, width=0.01, amplitude=0.01)),
             "Ramp": (Ramp, dict(t0=0.0, t1=0.02, amplitude=0.01)), "Table": (Table, dict(times=[0.0, 0.1], values=[0.0, 0.01])),
             "Hold": (Hold, dict(value=0.01))}

    def fly(kind, field, value):
        cls, kw = kinds[kind]
        sig = cls(**{**kw, field: value})
        bmfcp.simulate(f18, f18_level_trim, 0.05, inputs={"aileron": sig})

    @settings(**SETTINGS)
    @given(kind=st.sampled_from(sorted(kinds)), data=st.data(), value=BAD)
    def check(kind, data, value):
        field = data.draw(st.sampled_from(sorted(kinds[kind][1])))
        call_outcome(fly, dict(kind=kind, field=field, value=value))
    check()


def test_fuzz_make_schedule(f18, f18_level_trim):
    fuzz(api.make_schedule, dict(aircraft=f18, base_u=f18_level_trim.controls, inputs=None),
         ["aircraft", "base_u", "inputs"])


def test_fuzz_trim(f18):
    fuzz(bmfcp.trim, dict(aircraft=f18, speed=80.0),
         ["aircraft", "speed", "gamma", "altitude", "heading", "throttle", "turn_rate", "bank", "pitch_rate", "hold",
          "initial_guess", "tol", "check_limits", "warp"])


def test_fuzz_trim_at_rest(brick):
    fuzz(bmfcp.trim_at_rest, dict(aircraft=brick),
         ["aircraft", "controls", "heading", "altitude_guess", "theta_guess", "tol"])


def test_fuzz_linearize(f18, f18_level_trim):
    fuzz(linearize, dict(aircraft=f18, trim_point=f18_level_trim), ["aircraft", "trim_point", "states", "inputs"])


def test_fuzz_load_aircraft_and_scenario():
    fuzz(bmfcp.load_aircraft, dict(name_or_path="brick"), ["name_or_path", "overrides"])
    fuzz(load_scenario, dict(name_or_path="brick-tumble"), ["name_or_path", "overrides"])


def test_fuzz_events_and_controllers():
    cases = {"Event": (Event, dict(channel="altitude_m", op="<", value=0.0)),
             "SetControl": (SetControl, dict(control="throttle", value=0.0)),
             "SwitchController": (SwitchController, dict(mode=0)),
             "ControlSchedule": (ControlSchedule, dict(signals=[0.0])),
             "Sum": (lambda parts: Sum(*parts) if isinstance(parts, (list, tuple)) else Sum(parts), dict(parts=[Hold(0.0)])),
             "SwitchedController": (SwitchedController, dict(laws=(OpenLoop(),)))}
    extra = {"Event": ["description", "actions", "name"], "SetControl": ["ramp_s", "index"],
             "SwitchedController": ["initial"]}

    @settings(**SETTINGS)
    @given(kind=st.sampled_from(sorted(cases)), data=st.data(), value=BAD)
    def check(kind, data, value):
        cls, base = cases[kind]
        field = data.draw(st.sampled_from(sorted(base) + extra.get(kind, [])))
        call_outcome(cls, {**base, field: value})
    check()


def test_fuzz_simulate_batch(brick):
    """``simulate_batch`` (its program traced for its shapes only: ``shapes_only=True``)."""
    c0 = brick_state(brick)
    fuzz(simulate_batch, dict(aircraft=brick, initials=c0, controls=[], duration=0.05, dt=0.01, shapes_only=True),
         ["aircraft", "initials", "inputs", "params", "wind", "controls", "controller", "events", "keep", "chunk_size",
          "coords", "devices"])
