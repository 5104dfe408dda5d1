"""Compiled programs kept between processes (motion/program_cache.py, docs/program_cache.md).

A cache hit must be the same program: these tests try to fool the cache with what fooled it
before (user closures that print alike, a user's class whose source changes between two
processes) and with random winds, inputs and controllers, and assert that the cached path
returns, to the bit, what the ordinary compiled call returns.
"""
import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bmfcp
from bmfcp.environment import ConstantWind, ScheduledWind
from bmfcp.forces.base import Force, ResultantForce, Wrench
from bmfcp.motion import integrate, program_cache, trim as trim_mod
from bmfcp.motion.inputs import Controller, Doublet, Step


@pytest.fixture()
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(program_cache, "directory", lambda: tmp_path)
    monkeypatch.setattr(program_cache, "_PROGRAMS", {})
    monkeypatch.setattr(program_cache, "_FAST", {})
    monkeypatch.setattr(program_cache, "_PENDING", {})
    return tmp_path


def _never_traced(*a, **k):
    raise AssertionError("traced: the program should have come from the file")


def _same_program(blob_a: bytes, blob_b: bytes) -> bool:
    """Two serialised exports hold the same program: equal modules once printed without their
    source locations, equal argument and result types and shardings, the same platforms."""
    from jax import export
    from jax._src.interpreters import mlir
    from jax._src.lib.mlir import ir

    def parts(blob):
        e = export.deserialize(bytearray(blob))
        with mlir.make_ir_context():
            text = ir.Module.parse(e.mlir_module()).operation.get_asm(enable_debug_info=False)
        return (text, e.in_avals, e.out_avals, str(e.in_shardings_hlo), str(e.out_shardings_hlo), e.platforms,
                e.nr_devices)

    return parts(blob_a) == parts(blob_b)


def _uncached(monkeypatch):
    """The ordinary compiled call: no cache folder at all."""
    monkeypatch.setattr(program_cache, "directory", lambda: None)


# --- the reproduction: user winds that print alike ---------------------------------------

@pytest.fixture(scope="module")
def f16_trim():
    ac = bmfcp.load_aircraft("f16")
    return ac, bmfcp.trim(ac, speed=150.0, altitude=3000.0)


def test_user_wind_functions_never_share_a_program(f16_trim, cache_dir):
    ac, tp = f16_trim
    beta = lambda w: float(bmfcp.simulate(ac, tp, duration=2.0, dt=0.01, output_dt=0.5, wind=w)["beta_rad"][-1])
    side = beta(lambda t, p: jnp.array([0.0, 10.0, 0.0]))
    calm = beta(lambda t, p: jnp.array([0.0, 0.0, 0.0]))
    assert abs(np.degrees(side)) > 1.0               # a 10 m/s side wind: beta of order -1.8 deg
    assert calm == float(bmfcp.simulate(ac, tp, duration=2.0, dt=0.01, output_dt=0.5)["beta_rad"][-1])
    assert abs(calm) < 1e-9                           # the trim is in still air: no sideslip
    make = lambda v: (lambda t, p: jnp.array([0.0, v, 0.0]))    # one function, other captured values
    five, zero = beta(make(5.0)), beta(make(0.0))
    assert abs(np.degrees(five)) > 0.5 and zero == calm
    # only the run without a user's function went to disk
    assert len(list(cache_dir.glob("simulate-*"))) == 1


# --- value identity: what has it, what has not ---------------------------------------------------

