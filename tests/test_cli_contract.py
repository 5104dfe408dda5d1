"""The CLI contract (issue 11, items 3 and 7): bad input exits 2 with a message that names the
field, the value and what is allowed, decided before any trim or simulation starts; never the
catch-all ``bmfcp: failed: <Exception>``. The Python API refuses the same with an InputError.

The ``no_work`` fixture makes every trim solve, simulation and batch program raise, so a case
that passes here was refused before any long work began.
"""
import math
import re
from pathlib import Path

import numpy as np
import pytest

import bmfcp
from bmfcp.boundary import api, batch, runner
from bmfcp.boundary.cli import main
from bmfcp.environment.atmosphere import (StandardAtmosphere1976, StevensLewisAtmosphere, altitude_range)
from bmfcp.params.errors import InputError
from test_cli_contract_props import quiet_helpers

SCEN = Path(bmfcp.__file__).parent / "boundary" / "scenarios"
DOUBLET = (SCEN / "f18-doublet.toml").read_text()
SHORT = DOUBLET.replace("duration_s = 30.0", "duration_s = 0.5")
STATE = (SCEN / "brick-tumble.toml").read_text().replace("duration_s = 30.0", "duration_s = 0.5")


class WorkStarted(Exception):
    """Raised by the patched trim / simulation / batch entry points."""


def _boom(*a, **k):
    raise WorkStarted("a trim, simulation or batch program started")


@pytest.fixture
def no_work(monkeypatch):
    from bmfcp.motion import integrate, linearize, trim
    # imported here, before the patches: a module first imported while they are active would
    # keep _boom under its own name for the rest of the session (it did: linear_runner)
    from bmfcp.boundary import linear_runner
    monkeypatch.setattr(trim.program_cache, "call", _boom)          # every trim solve
    monkeypatch.setattr(api, "run_fixed_step_cached", _boom)        # bmfcp.simulate
    monkeypatch.setattr(batch, "_batch_program", _boom)             # simulate_batch
    monkeypatch.setattr(linearize, "run_linear", _boom)
    monkeypatch.setattr(linear_runner, "run_linear", _boom)
    monkeypatch.setattr(integrate, "run_fixed_step", _boom)
    quiet_helpers(monkeypatch)       # nor a preload compiling in the background (its doc)


def run_cli(argv, capsys):
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as e:          # argparse's own errors (exit 2, usage message)
        rc = e.code
    cap = capsys.readouterr()
    return rc, cap.out + cap.err


