"""The commands' contract on what a fuzzing campaign found (issue 26, section 2, classes 3, 4, 5,
6, 9 - 14): output and socket paths, campaign manifests, the Dask connection's timeout, the batch
seed's range, the turbulence, take-off study and FMU export options. Bad input is refused before
any work with exit 2 and a message naming the option (or the file and its field), the value and
what is allowed; never a traceback, never a numpy RuntimeWarning; nothing fails after the work that
could have been checked before it.

Most cases run the CLI in this process with the work replaced by a stub (``WorkStarted``, as
tests/test_cli_contract_props.py does): every example is then decided before any long work. The
batches that must really write their files fly brick-tumble for 1 s.
"""
import contextlib
import io
import json
import math
import os
import re
import socket
import stat
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from hypothesis import event, given, settings
from hypothesis import strategies as st

from bmfcp.boundary import campaign, server
from bmfcp.boundary.cli import main
from bmfcp.boundary.output_paths import check_writable
from bmfcp.params.errors import InputError
from test_cli_contract_props import SETTINGS, WorkStarted, _boom, no_work

TURB = ["turbulence", "--model", "dryden", "--altitude-m", "100", "--airspeed-mps", "70", "--wind20-mps", "15",
        "--duration-s", "2", "--dt-s", "0.01", "--seed", "1"]
SHORT = ["--set", "duration_s=1"]          # brick-tumble, 1 s of flight


@contextlib.contextmanager
def _nothing():
    yield


def cli(argv, *, work=False):
    """(exit status, stdout + stderr + every warning raised) of ``bmfcp ARGV`` in this process;
    ``work=False``: the work is a stub that raises WorkStarted (the turbulence field's synthesis
    and ``bmfcp serve``'s server too)."""
    buf = io.StringIO()
    with contextlib.ExitStack() as stack:
        if not work:
            stack.enter_context(no_work())
            mp = stack.enter_context(pytest.MonkeyPatch.context())
            from bmfcp.environment.turbulence import TurbulenceSpec
            mp.setattr(TurbulenceSpec, "field", _boom)
            mp.setattr(server, "serve", _boom)
        caught = stack.enter_context(warnings.catch_warnings(record=True))
        warnings.simplefilter("always")
        stack.enter_context(contextlib.redirect_stdout(buf))
        stack.enter_context(contextlib.redirect_stderr(buf))
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as e:                  # argparse's own usage errors: exit 2
            rc = e.code
    text = buf.getvalue() + "".join(f"{w.category.__name__}: {w.message}\n" for w in caught)
    return rc, text


def decided(rc, text):
    """'refused' (exit 2 with our message), 'work' (the stubbed work started), 'ok' (exit 0), or
    the test fails: never a traceback, another exit code, a failure of ours or a RuntimeWarning."""
    assert "Traceback" not in text and "RuntimeWarning" not in text, text
    if "WorkStarted" in text:
        return "work"
    assert rc in (0, 2), (rc, text)
    assert "bmfcp: failed" not in text, text
    return "ok" if rc == 0 else "refused"


def fuzz_decided(rc, text):
    """:func:`decided`, counted (pytest --hypothesis-show-statistics)."""
    outcome = decided(rc, text)
    event(outcome)
    return outcome


def refused(argv, *names):
    """Exit 2 before any work, the message naming each of ``names``; returns the message."""
    rc, text = cli(argv)
    assert decided(rc, text) == "refused", text
    for n in names:
        assert n in text, (n, text)
    return text


# ----------------------------------------------------------------------------------------------
# 3. output paths, one check for every command
# ----------------------------------------------------------------------------------------------

@pytest.fixture
def places(tmp_path):
    """Paths of every kind: (folder, a regular file, a FIFO)."""
    f = tmp_path / "a_file"
    f.write_text("keep\n")
    fifo = tmp_path / "a_fifo"
    os.mkfifo(fifo)
    return tmp_path, f, fifo


