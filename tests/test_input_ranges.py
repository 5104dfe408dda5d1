"""Issue 26, part 2 (fuzzing classes 1, 2, 7, 8 and 16): every physical quantity has a range a
user can be told (``params/ranges.py``, tabulated in docs/aircraft_files.md and docs/batch.md),
and a value outside it is refused before any work: exit status 2 at the CLI, an ``InputError``
from the Python API, naming the file or flag, the field, the value and the range.

The reproducers of the issue are here as they were filed. ``no_work`` replaces every trim solve,
simulation and batch program by a stub that raises ``WorkStarted``: a case that ends with exit 2
and no ``WorkStarted`` was refused before anything was trimmed, compiled or flown. The property
tests then throw huge, tiny, negative, NaN and infinite numbers at every physical field of a
short brick scenario (``--set``) and at every dispersible name (``--disperse``): each is
refused (exit 2, named) or, flown for real, ends with exit 0 and no numpy warning.
"""
import contextlib
import io
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import bmfcp
from bmfcp.boundary import api, batch
from bmfcp.boundary.cli import main
from bmfcp.params import ranges
from bmfcp.params.errors import InputError

SCEN = Path(bmfcp.__file__).parent / "boundary" / "scenarios"
AIRCRAFT = Path(bmfcp.__file__).parent / "params" / "aircraft"
SETTINGS = dict(deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


class WorkStarted(Exception):
    """Raised by the patched trim / simulation / batch entry points."""


def _boom(*a, **k):
    raise WorkStarted("a trim, simulation or batch program started")


@contextlib.contextmanager
def no_work():
    from bmfcp.motion import integrate, linearize, trim
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(trim.program_cache, "call", _boom)          # every trim solve
        mp.setattr(trim, "trim_at_rest", _boom)
        mp.setattr(api, "run_fixed_step_cached", _boom)        # bmfcp.simulate
        mp.setattr(batch, "_batch_program", _boom)             # simulate_batch
        mp.setattr(linearize, "run_linear", _boom)
        mp.setattr(integrate, "run_fixed_step", _boom)
        yield


def cli(argv, *, work=False):
    """(exit status, stdout + stderr, RuntimeWarnings) of ``bmfcp ARGV`` in this process; without
    ``work`` every trim and run is stubbed out."""
    buf = io.StringIO()
    stub = contextlib.nullcontext() if work else no_work()
    with warnings.catch_warnings(record=True) as caught, stub, contextlib.redirect_stdout(buf), \
            contextlib.redirect_stderr(buf):
        warnings.simplefilter("always")
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as e:
            rc = e.code
    numeric = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    return rc, buf.getvalue(), numeric


def refused(rc, out, *patterns):
    assert rc == 2, out
    assert "WorkStarted" not in out and "bmfcp: failed" not in out and "Traceback" not in out, out
    for pat in patterns:
        assert re.search(pat, out, flags=re.S), (pat, out)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("ranges")
    brick = d / "brick-short.toml"       # S of the issue: brick-tumble cut to 2 s
    brick.write_text((SCEN / "brick-tumble.toml").read_text().replace("duration_s = 30.0", "duration_s = 2.0"))
    f18 = d / "f18-short.toml"
    f18.write_text((SCEN / "f18-doublet.toml").read_text().replace("duration_s = 30.0", "duration_s = 0.5"))
    return {"S": brick, "F": f18, "out": d / "out"}


# ----------------------------------------------------------------------------------------------
# class 1: huge values in trims and aircraft fields
# ----------------------------------------------------------------------------------------------

def test_trim_speed_of_1e300_is_refused():
    rc, out, _ = cli(["trim", "f18harv", "--speed-mps", "1e300"])
    refused(rc, out, r"field '--speed-mps'", r"got 1e\+300", r"4000 m/s", r"X-43A")


@pytest.mark.parametrize("setting, patterns", [
    ("initial.speed_mps=1e300", [r"f18-short\.toml", r"field 'initial\.speed_mps'", r"4000 m/s"]),
    ("aircraft.mass.mass_kg=1e300", [r"f18harv\.toml", r"field 'mass\.mass_kg'", r"got 1e\+300", r"1e\+07 kg"]),
    ("aircraft.mass.mass_kg=1e-300", [r"field 'mass\.mass_kg'", r"got 1e-300", r"1e-05"]),
    ("aircraft.forces.aero.wing_area_m2=1e300", [r"field 'forces\[1\]\.wing_area_m2'", r"10000 m\^2"]),
    ("aircraft.reference.wing_area_m2=1e300", [r"field 'reference\.wing_area_m2'", r"10000 m\^2"]),
    ("aircraft.forces.engine_left.thrust_max_n=1e300", [r"field 'forces\[2\]\.thrust_max_n'", r"1e\+08 N"]),
    ("aircraft.environment.gravity_mps2=1e12", [r"field 'environment\.gravity_mps2'", r"1 \.\. 25 m/s\^2"]),
    ("aircraft.forces.aero.span_m=1e-300", [r"field 'forces\[1\]\.span_m'", r"1 km"]),
    ("aircraft.inertia.Iyy_kgm2=1e300", [r"field 'inertia\.Iyy_kgm2'", r"1e\+13 kg m\^2"]),
    ("aircraft.points.tailhook_m=[0, 0, 1e300]", [r"field 'points\.tailhook_m\[2\]'", r"1000 m"]),
    ("aircraft.forces.aero.Cl_differential_elevator_per_rad=1e300", [r"Cl_differential_elevator_per_rad", r"1000"]),
])
def test_huge_and_tiny_file_values_are_refused(files, setting, patterns):
    for cmd in (["run", files["F"]], ["batch", files["F"], "--runs", "2"]):
        rc, out, _ = cli(cmd + ["--set", setting, "--out", files["out"]])
        refused(rc, out, r"out of range", r"allowed", *patterns)


def test_api_trim_speed_and_rates_are_refused(f18):
    with no_work():
        with pytest.raises(InputError, match=r"4000 m/s") as e:
            bmfcp.trim(f18, speed=1e300)
        assert e.value.field == "speed"
        with pytest.raises(InputError, match=r"rad/s") as e:
            bmfcp.trim(f18, speed=100.0, turn_rate=1e3)
        assert e.value.field == "turn_rate"


# ----------------------------------------------------------------------------------------------
# class 2 and 8: dispersions checked as the file's value would be
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("scenario, disperse, patterns", [
    ("S", "u_mps=1e300", [r"\|u_mps\| <= 4000 m/s"]),
    ("S", "inertia_scale=1e300", [r"principal moments"]),
    ("S", "north_m=1e300", [r"\|north_m\| <= 2e\+07 m"]),
    ("S", "airspeed_mps=1e300", [r"0 <= airspeed_mps <= 4000 m/s"]),
    ("S", "environment.gravity.g=1e300", [r"1 \.\. 25 m/s\^2"]),
    ("F", "forces.aero.wing_area=1e300", [r"10000 m\^2"]),
    ("S", "environment.gravity.g=-9.8", [r"run 0 draws -9\.8", r"1 \.\. 25 m/s\^2"]),     # the brick climbed
    ("S", "mass_kg=1e300", [r"mass_kg > 0, within 1e-05 \.\. 1e\+07 kg"]),
    ("S", "mass_kg=uniform(1e-300,1e-299)", [r"uniform.*bound 1e-300", r"1e-05"]),
    ("F", "forces.aero.wing_area=-5", [r"run 0 draws -5", r"m\^2"]),
    ("F", "forces.aero.wing_area=0", [r"run 0 draws 0", r"m\^2"]),
    ("S", "p_dps=1e5", [r"\|p_dps\| <= 3600 deg/s"]),
    ("F", "forces.engine_left.r_eng_b=1e6", [r"1000 m"]),
    ("F", "forces.aero.coefficients.Cl_dd=-1e300", [r"\|forces\.aero\.coefficients\.Cl_dd\| <= 1000"]),
])
def test_dispersions_out_of_range_are_refused(files, scenario, disperse, patterns):
    rc, out, _ = cli(["batch", files[scenario], "--runs", "2", "--disperse", disperse, "--out", files["out"]])
    refused(rc, out, r"field '--disperse'", re.escape(disperse.split("=")[0]), *patterns)


def test_a_normal_is_refused_at_its_first_bad_draw_with_its_run_index(files, f18):
    """forces.aero.span=normal(11,100): a normal's support is unbounded, so its actual draws are
    checked (docs/batch.md); the message names the first run that draws a span outside
    1 mm .. 1 km, and the run is the one the seeded per-run generator says."""
    n, seed = 20, 4
    rc, out, _ = cli(["batch", files["F"], "--runs", str(n), "--seed", str(seed), "--disperse",
                      "forces.aero.span=normal(11,100)", "--out", files["out"]])
    draws = np.array([batch.run_generator(seed, k).normal(11.0, 100.0) for k in range(n)])
    bad = np.flatnonzero(~((draws >= 1e-3) & (draws <= 1e3)))
    assert bad.size > 0                               # (seed 4: several negative spans)
    refused(rc, out, rf"draws {bad.size} of {n} values", rf"run {bad[0]} draws {draws[bad[0]]:g}",
            r"0\.001 \.\. 1000 m")
    # a narrow normal around the file's span flies (gets to the work)
    rc, out, _ = cli(["batch", files["F"], "--runs", str(n), "--disperse", "forces.aero.span=normal(11.4,0.1)",
                      "--out", files["out"]])
    assert rc == 1 and "WorkStarted" in out, out


def test_dispersed_wind_components_are_checked_as_one_wind(files, f18, f18_level_trim):
    """Each component within 200 m/s, but 150 north and 150 east make 212 m/s: refused, at the
    CLI before the trim and from simulate_batch, as bmfcp.simulate refuses such a wind."""
    rc, out, _ = cli(["batch", files["F"], "--runs", "2", "--disperse", "wind_north_mps=150", "--disperse",
                      "wind_east_mps=150", "--out", files["out"]])
    refused(rc, out, r"--disperse", r"got 212\.13", r"200 m/s")
    with no_work(), pytest.raises(InputError, match=r"200 m/s") as e:
        batch.simulate_batch(f18, [f18_level_trim, f18_level_trim], wind=[[0.0, 0.0, 0.0], [150.0, 150.0, 0.0]],
                             duration=0.1)
    assert e.value.field == "wind"


# ----------------------------------------------------------------------------------------------
# class 7: control limits
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("setting, field", [
    ("aircraft.controls.rudder.max_deg=1e6", "controls.rudder.max_deg"),
    ("aircraft.controls.throttle.max=1e9", "controls.throttle.max"),
    ("aircraft.controls.aileron.min_deg=-370", "controls.aileron.min_deg"),
    ("aircraft.controls.rudder.drives={rudder=1e300}", "controls.rudder.drives.rudder"),
])
def test_absurd_control_limits_are_refused(files, setting, field):
    rc, out, _ = cli(["run", files["F"], "--set", setting, "--out", files["out"]])
    refused(rc, out, rf"field '{re.escape(field)}'", r"out of range")


def test_an_aircraft_file_with_limits_of_370_deg_is_refused(tmp_path):
    p = tmp_path / "wild.toml"
    p.write_text('extends = "f18harv"\nname = "wild"\n[controls]\n'
                 'rudder = { min_deg = -370.0, max_deg = 370.0, trim = "yaw" }\n'
                 'aileron = { min_deg = -370.0, max_deg = 370.0, trim = "roll" }\n')
    with pytest.raises(InputError, match=r"180 deg") as e:
        bmfcp.load_aircraft(p)
    assert e.value.file == str(p) and e.value.field in ("controls.rudder.min_deg", "controls.aileron.min_deg")
    rc, out, _ = cli(["trim", p, "--speed-mps", "100"])
    refused(rc, out, r"wild\.toml", r"min_deg", r"half a turn")


# ----------------------------------------------------------------------------------------------
# class 16: the API refuses what the CLI refuses, with the same checks
# ----------------------------------------------------------------------------------------------

def test_the_api_refuses_controls_outside_their_limits(f18, f18_level_trim):
    tp = f18_level_trim
    with no_work():
        with pytest.raises(InputError, match=r"0 \.\. 1 \(the aircraft's throttle limits\)") as e:
            bmfcp.simulate(f18, tp, 0.1, inputs={"throttle": 5.0})
        assert e.value.field == "inputs.throttle" and e.value.value == 5.0
        with pytest.raises(InputError, match=r"-24 \.\. 10\.5 deg") as e:
            bmfcp.simulate(f18, tp.state, 0.1, controls=[1e6] * 5)
        assert e.value.field == "controls.elevator_left"
        from bmfcp.motion.inputs import Doublet
        with pytest.raises(InputError, match=r"rudder limits") as e:        # trim + 1 rad of doublet
            bmfcp.simulate(f18, tp, 0.1, inputs={"rudder": Doublet(0.0, 0.05, 1.0)})
        assert e.value.field == "inputs.rudder"
        with pytest.raises(WorkStarted):                                     # within the limits: flown
            bmfcp.simulate(f18, tp, 0.1, inputs={"throttle": 0.5, "rudder": Doublet(0.0, 0.05, 0.1)})


def test_the_api_refuses_states_no_flight_has(f18, f18_level_trim):
    c = np.asarray(f18_level_trim.state, dtype=float)
    u = f18_level_trim.controls
    with no_work():
        for k, value, field, pat in ((7, 1e300, "initial.u", r"4000 m/s"), (11, -1e3, "initial.q", r"rad/s"),
                                     (0, 1e12, "initial.north", r"2e\+07 m")):
            bad = c.copy()
            bad[k] = value
            with pytest.raises(InputError, match=pat) as e:
                bmfcp.simulate(f18, bad, 0.1, controls=u)
            assert e.value.field == field
        bad = c.copy()
        bad[3:7] = 0.0
        with pytest.raises(InputError, match="quaternion") as e:
            bmfcp.simulate(f18, bad, 0.1, controls=u)
        with pytest.raises(InputError, match=r"4000 m/s") as e:               # the batch's initials too
            batch.simulate_batch(f18, np.stack([c, np.r_[c[:7], 1e300, c[8:]]]), controls=u, duration=0.1)
        assert e.value.field == "initials[1].u"


@pytest.mark.parametrize("params, field, why", [
    ({"mass": [-1.0]}, "params.mass", ranges.MASS_KG.why),
    ({"forces.aero.wing_area": [-5.0]}, "params.forces.aero.wing_area", ranges.AREA_M2.why),
    ({"environment.gravity.g": [9.8, -9.8]}, "params.environment.gravity.g", ranges.GRAVITY_MPS2.why),
    ({"inertia_scale": [1.0, 1e300]}, "params.inertia_scale", ranges.INERTIA_KGM2.why),
    ({"inertia_b": [-np.eye(3)]}, "params.inertia_b", "positive definite"),
    ({"forces.aero.coefficients.delta_CD": [0.1, 1e4]}, "params.forces.aero.coefficients.delta_CD",
     ranges.COEFFICIENT.why),
])
def test_simulate_batch_checks_its_parameters_as_the_cli_does(f18, f18_level_trim, params, field, why):
    with no_work():
        with pytest.raises(InputError) as e:
            batch.simulate_batch(f18, [f18_level_trim], params=params, duration=0.1)
    assert e.value.field == field and why in str(e.value)
    run = len(next(iter(params.values()))) - 1
    assert f"run {run} would fly" in str(e.value)


def test_both_edges_give_the_same_range(files, f18, f18_level_trim):
    """``--disperse mass_kg=...`` and ``simulate_batch(params={"mass_kg": ...})`` call the same
    check (batch.check_parameter_values / parameter_ok): the same range, the same reason."""
    rc, out, _ = cli(["batch", files["F"], "--runs", "2", "--disperse", "mass_kg=-1", "--out", files["out"]])
    refused(rc, out)
    with no_work(), pytest.raises(InputError) as e:
        batch.simulate_batch(f18, [f18_level_trim], params={"mass_kg": [-1.0]}, duration=0.1)
    assert e.value.allowed in out
    assert e.value.allowed == ranges.MASS_KG.allowed("mass_kg")


def test_a_leaf_without_a_declared_range_keeps_its_sign_and_scale(f18):
    """The fallback of docs/batch.md for a leaf with no declared range: within a factor of 1000
    of the aircraft's value, of its sign; a leaf whose value is 0 gives no scale and cannot be
    dispersed. The water's kinematic viscosity (1.19e-6 m^2/s) and level (0 m) have none."""
    nu = float(f18.environment.water.kinematic_viscosity)
    ok, allowed = batch.parameter_ok(f18, batch.resolve_parameter(f18, "environment.water.kinematic_viscosity"))
    assert list(ok(np.array([nu, 10 * nu, nu / 999, 1001 * nu, -nu, 0.0]))) == [True, True, True, False, False, False]
    assert "factor of 1000" in allowed
    ok, allowed = batch.parameter_ok(f18, batch.resolve_parameter(f18, "environment.water.level_m"))
    assert float(f18.environment.water.level_m) == 0.0 and not ok(np.array([0.0, 1.0])).any()
    assert "no scale" in allowed


# ----------------------------------------------------------------------------------------------
# the table is documented (that every built-in file lies inside the ranges is checked where the
# files are: tests/test_loaders.py loads and trims every built-in aircraft, and
# tests/test_cli_contract.py test_every_builtin_scenario_passes_the_checks gets every built-in
# scenario to its trim or run)
# ----------------------------------------------------------------------------------------------

def test_the_ranges_are_documented():
    docs = Path(__file__).parents[1] / "docs"
    table = (docs / "aircraft_files.md").read_text()
    num = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"
    pairs = {(float(a), float(b)) for a, b in re.findall(rf"({num}) \.\. ({num})", table)}
    for r in (ranges.MASS_KG, ranges.INERTIA_KGM2, ranges.AREA_M2, ranges.LENGTH_M, ranges.THRUST_N, ranges.POWER_W,
              ranges.GRAVITY_MPS2, ranges.MAC_FRACTION, ranges.WATER_DENSITY_KGM3):
        assert (r.lo, r.hi) in pairs, r
    bounds = {float(x) for x in re.findall(rf"\|\w+\\?\| <= ({num})", table)}     # |x| <= hi (| escaped in tables)
    for r in (ranges.SPEED_MPS, ranges.RATE_DPS, ranges.POSITION_M, ranges.COEFFICIENT, ranges.BODY_POSITION_M,
              ranges.MIXER_GAIN):
        assert r.hi in bounds, r
    leaves = (docs / "batch.md").read_text()
    for name in ranges.LEAF_RANGES:
        assert f"`{name}" in leaves, name


# ----------------------------------------------------------------------------------------------
# property tests: any value of any physical field is refused (exit 2, named) or flies (exit 0)
# ----------------------------------------------------------------------------------------------

EXTREME = st.sampled_from([1e300, -1e300, 1e-300, -1e-300, math.nan, math.inf, -math.inf, 0.0, -1.0, 1e6, -1e6,
                           1e7, 1e-5, 25.0, 1.0, 3999.0, 62.0, 2e7]) | st.floats(allow_nan=True, allow_infinity=True)

# the brick scenario's physical fields (--set PATH) -> is the value v flyable? (docs/aircraft_files.md "Ranges")
ALT = (-5000.0, 86000.0)                 # the U.S. 1976 atmosphere's range
BRICK_FIELDS = {
    "aircraft.mass.mass_kg": lambda v: 1e-5 <= v <= 1e7,
    "aircraft.environment.gravity_mps2": lambda v: 1.0 <= v <= 25.0,
    "initial.position_m[0]": lambda v: abs(v) <= 2e7,
    "initial.position_m[1]": lambda v: abs(v) <= 2e7,
    "initial.position_m[2]": lambda v: ALT[0] <= -v <= ALT[1],
    "initial.velocity_body_mps[0]": lambda v: abs(v) <= 4000.0,
    "initial.velocity_body_mps[2]": lambda v: abs(v) <= 4000.0,
    "initial.rates_dps[0]": lambda v: abs(v) <= 3600.0,
    "initial.rates_dps[2]": lambda v: abs(v) <= 3600.0,
    "initial.euler_deg[1]": lambda v: abs(v) <= 90.0,
    "aircraft.inertia.Ixz_kgm2": lambda v: _brick_inertia_ok(v),
}


def _brick_inertia_ok(ixz):
    """The rule of docs/aircraft_files.md for the brick's tensor with this Ixz: |Ixz| <= 1e13, the
    tensor positive definite, its principal moments within 1e-12 .. 1e13 kg m^2 and obeying the
    triangle inequality."""
    ixx, iyy, izz = 0.0025682174740883053, 0.008421011037627346, 0.009754655939231735   # brick.toml
    if not abs(ixz) <= 1e13:
        return False
    e = np.linalg.eigvalsh(np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]]))
    return bool(e[0] > 0 and e[0] + e[1] >= e[2] * (1 - 1e-9) and e[0] >= 1e-12 and e[2] <= 1e13)
