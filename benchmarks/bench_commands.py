"""Whole commands as a user feels them: process start to exit, warm (the compilation cache
filled by a first run) and cold (an empty cache: ``BMFCP_JAX_CACHE`` a new folder), with
minimum/median/maximum over repeats; and JSBSim's whole process for a flight of the same
length written to CSV (a 90 s F-16 flight at 120 Hz from Python: load, trim, run, write), the
peer of issue 16's targets. Then the same warm commands through a running ``bmfcp serve``
(docs/server.md: each command a process forked from one that has imported bmfcp and JAX),
timed the same way, from the caller's start to its exit.

    python benchmarks/bench_commands.py [--repeats R] [--cold-repeats C] [--only help,trim,...] [--no-served]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from common import ALT_M, JSBSIM_F16_TRIMMED, VT_MPS, fmt_stats, machine, result_line, run_process, stats

PY = sys.executable
BMFCP = [PY, "-m", "bmfcp.boundary.cli"]
OUT = Path(tempfile.mkdtemp(prefix="bmfcp-bench-cmd-"))

COMMANDS = {
    "help": ["--help"],
    "aircraft_list": ["aircraft", "list"],
    "scenarios_list": ["scenarios", "list"],
    "trim_f16": ["trim", "f16", "--speed-mps", f"{VT_MPS:.8f}", "--altitude-m", f"{ALT_M:.4f}"],
    "run_carrier_landing": ["run", "carrier-landing", "--out", str(OUT / "cl")],
    "run_carrier_landing_nonlinear": ["run", "carrier-landing-nonlinear", "--out", str(OUT / "cln")],
    "run_seaplane_landing": ["run", "seaplane-landing", "--out", str(OUT / "sl")],
}
TARGETS = {"help": 0.3, "aircraft_list": 0.3, "scenarios_list": 0.3, "trim_f16": 1.0, "run_carrier_landing": 2.0,
           "run_carrier_landing_nonlinear": 2.0, "run_seaplane_landing": 3.0}

JSBSIM_90S = (JSBSIM_F16_TRIMMED +
              "import csv\n"
              "rows = []\n"
              "for k in range(10800):\n"
              "    f.run()\n"
              "    rows.append((f.get_sim_time(), f['position/h-sl-ft'], f['attitude/theta-deg'], f['aero/alpha-deg'],"
              " f['velocities/vt-fps']))\n"
              "with open({out!r}, 'w', newline='') as fh:\n"
              "    csv.writer(fh).writerows(rows)\n")
run = run_process
SERVED = ("trim_f16", "run_carrier_landing", "run_carrier_landing_nonlinear", "run_seaplane_landing")


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--cold-repeats", type=int, default=1)
    ap.add_argument("--only", default=",".join(COMMANDS))
    ap.add_argument("--no-served", action="store_true", help="skip the runs through `bmfcp serve`")
    args = ap.parse_args(argv)
    names = [n for n in args.only.split(",") if n]
    base = dict(os.environ, BMFCP_SERVER="off")       # (a server the user runs is not used here)
    warm_cache = tempfile.mkdtemp(prefix="bmfcp-bench-warm-")
    res = {"machine": machine(), "commands": {}}
    print(f"whole commands, process start to exit ({args.repeats} warm, {args.cold_repeats} cold)")
    for n in names:
        cmd = BMFCP + COMMANDS[n]
        cold = [run(cmd, dict(base, BMFCP_JAX_CACHE=tempfile.mkdtemp(prefix="bmfcp-bench-cold-")))
                for _ in range(args.cold_repeats)]
        env = dict(base, BMFCP_JAX_CACHE=warm_cache)
        run(cmd, env)                                   # fill the warm cache
        warm = [run(cmd, env) for _ in range(args.repeats)]
        res["commands"][n] = {"cold": stats(cold), "warm": stats(warm), "target_warm_s": TARGETS.get(n)}
        print(fmt_stats(f"{n} warm", stats(warm)))
        print(fmt_stats(f"{n} cold", stats(cold)))
    served = [n for n in names if n in SERVED] if not args.no_served else []
    if served:
        env = dict(base, BMFCP_JAX_CACHE=warm_cache, BMFCP_SERVER=str(Path(tempfile.mkdtemp(prefix="bs", dir="/tmp"))
                                                                    / "s.sock"))
        from bmfcp.boundary.server import spawn
        proc = spawn(env["BMFCP_SERVER"], OUT / "server.log", env=env)
        try:
            for n in served:
                cmd = BMFCP + COMMANDS[n]
                run(cmd, env)
                warm = [run(cmd, env) for _ in range(args.repeats)]
                res["commands"][n]["served"] = stats(warm)
                print(fmt_stats(f"{n} through bmfcp serve", stats(warm)))
        finally:
            proc.terminate()
            proc.wait(timeout=60)
        n_served = sum(line.startswith("served pid") for line in (OUT / "server.log").read_text().splitlines())
        if n_served != len(served) * (args.repeats + 1):
            raise RuntimeError(f"bmfcp serve served {n_served} of {len(served) * (args.repeats + 1)} commands")
    try:
        import jsbsim  # noqa: F401
        j = [run([PY, "-c", JSBSIM_90S.format(out=str(OUT / "jsbsim.csv"))], base) for _ in range(args.repeats)]
        res["jsbsim_f16_90s_csv"] = stats(j)
        print(fmt_stats("JSBSim F-16 90 s at 120 Hz to CSV (whole process)", stats(j)))
        for n in ("run_carrier_landing", "run_carrier_landing_nonlinear"):
            if n in res["commands"]:
                r = res["commands"][n]["warm"]["median_s"] / res["jsbsim_f16_90s_csv"]["median_s"]
                res["commands"][n]["over_jsbsim_90s"] = r
                print(f"  {n}: warm median / JSBSim median = {r:.1f} (ambition: within 3x)")
                if "served" in res["commands"][n]:
                    r = res["commands"][n]["served"]["median_s"] / res["jsbsim_f16_90s_csv"]["median_s"]
                    res["commands"][n]["served_over_jsbsim_90s"] = r
                    print(f"  {n}: through bmfcp serve, median / JSBSim median = {r:.1f}")
    except ImportError:
        print("JSBSim not installed: pip install jsbsim (the peer's whole-process time)")
    result_line("commands", res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