FILE_OUTPUTS = {               # command line with OUT for the file it writes
    "turbulence --out": TURB + ["--out", "OUT"],
    "run --nesc-csv": ["run", "brick-tumble", "--out", "TMP", "--nesc-csv", "OUT"],
    "export-fmu -o": ["export-fmu", "f18harv", "--speed-mps", "150", "-o", "OUT"],
}
FOLDER_OUTPUTS = {             # command line with OUT for the folder it writes
    "run --out": ["run", "brick-tumble", "--out", "OUT"],
    "batch --out": ["batch", "brick-tumble", "--runs", "2", "--out", "OUT"],
    "campaign --out": ["batch", "brick-tumble", "--runs", "2", "--workers", "0", "--out", "OUT"],
    "takeoff-study --out": ["takeoff-study", "seaplane-takeoff", "--out", "OUT"],
}
FLAGS = {"turbulence --out": "--out", "run --nesc-csv": "--nesc-csv", "export-fmu -o": "-o/--output",
         "run --out": "--out", "batch --out": "--out", "campaign --out": "--out", "takeoff-study --out": "--out"}


def _argv(template, out, tmp):
    """The command line with OUT the path tried and TMP a folder of the run's other files."""
    return [str(out) if a == "OUT" else str(tmp / "other") if a == "TMP" else a for a in template]


@pytest.mark.parametrize("command", sorted(FILE_OUTPUTS) + sorted(FOLDER_OUTPUTS))
@pytest.mark.parametrize("kind", ["proc", "sys", "under_file", "fifo", "wrong_kind"])
def test_every_output_path_is_checked_before_the_work(places, command, kind):
    """``/proc/t.csv`` (FileNotFoundError after the work before), a path under a regular file
    (NotADirectoryError), a FIFO, a folder for a file or a file for a folder: exit 2 naming the
    option, before any work, nothing created."""
    folder, f, fifo = places
    is_file = command in FILE_OUTPUTS
    suffix = ".fmu" if command.startswith("export") else ".csv"
    out = {"proc": Path("/proc") / f"bmfcp_t{suffix}", "sys": Path("/sys") / f"bmfcp_t{suffix}",
           "under_file": f / f"x{suffix}", "fifo": fifo, "wrong_kind": folder if is_file else f}[kind]
    if kind == "fifo" and not is_file:
        out = fifo / "x"
    before = sorted(p.name for p in folder.iterdir())
    refused(_argv((FILE_OUTPUTS | FOLDER_OUTPUTS)[command], out, folder), FLAGS[command], str(out))
    assert sorted(p.name for p in folder.iterdir()) in (before, sorted(before + ["other"]))
    assert f.read_text() == "keep\n"


def test_the_path_check_creates_nothing_and_takes_what_can_be_written(tmp_path):
    deep = tmp_path / "a" / "b" / "c.csv"
    assert check_writable(deep, field="--out") == deep and not (tmp_path / "a").exists()
    assert check_writable(tmp_path / "new", field="--out", kind="folder") and not (tmp_path / "new").exists()
    assert check_writable(os.devnull, field="--out") == Path(os.devnull)
    (tmp_path / "old.csv").write_text("x")
    assert check_writable(tmp_path / "old.csv", field="--out")             # overwritten at the end
    for bad, kind in ((tmp_path, "file"), (tmp_path / "old.csv", "folder"), ("", "file"), ("a\0b", "file"),
                      (tmp_path / ("x" * 300), "file"), ("/proc/self/x", "folder")):
        with pytest.raises(InputError, match="field '--out'"):
            check_writable(bad, field="--out", kind=kind)


# ----------------------------------------------------------------------------------------------
# 4. campaign manifests, validated as any input file
# ----------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def good_manifest():
    """A manifest as bmfcp batch --workers writes it (brick-tumble, 4 runs in chunks of 2)."""
    from bmfcp.boundary.batch import load_batch_scenario, parse_dispersion
    sc = load_batch_scenario("brick-tumble")
    text = "mass_kg=normal(100,1)"
    m = campaign.new_manifest(sc, [parse_dispersion(text)], [text], 4, 7, 2)
    m["inputs_sha256"] = "0" * 64
    return json.loads(json.dumps(m))


