"""Campaigns on Dask (boundary/campaign.py, issue 15): real processes on 127.0.0.1 only.

One small campaign (the F-18 for 2 s, 24 runs in 6 chunks of 4, two dispersions) flown in this
process without Dask (``--workers 0``, the reference), on a local cluster of two worker
processes, on a scheduler and two ``dask worker`` processes started here, with a worker killed
mid-campaign, and with the client killed and the campaign resumed: every store must hold the
reference's bits, every run once. The services started here are stopped here (also on failure).
No timing assertions: speed lives in benchmarks/bench_campaign.py.
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from bmfcp.boundary import batch, campaign
from bmfcp.boundary.batch import batch_main

SCENARIO = ('name = "short"\naircraft = "f18harv"\nduration_s = 2.0\ndt_s = 0.01\noutput_dt_s = 0.1\n'
            '[initial]\ntype = "trim"\nspeed_mps = 80.0\naltitude_m = 1000.0\n'
            '[plots]\nchannels = ["altitude_m", "alpha_deg"]\n')
N, CHUNK = 24, 4
N_CHUNKS = N // CHUNK
DISPERSE = ["--disperse", "mass_kg=normal(15000,300)", "--disperse", "alpha_deg=uniform(-5,20)"]
DASK = str(Path(sys.executable).with_name("dask"))


def campaign_args(sc, out, seed=5):
    return ["batch", str(sc), "--runs", str(N), "--chunk", str(CHUNK), "--seed", str(seed), *DISPERSE, "--out", str(out)]


def cli(args, *, env=None, timeout=300):
    """``bmfcp ARGS`` in a fresh process (the CLI as users run it)."""
    return subprocess.run([sys.executable, "-m", "bmfcp.boundary.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, **(env or {})})


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def assert_same_store(a: Path, b: Path):
    """Every variable, coordinate and attribute of the two campaigns' stores equal, bit for bit
    (NaN where NaN), and the same summary.csv text."""
    with xr.open_zarr(a / campaign.STORE, consolidated=False) as x, xr.open_zarr(b / campaign.STORE,
                                                                                consolidated=False) as y:
        assert sorted(x.variables) == sorted(y.variables)
        assert x.attrs == y.attrs
        for k in x.variables:
            u, v = x[k].values, y[k].values
            assert u.dtype == v.dtype and u.shape == v.shape, k
            if u.dtype.kind == "f":
                assert np.array_equal(u.view(np.int64), v.view(np.int64)), k        # the bits
            else:
                assert np.array_equal(u, v), k
            assert x[k].attrs == y[k].attrs, k
    assert (a / "summary.csv").read_bytes() == (b / "summary.csv").read_bytes()


def attempts(out: Path, i: int) -> list[str]:
    p = campaign.Layout(out).attempts(i)
    return p.read_text().splitlines() if p.exists() else []


def compiled_once_per_process(out: Path):
    """Each process that flew chunks traced (compiled) the chunk program at most once, before its
    first chunk: the batch program's trace count its markers record is the same in all of them,
    1 (a worker) or 0 (the client with --workers 0, whose store layout traced the program with
    jax.eval_shape: the cached trace is compiled without tracing again)."""
    lay = campaign.Layout(out)
    seen = {}
    for i in lay.complete(N_CHUNKS):
        m = json.loads(lay.marker(i).read_text())
        seen.setdefault(m["pid"], set()).add(m["traces_in_process"])
    return all(len(v) == 1 and v <= {0, 1} for v in seen.values()), seen


def assert_every_run_once(out: Path):
    lay = campaign.Layout(out)
    assert lay.complete(N_CHUNKS) == list(range(N_CHUNKS))
    table = pd.read_csv(out / "summary.csv")
    assert list(table["run"]) == list(range(N))
    with xr.open_zarr(lay.store, consolidated=False) as s:
        assert list(s["run"].values) == list(range(N))
        assert bool((s["valid"].values[:, 0] == 1).all())            # every run's first sample written


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    p = tmp_path_factory.mktemp("campaign") / "short.toml"
    p.write_text(SCENARIO)
    return p


@pytest.fixture(scope="module")
def reference(scenario):
    """The campaign in one process, without Dask (``--workers 0``)."""
    out = scenario.parent / "reference"
    r = cli(campaign_args(scenario, out) + ["--workers", "0"])
    assert r.returncode == 0, r.stderr + r.stdout
    return out


@pytest.fixture(scope="module")
def dask_cluster(scenario):
    """A ``dask scheduler`` and two ``dask worker`` processes (``--nthreads 1``, no nanny) on
    127.0.0.1; the workers sleep 1 s between flying a chunk and writing it (so a test can kill one
    mid-chunk). Stopped at the end, also on failure."""
    port = free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, campaign.DELAY_ENV: "1.0"}
    procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)]
    try:
        from distributed import Client
        deadline = time.monotonic() + 60
        while True:                                   # the scheduler listening
            try:
                with socket.create_connection(("127.0.0.1", port), timeout=1):
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        for _ in range(2):
            procs.append(subprocess.Popen([DASK, "worker", addr, "--nthreads", "1", "--no-nanny", "--host",
                                           "127.0.0.1", "--no-dashboard"], stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL, env=env))
        with Client(addr, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
        yield addr, procs[1:]
    finally:
        for p in procs[::-1]:
            if p.poll() is None:
                p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


# ----------------------------------------------------------------------------------------------
# deterministic draws
# ----------------------------------------------------------------------------------------------

def test_run_k_draws_depend_on_seed_and_k_only():
    disp = [batch.parse_dispersion(s) for s in ("mass_kg=normal(15000,300)", "alpha_deg=uniform(-5,20)", "throttle=0.5")]
    whole = batch.draw_values(disp, 7, 10)
    part = batch.draw_values(disp, 7, 4, first=6)
    for k in whole:
        np.testing.assert_array_equal(whole[k][6:], part[k])
    g = np.random.default_rng(np.random.SeedSequence(7).spawn(4)[3])     # run 3: its own stream, the order given
    assert whole["mass_kg"][3] == g.normal(15000, 300) and whole["alpha_deg"][3] == g.uniform(-5, 20)
    assert not np.array_equal(batch.draw_values(disp, 8, 10)["mass_kg"], whole["mass_kg"])


# ----------------------------------------------------------------------------------------------
# the same bits in-process, on a local cluster, on a scheduler; the in-process batch
# ----------------------------------------------------------------------------------------------

def test_reference_campaign_files(reference):
    lay = campaign.Layout(reference)
    m = json.loads(lay.manifest.read_text())
    assert (m["runs"], m["chunk_size"], m["n_chunks"], m["seed"]) == (N, CHUNK, N_CHUNKS, 5)
    assert m["dispersions"][0] == ["mass_kg", "normal", 15000.0, 300.0] and len(m["scenario_sha256"]) == 64
    assert_every_run_once(reference)
    for i in range(N_CHUNKS):                                  # each chunk flown once
        assert [line.split()[-1] for line in attempts(reference, i)] == ["start", "done"]
    ok, seen = compiled_once_per_process(reference)              # 6 chunks, one program
    assert ok and len(seen) == 1, seen
    # the drawn values in the store are the per-run draws
    drawn = batch.draw_values([batch.parse_dispersion(s) for s in DISPERSE[1::2]], 5, N)
    with xr.open_zarr(lay.store, consolidated=False) as s:
        np.testing.assert_array_equal(s["mass_kg"].values, drawn["mass_kg"])
        np.testing.assert_array_equal(s["alpha_deg_dispersed"].values, drawn["alpha_deg"])
        alt = s["altitude_m"].values
    # statistics and envelopes from the store (dask), equal to the same reductions in memory
    summary = json.loads((reference / "summary.json").read_text())
    assert summary["runs"] == N and sum(summary["stops"].values()) == N
    np.testing.assert_allclose(summary["envelopes"]["altitude_m"]["mean"], np.nanmean(alt, axis=0), rtol=1e-14)
    np.testing.assert_array_equal(summary["envelopes"]["altitude_m"]["max"], np.nanmax(alt, axis=0))
    assert (reference / "plots" / "envelopes.png").stat().st_size > 0
    # a task for a complete chunk returns at once and flies nothing
    info = campaign.run_chunk(b"", "unused", str(reference), 2, 8, 12, CHUNK)
    assert info["skipped"] and len(attempts(reference, 2)) == 2


def _chunk_files(store: Path, i: int) -> dict:
    """The bytes of chunk ``i`` (along run) of every array of a Zarr v3 store (``<array>/c/<i>[/...]``)."""
    out = {}
    for p in sorted(store.rglob("*")):
        parts = p.relative_to(store).parts
        if p.is_file() and "c" in parts and parts[parts.index("c") + 1:parts.index("c") + 2] == (str(i),):
            out[str(p.relative_to(store))] = p.read_bytes()
    return out


def test_region_write_writes_the_bytes_of_xarray(reference, tmp_path):
    """The chunk write (every array at once through zarr's asynchronous API) leaves the same bytes
    in the store as ``Dataset.to_zarr(region=...)``: the reference's chunk 2, its files removed,
    written back both ways from the decoded data (integers, floats, text)."""
    src = reference / campaign.STORE
    with xr.open_zarr(src, consolidated=False) as s:
        region = s.isel(run=slice(8, 12)).load()
    region = campaign._store_form(region.drop_vars([k for k in region.variables
                                                    if not region[k].dims or region[k].dims[0] != "run"]))
    kinds = {region[k].dtype.kind for k in region.variables}
    assert {"i", "f"} <= kinds and kinds & {"O", "T"}, kinds                # integers, floats, text
    # (the index coordinate, run, is written with the store's layout; a region write leaves it)
    original = {k: v for k, v in _chunk_files(src, 2).items() if k.split("/")[0] not in region.indexes}
    assert len(original) > len(region.variables) // 2       # (a chunk of fill values has no file)
    stores = {}
    for how in ("direct", "xarray"):
        d = tmp_path / how
        shutil.copytree(src, d)
        for rel in original:
            (d / rel).unlink()
        if how == "direct":
            campaign.write_region(d, region, 8, 12)
        else:
            region.to_zarr(d, region={"run": slice(8, 12)}, consolidated=False)
        stores[how] = {k: v for k, v in _chunk_files(d, 2).items() if k.split("/")[0] not in region.indexes}
    assert stores["direct"] == stores["xarray"] == original


def test_flight_slots():
    """A worker flies on all but one of its threads (the last one writes), at least one."""
    assert [campaign.flight_slots(n) for n in (1, 2, 3, 8)] == [1, 1, 2, 7]


def test_campaign_equals_the_in_process_batch(reference, scenario, capsys):
    """The in-process batch (no flag: batch.nc, the runs split over the CPU devices) holds the
    same runs; its last bits may differ (one device per chunk in a campaign, a split run axis is
    another program), to 1e-12."""
    out = scenario.parent / "inprocess"
    assert batch_main(campaign_args(scenario, out)[1:]) == 0
    capsys.readouterr()
    with xr.open_dataset(out / "batch.nc") as f, xr.open_zarr(reference / campaign.STORE, consolidated=False) as s:
        for k in f.variables:
            u, v = s[k].values, f[k].values
            if u.dtype.kind == "f":
                np.testing.assert_allclose(u, v, rtol=1e-12, atol=1e-12, err_msg=k)
            elif u.dtype.kind in "iub":
                assert np.array_equal(u, v), k
            else:                                              # text
                assert [str(x) for x in u.ravel()] == [str(x) for x in v.ravel()], k


def test_local_cluster_gives_the_same_bits(reference, scenario):
    out = scenario.parent / "local2"
    r = cli(campaign_args(scenario, out) + ["--workers", "2"])
    assert r.returncode == 0, r.stderr + r.stdout
    assert "2 workers" in r.stdout and "campaign: 24/24 runs (100 %)" in r.stderr
    assert_same_store(reference, out)
    ok, seen = compiled_once_per_process(out)
    assert ok and set().union(*seen.values()) == {1}, seen              # two workers, one trace each
    s = cli(["batch", "--status", out])
    assert s.returncode == 0 and f"complete: {N_CHUNKS} of {N_CHUNKS} chunks, {N} of {N} runs" in s.stdout


def test_scheduler_and_dask_workers_give_the_same_bits(reference, scenario, dask_cluster):
    addr, _ = dask_cluster
    out = scenario.parent / "sched"
    r = cli(campaign_args(scenario, out) + ["--scheduler", addr])
    assert r.returncode == 0, r.stderr + r.stdout
    assert addr in r.stdout
    assert_same_store(reference, out)
    ok, seen = compiled_once_per_process(out)
    assert ok and set().union(*seen.values()) == {1}, seen              # two workers, one trace each


# ----------------------------------------------------------------------------------------------
# nothing lost, nothing twice
# ----------------------------------------------------------------------------------------------

def _wait_for(cond, timeout, what):
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def test_a_worker_killed_mid_chunk(reference, scenario, dask_cluster):
    """SIGKILL a worker while it flies a chunk: the scheduler re-runs the chunk on the other
    worker, the campaign completes, every run once, the reference's bits. (Runs last: it leaves
    the cluster one worker.)"""
    addr, workers = dask_cluster
    victim = workers[0]
    out = scenario.parent / "killed-worker"
    proc = subprocess.Popen([sys.executable, "-m", "bmfcp.boundary.cli", *campaign_args(scenario, out),
                             "--scheduler", addr], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lay = campaign.Layout(out)

        def victim_mid_chunk():
            for i in range(N_CHUNKS):
                lines = attempts(out, i)
                if lines and lines[-1].split()[2:] == [str(victim.pid), "start"] and not lay.marker(i).exists():
                    return i
            return None
        # stopped (SIGSTOP) before it is looked at, the victim cannot finish the chunk in between
        hit, deadline = None, time.monotonic() + 240
        while hit is None:
            _wait_for(lambda: victim_mid_chunk() is not None, max(1.0, deadline - time.monotonic()),
                      "the worker to start a chunk")
            victim.send_signal(signal.SIGSTOP)
            hit = victim_mid_chunk()
            if hit is None:                       # it wrote the marker just before it was stopped
                victim.send_signal(signal.SIGCONT)
        victim.send_signal(signal.SIGKILL)
        victim.wait(timeout=30)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr + stdout
    assert_every_run_once(out)
    starts = [line for line in attempts(out, hit) if line.endswith("start")]
    assert len(starts) == 2 and starts[0].split()[2] == str(victim.pid)      # killed there, re-run elsewhere
    assert_same_store(reference, out)


def test_client_killed_then_resumed(reference, scenario):
    """SIGKILL the client (and its local cluster: the whole process group) after two chunks are
    complete; --resume runs only the others: completed chunks are neither flown nor written
    again (their attempt logs and markers unchanged), every run once, the reference's bits."""
    out = scenario.parent / "killed-client"
    proc = subprocess.Popen([sys.executable, "-m", "bmfcp.boundary.cli", *campaign_args(scenario, out),
                             "--workers", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, campaign.DELAY_ENV: "1.0"}, start_new_session=True)
    lay = campaign.Layout(out)
    try:
        _wait_for(lambda: len(lay.complete(N_CHUNKS)) >= 2, 240, "two complete chunks")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    time.sleep(0.5)
    done = lay.complete(N_CHUNKS)
    assert len(done) < N_CHUNKS, "the campaign finished before the client was killed: nothing to resume"
    before = {i: (lay.marker(i).stat().st_mtime_ns, lay.marker(i).read_bytes(), attempts(out, i)) for i in done}
    assert not (out / "summary.csv").exists()
    s = cli(["batch", "--status", out])
    assert s.returncode == 0 and f"complete: {len(done)} of {N_CHUNKS} chunks" in s.stdout and "--resume" in s.stdout
    r = cli(["batch", "--resume", out, "--workers", "0"])                 # another executor: the same bits
    assert r.returncode == 0, r.stderr + r.stdout
    assert f"resuming {out}: {len(done)} of {N_CHUNKS} chunks complete, {N_CHUNKS - len(done)} to run" in r.stdout
    for i in done:
        assert (lay.marker(i).stat().st_mtime_ns, lay.marker(i).read_bytes(), attempts(out, i)) == before[i]
        # one attempt, flown once; its "done" line follows the marker (the commit point), so a
        # kill that lands between the two leaves a complete chunk whose log ends at "start"
        assert [line.split()[-1] for line in attempts(out, i)] in (["start", "done"], ["start"])
    assert_every_run_once(out)
    assert_same_store(reference, out)


