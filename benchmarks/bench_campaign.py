"""Campaigns on Dask (issue 15): dispersed 60 s F-16 runs at 120 Hz, runs per second in-process
and on a local Dask cluster of 1 and 2 worker processes, the Dask (and store) overhead against
in-process ``simulate_batch``, and JSBSim flown the same way (one process per core).

The campaign: ``benchmarks/f16-level.toml`` (the NESC F-16 trim, 60 s at 120 Hz, outputs at
10 Hz) with ``mass_kg=normal(9298.6,186)``, ``xcg_mac=uniform(0.2,0.3)``,
``wind_north_mps=normal(0,2)``, seed 1, chunks of ``--chunk`` runs.

* in-process, two ways: ``simulate_batch`` of all N runs as ``bmfcp batch`` without flags does
  it (the runs split over the CPU devices, one per core, chunks of 128 per device), and on one
  device in chunks of C (the program a campaign task runs, one after the other);
* a campaign on a local cluster of K workers (``--workers K``'s cluster, two threads each: one flies, one writes):
  the chunk tasks from submission to the last completion marker, each task flying its chunk,
  writing it into the Zarr store, its summary rows, fsync and marker; the workers warmed first
  (each compiled the program, as it does once per campaign), the store laid out before the clock
  starts (timed apart, as is the end: summary.csv, summary.json, envelopes from the store);
* JSBSim: its f16 after its trim, a dispersed north wind, ``--jsbsim-runs`` runs in each of K
  processes at once (K = 1, 2), runs/s = K x M / the slowest process's wall time.

Overhead = in-process runs/s on the same cores / campaign runs/s - 1 (target < 10 %).

    python benchmarks/bench_campaign.py [--runs N] [--chunk C] [--repeats R] [--jsbsim-runs M]
"""
from __future__ import annotations

import argparse
import io
import json
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from common import DT, DURATION, HERE, N_STEPS, fmt_stats, jsbsim_rate, machine, result_line, stats

DISPERSE = ["mass_kg=normal(9298.6,186)", "xcg_mac=uniform(0.2,0.3)", "wind_north_mps=normal(0,2)"]