def _campaign(folder: Path, manifest) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / campaign.MANIFEST).write_text(manifest if isinstance(manifest, str) else json.dumps(manifest))
    return folder


@pytest.mark.parametrize("option", ["--status", "--resume"])
def test_a_manifest_without_its_fields_is_refused_naming_the_file_and_field(tmp_path, option):
    """``{"kind": "bmfcp campaign", "format": 1}``: KeyError 'n_chunks' (--status) and
    'scenario_file' (--resume) before."""
    d = _campaign(tmp_path / "c", {"kind": "bmfcp campaign", "format": 1})
    argv = ["batch", option, d] + (["--workers", "0"] if option == "--resume" else [])
    refused(argv, "campaign.json", "field 'scenario'", "missing")


@pytest.mark.parametrize("field, value", [("runs", "4"), ("runs", 0), ("seed", -1), ("seed", 2 ** 63), ("n_chunks", 3),
                                          ("n_chunks", 2.0), ("chunk_size", 5), ("chunk_size", True),
                                          ("scenario_sha256", 5), ("dispersions", [["mass_kg", "normal", 1, -1]]),
                                          ("dispersions", [["mass_kg", "poisson", 1, 1]]), ("dispersions", {"a": 1}),
                                          ("disperse", []), ("overrides", "duration_s=1"), ("plots", [1]),
                                          ("bmfcp_version", None)])
def test_a_manifest_field_of_the_wrong_type_or_range_is_refused(tmp_path, good_manifest, field, value):
    m = dict(good_manifest, **{field: value})
    d = _campaign(tmp_path / "c", m)
    for option in ("--status", "--resume"):
        argv = ["batch", option, d] + (["--workers", "0"] if option == "--resume" else [])
        refused(argv, "campaign.json", f"field '{field}")


def test_a_good_manifest_is_read(tmp_path, good_manifest, capsys):
    d = _campaign(tmp_path / "c", good_manifest)
    rc, text = cli(["batch", "--status", d])
    assert decided(rc, text) == "ok" and "complete: 0 of 2 chunks, 0 of 4 runs" in text, text


# ----------------------------------------------------------------------------------------------
# 5, 13. the Dask connection's timeout: bounded
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("value", ["inf", "nan", "0", "-1", "1e300", "3601"])
def test_connect_timeout_out_of_range_is_refused_at_once(value):
    """``--connect-timeout inf``: KeyError inside Dask before; ``1e300``: a hang. Now exit 2 at
    once, in-process batches too (the option is checked wherever it is given)."""
    t0 = time.monotonic()
    refused(["batch", "brick-tumble", "--runs", "2", "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", value],
            "--connect-timeout", "3600")
    refused(["batch", "brick-tumble", "--runs", "2", "--connect-timeout", value], "--connect-timeout")
    assert time.monotonic() - t0 < 5.0


def test_an_unreachable_scheduler_is_refused_within_its_timeout():
    """(No scheduler listens on port 1 of this machine: the client gives up after the timeout.)"""
    t0 = time.monotonic()
    refused(["batch", "brick-tumble", "--runs", "2", "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "0.5"],
            "--scheduler", "tcp://127.0.0.1:1")
    assert time.monotonic() - t0 < 60.0                # (the timeout, and importing dask.distributed)
    assert campaign.check_connect_timeout(3600) == 3600.0


# ----------------------------------------------------------------------------------------------
# 6. the seed: every value of the documented range is written
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 3_000_000_000, 2 ** 63 - 1])
def test_every_seed_of_the_range_writes_batch_nc(tmp_path, seed):
    """A seed above 2^31 - 1 failed after the runs (``no netCDF writer available``: scipy's
    netCDF3, the writer of the core dependencies, has no 64-bit integer attribute); batch.nc now
    keeps the seed as text, the same in every writer. The ends of the range and the reproducer."""
    out = tmp_path / "b"
    rc, text = cli(["batch", "brick-tumble", *SHORT, "--runs", "2", "--seed", seed, "--out", out], work=True)
    assert decided(rc, text) == "ok", text
    with xr.open_dataset(out / "batch.nc") as f:
        assert f.attrs["seed"] == str(seed) and int(f.attrs["seed"]) == seed
    assert (out / "summary.csv").is_file()