def test_value_token_separates_what_shapes_a_program(f18):
    tok = program_cache.value_token
    assert tok((f18, jnp.zeros(9), "throttle")) == tok((f18, jnp.ones(9), "throttle"))    # values: arguments
    assert tok((f18, jnp.zeros(9), "throttle")) != tok((f18, jnp.zeros(9), "gamma"))      # options are not
    assert tok((f18, jnp.zeros(9))) != tok((f18, jnp.zeros(10)))                           # shapes
    assert tok((1.0,)) != tok((1,)) != tok((True,)) and tok((0.0,)) != tok((-0.0,))      # exact statics
    assert tok(dataclasses.replace(f18, alpha_limits=(0.0, 1.0))) != tok(f18)
    other = bmfcp.load_aircraft("f18harv_pa")
    assert tok(other) != tok(f18)
    assert tok(bmfcp.load_aircraft("f18harv")) == tok(f18)    # the same files: the same program
    for bad in (lambda t, p: 0.0, UserWind(jnp.zeros(3)), object(), UserController(jnp.asarray(1.0))):
        with pytest.raises(program_cache.NoValueIdentity):
            tok((f18, bad))


def test_dave_ml_plans_are_identified_by_their_bytes(tmp_path):
    from bmfcp.params import daveml
    src = Path(bmfcp.__file__).parent / "params" / "data" / "f16" / "F16_aero.dml"
    a = tmp_path / "a.dml"
    a.write_bytes(src.read_bytes())
    m1, m2 = daveml.load(a), daveml.load(a)
    assert program_cache.value_token(m1) == program_cache.value_token(m2)
    a.write_bytes(src.read_bytes().replace(b"</DAVEfunc>", b"<!-- edited --></DAVEfunc>"))
    assert program_cache.value_token(daveml.load(a)) != program_cache.value_token(m1)


# --- user classes, in-process and across processes -----------------------------------------------

class UserWind(eqx.Module):
    """A user's wind model (not bmfcp's): compiled the ordinary way."""
    w: jnp.ndarray

    def __call__(self, t, p):
        return self.w * jnp.sin(0.5 * t)


class UserController(Controller):
    """A user's roll damper (a subclass of bmfcp's interface, defined here)."""
    gain: jnp.ndarray

    def __call__(self, t, state, y, u_ref, dt):
        return u_ref.at[2].add(-self.gain * y["p_radps"] + 0.02), state


class UserForce(Force):
    """A user's side force built in code."""
    f: jnp.ndarray

    def wrench(self, fc):
        return Wrench(jnp.stack([0.0, self.f, 0.0]), jnp.zeros(3))


def test_an_aircraft_holding_a_user_force_is_compiled_normally(f18, f18_level_trim, cache_dir, monkeypatch):
    ac = eqx.tree_at(lambda a: a.forces, f18, ResultantForce(f18.forces.forces + (UserForce(jnp.asarray(2000.0)),),
                                                             f18.forces.labels + ("user",)))
    s0 = dict(program_cache.STATS)
    cached = bmfcp.simulate(ac, f18_level_trim, duration=1.0, dt=0.01, output_dt=0.5)
    assert program_cache.STATS["fallback"] == s0["fallback"] + 1 and not list(cache_dir.glob("simulate-*"))
    assert abs(cached["beta_rad"][-1]) > 1e-4                          # the user's force acts
    _uncached(monkeypatch)
    plain = bmfcp.simulate(ac, f18_level_trim, duration=1.0, dt=0.01, output_dt=0.5)
    np.testing.assert_array_equal(cached["beta_rad"], plain["beta_rad"])


_LAW_V1 = """
import jax.numpy as jnp
from bmfcp.motion.inputs import Controller
class Law(Controller):
    def __call__(self, t, state, y, u_ref, dt):
        return u_ref.at[2].add(+0.05), state
"""

_RUN = """
import sys, json
sys.path.insert(0, sys.argv[1])
import bmfcp, numpy as np
bmfcp.configure()                      # the cache folder from BMFCP_JAX_CACHE
from user_law import Law
ac = bmfcp.load_aircraft("f18harv")
tp = bmfcp.trim(ac, speed=80.0, altitude=1000.0)
r = bmfcp.simulate(ac, tp, duration=1.0, dt=0.02, output_dt=0.5, controller=Law())
print(json.dumps([float(x).hex() for x in np.asarray(r["phi_rad"])]))
"""