def _warm(payload, key, chunk):
    """On a worker: unpickle the setup (cached) and compile the chunk program (what a worker
    does once per campaign, before its first chunk)."""
    from bmfcp.boundary import campaign
    from bmfcp.boundary.batch import simulate_batch
    campaign._configure_once()
    setup = campaign._setup_from(payload, key)
    _, kw = campaign._padded_runs(setup, 0, chunk, chunk)
    simulate_batch(setup.aircraft, kw.pop("initials"), chunk_size=chunk, devices=campaign._chunk_devices(), **kw)
    return True


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=2000)
    p.add_argument("--chunk", type=int, default=128)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--jsbsim-runs", type=int, default=10, help="runs per JSBSim process")
    p.add_argument("--workers", default="1,2")
    p.add_argument("--tmp", default=None, help="folder for the campaigns' stores (default: a temporary one)")
    args = p.parse_args(argv)
    N, C = args.runs, args.chunk
    ks = [int(k) for k in args.workers.split(",")]

    import bmfcp
    bmfcp.configure()
    import jax

    from bmfcp.boundary import campaign
    from bmfcp.boundary.batch import load_batch_scenario, parse_dispersion, prepare_batch, simulate_batch
    sc = load_batch_scenario(str(HERE / "f16-level.toml"))
    disp = [parse_dispersion(s) for s in DISPERSE]
    setup = prepare_batch(sc, disp, N, 1, memory_runs=C)
    kw = setup.runs(0, N)
    initials = kw.pop("initials")
    out = {"runs": N, "chunk": C, "duration_s": DURATION, "dt_s": DT, "machine": machine()}

    def inproc(chunk, devices):
        return lambda: simulate_batch(setup.aircraft, initials, chunk_size=chunk, devices=devices, **kw)

    payload, key = campaign.setup_payload(setup)
    root = Path(args.tmp or tempfile.mkdtemp(prefix="bmfcp-bench-campaign-"))
    clusters = {}

    def campaign_once(k, r):
        """One timed campaign on the warm cluster of k workers: (tasks s, store layout s, finish s)."""
        client = clusters[k][1]
        d = root / f"w{k}-{r}"
        shutil.rmtree(d, ignore_errors=True)
        lay = campaign.Layout(d)
        lay.chunks.mkdir(parents=True)
        m = campaign.new_manifest(sc, disp, DISPERSE, N, 1, min(C, N))
        m["inputs_sha256"] = campaign.inputs_digest(setup)
        campaign.write_atomic(lay.manifest, json.dumps(m))
        t = time.perf_counter()
        campaign.init_store(setup, lay, m["chunk_size"], m)
        t_init = time.perf_counter() - t
        bar = campaign.Progress(N, 0, stream=io.StringIO())
        t = time.perf_counter()
        failed = campaign._run_tasks(client, payload, key, lay, list(range(m["n_chunks"])), m, bar, lambda *_: None)
        t_tasks = time.perf_counter() - t
        assert not failed, failed
        t = time.perf_counter()
        campaign.finish(d, m, say=None)
        t_end = time.perf_counter() - t
        shutil.rmtree(d, ignore_errors=True)
        return t_tasks, t_init, t_end

    names = {"ip_all": "in-process, split over the CPU devices (bmfcp batch)",
             "ip_one": "in-process, one device, chunks of C"}
    fns = {"ip_all": inproc(None, None), "ip_one": inproc(C, jax.devices()[:1])}
    first = {}
    for n_, fn in fns.items():                 # compile
        t = time.perf_counter()
        fn()
        first[n_] = time.perf_counter() - t
    info = {}
    try:
        for k in ks:                           # start and warm every cluster before any timing
            t = time.perf_counter()
            clusters[k] = campaign._local_cluster(k)
            t_start = time.perf_counter() - t
            t = time.perf_counter()
            clusters[k][1].run(_warm, payload, key, C)
            info[k] = {"cluster_start_s": t_start, "warm_compile_s": time.perf_counter() - t}
        times = {n_: [] for n_ in fns} | {k: [] for k in ks}
        inits, ends = {k: [] for k in ks}, {k: [] for k in ks}
        for r in range(args.repeats):          # interleaved, so the machine's load drifts over all alike
            for n_, fn in fns.items():
                t = time.perf_counter()
                fn()
                times[n_].append(time.perf_counter() - t)
            for k in ks:
                a, b, c = campaign_once(k, r)
                times[k].append(a)
                inits[k].append(b)
                ends[k].append(c)
            print(f"  repeat {r}: " + ", ".join(f"{x}: {times[x][-1]:.2f} s" for x in times), flush=True)
    finally:
        for cluster, client in clusters.values():
            client.close()
            cluster.close()
    if args.tmp is None:
        shutil.rmtree(root, ignore_errors=True)
    rates = {}
    for n_ in fns:
        s = stats(times[n_])
        rates[names[n_]] = {"time": s, "runs_per_s": {"median": N / s["median_s"], "min": N / s["max_s"], "max": N / s["min_s"]},
                            "first_call_s": first[n_]}
        print(fmt_stats(names[n_], s), f" first call {first[n_]:.1f} s; {N / s['median_s']:.1f} runs/s "
              f"(min {N / s['max_s']:.1f}, max {N / s['min_s']:.1f})", flush=True)
    camp = {}
    for k in ks:
        s = stats(times[k])
        camp[k] = {"time": s, "runs_per_s": {"median": N / s["median_s"], "min": N / s["max_s"], "max": N / s["min_s"]}, **info[k],
                   "store_layout": stats(inits[k]), "finish": stats(ends[k])}
        print(fmt_stats(f"campaign, local cluster of {k} worker(s)", s),
              f" {N / s['median_s']:.1f} runs/s (min {N / s['max_s']:.1f}, max {N / s['min_s']:.1f}); "
              f"cluster start {info[k]['cluster_start_s']:.1f} s, warm-up (compile) {info[k]['warm_compile_s']:.1f} s, "
              f"store layout median {stats(inits[k])['median_s']:.2f} s, finish median "
              f"{stats(ends[k])['median_s']:.2f} s", flush=True)

    ip2 = rates["in-process, split over the CPU devices (bmfcp batch)"]["runs_per_s"]["median"]
    ip1 = rates["in-process, one device, chunks of C"]["runs_per_s"]["median"]
    overhead = {}
    for k in ks:
        ref = ip1 if k == 1 else ip2
        overhead[k] = ref / camp[k]["runs_per_s"]["median"] - 1.0
        print(f"  overhead of the campaign on {k} worker(s) against in-process on the same cores "
              f"({'one device' if k == 1 else 'all devices'}), medians: {100 * overhead[k]:+.1f} %; "
              f"against in-process on one device: {100 * (ip1 * min(k, 2) / camp[k]['runs_per_s']['median'] - 1):+.1f} % "
              f"(k x the one-device rate)")

    js = {}
    for k in ks:
        rs = [jsbsim_rate(k, args.jsbsim_runs) for _ in range(args.repeats)]
        js[k] = {"runs_per_s": {"median": float(np.median(rs)), "min": min(rs), "max": max(rs)}}
        print(f"  JSBSim, {k} process(es) x {args.jsbsim_runs} runs: median {np.median(rs):.2f} runs/s "
              f"(min {min(rs):.2f}, max {max(rs):.2f})", flush=True)
    for k in ks:
        print(f"  ratio campaign / JSBSim runs per second, {k} worker(s) / process(es): "
              f"{camp[k]['runs_per_s']['median'] / js[k]['runs_per_s']['median']:.1f}")
    print(f"  one run = {N_STEPS} steps; runs/s x {N_STEPS} = aircraft-steps/s")
    result_line("campaign", {**out, "in_process": rates, "campaign": camp, "overhead": overhead, "jsbsim": js})


if __name__ == "__main__":
    main()