def test_a_seed_past_the_range_is_refused():
    refused(["batch", "brick-tumble", "--runs", "2", "--seed", 2 ** 63], "--seed", str(2 ** 63 - 1))


# ----------------------------------------------------------------------------------------------
# 9, 14. bmfcp turbulence: every option bounded, the right one named
# ----------------------------------------------------------------------------------------------

def _turb(**flags):
    argv = list(TURB)
    for k, v in flags.items():
        flag = "--" + k.replace("_", "-")
        if flag in argv:
            argv[argv.index(flag) + 1] = str(v)
        else:
            argv += [flag, str(v)]
    return argv


@pytest.mark.parametrize("flag, value, allowed", [
    ("airspeed_mps", "1e300", "4000"), ("wind20_mps", "500", "200"), ("wind20_mps", "1e300", "200"),
    ("span_m", "1e300", "1000"), ("span_m", "1e-300", "0.001"), ("duration_s", "1e9", "36000"),
    ("dt_s", "2", "<= 1"), ("airspeed_mps", "0", "> 0")])
def test_turbulence_options_have_upper_and_lower_bounds(tmp_path, flag, value, allowed):
    """Each exited 0 before (``--wind20-mps 1e300 --out``: OverflowError); the wind limit is a
    scenario's [wind] limit, from the same constant."""
    for extra in (["--params-json"], ["--out", tmp_path / "t.csv"]):
        refused(_turb(**{flag: value}) + extra, "--" + flag.replace("_", "-"), allowed)
    assert not (tmp_path / "t.csv").exists()


def test_a_slow_airspeed_names_the_airspeed_and_sane_numbers():
    """``--airspeed-mps 1e-300`` named --dt-s and printed a 300-digit grid size; the grid covers
    256 travel times L / V, so it is the airspeed (or a coarser step) that makes it fit."""
    text = refused(_turb(airspeed_mps="1e-300") + ["--params-json"], "--airspeed-mps", "grid")
    assert not re.search(r"\d{20,}", text), text
    text = refused(_turb(airspeed_mps="0.5") + ["--params-json"], "--airspeed-mps")   # L_u 263 m: 256 L / V > 2^22 dt
    assert re.search(r"--airspeed-mps >= [\d.]+ m/s", text) and not re.search(r"\d{20,}", text), text
    text = refused(_turb(duration_s="36000", dt_s="0.005") + ["--params-json"], "--dt-s", "grid")
    assert "--duration-s" in text


def test_turbulence_in_range_still_works(tmp_path):
    out = tmp_path / "new" / "t.csv"
    rc, text = cli(_turb(duration_s="1", dt_s="0.05") + ["--out", out, "--params-json"], work=True)
    assert decided(rc, text) == "ok", text
    assert json.loads(text[text.index("{"): text.rindex("}") + 1])["grid_points"] >= 16
    assert len(out.read_text().splitlines()) == 1 + 21