# dispersible names of the brick -> is the constant v flyable?
BRICK_DISPERSIONS = {
    "mass_kg": lambda v: 1e-5 <= v <= 1e7,
    "environment.gravity.g": lambda v: 1.0 <= v <= 25.0,
    "north_m": lambda v: abs(v) <= 2e7,
    "altitude_m": lambda v: ALT[0] <= v <= ALT[1],
    "u_mps": lambda v: abs(v) <= 4000.0,
    "airspeed_mps": lambda v: 0.0 <= v <= 4000.0,
    "q_dps": lambda v: abs(v) <= 3600.0,
    "theta_deg": lambda v: abs(v) <= 90.0,
    "environment.atmosphere.delta_temperature": lambda v: abs(v) <= 80.0,
    "environment.water.density": lambda v: 900.0 <= v <= 1100.0,
}


def _flies(files, argv):
    """Fly ``argv`` for real (a 2 s brick batch of 2 runs: one compiled program for every value):
    exit 0 and no numpy RuntimeWarning."""
    rc, out, numeric = cli(argv, work=True)
    assert rc == 0, out
    assert not numeric, [str(w.message) for w in numeric]


@settings(max_examples=30, **SETTINGS)
@given(path=st.sampled_from(sorted(BRICK_FIELDS)), value=EXTREME)
def test_any_set_value_is_refused_or_flies(files, path, value):
    text = f"{path}={value!r}"
    argv = ["batch", files["S"], "--runs", "2", "--set", text, "--out", files["out"]]
    rc, out, numeric = cli(argv)
    ok = math.isfinite(value) and BRICK_FIELDS[path](value)
    if not ok:
        event("refused")
        refused(rc, out, r"--set|\.toml")
        assert not numeric, [str(w.message) for w in numeric]
        return
    event("flown")
    assert rc == 1 and "WorkStarted" in out, out              # every check passed: to the work
    _flies(files, argv)