def write(tmp_path, text, name="sc.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def expect_2(rc, out, *patterns):
    assert rc == 2, out
    assert "bmfcp: failed" not in out and "Traceback" not in out, out
    for pat in patterns:
        assert re.search(pat, out, flags=re.S), (pat, out)


# ----------------------------------------------------------------------------------------------
# item 3: trim arguments, altitude range, plot channels, --out, --flightgear
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("argv,patterns", [
    (["--speed-mps", "0"], [r"'--speed-mps'", r"got 0\.0", r"> 0 m/s"]),
    (["--speed-mps", "-5"], [r"'--speed-mps'", r"-5", r"> 0 m/s"]),
    (["--speed-mps", "80", "--bank-deg", "90"], [r"'--bank-deg'", r"got 90", r"< 90 deg"]),
    (["--speed-mps", "80", "--bank-deg", "-135"], [r"'--bank-deg'", r"-135", r"< 90 deg"]),
    (["--speed-mps", "80", "--gamma-deg", "95"], [r"'--gamma-deg'", r"95", r"<= 90 deg"]),
    (["--speed-mps", "80", "--heading-deg", "1e300"], [r"'--heading-deg'", r"1e\+300", r"<= 360 deg"]),
    (["--speed-mps", "80", "--altitude-m", "1e6"], [r"'--altitude-m'", r"1000000", r"-5000 \.\. 86000 m",
                                                     r"1976 U\.S\. Standard Atmosphere"]),
    (["--speed-mps", "80", "--altitude-m", "-6000"], [r"'--altitude-m'", r"-6000", r"-5000 \.\. 86000 m"]),
    (["--speed-mps", "80", "--throttle", "1.5"], [r"'--throttle'", r"1\.5", r"0 ?\.\. ?1"]),
])
def test_trim_flags_exit_2_before_the_trim(no_work, capsys, argv, patterns):
    expect_2(*run_cli(["trim", "f18harv"] + argv, capsys), *patterns)


@pytest.mark.parametrize("sub", ["trim", "linearize"])
def test_empty_or_directory_aircraft_exit_2(no_work, capsys, tmp_path, sub):
    expect_2(*run_cli([sub, "", "--speed-mps", "80"], capsys), r"'AIRCRAFT'", r"empty")
    expect_2(*run_cli([sub, str(tmp_path), "--speed-mps", "80"], capsys), r"'AIRCRAFT'", r"directory",
             re.escape(str(tmp_path)))


def test_linearize_names_checked_before_the_trim(no_work, capsys):
    base = ["linearize", "f18harv", "--speed-mps", "80", "--altitude-m", "1000"]
    expect_2(*run_cli(base + ["--states", "u", "u"], capsys), r"'--states'", r"named twice", r"'u'")
    expect_2(*run_cli(base + ["--states", "u", "zz"], capsys), r"'--states'", r"unknown state.*'zz'", r"theta")
    expect_2(*run_cli(base + ["--inputs", "aileron", "aileron"], capsys), r"'--inputs'", r"named twice")
    expect_2(*run_cli(base[:3] + ["0"], capsys), r"'--speed-mps'")


def test_altitude_range_comes_from_the_atmosphere_models():
    """US 1976: -5 km .. 86 km (NOAA-S/T 76-1562); past its top layer the model has no air."""
    assert StandardAtmosphere1976.ALTITUDE_RANGE_M == (-5000.0, 86000.0)
    atm = StandardAtmosphere1976()
    for z in (-5000.0, 0.0, 86000.0):
        s = atm(z)
        assert all(np.isfinite(float(x)) and float(x) > 0 for x in (s.temperature, s.pressure, s.density))
    assert not np.isfinite(float(atm(1e6).density))      # what the old trim met: "residual norm nan"
    assert StevensLewisAtmosphere.ALTITUDE_RANGE_M == pytest.approx((0.0, 50000 * 0.3048))
    ac = bmfcp.load_aircraft("f18harv")
    assert altitude_range(ac)[:2] == (-5000.0, 86000.0)
    # an aircraft with a force model on the book's air data: the intersection
    import equinox as eqx
    f16 = bmfcp.load_aircraft("f16")
    i = [k for k, f in enumerate(f16.forces.forces) if hasattr(f, "atmosphere")][0]
    sl = eqx.tree_at(lambda a: a.forces.forces[i].atmosphere, f16, StevensLewisAtmosphere(), is_leaf=lambda x: x is None)
    lo, hi, src = altitude_range(sl)
    assert (lo, hi) == pytest.approx((0.0, 15240.0)) and "Stevens" in src and "1976" in src
    with pytest.raises(InputError, match=r"altitude.*15240"):
        bmfcp.trim(sl, speed=150.0, altitude=16000.0)


def test_altitude_range_edges_are_accepted(no_work):
    ac = bmfcp.load_aircraft("f18harv")
    from bmfcp.motion.trim import check_altitude
    check_altitude(ac, -5000.0)
    check_altitude(ac, 86000.0)
    for bad in (-5000.001, 86000.001):
        with pytest.raises(InputError, match="altitude"):
            check_altitude(ac, bad)
    with pytest.raises(WorkStarted):         # a valid altitude gets as far as the solve
        bmfcp.trim(ac, speed=80.0, altitude=86000.0)


def test_bank_limit_is_what_the_trim_can_solve(f18):
    """|bank| < 90 deg is the input contract; 89 deg is not refused as input: the F-18 cannot
    hold it (a failed trim, TrimError), while 60 deg solves."""
    from bmfcp.motion.trim import TrimError
    tp = bmfcp.trim(f18, speed=120.0, altitude=1000.0, bank=math.radians(60.0))
    assert tp.converged and tp.phi == pytest.approx(math.radians(60.0))
    with pytest.raises(TrimError):
        bmfcp.trim(f18, speed=120.0, altitude=1000.0, bank=math.radians(89.0))
    with pytest.raises(InputError, match=r"bank"):
        bmfcp.trim(f18, speed=120.0, altitude=1000.0, bank=math.pi / 2)


def test_unknown_plot_channel_exit_2_before_the_run(no_work, capsys, tmp_path):
    p = write(tmp_path, SHORT.replace('"airspeed_mps"]', '"nosuch_deg"]'))
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), re.escape(str(p)), r"plots\.channels\[5\]",
             r"nosuch_deg", r"allowed: .*alpha_deg")
    p = write(tmp_path, SHORT.replace('"airspeed_mps"]', '"alpha_rad"]'))      # SI names are not plot names
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), r"alpha_rad")


