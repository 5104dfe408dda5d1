"""``make demo``: run the paper's case studies and the core examples, CSV and plots under out/."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

CASES = ["carrier-landing", "carrier-landing-nonlinear", "carrier-landing-airwake", "carrier-landing-airwake-linear",
         "seaplane-takeoff", "seaplane-landing", "seaplane-takeoff-ss3", "seaplane-landing-ss3", "f18-level",
         "f18-doublet", "brick-tumble"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="out")
    ap.add_argument("--quiet", action="store_true", help="no live status line on the terminal")
    args = ap.parse_args(argv)
    start = time.monotonic()
    from bmfcp.boundary.config import configure
    configure()
    from bmfcp.boundary.runner import run_scenario
    from bmfcp.boundary.scenario import list_builtin
    from bmfcp.params.errors import InputError
    from bmfcp.motion.trim import TrimError
    from bmfcp.boundary.plotting import PlotWorker
    from bmfcp.boundary.progress import Status, elapsed
    out = Path(args.out)
    results = {}
    status = 0
    plotter = PlotWorker.start()            # draws each case's figure while the next one flies
    try:
        for k, name in enumerate(CASES, 1):
            if name not in list_builtin():
                print(f"{name}: not available in this version, skipped")
                continue
            t0 = time.monotonic()
            # which case, of how many, and how long it took: a first demo compiles every model
            def said(text, k=k, t0=t0):
                print(f"[{k}/{len(CASES)}] {text} ({elapsed(time.monotonic() - t0)})", flush=True)
            try:
                with Status(f"[{k}/{len(CASES)}] {name}", enabled=None if not args.quiet else False) as st:
                    results[name], _ = run_scenario(name, out / name, plotter=plotter, progress=said, status=st)
            except (InputError, TrimError) as e:
                print(f"[{k}/{len(CASES)}] {name}: failed: {e}", file=sys.stderr)
                status = 1
    finally:
        if plotter is not None:
            plotter.close()
    if "carrier-landing" in results and "carrier-landing-nonlinear" in results:
        lin, nl = results["carrier-landing"], results["carrier-landing-nonlinear"]
        import numpy as np
        lin.plot(out / "carrier-landing" / "plots" / "linear-vs-nonlinear.png",
                 [["hook_height_m", "hook_height_cmd_m"], "hook_height_error_m", "theta_deg", "alpha_deg"],
                 title="carrier landing: linear model (solid) vs nonlinear model (dashed)",
                 overlay={"hook_height_m": [("hook_height_m, nonlinear model", nl.time, nl["hook_height_m"])],
                          "hook_height_error_m": [("hook_height_error_m, nonlinear model", nl.time,
                                                   nl["hook_height_error_m"])],
                          "theta_deg": [("theta_deg, nonlinear model", nl.time, np.degrees(nl["theta_rad"]))],
                          "alpha_deg": [("alpha_deg, nonlinear model", nl.time, np.degrees(nl["alpha_rad"]))]})
        print(f"linear vs nonlinear overlay: {out}/carrier-landing/plots/linear-vs-nonlinear.png")
    if "carrier-landing-airwake" in results and "carrier-landing-airwake-linear" in results:
        nl, lin = results["carrier-landing-airwake"], results["carrier-landing-airwake-linear"]
        path = out / "carrier-landing-airwake" / "plots" / "airwake-linear-vs-nonlinear.png"
        nl.plot(path, [["hook_height_m", "hook_height_cmd_m"], "hook_height_error_m", "glide_path_lateral_error_m",
                       ["wind_north_mps", "wind_east_mps", "wind_down_mps"], "deck_touchdown_point_height_m",
                       "hook_height_above_deck_m"],
                title="carrier landing to a moving deck in turbulence and airwake: nonlinear (solid) vs linear (dashed)",
                overlay={n: [(f"{n}, linear model", lin.time, lin[n])]
                         for n in ("hook_height_m", "hook_height_error_m", "glide_path_lateral_error_m",
                                   "hook_height_above_deck_m")})
        print(f"airwake linear vs nonlinear overlay: {path}")
    print(f"demo: {len(results)} of {len(CASES)} case studies in {elapsed(time.monotonic() - start)}, under {out}/")
    return status


if __name__ == "__main__":
    sys.exit(main())