@settings(max_examples=30, **SETTINGS)
@given(name=st.sampled_from(sorted(BRICK_DISPERSIONS)), value=EXTREME, form=st.sampled_from(["const", "uniform",
                                                                                              "normal"]))
def test_any_dispersion_is_refused_or_flies(files, name, value, form):
    ok_value = BRICK_DISPERSIONS[name]
    if form == "const":
        text, ok = f"{name}={value!r}", math.isfinite(value) and ok_value(value)
    elif form == "uniform":       # from the file's neighbourhood to the value: both ends checked
        lo, hi = sorted((0.5 * value, value)) if math.isfinite(value) else (value, value)
        text, ok = f"{name}=uniform({lo!r},{hi!r})", math.isfinite(value) and ok_value(lo) and ok_value(hi)
    else:                         # a normal: its draws are checked (both runs, seed 0)
        std = abs(value) * 0.01 if math.isfinite(value) else 1.0
        text = f"{name}=normal({value!r},{std!r})"
        draws = [batch.run_generator(0, k).normal(value, std) for k in range(2)] if math.isfinite(value) else []
        ok = math.isfinite(value) and all(ok_value(x) for x in draws)
    argv = ["batch", files["S"], "--runs", "2", "--seed", "0", "--disperse", text, "--out", files["out"]]
    rc, out, numeric = cli(argv)
    if not ok:
        event("refused")
        refused(rc, out, r"field '--disperse'")
        assert not numeric, [str(w.message) for w in numeric]
        return
    event("flown")
    assert rc == 1 and "WorkStarted" in out, out
    _flies(files, argv)