@pytest.mark.parametrize("panel", ['["a", 3]', "3", "[]", '""', '[["a"]]', "true"])
def test_non_string_plot_channel_exit_2(no_work, capsys, tmp_path, panel):
    p = write(tmp_path, SHORT.replace('"airspeed_mps"]', f"{panel}]"))
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), r"plots\.channels\[5\]", r"channel name")


def test_derived_degree_names_still_plot(tmp_path, capsys):
    """The CSV's derived names (_deg, _dps) are the plot names, as before."""
    p = write(tmp_path, SHORT.replace('channels = ["elevator_left_deg", "alpha_deg", "q_dps", "theta_deg", '
                                      '"altitude_m", "airspeed_mps"]',
                                      'channels = [["elevator_left_deg", "elevator_right_deg"], "q_dps", "beta_deg", '
                                      '"chi_deg", "mach", "tailhook_height_m", "CL"]'))
    rc, out = run_cli(["run", p, "--out", tmp_path / "o"], capsys)
    assert rc == 0, out
    assert (tmp_path / "o" / "plots" / "f18-doublet.png").stat().st_size > 1000


def test_out_that_cannot_be_written_exit_2_before_the_run(no_work, capsys, tmp_path):
    p = write(tmp_path, SHORT)
    f = write(tmp_path, "x", "a_file")
    expect_2(*run_cli(["run", p, "--out", f], capsys), r"'--out'", r"not a folder", re.escape(str(f)))
    expect_2(*run_cli(["run", p, "--out", f / "sub"], capsys), r"'--out'", r"Not a directory|not a folder")
    expect_2(*run_cli(["run", p, "--out", "/dev/null/x"], capsys), r"'--out'", r"/dev/null/x")
    (tmp_path / "o" / "timeseries.csv").mkdir(parents=True)           # an output file's name taken by a folder
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), r"'--out'", r"timeseries\.csv")
    expect_2(*run_cli(["batch", p, "--runs", "2", "--out", f], capsys), r"'--out'", r"not a folder")
    expect_2(*run_cli(["batch", p, "--runs", "2", "--out", "/dev/null/x"], capsys), r"'--out'")


def test_export_fmu_output_checked_first(no_work, capsys, tmp_path):
    expect_2(*run_cli(["export-fmu", "f18harv", "--speed-mps", "80", "-o", "/dev/null/x.fmu"], capsys),
             r"'-o/--output'", r"/dev/null")
    expect_2(*run_cli(["export-fmu", "f18harv", "--speed-mps", "80", "-o", tmp_path], capsys),
             r"'-o/--output'", r"folder")
    expect_2(*run_cli(["export-fmu", "", "--speed-mps", "80", "-o", tmp_path / "a.fmu"], capsys), r"'AIRCRAFT'")
    expect_2(*run_cli(["export-fmu", "f18harv", "--speed-mps", "80", "--gamma-deg", "120", "-o", tmp_path / "a.fmu"],
                      capsys), r"'--gamma-deg'", r"got 120")


@pytest.mark.parametrize("extra,patterns", [
    (["--flightgear", "localhost"], [r"'--flightgear'", r"'localhost'", r"HOST:PORT"]),
    (["--flightgear", "localhost:"], [r"'--flightgear'", r"HOST:PORT"]),
    (["--flightgear", "localhost:99999"], [r"'--flightgear'", r"1\.\.65535"]),
    (["--flightgear", "no-such-host.invalid:5500"], [r"'--flightgear'", r"resolve"]),
    (["--flightgear", "127.0.0.1:5500", "--origin-lat-deg", "91"], [r"'--origin-lat-deg'", r"91", r"-90 \.\. 90"]),
    (["--flightgear", "127.0.0.1:5500", "--origin-lon-deg", "-181"], [r"'--origin-lon-deg'", r"-181"]),
    (["--flightgear", "127.0.0.1:5500", "--fg-rate-hz", "0"], [r"'--fg-rate-hz'"]),
    (["--origin-lat-deg", "45"], [r"'--origin-lat-deg'", r"without --flightgear"]),
    (["--realtime"], [r"'--realtime'", r"without --flightgear"]),
    (["--fg-rate-hz", "30"], [r"'--fg-rate-hz'", r"without --flightgear"]),
    (["--fg-rate-hz", "0"], [r"'--fg-rate-hz'", r"without --flightgear"]),
])
def test_flightgear_options_checked_before_the_run(no_work, capsys, tmp_path, extra, patterns):
    p = write(tmp_path, SHORT)
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"] + extra, capsys), *patterns)