def test_a_scenario_turbulence_with_a_slow_airspeed_names_its_field(tmp_path):
    """The same grid check behind a scenario's [wind] of kind "turbulence"."""
    from bmfcp.boundary.scenario import load_scenario, wind_model
    p = tmp_path / "s.toml"
    p.write_text((Path(__file__).parents[1] / "src/bmfcp/boundary/scenarios/brick-tumble.toml").read_text()
                 + '\n[wind]\nkind = "turbulence"\nmodel = "dryden"\nseed = 1\nwind20_mps = 10.0\nspan_m = 5.0\n'
                   'airspeed_mps = 1e-300\naltitude_m = 100.0\n')
    with pytest.raises(InputError, match=r"wind\.airspeed_mps") as e:
        wind_model(load_scenario(p))
    assert not re.search(r"\d{20,}", str(e.value))
    p.write_text(p.read_text().replace("airspeed_mps = 1e-300", "airspeed_mps = 1e300"))
    with pytest.raises(InputError, match=r"wind\.airspeed_mps"):
        wind_model(load_scenario(p))


# ----------------------------------------------------------------------------------------------
# 10. bmfcp takeoff-study
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("argv, flag", [
    (["--power-scale", "1:1e300:2"], "--power-scale"), (["--wing-area-scale", "0.01:1:3"], "--wing-area-scale"),
    (["--target-s", "1e300"], "--target-s"), (["--target-s", "61"], "--target-s"), (["--target-s", "nan"], "--target-s")])
def test_takeoff_study_options_are_bounded(tmp_path, argv, flag):
    """``--power-scale 1:1e300:2`` and ``--target-s 1e300`` flew and exited 0 with an All-NaN
    warning; a target past the scenario's 60 s cannot be met within a run."""
    refused(["takeoff-study", "seaplane-takeoff", *argv, "--out", tmp_path / "o"], flag)
    assert not (tmp_path / "o").exists()


def test_a_study_where_no_design_lifts_off_draws_without_warnings(tmp_path):
    """The figure of a grid whose lift-off times are all NaN (no design lifts off): no All-NaN
    RuntimeWarning (the target's contour is not drawn)."""
    from bmfcp.boundary.design_study import _write
    pw, ws = np.meshgrid([10.0, 20.0], [500.0, 600.0, 700.0], indexing="ij")
    T = np.full(pw.shape, np.nan)
    runs = [{"power_w": 1.0, "wing_area_m2": 1.0, "liftoff_time_s": None, "initial_condition_failed": None}
            for _ in range(T.size)]
    study = {"scenario": "s", "weight_n": 1.0, "runs": runs, "on_target_contour": []}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _write(tmp_path, study, pw, ws, T, 15.0, {"power_to_weight_w_per_n": 15.0, "wing_loading_n_per_m2": 600.0})
    assert not [w for w in caught if issubclass(w.category, RuntimeWarning)], [str(w.message) for w in caught]
    assert (tmp_path / "plots" / "takeoff_study.png").is_file()


# ----------------------------------------------------------------------------------------------
# 11. bmfcp export-fmu: the experiment's step and stop time bounded
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("argv, flag", [
    (["--step-size-s", "1e9"], "--step-size-s"), (["--step-size-s", "1e-300"], "--step-size-s"),
    (["--step-size-s", "0"], "--step-size-s"), (["--stop-time-s", "1e9"], "--stop-time-s"),
    (["--stop-time-s", "-1"], "--stop-time-s"), (["--step-size-s", "0.5", "--stop-time-s", "0.1"], "--step-size-s")])
def test_export_fmu_experiment_is_bounded(tmp_path, argv, flag):
    """``--step-size-s 1e9`` wrote the FMU; a 1e-300 s step would make doStep never return."""
    out = tmp_path / "x.fmu"
    refused(["export-fmu", "f18harv", "--speed-mps", "150", *argv, "-o", out], flag)
    assert not out.exists()


def test_export_fmu_api_refuses_the_step_before_the_trim(tmp_path):
    from bmfcp.boundary.fmu.export import export_fmu
    with no_work(), pytest.raises(InputError, match="field 'step_size'"):
        export_fmu("f18harv", tmp_path / "x.fmu", trim={"speed": 150.0}, step_size=1e9)


