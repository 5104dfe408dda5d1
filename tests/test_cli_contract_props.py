"""Property-based tests of the CLI contract (issue 11): whatever a scenario file or a command
line holds, the CLI either refuses it with exit status 2 and a message naming the file or flag,
or (for good input) gets to the trim / simulation, which these tests replace by a stub that
raises ``WorkStarted``: so every example is decided before any long work, and none reaches the
catch-all ``bmfcp: failed: <Exception>``. Where an independent statement of the rules is short
(trim flags, batch seed/runs, dispersions, FlightGear options), the test also checks that
exactly the input the rules allow gets through.
"""
import contextlib
import io
import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import bmfcp
from bmfcp.boundary import api, batch
from bmfcp.boundary.cli import main
from bmfcp.params.errors import InputError

SCEN = Path(bmfcp.__file__).parent / "boundary" / "scenarios"
BASES = {
    "doublet": (SCEN / "f18-doublet.toml").read_text().replace("duration_s = 30.0", "duration_s = 0.5"),
    "state": (SCEN / "brick-tumble.toml").read_text().replace("duration_s = 30.0", "duration_s = 0.5"),
    "rest": (SCEN / "seaplane-takeoff.toml").read_text(),
}
for k, v in list(BASES.items()):
    BASES[k] = tomllib.loads(v)
BASES["doublet"]["wind"] = {"kind": "table", "times_s": [0.0, 1.0], "north_mps": [0.0, 2.0],
                            "east_mps": [0.0, 0.0], "down_mps": [0.0, 0.5]}
BASES["doublet"]["events"] = [{"channel": "altitude_m", "op": "<", "value": 0.0}]
SETTINGS = dict(deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


class WorkStarted(Exception):
    pass


def _boom(*a, **k):
    raise WorkStarted("work started")


@contextlib.contextmanager
def no_work():
    from bmfcp.motion import integrate, linearize, trim
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(trim.program_cache, "call", _boom)
        mp.setattr(api, "run_fixed_step_cached", _boom)
        mp.setattr(batch, "_batch_program", _boom)
        mp.setattr(linearize, "run_linear", _boom)
        mp.setattr(integrate, "run_fixed_step", _boom)
        quiet_helpers(mp)
        yield


def quiet_helpers(mp):
    """No work in the background either. ``bmfcp run`` starts compiling the run's program in a
    thread before its trim (``runner.preload_programs``): a compilation per program (a mutated
    duration is another program; 10-160 s each measured for these bases) that decides nothing, as
    a preload never fails (``api.preload_simulate`` catches everything): here it has nothing to
    do, as without a cache folder. And no plotting process is started for a figure that no run
    will draw (``PlotWorker``: a process per command)."""
    from bmfcp.motion import program_cache
    mp.setattr(program_cache, "preload", lambda *a, **k: None)
    mp.setenv("BMFCP_PLOT_WORKER", "off")


def cli(argv):
    """(exit status, stdout + stderr) of ``bmfcp ARGV`` run in this process, no work allowed."""
    buf = io.StringIO()
    with no_work(), contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as e:       # argparse's errors: exit 2 with a usage line
            rc = e.code
    return rc, buf.getvalue()


def decided(rc, out):
    """'refused' (exit 2, an InputError message), 'work' (got to the stubbed trim/run) or fail."""
    if "WorkStarted" in out:
        return "work"
    assert rc == 2, out
    assert "bmfcp: failed" not in out and "Traceback" not in out, out
    return "refused"


# ----------------------------------------------------------------------------------------------
# a minimal TOML writer (inline tables only: enough for any dict of TOML values)
# ----------------------------------------------------------------------------------------------

def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_doc(d: dict) -> str:
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in d.items())


def test_toml_writer_round_trips():
    for d in BASES.values():
        assert tomllib.loads(toml_doc(d)) == d


FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e-9, -1.0, 1.0, 1e300,
                                                                                    -1e308, 90.0, 1e6, 0.5]))
SCALARS = st.one_of(FLOATS, st.integers(-2**63, 2**63 - 1), st.text(max_size=8), st.booleans())
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.text(max_size=5), inner, max_size=3)),
                      max_leaves=6)