# ----------------------------------------------------------------------------------------------
# item 7: what fuzzing found
# ----------------------------------------------------------------------------------------------

def test_empty_or_directory_scenario_exit_2(no_work, capsys, tmp_path):
    expect_2(*run_cli(["run", ""], capsys), r"'scenario'", r"empty")
    expect_2(*run_cli(["run", tmp_path], capsys), r"'scenario'", r"directory")
    expect_2(*run_cli(["batch", tmp_path, "--runs", "2"], capsys), r"'scenario'", r"directory")
    p = write(tmp_path, SHORT.replace('aircraft = "f18harv"', 'aircraft = ""'))
    expect_2(*run_cli(["run", p], capsys), re.escape(str(p)), r"'aircraft'")
    expect_2(*run_cli(["verify", "daveml", tmp_path], capsys), r"'FILE'", r"folder")


def test_unknown_aircraft_in_a_scenario_names_the_scenario_file(no_work, capsys, tmp_path):
    p = write(tmp_path, SHORT.replace('aircraft = "f18harv"', 'aircraft = "nosuchplane"'))
    for argv in (["run", p, "--out", tmp_path / "o"], ["batch", p, "--runs", "2", "--out", tmp_path / "o"]):
        expect_2(*run_cli(argv, capsys), re.escape(str(p)) + r": field 'aircraft': unknown aircraft", r"nosuchplane",
                 r"f18harv")


@pytest.mark.parametrize("seed", ["-1", str(2**70), str(2**63)])
def test_batch_seed_out_of_range(no_work, capsys, tmp_path, seed):
    expect_2(*run_cli(["batch", write(tmp_path, SHORT), "--runs", "2", "--seed", seed], capsys), r"'--seed'",
             re.escape(seed), r"0 \.\. 9223372036854775807")


def test_batch_seed_limit_accepted(no_work, capsys, tmp_path):
    rc, out = run_cli(["batch", write(tmp_path, SHORT), "--runs", "2", "--seed", str(2**63 - 1),
                       "--out", tmp_path / "o"], capsys)
    assert "WorkStarted" in out                       # past every check, into the trim


def test_memory_estimate_refuses_with_the_figure(no_work, capsys, tmp_path):
    rc, out = run_cli(["batch", write(tmp_path, SHORT), "--runs", "100000000000", "--out", tmp_path / "o"], capsys)
    expect_2(rc, out, r"'duration_s/dt_s/output_dt_s and --runs'", r"GiB", r"100,000,000,000 runs x 11 samples",
             r"limit of [\d.]+ GiB")
    p = write(tmp_path, DOUBLET.replace("dt_s = 0.01", "dt_s = 1e-9").replace("output_dt_s = 0.05\n", ""))
    rc, out = run_cli(["run", p, "--out", tmp_path / "o"], capsys)
    n = 30_000_000_001
    nch = len(api.output_names(bmfcp.load_aircraft("f18harv"), data_range=True))   # every channel the run has
    gib = n * nch * 8 / 2**30
    expect_2(rc, out, re.escape(str(p)), r"'duration_s/dt_s/output_dt_s'", re.escape(f"{gib:.3g} GiB"),
             re.escape(f"{n:,} samples x {nch} channels x 8 bytes"))