# ----------------------------------------------------------------------------------------------
# 12. bmfcp serve --socket: only a stale socket of ours is replaced, no folder made
# ----------------------------------------------------------------------------------------------

def _stale_socket(path: Path) -> Path:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.bind(str(path))
    s.close()                                      # the file stays; nobody listens
    assert stat.S_ISSOCK(os.lstat(path).st_mode)
    return path


def test_serve_never_deletes_a_file_at_the_socket_path(tmp_path):
    """``echo keep > victim.txt; bmfcp serve --socket victim.txt``: victim.txt was gone."""
    victim = tmp_path / "victim.txt"
    victim.write_text("keep\n")
    rc, text = cli(["serve", "--socket", victim, "--idle-minutes", "0.02"], work=True)
    assert decided(rc, text) == "refused" and "--socket" in text and "not a socket" in text, text
    assert victim.read_text() == "keep\n"


def test_serve_makes_no_folder_and_wants_a_private_one(tmp_path):
    """It made ``/nonexistent_dir/x``; a folder others can write lets them replace the socket."""
    refused(["serve", "--socket", tmp_path / "no" / "such" / "s.sock", "--idle-minutes", "0.02"], "--socket",
            "does not exist")
    assert not (tmp_path / "no").exists()
    refused(["serve", "--socket", tmp_path, "--idle-minutes", "0.02"], "--socket", "folder")
    public = tmp_path / "public"
    public.mkdir(mode=0o755)
    os.chmod(public, 0o755)
    refused(["serve", "--socket", public / "s.sock", "--idle-minutes", "0.02"], "--socket", "private")
    link = tmp_path / "link.sock"
    link.symlink_to(tmp_path / "victim")
    refused(["serve", "--socket", link, "--idle-minutes", "0.02"], "--socket", "link")
    refused(["serve", "--socket", tmp_path / "s.sock", "--idle-minutes", "1e300"], "--idle-minutes")


def test_serve_replaces_a_stale_socket_of_its_own(tmp_path):
    """The case the rule is for: a server that died left its socket; a new one takes its place
    (a real ``bmfcp serve``, idle after 1.2 s) and removes it when it stops."""
    folder = Path(__import__("tempfile").mkdtemp(prefix="bmfcp-stale-", dir="/tmp"))     # short: a Unix socket
    try:
        sock = _stale_socket(folder / "s.sock")
        assert server.check_socket_path(sock) is False
        proc = server.spawn(sock, folder / "log", idle_minutes=0.02)
        assert proc.wait(timeout=120) == 0
        assert "ready on" in (folder / "log").read_text() and not sock.exists()
    finally:
        for p in folder.iterdir():
            p.unlink()
        folder.rmdir()


def test_serve_leaves_a_socket_a_server_listens_on(tmp_path):
    sock = tmp_path / "s.sock"
    live = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    live.bind(str(sock))
    live.listen(1)
    try:
        rc, text = cli(["serve", "--socket", sock, "--idle-minutes", "0.02"], work=True)
        assert rc == 1 and "already listening" in text and "Traceback" not in text, text
        assert stat.S_ISSOCK(os.lstat(sock).st_mode)
    finally:
        live.close()


# ----------------------------------------------------------------------------------------------
# fuzz: the surfaces above, any value
# ----------------------------------------------------------------------------------------------

JSON = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(-2 ** 70, 2 ** 70),
                              st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=6)),
                    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=4), inner,
                                                                                          max_size=3)), max_leaves=6)