# ----------------------------------------------------------------------------------------------
# bad input: exit 2, a clear message, nothing overwritten
# ----------------------------------------------------------------------------------------------

def _snapshot(d: Path) -> dict:
    return {str(p.relative_to(d)): (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted(d.rglob("*")) if p.is_file()}


def test_unreachable_scheduler_is_bad_input(scenario, capsys):
    out = scenario.parent / "unreachable"
    addr = f"tcp://127.0.0.1:{free_port()}"
    assert batch_main(campaign_args(scenario, out)[1:] + ["--scheduler", addr, "--connect-timeout", "2"]) == 2
    err = capsys.readouterr().err
    assert "'--scheduler'" in err and addr in err and "cannot reach the Dask scheduler" in err
    assert not out.exists()                                    # nothing made


def test_a_folder_holding_another_campaign_is_refused(reference, scenario, capsys):
    before = _snapshot(reference)
    assert batch_main(campaign_args(scenario, reference, seed=6)[1:] + ["--workers", "0"]) == 2
    err = capsys.readouterr().err
    assert "holds another campaign" in err and "'seed'" in err and "nothing was changed" in err
    assert batch_main(campaign_args(scenario, reference)[1:] + ["--workers", "0"]) == 2
    assert f"--resume {reference}" in capsys.readouterr().err
    assert _snapshot(reference) == before


def test_resume_of_a_folder_that_is_not_a_campaign(tmp_path, reference, capsys):
    assert batch_main(["--resume", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "not a campaign folder" in err and "'--resume'" in err
    (tmp_path / campaign.MANIFEST).write_text('{"kind": "something else"}')
    before = _snapshot(tmp_path)
    assert batch_main(["--resume", str(tmp_path)]) == 2
    assert "not a bmfcp campaign manifest" in capsys.readouterr().err
    assert batch_main(["--resume", str(tmp_path / "nosuch")]) == 2
    assert "no such folder" in capsys.readouterr().err
    assert batch_main(["--status", str(tmp_path)]) == 2
    assert _snapshot(tmp_path) == before
    assert batch_main(["--resume", str(reference), "--runs", "3"]) == 2       # a resume takes DIR's settings
    assert "--resume takes the campaign's own settings" in capsys.readouterr().err


def _same_runs(a: Path, b: Path):
    """Every variable of two campaigns' stores equal, bit for bit (their attributes name their
    own scenario files and --set texts)."""
    with xr.open_zarr(a / campaign.STORE, consolidated=False) as x, xr.open_zarr(b / campaign.STORE,
                                                                                consolidated=False) as y:
        assert sorted(x.variables) == sorted(y.variables)
        for k in x.variables:
            u, v = x[k].values, y[k].values
            assert u.dtype == v.dtype and u.shape == v.shape, k
            assert np.array_equal(u.view(np.int64), v.view(np.int64)) if u.dtype.kind == "f" else np.array_equal(u, v), k


def test_set_is_kept_by_the_campaign_and_applied_again_on_resume(scenario, capsys):
    """``--set`` in a campaign: the runs of the edited scenario file (the bits), the texts in
    campaign.json; a resumed campaign applies them again (the chunk flown again is the same bits),
    ``--resume`` with ``--set`` and another ``--set`` into the folder are refused."""
    small = ["--runs", "8", "--chunk", "4", "--seed", "2", "--disperse", "mass_kg=normal(15000,300)", "--workers", "0"]
    edited = scenario.parent / "short-85.toml"
    edited.write_text(SCENARIO.replace("speed_mps = 80.0", "speed_mps = 85.0"))
    a, b = scenario.parent / "set-a", scenario.parent / "set-b"
    assert batch_main([str(scenario), *small, "--set", "initial.speed_mps=85", "--out", str(a)]) == 0
    assert "--set initial.speed_mps=85 (every run)" in capsys.readouterr().out
    assert batch_main([str(edited), *small, "--out", str(b)]) == 0
    m = json.loads(campaign.Layout(a).manifest.read_text())
    assert m["overrides"] == ["initial.speed_mps=85"] and json.loads(campaign.Layout(b).manifest.read_text())["overrides"] == []
    assert json.loads((a / "summary.json").read_text())["overrides"] == ["initial.speed_mps=85"]
    _same_runs(a, b)
    with xr.open_zarr(a / campaign.STORE, consolidated=False) as s:
        assert abs(float(s["airspeed_mps"].values[0, 0]) - 85.0) < 1e-9
    capsys.readouterr()
    assert batch_main(["--status", str(a)]) == 0
    assert "--set initial.speed_mps=85" in capsys.readouterr().out
    # a chunk not complete (its marker gone, as after a kill before it): --resume flies it again
    lay = campaign.Layout(a)
    lay.marker(1).unlink()
    (a / "summary.csv").unlink()
    assert batch_main(["--resume", str(a), "--workers", "0"]) == 0
    assert "1 to run" in capsys.readouterr().out
    _same_runs(a, b)
    assert [line.split()[-1] for line in attempts(a, 1)] == ["start", "done", "start", "done"]
    before = _snapshot(a)
    assert batch_main(["--resume", str(a), "--set", "initial.speed_mps=90"]) == 2
    err = capsys.readouterr().err
    assert "'--set'" in err and "--resume takes the campaign's own settings" in err
    assert batch_main([str(scenario), *small, "--set", "initial.speed_mps=90", "--out", str(a)]) == 2
    err = capsys.readouterr().err
    assert "holds another campaign" in err and "'overrides'" in err
    assert _snapshot(a) == before


def test_negative_workers_is_bad_input(scenario, capsys):
    """``--workers -1`` is refused (it is not ``--workers`` alone, one worker per core)."""
    out = scenario.parent / "negative-workers"
    assert batch_main(campaign_args(scenario, out)[1:] + ["--workers", "-1"]) == 2
    err = capsys.readouterr().err
    assert "--workers" in err and "whole number >= 0" in err and "-1" in err
    assert not out.exists()