def test_memory_limit_reads_the_machine(monkeypatch):
    import os
    assert api.physical_memory_bytes() == os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    monkeypatch.setattr(api, "physical_memory_bytes", lambda: 4 * 2**30)
    assert api.memory_limit_bytes() == 2**30
    api.check_output_memory(2**27 // 8, 8)                          # exactly 1 GiB: accepted
    with pytest.raises(InputError, match=r"1 GiB.*limit of 1 GiB"):
        api.check_output_memory(2**27 // 8 + 1, 8)


def test_simulate_refuses_an_output_that_does_not_fit(no_work, f18, f18_level_trim):
    with pytest.raises(InputError, match=r"GiB"):
        bmfcp.simulate(f18, f18_level_trim, duration=30.0, dt=1e-9)
    with pytest.raises(InputError, match=r"GiB.*1,000,000 runs"):
        batch.simulate_batch(f18, f18_level_trim, params={"mass": np.full(1_000_000, 15000.0)}, duration=3600.0,
                             dt=0.01)


@pytest.mark.parametrize("disperse,patterns", [
    ("inertia_scale=-1", [r"inertia_scale=-1", r"factor > 0"]),
    ("inertia_scale=uniform(-1,0.1)", [r"inertia_scale", r"values the model cannot fly"]),   # (most draws < 0)
    ("throttle=5", [r"throttle=5", r"0 \.\. 1"]),
    ("elevator_left_deg=1e6", [r"elevator_left_deg=1e\+06", r"elevator_left limits, -24 \.\. 10\.5 deg"]),
    ("theta_deg=100", [r"theta_deg", r"<= 90 deg"]),
    ("wind_north_mps=1e300", [r"wind_north_mps", r"200 m/s"]),
    ("altitude_m=-1e5", [r"altitude_m", r"-5000 \.\. 86000 m"]),
    ("airspeed_mps=-3", [r"airspeed_mps", r"0 <= airspeed_mps <= 4000 m/s"]),     # params/ranges.py AIRSPEED_MPS
    ("mass_kg=0", [r"run 0 draws 0", r"mass_kg > 0, within 1e-05 \.\. 1e\+07 kg"]),          # params/ranges.py MASS_KG
])
def test_dispersions_the_model_cannot_fly(no_work, capsys, tmp_path, disperse, patterns):
    rc, out = run_cli(["batch", write(tmp_path, SHORT), "--runs", "3", "--disperse", disperse,
                       "--out", tmp_path / "o"], capsys)
    expect_2(rc, out, r"'--disperse'", *patterns)


def test_dispersions_inside_the_limits_pass_the_checks(no_work, capsys, tmp_path):
    rc, out = run_cli(["batch", write(tmp_path, SHORT), "--runs", "3", "--disperse", "throttle=uniform(0.2,0.9)",
                       "--disperse", "inertia_scale=normal(1,0.01)", "--disperse", "elevator_left_deg=-5",
                       "--out", tmp_path / "o"], capsys)
    assert rc == 1 and "WorkStarted" in out, out        # into the trim: every check passed


def test_dispersed_values_are_the_seeded_draws():
    """Drawing first (checks) and applying after the trim gives the same numbers as one pass."""
    ac = bmfcp.load_aircraft("f18harv")
    disp = [batch.parse_dispersion(s) for s in ("mass_kg=normal(15000,300)", "theta_deg=normal(14,0.5)",
                                                "throttle=uniform(0.1,0.9)")]
    drawn = batch.draw_dispersions(ac, disp, np.random.default_rng(7), 5)
    rng = np.random.default_rng(7)
    np.testing.assert_array_equal(drawn["mass_kg"], rng.normal(15000, 300, 5))
    np.testing.assert_array_equal(drawn["theta_deg"], rng.normal(14, 0.5, 5))
    np.testing.assert_array_equal(drawn["throttle"], rng.uniform(0.1, 0.9, 5))


@pytest.mark.parametrize("table,patterns", [
    ("[wind]\nnorth_mps = 1e300\n", [r"'wind'", r"1e\+300", r"200 m/s"]),
    ("[wind]\nkind = 'table'\ntimes_s = [0, 2, 1]\nnorth_mps = [0, 1, 2]\neast_mps = [0, 0, 0]\n"
     "down_mps = [0, 0, 0]\n", [r"'wind\.times_s'", r"strictly increasing", r"\[0\.0, 2\.0, 1\.0\]"]),
    ("[wind]\nkind = 'table'\ntimes_s = [0, 1]\nnorth_mps = [0, 1e9]\neast_mps = [0, 0]\ndown_mps = [0, 0]\n",
     [r"'wind \(sample 1\)'", r"200 m/s"]),
    ("[wind]\nkind = 'table'\ntimes_s = [0, 1]\nnorth_mps = [0]\neast_mps = [0, 0]\ndown_mps = [0, 0]\n",
     [r"'wind\.north_mps'", r"2 values"]),
    ("[summary]\nkind = 'water'\nfoo = 1\n", [r"'summary\.foo'", r"unknown key", r"kind"]),
    ("[summary]\nkind = 'nosuch'\n", [r"'summary\.kind'", r"nosuch", r"water"]),
    ("[summary]\nkind = 'water'\n", [r"'summary\.kind'", r"water_contact"]),      # an F-18 has no hull
    ("[[events]]\nchannel = 'nosuch_m'\nop = '<'\nvalue = 0.0\n", [r"'events\[0\]\.channel'", r"nosuch_m",
                                                                  r"altitude_m"]),
])
def test_scenario_tables_checked_before_the_run(no_work, capsys, tmp_path, table, patterns):
    p = write(tmp_path, SHORT.replace("[[inputs]]", table + "\n[[inputs]]", 1))
    rc, out = run_cli(["run", p, "--out", tmp_path / "o"], capsys)
    expect_2(rc, out, re.escape(str(p)), *patterns)


@pytest.mark.parametrize("old,new,patterns", [
    ("euler_deg = [0.0, 0.0, 0.0]", "euler_deg = [1e300, 0.0, 0.0]", [r"euler_deg\[0\]", r"1e\+300", r"360"]),
    ("euler_deg = [0.0, 0.0, 0.0]", "euler_deg = [0.0, 91.0, 0.0]", [r"euler_deg\[1\]", r"91", r"90 deg"]),
    ("position_m = [0.0, 0.0, -9144.0]", "position_m = [0.0, 0.0, -1e6]", [r"position_m\[2\]", r"86000"]),
    ("aileron_deg = 0.0", "aileron_deg = 1e6", [r"initial\.controls\.aileron_deg", r"got 1000000\.0",
                                               r"-25 \.\. 25 deg"]),
])
def test_explicit_state_checked(no_work, capsys, tmp_path, old, new, patterns):
    state = STATE
    if "aileron" in old:      # an aircraft with controls: the F-18, all five given, one out of its limits
        state = STATE.replace('aircraft = "brick"', 'aircraft = "f18harv"').replace(
            "\n[plots]", "\n[initial.controls]\nelevator_left_deg = 0.0\nelevator_right_deg = 0.0\naileron_deg = 0.0\n"
                         "rudder_deg = 0.0\nthrottle = 0.5\n\n[plots]")
    p = write(tmp_path, state.replace(old, new))
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), re.escape(str(p)), *patterns)