@settings(max_examples=50, **SETTINGS)
@given(data=st.data(), option=st.sampled_from(["--status", "--resume"]))
def test_fuzz_campaign_manifests(tmp_path_factory, good_manifest, data, option):
    """A manifest with fields missing, of another type or value, or not JSON at all: read (exit 0,
    or the resume's work starts) or refused naming the file, never a KeyError or TypeError."""
    m = dict(good_manifest)
    for key in data.draw(st.lists(st.sampled_from(sorted(m)), max_size=3, unique=True), label="changed"):
        if data.draw(st.booleans(), label=f"drop {key}"):
            del m[key]
        else:
            m[key] = data.draw(JSON, label=key)
    text = data.draw(st.sampled_from([None, None, None, "", "{", "[1]", "null"]), label="raw")
    d = _campaign(tmp_path_factory.mktemp("camp"), json.dumps(m) if text is None else text)
    argv = ["batch", option, d] + (["--workers", "0"] if option == "--resume" else [])
    rc, out = cli(argv)
    outcome = fuzz_decided(rc, out)
    if outcome == "refused":
        assert "campaign.json" in out or option in out, out


NUMBER = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([0.0, -1.0, 1e-300, 1e-9, 0.01, 0.5, 2.0, 15.0, 70.0, 200.0, 201.0, 500.0, 3999.0,
                                    4001.0, 1e300, 36000.0]))


def _num(x):
    return repr(float(x))


def mostly(good, bad=NUMBER):
    """Four times in five a value from ``good`` (so that examples get past the other options too)."""
    return st.integers(0, 4).flatmap(lambda k: bad if k == 0 else st.sampled_from(good))


@settings(max_examples=60, **SETTINGS)
@given(airspeed=mostly([0.5, 20.0, 70.0, 250.0, 4000.0]), wind20=st.none() | mostly([0.0, 5.0, 15.0, 200.0]),
       span=st.none() | mostly([0.001, 1.0, 11.4, 1000.0]), duration=mostly([0.1, 2.0, 60.0, 36000.0]),
       dt=mostly([0.001, 0.01, 0.1, 1.0]), altitude=mostly(["0", "100", "3000"], st.sampled_from(["400", "30000", "1e300", "-1", "nan"])),
       out=st.booleans())
def test_fuzz_turbulence_options(tmp_path_factory, airspeed, wind20, span, duration, dt, altitude, out):
    """Any turbulence options: exit 0 (the parameters printed; a CSV's synthesis is the stubbed
    work) only with every value inside its documented range, else exit 2 naming a flag."""
    argv = ["turbulence", "--model", "dryden", f"--altitude-m={altitude}", f"--airspeed-mps={_num(airspeed)}",
            f"--duration-s={_num(duration)}", f"--dt-s={_num(dt)}", "--seed", "1", "--exceedance", "1e-3",
            "--params-json"]
    if wind20 is not None:
        argv.append(f"--wind20-mps={_num(wind20)}")
    if span is not None:
        argv.append(f"--span-m={_num(span)}")
    if out:
        argv += ["--out", tmp_path_factory.mktemp("turb") / "t.csv"]
    rc, text = cli(argv)
    outcome = fuzz_decided(rc, text)
    if outcome == "refused":
        assert re.search(r"field '--[a-z0-9-]+", text), text
    else:
        assert 0 < airspeed <= 4000 and 0 < duration <= 36000 and 0 < dt <= 1 and dt <= duration, argv
        assert (wind20 is None or 0 <= wind20 <= 200) and (span is None or 1e-3 <= span <= 1e3), argv


SCALE = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, 0.05, 0.1, 0.8, 1.0, 2.4, 10.0,
                                                                                   10.5, 1e300]))


@settings(max_examples=30, **SETTINGS)
@given(lo=mostly([0.1, 0.5, 1.0], SCALE), hi=mostly([1.5, 2.4, 10.0], SCALE),
       n=st.one_of(st.integers(2, 9), st.integers(-1, 70)), target=mostly([1.0, 15.0, 60.0]),
       which=st.sampled_from(["--power-scale", "--wing-area-scale"]))
def test_fuzz_takeoff_study_options(tmp_path_factory, lo, hi, n, target, which):
    """The study's grid and target: the work starts exactly when the documented ranges hold."""
    argv = ["takeoff-study", "seaplane-takeoff", f"{which}={_num(lo)}:{_num(hi)}:{n}", f"--target-s={_num(target)}",
            "--out", tmp_path_factory.mktemp("study") / "o"]
    outcome = fuzz_decided(*cli(argv))
    ok = 0.1 <= lo < hi <= 10 and 2 <= n <= 64 and 0 < target <= 60
    assert (outcome == "work") == ok, argv