def test_a_user_controller_edited_between_two_processes(tmp_path):
    law = tmp_path / "user_law.py"
    run = lambda cache: subprocess.run([sys.executable, "-c", _RUN, str(tmp_path)], capture_output=True, text=True,
                                       env={**os.environ, "BMFCP_JAX_CACHE": cache}, timeout=600, check=True).stdout
    cache = str(tmp_path / "cache")
    law.write_text(_LAW_V1)
    first = run(cache)
    law.write_text(_LAW_V1.replace("+0.05", "-0.05"))       # the user edits the law
    second = run(cache)
    assert first != second
    phi1, phi2 = (float.fromhex(eval(x)[-1]) for x in (first, second))
    assert phi1 > 0.0 > phi2                                  # right aileron rolls one way, left the other
    assert second == run("off")                               # and exactly what no cache gives
    assert not list((tmp_path / "cache" / "exported").glob("simulate-*"))


# --- property: cached == uncached, to the bit -----------------------------------------------------

_kinds = st.sampled_from(["constant", "table", "user"])
_num = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False, width=64)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(kind=_kinds, w=st.tuples(_num(-8, 8), _num(-8, 8), _num(-3, 3)), t0=_num(0.0, 0.6),
       amp=_num(-0.05, 0.05), gain=st.one_of(st.none(), _num(0.0, 2.0)), step=st.booleans())
def test_cached_equals_uncached_bit_for_bit(f18, f18_level_trim, tmp_path_factory, monkeypatch, kind, w, t0, amp,
                                             gain, step):
    wind = {"constant": ConstantWind(jnp.asarray(w)),
            "table": ScheduledWind(jnp.asarray([0.0, 0.5, 1.0]), jnp.asarray([[0.0, 0.0, 0.0], w, w])),
            "user": UserWind(jnp.asarray(w))}[kind]
    inputs = {"aileron": Doublet(t0, 0.2, amp), "rudder": Step(t0, -amp)} if step else {"elevator_left": Doublet(t0, 0.2, amp)}
    controller = None if gain is None else UserController(jnp.asarray(gain))
    run = lambda: bmfcp.simulate(f18, f18_level_trim, duration=1.0, dt=0.01, output_dt=0.25, wind=wind,
                                 inputs=inputs, controller=controller)
    folder = tmp_path_factory.getbasetemp() / "property-cache"   # shared by the examples: programs reused
    with monkeypatch.context() as m:
        m.setattr(program_cache, "directory", lambda: folder)
        cached = run()
        program_cache.forget()                                    # as a fresh process: from the file
        loaded = run()
    with monkeypatch.context() as m:
        m.setattr(program_cache, "directory", lambda: None)
        plain = run()
    for ch in plain.channels:
        np.testing.assert_array_equal(np.asarray(cached[ch]), np.asarray(plain[ch]), err_msg=ch)
        np.testing.assert_array_equal(np.asarray(loaded[ch]), np.asarray(plain[ch]), err_msg=ch)


# --- the speed-up where it is sound: built-in aircraft, trims and runs ---------------------------

def test_trim_from_disk_is_the_compiled_call(f18, cache_dir, monkeypatch):
    s0 = dict(program_cache.STATS)
    tp = bmfcp.trim(f18, speed=85.0, gamma=-0.03, altitude=300.0)
    assert program_cache.STATS["exported"] == s0["exported"] + 1
    assert len(list(cache_dir.glob("trim-*.jaxexport"))) == 1
    with monkeypatch.context() as m:
        _uncached(m)
        ref = bmfcp.trim(f18, speed=85.0, gamma=-0.03, altitude=300.0)
    np.testing.assert_array_equal(tp.state, ref.state)
    np.testing.assert_array_equal(tp.controls, ref.controls)
    # as a fresh process: nothing in memory, the Python code must not run again
    program_cache.forget()
    monkeypatch.setattr(trim_mod, "_solve_program", _never_traced)
    monkeypatch.setattr(trim_mod, "_solve", _never_traced)
    again = bmfcp.trim(f18, speed=85.0, gamma=-0.03, altitude=300.0)
    assert program_cache.STATS["loaded"] == s0["loaded"] + 1
    np.testing.assert_array_equal(again.state, tp.state)
    # other numbers: the same program, found in memory, not recompiled
    other = bmfcp.trim(f18, speed=95.0, gamma=0.0, altitude=900.0)
    assert program_cache.STATS["loaded"] == s0["loaded"] + 1 and program_cache.STATS["exported"] == s0["exported"] + 1
    assert other.converged and other.speed == 95.0
    (prog,) = program_cache._PROGRAMS.values()
    assert prog._cache_size() == 1


