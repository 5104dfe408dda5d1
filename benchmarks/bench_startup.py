"""Start-up: wall time of ``bmfcp trim f16 ...`` as a fresh process, cold (empty JAX compilation
cache: ``BMFCP_JAX_CACHE`` set to a new temporary folder) and warm (the same folder again), and
the floor ``python -c "import bmfcp"``; JSBSim's equivalent (a fresh process that loads its f16
and trims it) for comparison.

    python benchmarks/bench_startup.py [--repeats R]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

from common import ALT_M, VT_MPS, fmt_stats, machine, result_line, stats

PY = sys.executable
TRIM_ARGS = ["trim", "f16", "--speed-mps", f"{VT_MPS:.8f}", "--altitude-m", f"{ALT_M:.4f}"]
JSBSIM = ("import jsbsim; f = jsbsim.FGFDMExec(None); f.set_debug_level(0); f.load_model('f16'); "
          "f.disable_output(); f.set_dt(1/120); f['ic/h-sl-ft'] = 10013.0; f['ic/vt-fps'] = 565.6854; "
          "f.run_ic(); f['propulsion/set-running'] = -1; f['simulation/do_simple_trim'] = 1; "
          "print(f['aero/alpha-deg'])")


def run(cmd, env):
    t = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr[-2000:]}")
    return dt


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    base = dict(os.environ)
    cache = tempfile.mkdtemp(prefix="bmfcp-jax-cache-")
    env = {**base, "BMFCP_JAX_CACHE": cache}
    cli = [PY, "-m", "bmfcp.boundary.cli"] + TRIM_ARGS
    cold = run(cli, env)
    mode = "bmfcp trim f16 (python -m bmfcp.boundary.cli)"
    warm = [run(cli, env) for _ in range(args.repeats)]
    imp = [run([PY, "-c", "import bmfcp"], env) for _ in range(args.repeats)]
    nocache = run(cli, {**base, "BMFCP_JAX_CACHE": "off"})
    js = [run([PY, "-c", JSBSIM], base) for _ in range(args.repeats)]
    sw, si, sj = stats(warm), stats(imp), stats(js)
    print(f"start-up: {mode} as a fresh process")
    print(f"  cold (empty compilation cache)              {cold:.2f} s")
    print(f"  cache off (BMFCP_JAX_CACHE=off)              {nocache:.2f} s")
    print(fmt_stats("warm (same cache folder)", sw))
    print(fmt_stats("python -c 'import bmfcp' (the floor)", si))
    print(fmt_stats("JSBSim: fresh process, load f16, trim", sj))
    print(f"  warm bmfcp trim < 2 s: {'yes' if sw['median_s'] < 2.0 else 'no'}; "
          f"ratio JSBSim / bmfcp (warm) {sj['median_s'] / sw['median_s']:.2f}")
    result_line("startup", {"cold_s": cold, "cache_off_s": nocache, "warm": sw, "import": si, "jsbsim": sj,
                            "mode": mode, "machine": machine()})


if __name__ == "__main__":
    main()
