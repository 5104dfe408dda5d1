"""Shared pieces of the benchmarks: the flight condition, JSBSim's F-16, timing and reporting.

The condition is the NESC F-16 trim (README Table 11): 10,013 ft, 565.6854 ft/s, level, wings
level, both simulators trimmed by their own trim routine and flown at 120 Hz.

Every benchmark prints its figures and the ratio against JSBSim measured in the same process,
and ends with one line ``RESULT {json}`` that ``run_all.py`` collects.
"""
from __future__ import annotations

import contextlib
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

FT = 0.3048
ALT_FT = 10013.0
VT_FPS = 565.6854
ALT_M = ALT_FT * FT
VT_MPS = VT_FPS * FT
DT = 1.0 / 120.0
DURATION = 60.0
N_STEPS = int(round(DURATION / DT))      # 7200


def stats(ts) -> dict:
    ts = list(ts)
    return {"median_s": statistics.median(ts), "min_s": min(ts), "max_s": max(ts), "n": len(ts)}


def fmt_stats(name, s, unit="s") -> str:
    return (f"  {name:44s} median {s['median_s']:.4f} {unit}  min {s['min_s']:.4f}  max {s['max_s']:.4f}  "
            f"(n={s['n']})")


def timed(fn, repeats: int):
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


@contextlib.contextmanager
def quiet_stdout():
    """Silence C/C++ output on fd 1 (JSBSim prints its banner and linearization reports)."""
    sys.stdout.flush()
    fd = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            sys.stdout.flush()
            os.dup2(fd, 1)
            os.close(fd)


def machine() -> dict:
    info = {"python": platform.python_version(), "platform": platform.platform(), "nproc": os.cpu_count()}
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
        for line in lscpu.splitlines():
            k, _, v = line.partition(":")
            if k.strip() in ("Model name", "CPU(s)", "Thread(s) per core", "L2 cache", "L3 cache", "Flags"):
                info[k.strip()] = v.strip() if k.strip() != "Flags" else (
                    "avx512f" if "avx512f" in v else ("avx2" if "avx2" in v else "sse"))
    except (OSError, subprocess.SubprocessError):
        pass
    try:
        info["load_average"] = os.getloadavg()
    except OSError:
        pass
    for mod in ("jax", "jaxlib", "equinox", "jsbsim", "numpy"):
        try:
            info[mod] = __import__(mod).__version__
        except Exception:
            pass
    info["XLA_FLAGS"] = os.environ.get("XLA_FLAGS", "")
    info["patches"] = os.environ.get("BMFCP_BENCH_PATCHES", "")
    return info


#: a fresh JSBSim process's set-up: the F-16 at the benchmark's trim point, trimmed (statements
#: separated by newlines; a script appends what it measures)
JSBSIM_F16_TRIMMED = ("import jsbsim\n"
                      "f = jsbsim.FGFDMExec(None); f.set_debug_level(0); f.load_model('f16'); f.disable_output()\n"
                      "f.set_dt(1/120); f['ic/h-sl-ft'] = 10013.0; f['ic/vt-fps'] = 565.6854; f.run_ic()\n"
                      "f['propulsion/set-running'] = -1; f['simulation/do_simple_trim'] = 1\n")


def run_process(cmd, env, timeout=900) -> float:
    """Wall time [s] of a whole process, start to exit; raises if it fails."""
    import subprocess
    import time
    t = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    dt = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr[-2000:]}")
    return dt


def result_line(name: str, data: dict):
    print("RESULT " + json.dumps({"benchmark": name, **data}, default=float), flush=True)


# ----------------------------------------------------------------------------------------------
# bmfcp
# ----------------------------------------------------------------------------------------------

def bmfcp_f16():
    """Import bmfcp, load the F-16 and trim it at the NESC condition.
    Returns (bmfcp, aircraft, trim point, patches applied: none, they are in the core now)."""
    import bmfcp
    if hasattr(bmfcp, "configure"):      # what the CLI does (older bmfcp set it at import)
        bmfcp.configure()
    applied = ()
    ac = bmfcp.load_aircraft("f16")
    tp = bmfcp.trim(ac, speed=VT_MPS, gamma=0.0, altitude=ALT_M)
    return bmfcp, ac, tp, applied


# ----------------------------------------------------------------------------------------------
# JSBSim
# ----------------------------------------------------------------------------------------------

def jsbsim_f16(dt=DT, vt_fps=VT_FPS, alt_ft=ALT_FT, trim=True, extra_ic=None):
    """JSBSim's own f16 (shipped with the jsbsim package), output off, at the NESC condition,
    engine running, trimmed with FGTrim 'full' (``simulation/do_simple_trim = 1``)."""
    import jsbsim
    with quiet_stdout():
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        fdm.load_model("f16")
        fdm.disable_output()
        fdm.set_dt(dt)
        set_ic(fdm, vt_fps, alt_ft, extra_ic)
        if trim:
            fdm["simulation/do_simple_trim"] = 1
    return fdm


def set_ic(fdm, vt_fps=VT_FPS, alt_ft=ALT_FT, extra_ic=None):
    fdm["ic/h-sl-ft"] = alt_ft
    fdm["ic/vt-fps"] = vt_fps
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    fdm["ic/phi-deg"] = 0.0
    for k, v in (extra_ic or {}).items():
        fdm[k] = v
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1


def jsbsim_fly(fdm, n_steps=N_STEPS):
    run = fdm.run
    for _ in range(n_steps):
        run()


def _jsbsim_worker(m: int, seed: int):
    import sys
    sys.path.insert(0, str(HERE))
    import numpy as np
    from common import jsbsim_f16, jsbsim_fly, set_ic
    rng = np.random.default_rng(seed)
    fdm = jsbsim_f16()
    t0 = time.perf_counter()
    for _ in range(m):
        set_ic(fdm)
        fdm["simulation/do_simple_trim"] = 1
        fdm["atmosphere/wind-north-fps"] = float(rng.normal(0.0, 2.0)) / 0.3048
        jsbsim_fly(fdm)
    return time.perf_counter() - t0


def jsbsim_rate(k: int, m: int) -> float:
    """JSBSim's runs per second on this machine with ``k`` processes at once (one per core, as a
    JSBSim campaign runs), each flying ``m`` dispersed 60 s F-16 runs: k x m / the slowest
    process's wall time."""
    import multiprocessing as mp
    with mp.get_context("spawn").Pool(k) as pool:
        walls = pool.starmap(_jsbsim_worker, [(m, j) for j in range(k)])
    return k * m / max(walls)