def test_simulation_from_disk_is_the_compiled_call(f18, f18_level_trim, cache_dir, monkeypatch):
    run = lambda: bmfcp.simulate(f18, f18_level_trim, duration=2.0, dt=0.01, output_dt=0.1,
                                 inputs={"aileron": Step(0.5, 0.02)})
    s0 = dict(program_cache.STATS)
    first = run()
    assert program_cache.STATS["exported"] == s0["exported"] + 1
    program_cache.forget()
    with monkeypatch.context() as m:
        m.setattr(integrate, "_run_fixed_step", _never_traced)
        again = run()
    assert program_cache.STATS["loaded"] == s0["loaded"] + 1
    _uncached(monkeypatch)
    ref = run()
    for ch in ref.channels:
        np.testing.assert_array_equal(first[ch], ref[ch], err_msg=ch)
        np.testing.assert_array_equal(again[ch], ref[ch], err_msg=ch)


def test_a_preloaded_run_is_the_run_it_stands_for(f18, f18_level_trim, cache_dir, monkeypatch):
    """``api.preload_simulate`` (placeholder state and controls, in a thread) loads the program
    that a later ``simulate`` with the same arguments takes, and only that one: the call computes
    its key again. Tried: a preload made with other signal values of the same structure (the
    values are the program's arguments: the same program, which then computes the real run to the
    bit), and a preload of another program (another duration: another key, so the run loads its
    own)."""
    from bmfcp.boundary import api
    kw = dict(duration=2.0, dt=0.01, output_dt=0.1)
    run = lambda **more: bmfcp.simulate(f18, f18_level_trim, inputs={"aileron": Step(0.5, 0.02)}, **kw, **more)
    first = run()
    bmfcp.simulate(f18, f18_level_trim, duration=3.0, dt=0.01, output_dt=0.1, inputs={"aileron": Step(0.5, 0.02)})
    program_cache.forget()
    s0 = dict(program_cache.STATS)
    thread = api.preload_simulate(f18, inputs={"aileron": Step(-0.3, 0.07)}, **kw)         # other values
    assert thread is not None
    with monkeypatch.context() as m:
        m.setattr(integrate, "_run_fixed_step", _never_traced)
        m.setattr(program_cache, "_load_or_export", _never_traced)       # only the preloaded program
        again = run()
    assert program_cache.STATS["loaded"] == s0["loaded"] + 1 and not thread.is_alive()
    program_cache.forget()
    s1 = dict(program_cache.STATS)
    thread = api.preload_simulate(f18, inputs={"aileron": Step(0.5, 0.02)}, duration=3.0, dt=0.01,
                                  output_dt=0.1)                         # the 3 s run's program
    assert thread is not None
    other = run()                                                         # (2 s): its own program
    thread.join()
    assert program_cache.STATS["loaded"] == s1["loaded"] + 2
    assert len(other.time) == len(first.time) == 21
    _uncached(monkeypatch)
    ref = run()
    for ch in ref.channels:
        np.testing.assert_array_equal(again[ch], ref[ch], err_msg=ch)
        np.testing.assert_array_equal(other[ch], ref[ch], err_msg=ch)
        np.testing.assert_array_equal(first[ch], ref[ch], err_msg=ch)


