"""Many aircraft: N dispersed 60 s F-16 runs at 120 Hz, bmfcp batched against JSBSim looping.

bmfcp: ``simulate_batch`` (one vmapped compiled program) from the nominal trim with per-run
mass (normal, 2 %), CM position (uniform 20-30 % MAC) and north wind (normal, 2 m/s);
601 output samples per run (10 Hz, all channels) returned as an xarray Dataset.
JSBSim: its f16 after its trim with a dispersed north wind (mass and CM dispersions do not
change the cost of a JSBSim step, so they are left out), M runs one after the other (M < N; the figure is scaled as aircraft-steps per second, which
is what a loop of N runs would give: the runs are independent and of equal length); and, the
fair peer of a batch that uses every core (issue 16), the same runs in one JSBSim process per
core at once: the machine's rate, K x M runs over the slowest process's wall time.

    python benchmarks/bench_batch.py [--runs N] [--jsbsim-runs M] [--repeats R] [--chunk K]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from common import (DT, DURATION, N_STEPS, bmfcp_f16, fmt_stats, jsbsim_f16, jsbsim_fly, jsbsim_rate, machine,
                    result_line, set_ic, stats)


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=1000)
    p.add_argument("--jsbsim-runs", type=int, default=20)
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--chunk", type=int, default=None)
    args = p.parse_args(argv)
    N = args.runs

    bmfcp, ac, tp, patches = bmfcp_f16()
    from bmfcp.boundary.batch import simulate_batch
    rng = np.random.default_rng(1)

    def draw():
        return dict(mass=float(ac.mass) * (1 + 0.02 * rng.standard_normal(N)), xcg_mac=rng.uniform(0.2, 0.3, N),
                    wind=np.stack([rng.normal(0.0, 2.0, N), np.zeros(N), np.zeros(N)], axis=1))

    def run(d):
        return simulate_batch(ac, tp, params={"mass": d["mass"], "xcg_mac": d["xcg_mac"]}, wind=d["wind"],
                              duration=DURATION, dt=DT, output_dt=12 * DT, chunk_size=args.chunk)

    t = time.perf_counter()
    ds = run(draw())
    first = time.perf_counter() - t
    times = []
    for _ in range(args.repeats):
        d = draw()                      # other numbers each time: the compiled program is reused
        t = time.perf_counter()
        ds = run(d)
        times.append(time.perf_counter() - t)
    sb = stats(times)
    steps = N * N_STEPS
    bm_rate = steps / sb["median_s"]
    # Stop.END_TIME (bmfcp.motion.system) is 0; the literal keeps this script runnable against
    # older trees for before/after comparisons (and imports nothing before configure())
    n_ok = int((ds["stop_code"].values == 0).sum())
    mem_mb = sum(v.nbytes for v in ds.data_vars.values()) / 1e6

    fdm = jsbsim_f16()
    js = []
    for k in range(args.jsbsim_runs):
        set_ic(fdm)
        fdm["simulation/do_simple_trim"] = 1
        fdm["atmosphere/wind-north-fps"] = float(rng.normal(0.0, 2.0)) / 0.3048
        t = time.perf_counter()
        jsbsim_fly(fdm)
        js.append(time.perf_counter() - t)
    sj = stats(js)
    js_rate = N_STEPS / sj["median_s"]
    ratio = bm_rate / js_rate
    import os
    cores = max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
    machine_rates = [jsbsim_rate(cores, max(1, args.jsbsim_runs // 2)) * N_STEPS for _ in range(args.repeats)]
    js_machine = float(np.median(machine_rates))
    ratio_machine = bm_rate / js_machine
    print(f"many aircraft: {N} dispersed F-16 runs, {DURATION:g} s at {1 / DT:g} Hz ({steps:.3g} aircraft-steps)")
    print(f"  bmfcp first call (compilation + run) {first:.2f} s; {n_ok}/{N} runs reached the end; "
          f"kept output {mem_mb:.0f} MB")
    print(fmt_stats(f"bmfcp simulate_batch, {N} runs", sb))
    print(fmt_stats(f"JSBSim one run ({args.jsbsim_runs} runs timed)", sj))
    print(f"  aircraft-steps/s: bmfcp {bm_rate:.3g}, JSBSim {js_rate:.3g} "
          f"(JSBSim for {N} runs: {N * sj['median_s']:.1f} s, scaled from {args.jsbsim_runs})")
    print(f"  ratio bmfcp / JSBSim aircraft-steps per second: {ratio:.2f} (one JSBSim process)")
    print(f"  JSBSim with {cores} processes at once: {js_machine:.3g} aircraft-steps/s (median of "
          f"{len(machine_rates)}: {', '.join(f'{r:.3g}' for r in machine_rates)}); "
          f"ratio per machine {ratio_machine:.2f} (issue 16: >= 20, ambition 30)")
    result_line("batch", {"runs": N, "bmfcp": sb, "jsbsim_per_run": sj, "bmfcp_steps_per_s": bm_rate,
                          "jsbsim_steps_per_s": js_rate, "ratio": ratio, "first_call_s": first,
                          "jsbsim_machine_steps_per_s": js_machine, "jsbsim_processes": cores,
                          "ratio_per_machine": ratio_machine,
                          "jsbsim_runs_timed": args.jsbsim_runs, "patches": patches, "machine": machine()})


if __name__ == "__main__":
    main()