def _paths(d, prefix=()):
    """Every key path in a scenario dict (tables, array-of-table items and leaves)."""
    out = []
    if isinstance(d, dict):
        for k, v in d.items():
            out.append(prefix + (k,))
            out += _paths(v, prefix + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            if isinstance(v, (dict, list)):
                out += _paths(v, prefix + (i,))
    return out


def _parent(d, path):
    for seg in path[:-1]:
        d = d[seg]
    return d


@st.composite
def mutated_scenarios(draw):
    base = json.loads(json.dumps(BASES[draw(st.sampled_from(sorted(BASES)))]))   # a deep copy
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(base)
        path = draw(st.sampled_from(paths))
        parent = _parent(base, path)
        op = draw(st.sampled_from(["replace", "replace", "nudge", "nudge", "delete", "add"]))
        old = parent[path[-1]]
        if op == "nudge" and isinstance(old, (int, float)) and not isinstance(old, bool):
            parent[path[-1]] = float(old) * draw(st.floats(-3.0, 3.0)) + draw(st.sampled_from([0.0, 0.0, 1e-3, -1.0]))
        elif op in ("replace", "nudge"):
            parent[path[-1]] = draw(VALUES)
        elif op == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif op == "add" and isinstance(parent.get(path[-1]) if isinstance(parent, dict) else None, dict):
            parent[path[-1]][draw(st.text(min_size=1, max_size=6))] = draw(SCALARS)
    return base


@settings(max_examples=300, **SETTINGS)
@given(sc=mutated_scenarios())
def test_scenario_loader_never_fails_uncaught(tmp_path, sc):
    """A mutated scenario file is refused (exit 2, the file named) or gets to the trim / run."""
    p = tmp_path / "sc.toml"
    p.write_text(toml_doc(sc))
    rc, out = cli(["run", p, "--out", tmp_path / "o"])
    outcome = decided(rc, out)
    event(outcome)
    if outcome == "refused":
        assert str(p) in out, out


@settings(max_examples=150, **SETTINGS)
@given(sc=mutated_scenarios())
def test_scenario_loader_in_the_api_raises_input_error_only(tmp_path, sc):
    from bmfcp.boundary.scenario import load_scenario
    p = tmp_path / "sc.toml"
    p.write_text(toml_doc(sc))
    try:
        s = load_scenario(p)
    except InputError as e:
        assert str(p) in str(e)
        return
    assert s.dt <= s.duration and s.output_dt <= s.duration
    k = round(s.output_dt / s.dt)
    assert k >= 1 and abs(k * s.dt - s.output_dt) <= 1e-9 * max(1.0, s.output_dt)


# ----------------------------------------------------------------------------------------------
# the command line's options, against a short statement of the rules
# ----------------------------------------------------------------------------------------------

NUM = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                st.sampled_from([0.0, -0.0, 90.0, -90.0, 89.999, 360.0, 360.0001, -5000.0, 86000.0, 86000.1, 1.0, 1e-300]))


def trim_flags_ok(speed, gamma, alt, heading, bank, throttle):
    vals = [v for v in (speed, gamma, alt, heading, bank, throttle) if v is not None]
    if not all(math.isfinite(v) for v in vals):
        return False
    return (0 < speed <= 4000.0 and abs(math.radians(gamma)) <= math.pi / 2 and abs(math.radians(heading)) <= 2 * math.pi
            and (bank is None or abs(math.radians(bank)) < math.pi / 2)
            and (throttle is None or 0 <= throttle <= 1) and -5000.0 <= alt <= 86000.0)


@settings(max_examples=120, **SETTINGS)
@given(speed=NUM, gamma=NUM, alt=NUM, heading=NUM, bank=st.none() | NUM, throttle=st.none() | NUM,
       sub=st.sampled_from(["trim", "linearize"]))
def test_trim_flags(speed, gamma, alt, heading, bank, throttle, sub):
    # (FLAG=VALUE: argparse takes "-1e-38" after a flag for another flag, not a negative number)
    argv = [sub, "f18harv", f"--speed-mps={speed!r}", f"--gamma-deg={gamma!r}", f"--altitude-m={alt!r}",
            f"--heading-deg={heading!r}"]
    if sub == "trim":
        argv += ([] if bank is None else [f"--bank-deg={bank!r}"]) + \
                ([] if throttle is None else [f"--throttle={throttle!r}"])
    else:
        bank = throttle = None
    rc, out = cli(argv)
    outcome = decided(rc, out)
    assert (outcome == "work") == trim_flags_ok(speed, gamma, alt, heading, bank, throttle), out
    if outcome == "refused":
        assert any(f in out for f in ("--speed-mps", "--gamma-deg", "--altitude-m", "--heading-deg", "--bank-deg",
                                      "--throttle")), out