def test_a_first_run_preload_compiles_the_program_the_run_would(f18, f18_level_trim, cache_dir, monkeypatch):
    """With nothing on disk, ``api.preload_simulate`` exports, writes and compiles the run in its
    thread (on a first run, beside the trim's own compilation). Tried: the run then takes that
    program without tracing anything; the program the preload wrote is the one the run writes when
    nothing was preloaded (the export from placeholder shapes is the export from the real arrays:
    the same module, operation for operation, and the same argument and result types and
    shardings; only the source locations kept for debugging differ, as they do between any two
    callers); both give, to the bit, what the ordinary compiled call gives. Without the
    function to export, a preload with nothing on disk does nothing."""
    from bmfcp.boundary import api
    kw = dict(duration=2.0, dt=0.01, output_dt=0.1)
    run = lambda: bmfcp.simulate(f18, f18_level_trim, inputs={"aileron": Step(0.5, 0.02)}, **kw)
    args, kwargs = api._run_arguments(f18, np.zeros(f18.n_states), np.zeros(f18.n_controls), 2.0, 0.01,
                                      {"aileron": Step(0.5, 0.02)}, None, None, 0.1, (), 0.0)
    assert program_cache.preload("simulate", args, kwargs) is None                 # no function, no file
    s0 = dict(program_cache.STATS)
    thread = api.preload_simulate(f18, inputs={"aileron": Step(-0.3, 0.07)}, **kw)   # other values
    assert thread is not None
    thread.join()
    assert program_cache.STATS["exported"] == s0["exported"] + 1
    (path,) = cache_dir.glob("simulate-*.jaxexport")
    preloaded = path.read_bytes()
    with monkeypatch.context() as m:
        m.setattr(integrate, "_run_fixed_step", _never_traced)
        m.setattr(program_cache, "_load_or_export", _never_traced)       # only the preloaded program
        first = run()
    path.unlink()
    program_cache.forget()
    again = run()                                                         # exports it itself
    assert program_cache.STATS["exported"] == s0["exported"] + 2
    assert _same_program(path.read_bytes(), preloaded)
    _uncached(monkeypatch)
    ref = run()
    for ch in ref.channels:
        np.testing.assert_array_equal(first[ch], ref[ch], err_msg=ch)
        np.testing.assert_array_equal(again[ch], ref[ch], err_msg=ch)


def test_damaged_file_is_written_again(f18, cache_dir):
    bmfcp.trim(f18, speed=82.0, gamma=0.0, altitude=100.0)
    (path,) = cache_dir.glob("trim-*.jaxexport")
    path.write_bytes(b"not a program")
    program_cache.forget()
    s0 = dict(program_cache.STATS)
    tp = bmfcp.trim(f18, speed=82.0, gamma=0.0, altitude=100.0)
    assert tp.converged and program_cache.STATS["exported"] == s0["exported"] + 1
    assert path.read_bytes() != b"not a program"


def test_builtin_scenarios_have_value_identity():
    """Every built-in nonlinear scenario's run is eligible for the cache (the speed-up kept)."""
    from bmfcp.boundary import api, runner
    seen = []

    class Seen(Exception):
        pass

    def spy(aircraft, c0, schedule, wind=None, controller=None, **kw):
        program_cache.program_key("simulate", (aircraft, c0, schedule, wind, controller), kw)   # raises if none
        seen.append(aircraft.name)
        raise Seen

    with pytest.MonkeyPatch.context() as m:
        m.setattr(api, "run_fixed_step_cached", spy)
        for name in ("f18-level", "carrier-landing-nonlinear", "brick-tumble"):
            with pytest.raises(Seen):
                runner.run_scenario(name, write=False)
    assert len(seen) == 3


def test_source_text_is_in_the_key(monkeypatch, f18):
    key = program_cache.program_key("trim", (f18, jnp.zeros(9)))
    monkeypatch.setattr(program_cache, "_SOURCE_HASH", ["another bmfcp"])
    assert program_cache.program_key("trim", (f18, jnp.zeros(9))) != key