SOCKET_KINDS = ["victim_file", "folder", "missing_parent", "public_folder", "private_new", "stale_socket", "link",
                "empty", "long", "under_file", "proc", "relative_victim"]


@settings(max_examples=40, **SETTINGS)
@given(kind=st.sampled_from(SOCKET_KINDS), idle=st.sampled_from(["0.02", "30", "0", "-1", "nan", "1e300"]))
def test_fuzz_serve_socket_paths(tmp_path_factory, kind, idle):
    """Whatever is at the socket path: served (the stubbed server) only for nothing in a private
    folder of ours or a stale socket of ours; every other path refused, nothing at it touched and
    no folder made."""
    d = tmp_path_factory.mktemp("srv")
    victim = d / "victim.txt"
    victim.write_text("keep\n")
    public = d / "public"
    public.mkdir()
    os.chmod(public, 0o755)
    link = d / "link"
    link.symlink_to(victim)
    path = {"victim_file": victim, "folder": d, "missing_parent": d / "no" / "s.sock", "public_folder": public / "s",
            "private_new": d / "s.sock", "link": link, "empty": "", "long": d / ("x" * 120),
            "under_file": victim / "s.sock", "proc": "/proc/bmfcp.sock", "relative_victim": os.path.relpath(victim),
            "stale_socket": None}[kind]
    if kind == "stale_socket":
        path = _stale_socket(d / "stale.sock")
    rc, text = cli(["serve", "--socket", path, "--idle-minutes", idle])
    outcome = fuzz_decided(rc, text)
    idle_ok = idle in ("0.02", "30")
    assert (outcome == "work") == (idle_ok and kind in ("private_new", "stale_socket")), (kind, idle, text)
    assert victim.read_text() == "keep\n" and not (d / "no").exists() and link.is_symlink()


PATH_KINDS = ["fresh", "existing_file", "existing_dir", "under_file", "proc", "sys", "dev_null", "fifo", "empty"]


@settings(max_examples=60, **SETTINGS)
@given(command=st.sampled_from(sorted(FILE_OUTPUTS) + sorted(FOLDER_OUTPUTS)), kind=st.sampled_from(PATH_KINDS))
def test_fuzz_output_paths(tmp_path_factory, command, kind):
    """Every command's output path, of any kind: the work starts exactly for a path that can be
    written as the command's file or folder; otherwise exit 2 naming the option; what was at the
    path is kept."""
    d = tmp_path_factory.mktemp("out")
    f = d / "a_file"
    f.write_text("keep\n")
    fifo = d / "a_fifo"
    os.mkfifo(fifo)
    suffix = ".fmu" if command.startswith("export") else ".csv"
    path = {"fresh": d / "new" / f"x{suffix}", "existing_file": f, "existing_dir": d, "under_file": f / "x",
            "proc": f"/proc/bmfcp{suffix}", "sys": f"/sys/bmfcp{suffix}", "dev_null": os.devnull, "fifo": fifo,
            "empty": ""}[kind]
    is_file = command in FILE_OUTPUTS
    rc, text = cli(_argv((FILE_OUTPUTS | FOLDER_OUTPUTS)[command], path, d))
    outcome = fuzz_decided(rc, text)
    ok = {"fresh": True, "existing_file": is_file and not command.startswith("export"),
          "existing_dir": not is_file, "dev_null": is_file and not command.startswith("export")}.get(kind, False)
    assert (outcome in ("work", "ok")) == ok, (command, kind, text)
    if outcome == "refused":
        assert FLAGS[command] in text, text
    if kind != "existing_file" or outcome == "refused":
        assert f.read_text() == "keep\n"
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