def test_step_longer_than_the_run_names_the_real_field(no_work, capsys, tmp_path):
    p = write(tmp_path, DOUBLET.replace("dt_s = 0.01", "dt_s = 1.0").replace("duration_s = 30.0", "duration_s = 0.25"))
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), re.escape(str(p)), r"'dt_s'",
             r"longer than the run", r"<= duration_s \(0\.25 s\)")
    p = write(tmp_path, DOUBLET.replace("output_dt_s = 0.05", "output_dt_s = 0.015"))
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), re.escape(str(p)), r"'output_dt_s'",
             r"whole multiple", r"0\.01")
    p = write(tmp_path, DOUBLET.replace("output_dt_s = 0.05", "output_dt_s = 60.0"))
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), r"'output_dt_s'", r"longer than the run")


def test_subnormal_step_is_refused_not_overflowed(no_work, capsys, tmp_path, f18, f18_level_trim):
    """(hypothesis found dt_s = 2.2e-313: output_dt_s / dt_s = inf, an OverflowError)"""
    p = write(tmp_path, SHORT.replace("dt_s = 0.01", "dt_s = 2.2250738585e-313"))
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), r"'dt_s'", r"too many integration steps")
    with pytest.raises(InputError, match=r"'dt'.*too many"):
        bmfcp.simulate(f18, f18_level_trim, duration=1.0, dt=5e-324, output_dt=0.5)
    with pytest.raises(InputError, match=r"'dt'.*too many"):
        batch.simulate_batch(f18, f18_level_trim, duration=1.0, dt=5e-324, output_dt=0.5)
    with pytest.raises(InputError, match=r"'duration'"):
        batch.simulate_batch(f18, f18_level_trim, duration="&")