def test_output_names_kept_by_value_identity(f18, cache_dir, monkeypatch):
    """The names of a model's channels (found by tracing h, 0.5 s for the F-18) are kept under
    the same rule: a fresh process reads them, an aircraft holding a user's force traces again."""
    from bmfcp.boundary import api
    monkeypatch.setattr(api, "_NAMES", {})
    names = api.output_names(f18)
    assert len(list(cache_dir.glob("output-names-*.json"))) == 1
    monkeypatch.setattr(api, "_NAMES", {})                           # as a fresh process
    with monkeypatch.context() as m:
        m.setattr("jax.eval_shape", _never_traced)
        assert api.output_names(f18) == names
    ac = eqx.tree_at(lambda a: a.forces, f18, ResultantForce(f18.forces.forces + (UserForce(jnp.asarray(1.0)),),
                                                             f18.forces.labels + ("user",)))
    assert api.output_names(ac) == names                             # (the user's force has no channels)
    assert len(list(cache_dir.glob("output-names-*.json"))) == 1     # traced, not kept


# --- the linear model's programs: the Jacobians, the output map at a state, the linear run -------

def test_linear_model_programs_from_disk_never_serve_another_model(f18pa, cache_dir, monkeypatch):
    """The Jacobians, ``outputs_at`` and the linear run, kept on disk, against the uncached calls,
    bit for bit, for things that must not share a result: two trims (other numbers: one program,
    other arguments), two state selections (other shapes), control laws whose gains differ (other
    arguments) or that track another channel (a static field: another program of the same shapes,
    the case a key that missed it would get wrong) and a wind. Read back as a fresh process would; each case
    differs from the others, so a program served for the wrong one would be seen."""
    import math

    from bmfcp.gnc.carrier_design import DEFAULT_GAINS, FAST_GAINS, make_law
    from bmfcp.motion import linearize as lin
    from bmfcp.motion.equations import outputs_at
    from bmfcp.motion.inputs import ControlSchedule
    tps = [bmfcp.trim(f18pa, speed=v, gamma=math.radians(-g), altitude=300.0) for v, g in ((80.0, 4.0), (75.0, 3.0))]
    cases = []
    for tp in tps:
        for states in (lin.PAPER_STATES, lin.PAPER_STATES[:6]):
            for gains, channel in ((DEFAULT_GAINS, "tailhook_height_m"), (FAST_GAINS, "tailhook_height_m"),
                                   (DEFAULT_GAINS, "altitude_m")):
                for wind in (ConstantWind(), ConstantWind(jnp.asarray([-5.0, 1.0, 0.5]))):
                    cases.append((tp, states, gains, channel, wind))

    def compute(tp, states, gains, channel, wind):
        lm = lin.linearize(f18pa, tp, states=states)
        h0 = float(outputs_at(f18pa, tp.state, tp.controls)["tailhook_height_m"])
        law = dataclasses.replace(make_law(f18pa, tp, h0, math.radians(4.0), tp.speed, gains), hook_channel=channel)
        ys, dx, _, _ = lin.run_linear(lm, ControlSchedule.hold(tp.controls), wind, law, duration=3.0, dt=0.02,
                                      output_dt=0.5)
        return [lm.A, lm.B, np.asarray(ys["tailhook_height_m"]), np.asarray(ys["alpha_rad"]), np.asarray(dx)]

    kept = [compute(*c) for c in cases]
    program_cache.forget()                                       # as a fresh process: from the files
    for name in ("_jacobians_program", "_jacobians_jitted", "_run_linear_program", "_run_linear_jitted"):
        monkeypatch.setattr(lin, name, _never_traced)
    loaded = [compute(*c) for c in cases]
    monkeypatch.undo()
    _uncached(monkeypatch)
    plain = [compute(*c) for c in cases]
    for k, (a, b, c) in enumerate(zip(kept, loaded, plain)):
        for x, y, z in zip(a, b, c):
            np.testing.assert_array_equal(x, z, err_msg=f"case {k}")
            np.testing.assert_array_equal(y, z, err_msg=f"case {k} from disk")
    answers = [b"".join(np.ascontiguousarray(x).tobytes() for x in p) for p in plain]
    assert len(set(answers)) == len(cases)                       # every case its own answer