SET_PATHS = st.one_of(
    st.sampled_from(["duration_s", "dt_s", "output_dt_s", "initial.speed_mps", "initial.altitude_m", "initial.type",
                     "inputs[0].amplitude_deg", "inputs[7].amplitude_deg", "events[0].value", "wind.north_mps",
                     "aircraft.mass.mass_kg", "aircraft.forces.aero.type", "aircraft.no_such_table.x", "no_such_key",
                     "initial", "aircraft", "aircraft.mass", "a..b", "x[", "[0]", "", "name"]),
    st.text(max_size=12))
SET_VALUES = st.one_of(st.sampled_from(["31.5", "-3", "0", "nan", "inf", "1e309", '"text"', "[1, 2]", "true", "{a = 1}",
                                        "", "=", "0x10", "1_000", "2026-12-15"]), st.text(max_size=8))


@settings(max_examples=150, **SETTINGS)
@given(cmd=st.sampled_from(["run", "batch"]), sets=st.lists(st.tuples(SET_PATHS, SET_VALUES), min_size=1, max_size=3))
def test_set_never_fails_uncaught(short_scenario, tmp_path, cmd, sets):
    """``--set PATH=VALUE`` (run and batch), any path and value: refused (exit 2, naming --set or
    the file) or the work starts."""
    argv = [cmd, short_scenario, "--out", tmp_path / "o"] + (["--runs", "2"] if cmd == "batch" else [])
    for path, value in sets:
        argv.append(f"--set={path}={value}")
    rc, out = cli(argv)
    outcome = decided(rc, out)
    event(f"{cmd}: {outcome}")
    if outcome == "refused":
        assert "--set" in out or str(short_scenario) in out or ".toml" in out, out


_F18_MOMENTS = np.linalg.eigvalsh(np.asarray(bmfcp.load_aircraft("f18harv").inertia_b))
DISPERSIBLE = {   # name -> is the constant value v flyable? (f18harv; its limits from the file; the
    # quantities' ranges of docs/aircraft_files.md: mass 1e-5 .. 1e7 kg, principal moments
    # 1e-12 .. 1e13 kg m^2, speeds up to 4000 m/s, rates up to 3600 deg/s)
    "mass_kg": lambda v: 1e-5 <= v <= 1e7,
    "inertia_scale": lambda v: v > 0 and 1e-12 <= v * _F18_MOMENTS[0] and v * _F18_MOMENTS[-1] <= 1e13,
    "throttle": lambda v: 0 <= v <= 1,
    "elevator_left_deg": lambda v: math.radians(-24.0) <= math.radians(v) <= math.radians(10.5),
    "theta_deg": lambda v: abs(v) <= 90,
    "phi_deg": lambda v: abs(v) <= 360,
    "beta_deg": lambda v: abs(v) <= 90,
    "alpha_deg": lambda v: abs(v) <= 180,
    "airspeed_mps": lambda v: 0 <= v <= 4000,
    "wind_east_mps": lambda v: abs(v) <= 200,
    "altitude_m": lambda v: -5000 <= v <= 86000,
    "q_dps": lambda v: abs(v) <= 3600,
}


@pytest.fixture(scope="module")
def short_scenario(tmp_path_factory):
    p = tmp_path_factory.mktemp("batch") / "short.toml"
    p.write_text((SCEN / "f18-doublet.toml").read_text().replace("duration_s = 30.0", "duration_s = 0.5"))
    return p


@settings(max_examples=120, **SETTINGS)
@given(runs=st.one_of(st.integers(-3, 12), st.integers(-10, 10**13)), seed=st.integers(-10, 2**70),
       name=st.sampled_from(sorted(DISPERSIBLE)),
       value=st.one_of(st.floats(-1e6, 1e6), st.sampled_from([0.0, -1.0, 1.0, 5.0, 1e300, -1e300, 0.5, 90.0]))
       | st.none())