def test_linear_scenario_needs_a_trim_before_loading(no_work, capsys, tmp_path):
    p = write(tmp_path, STATE.replace('aircraft = "brick"', 'aircraft = "brick"\nmodel = "linear"'))
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), r"'initial\.type'", r"'state'", r"trim")


# ----------------------------------------------------------------------------------------------
# the Python API
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kw,pattern", [
    (dict(speed=None), r"'speed'.*missing"),
    (dict(speed=""), r"'speed'.*must be a number.*''"),
    (dict(speed="80"), r"'speed'.*must be a number"),
    (dict(speed=[80.0, 1.0]), r"'speed'.*must be a number"),
    (dict(speed=True), r"'speed'.*must be a number"),
    (dict(speed=0.0), r"'speed'.*> 0 m/s"),
    (dict(speed=80.0, gamma=-4), r"'gamma'.*-4 rad is -229\.183 deg.*math\.radians\(-4\) = -0\.0698132 rad"),
    (dict(speed=80.0, bank=30), r"'bank'.*math\.radians\(30\) = 0\.523599 rad"),
    (dict(speed=80.0, heading=90), r"'heading'.*math\.radians\(90\)"),
    (dict(speed=80.0, gamma=float("nan")), r"'gamma'.*finite"),
    (dict(speed=80.0, altitude=1e6), r"'altitude'.*-5000 \.\. 86000 m"),
    (dict(speed=80.0, throttle=2.0), r"'throttle'.*0 \.\. 1"),
    (dict(speed=80.0, bank=0.1, turn_rate=0.1), r"turn rate or a bank"),
])
def test_api_trim_arguments(no_work, f18, kw, pattern):
    with pytest.raises(InputError, match=pattern):
        bmfcp.trim(f18, **kw)


def test_api_radian_hint_only_where_degrees_make_sense(no_work, f18):
    with pytest.raises(InputError) as e:
        bmfcp.trim(f18, speed=80.0, gamma=500.0)           # 500 deg is no flight-path angle either
    assert "math.radians" not in str(e.value)
    with pytest.raises(InputError) as e:
        bmfcp.trim(f18, speed=80.0, bank=math.pi / 2)       # the edge itself: no degree hint
    assert "math.radians" not in str(e.value)
    for ok in (dict(gamma=-math.pi / 2), dict(gamma=math.radians(-4)), dict(heading=2 * math.pi), dict(bank=1.5)):
        with pytest.raises(WorkStarted):                       # accepted, on to the solve
            bmfcp.trim(f18, speed=80.0, **ok)


@pytest.mark.parametrize("kw,pattern", [
    (dict(duration="&"), r"'duration'.*must be a number of seconds.*'&'"),
    (dict(duration=None), r"'duration'"),
    (dict(duration=1.0, dt="0.01"), r"'dt'"),
    (dict(duration=1.0, dt=-0.01), r"'dt'.*> 0"),
    (dict(duration=0.25, dt=1.0), r"'dt'.*longer than the run"),
    (dict(duration=1.0, output_dt=2.0), r"'output_dt'.*longer than the run"),
    (dict(duration=1.0, wind=[1e300, 0.0, 0.0]), r"'wind'.*200 m/s"),
    (dict(duration=1.0, wind="north"), r"'wind'"),
    (dict(duration=1.0, inputs="x"), r"'inputs'"),
    (dict(duration=1.0, events=[1]), r"'events\[0\]'"),
    (dict(duration=1.0, controller=3), r"'controller'"),
])
def test_api_simulate_arguments(no_work, f18, f18_level_trim, kw, pattern):
    with pytest.raises(InputError, match=pattern):
        bmfcp.simulate(f18, f18_level_trim, **kw)


def test_api_simulate_initial_state(no_work, f18, f18_level_trim):
    from bmfcp.motion.integrate import Event
    c = np.asarray(f18_level_trim.state).copy()
    c[2] = -1e6
    with pytest.raises(InputError, match=r"'initial \(altitude\)'.*86000"):
        bmfcp.simulate(f18, c, duration=1.0, controls=f18_level_trim.controls)
    with pytest.raises(InputError, match=r"'initial'"):
        bmfcp.simulate(f18, None, duration=1.0, controls=f18_level_trim.controls)
    with pytest.raises(InputError, match=r"'events\[0\]\.channel'.*nosuch"):
        bmfcp.simulate(f18, f18_level_trim, duration=1.0, events=[Event("nosuch", "<", 0.0)])
    with pytest.raises(WorkStarted):
        bmfcp.simulate(f18, f18_level_trim, duration=1.0, wind=[5.0, 0.0, 0.0])


def test_output_names_are_the_run_channels(f18, f18_level_trim):
    r = bmfcp.simulate(f18, f18_level_trim, duration=0.1, dt=0.01)
    names = api.output_names(f18)
    assert set(names) <= set(r.channels) and len(names) >= 30


@pytest.mark.parametrize("name", sorted(p.stem for p in SCEN.glob("*.toml")))
def test_every_builtin_scenario_passes_the_checks(no_work, capsys, tmp_path, name):
    """No built-in scenario is refused by the checks: each gets to its trim or run."""
    rc, out = run_cli(["run", name, "--out", tmp_path / "o"], capsys)
    assert "WorkStarted" in out, out
    if name in ("f18-level", "f18-doublet"):
        rc, out = run_cli(["batch", name, "--runs", "3", "--out", tmp_path / "b"], capsys)
        assert "WorkStarted" in out, out


# ----------------------------------------------------------------------------------------------
# terrain from files (issue 11 follow-up): checked before the trim, exit 2
# ----------------------------------------------------------------------------------------------

ATMOSPHERE_RANGE = r"-5000 \.\. 86000 m \(the 1976 U\.S\. Standard Atmosphere"


@pytest.mark.parametrize("table,patterns", [
    ("[environment]\nterrain_elevation_m = 1e6\n", [r"got 1000000\.0", ATMOSPHERE_RANGE]),
    ("[environment]\nterrain_elevation_m = -6000.0\n", [r"got -6000\.0", ATMOSPHERE_RANGE]),
    ("[environment]\nterrain_elevation_m = nan\n", [r"must be finite", r"got nan"]),
    ("[environment]\nterrain_elevation_m = inf\n", [r"must be finite", r"got inf"]),
    ("[environment]\nterrain_elevation_m = 'high'\n", [r"must be a number", r"got 'high'"]),
])
def test_scenario_terrain_checked_before_the_run(no_work, capsys, tmp_path, table, patterns):
    p = write(tmp_path, SHORT.replace("[[inputs]]", table + "\n[[inputs]]", 1))
    for cmd in (["run", p, "--out", tmp_path / "o"], ["batch", p, "--runs", "2", "--out", tmp_path / "b"]):
        expect_2(*run_cli(cmd, capsys), re.escape(f"{p}: field 'environment.terrain_elevation_m'"), *patterns)


def test_scenario_environment_table_refuses_unknown_keys(no_work, capsys, tmp_path):
    p = write(tmp_path, SHORT.replace("[[inputs]]", "[environment]\nterrain_m = 3.0\n\n[[inputs]]", 1))
    expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), re.escape(f"{p}: field 'environment.terrain_m'"),
             r"unknown key", r"allowed: .*terrain_elevation_m")


@pytest.mark.parametrize("value,patterns", [
    ("1e6", [r"got 1000000\.0", ATMOSPHERE_RANGE]),
    ("nan", [r"must be finite"]),
    ("'x'", [r"must be a number", r"got 'x'"]),
])
def test_aircraft_file_terrain_checked_before_the_run(no_work, capsys, tmp_path, value, patterns):
    ac = write(tmp_path, f'extends = "f18harv"\nname = "f18_over_ground"\n[environment]\n'
                         f'terrain_elevation_m = {value}\n', "ac.toml")
    sc = write(tmp_path, SHORT.replace('aircraft = "f18harv"', 'aircraft = "ac.toml"'))
    where = re.escape(f"{ac}: field 'environment.terrain_elevation_m'")
    expect_2(*run_cli(["run", sc, "--out", tmp_path / "o"], capsys), where, *patterns)
    expect_2(*run_cli(["trim", ac, "--speed-mps", "80"], capsys), where, *patterns)


def test_terrain_inside_the_range_passes_the_checks(no_work, capsys, tmp_path):
    p = write(tmp_path, SHORT.replace("[[inputs]]", "[environment]\nterrain_elevation_m = -5000.0\n\n[[inputs]]", 1))
    rc, out = run_cli(["run", p, "--out", tmp_path / "o"], capsys)
    assert "WorkStarted" in out, out