def test_batch_options(short_scenario, f18, tmp_path, monkeypatch, runs, seed, name, value):
    # A 256 MiB machine (its output limit, a quarter: some 5,000 runs of this scenario): the rule
    # checked (work exactly when the runs fit, whatever the limit) is the same, and both sides of
    # the limit are still drawn. At this machine's 23 GiB (millions of runs fit) an example of a
    # million runs spent 90-115 s drawing its runs' seeds and dispersions (batch.draw_values, a
    # generator per run) before it got to the stubbed batch program.
    monkeypatch.setattr(api, "physical_memory_bytes", lambda: 2**28)
    argv = ["batch", short_scenario, f"--runs={runs}", f"--seed={seed}", "--out", tmp_path / "o"]
    if value is not None:
        argv.append(f"--disperse={name}={value!r}")
    rc, out = cli(argv)
    outcome = decided(rc, out)
    names = api.output_names(f18, data_range=True)      # what the batch checks (f18: f18harv)
    limit = api.memory_limit_bytes()
    fits = limit is None or max(runs, 1) * 11 * len(names) * 8 <= limit
    ok = runs >= 1 and 0 <= seed <= 2**63 - 1 and fits and (value is None or DISPERSIBLE[name](value))
    assert (outcome == "work") == ok, out


OUT_KINDS = ["fresh", "file", "under_file", "dev_null", "existing_dir"]


@settings(max_examples=80, **SETTINGS)
@given(out_kind=st.sampled_from(OUT_KINDS),
       fg=st.one_of(st.none(), st.sampled_from(["127.0.0.1:5500", "localhost", "127.0.0.1:", ":5500", "127.0.0.1:0",
                                                "127.0.0.1:70000", "no-such-host.invalid:5500", "[::1]:5500"])),
       lat=st.none() | NUM, lon=st.none() | NUM, rate=st.none() | NUM, realtime=st.booleans())
def test_run_options(short_scenario, tmp_path_factory, out_kind, fg, lat, lon, rate, realtime):
    tmp = tmp_path_factory.mktemp("run")
    f = tmp / "a_file"
    f.write_text("x")
    out = {"fresh": tmp / "new" / "o", "file": f, "under_file": f / "o", "dev_null": Path("/dev/null/o"),
           "existing_dir": tmp}[out_kind]
    argv = ["run", short_scenario, "--out", out]
    for flag, v in (("--flightgear", fg), ("--origin-lat-deg", lat), ("--origin-lon-deg", lon), ("--fg-rate-hz", rate)):
        if v is not None:
            argv.append(f"{flag}={v if isinstance(v, str) else repr(v)}")
    if realtime:
        argv.append("--realtime")
    rc, text = cli(argv)
    outcome = decided(rc, text)
    fg_ok = fg in ("127.0.0.1:5500", ":5500")
    options_ok = (fg is None and lat is None and lon is None and rate is None and not realtime) or (
        fg_ok and (lat is None or (math.isfinite(lat) and abs(lat) <= 90))
        and (lon is None or (math.isfinite(lon) and abs(lon) <= 180))
        and (rate is None or (math.isfinite(rate) and 0 < rate <= 1000)))
    ok = options_ok and out_kind in ("fresh", "existing_dir")
    assert (outcome == "work") == ok, (argv, text)


# ----------------------------------------------------------------------------------------------
# the Python API: wrong types and magnitudes are InputErrors, before any work
# ----------------------------------------------------------------------------------------------

ANY = st.one_of(st.none(), st.text(max_size=4), st.booleans(), NUM, st.lists(NUM, max_size=3),
                st.integers(-10**30, 10**30), st.just(np.float32(80.0)), st.just(np.array([1.0, 2.0])))


@settings(max_examples=120, **SETTINGS)
@given(speed=ANY, gamma=ANY, altitude=ANY)
def test_api_trim_any_argument(f18, speed, gamma, altitude):
    with no_work():
        try:
            bmfcp.trim(f18, speed=speed, gamma=gamma, altitude=altitude)
        except InputError as e:
            assert "field '" in str(e)
        except WorkStarted:
            pass


@settings(max_examples=80, **SETTINGS)
@given(duration=ANY, dt=ANY, output_dt=ANY | st.none())
def test_api_simulate_any_timing(f18, f18_level_trim, duration, dt, output_dt):
    with no_work():
        try:
            bmfcp.simulate(f18, f18_level_trim, duration=duration, dt=dt, output_dt=output_dt)
        except InputError as e:
            assert "field '" in str(e)
        except WorkStarted:
            pass
