"""``bmfcp turbulence``: one realisation of MIL-F-8785C / MIL-HDBK-1797 continuous turbulence as a
CSV time series, and the intensities and scale lengths it used.

    bmfcp turbulence --model dryden --altitude-m 100 --airspeed-mps 70 --wind20-mps 15 \\
        --duration-s 60 --dt-s 0.01 --seed 1 --out gusts.csv [--params-json]

The CSV: ``time_s,u_g_mps,v_g_mps,w_g_mps,p_g_radps,q_g_radps,r_g_radps`` at ``t = k dt``, in the
turbulence axes (x horizontal along the direction of flight through the field, y right, z down;
docs/turbulence.md).
``--params-json`` prints ``{"sigma_u_mps", "sigma_v_mps", "sigma_w_mps", "L_u_m", "L_v_m",
"L_w_m", ...}``. Bad flags exit with status 2 and a message naming the flag, before any gust is
drawn (the limits: docs/turbulence.md).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from bmfcp.params.errors import InputError

#: the default span: the F-18 HARV's, 37.42 ft (params/aircraft/f18harv.toml span_m)
DEFAULT_SPAN_M = 11.405616
#: the largest CSV asked for (rows)
MAX_ROWS = 10_000_000


def configure_parser(p: argparse.ArgumentParser):
    """Add the ``bmfcp turbulence`` arguments to ``p`` (a subparser of the main CLI)."""
    from bmfcp.environment.turbulence import MODELS, SEVERITIES
    p.add_argument("--model", choices=list(MODELS), required=True, help="the spectral form")
    p.add_argument("--altitude-m", type=float, required=True, help="height above the surface [m]")
    p.add_argument("--airspeed-mps", type=float, required=True, help="airspeed of the frozen-field traversal [m/s]")
    p.add_argument("--wind20-mps", type=float, default=None,
                   help="wind speed at 20 ft [m/s] (the low-altitude model, below 2000 ft)")
    p.add_argument("--severity", choices=list(SEVERITIES), default=None,
                   help="light | moderate | severe: W20 15/30/45 kt and exceedance 1e-2/1e-3/1e-5")
    p.add_argument("--exceedance", type=float, default=None,
                   help="medium/high-altitude probability of exceedance (above 1000 ft): 0.2, 0.1, 1e-2 ... 1e-6")
    p.add_argument("--duration-s", type=float, required=True)
    p.add_argument("--dt-s", type=float, required=True)
    p.add_argument("--seed", type=int, required=True, help="whole number >= 0 (jax.random key)")
    p.add_argument("--span-m", type=float, default=DEFAULT_SPAN_M,
                   help=f"wing span b [m] for the rotary gusts (default {DEFAULT_SPAN_M}, the F-18 HARV's)")
    p.add_argument("--out", default=None, help="the CSV file to write")
    p.add_argument("--params-json", action="store_true", help="print the intensities and scale lengths as JSON")
    return p


def _check(args):
    """Every flag checked before the gusts are drawn (the limits are the scenario file's, from the
    same constants: a ``[wind]`` table of kind "turbulence" and the run's ``duration_s`` /
    ``dt_s``); returns (W20 [m/s] or None, exceedance or None, the grid's size)."""
    from bmfcp.boundary.scenario import MAX_DT_S, MAX_DURATION_S, MAX_WIND_MPS
    from bmfcp.boundary.wind_turbulence import (MAX_AIRSPEED_MPS, MAX_HEIGHT_M, MAX_SEED, MAX_SPAN_M, MIN_SPAN_M,
                                                check_grid, statistics_source)
    from bmfcp.environment.turbulence import turbulence_parameters
    for flag in ("altitude_m", "airspeed_mps", "wind20_mps", "exceedance", "duration_s", "dt_s", "span_m"):
        v = getattr(args, flag)
        if v is not None and not math.isfinite(v):
            raise InputError("must be a finite number", field="--" + flag.replace("_", "-"), value=v)
    if not 0.0 <= args.altitude_m <= MAX_HEIGHT_M:
        raise InputError("out of range", field="--altitude-m", value=args.altitude_m,
                         allowed=f"0 .. {MAX_HEIGHT_M:g} m (80,000 ft, the top of MIL-F-8785C Figure 7) above the surface")
    from bmfcp.params.ranges import LENGTH_M, TRIM_SPEED_MPS
    limits = {"airspeed_mps": (0.0, MAX_AIRSPEED_MPS, f"m/s ({TRIM_SPEED_MPS.why})"),
              "duration_s": (0.0, MAX_DURATION_S, "s (a scenario's duration_s)"),
              "dt_s": (0.0, MAX_DT_S, "s (a scenario's dt_s)")}
    for flag, (lo, hi, unit) in limits.items():
        v = getattr(args, flag)
        if not lo < v <= hi:
            raise InputError("out of range", field="--" + flag.replace("_", "-"), value=v,
                             allowed=f"> {lo:g} and <= {hi:g} {unit}")
    if not MIN_SPAN_M <= args.span_m <= MAX_SPAN_M:
        raise InputError("out of range", field="--span-m", value=args.span_m,
                         allowed=f"{MIN_SPAN_M:g} .. {MAX_SPAN_M:g} m ({LENGTH_M.why})")
    if args.wind20_mps is not None and not 0.0 <= args.wind20_mps <= MAX_WIND_MPS:
        raise InputError("out of range", field="--wind20-mps", value=args.wind20_mps,
                         allowed=f"0 .. {MAX_WIND_MPS:g} m/s (as a scenario's [wind]: faster than any wind measured)")
    if args.dt_s > args.duration_s:
        raise InputError("the step is longer than the record", field="--dt-s", value=args.dt_s,
                         allowed=f"<= --duration-s ({args.duration_s:g} s)")
    if args.duration_s / args.dt_s + 1 > MAX_ROWS:
        raise InputError("too many samples", field="--dt-s", value=args.dt_s,
                         allowed=f">= --duration-s / {MAX_ROWS} ({args.duration_s / MAX_ROWS:.3g} s)")
    if not 0 <= args.seed <= MAX_SEED:
        raise InputError("out of range", field="--seed", value=args.seed, allowed=f"0 .. {MAX_SEED}")
    if args.out is None and not args.params_json:
        raise InputError("nothing to do", field="--out", allowed="--out FILE.csv and/or --params-json")
    w20, exc = statistics_source(height_m=args.altitude_m, wind20_mps=args.wind20_mps, severity=args.severity,
                                 exceedance=args.exceedance, file=None,
                                 fields={"wind20": "--wind20-mps", "severity": "--severity",
                                         "exceedance": "--exceedance"})
    n = check_grid([turbulence_parameters(args.model, args.altitude_m, w20, exc)], airspeed_mps=args.airspeed_mps,
                   duration_s=args.duration_s, dt_s=args.dt_s,
                   fields={"airspeed": "--airspeed-mps", "dt": "--dt-s", "duration": "--duration-s"},
                   max_dt_s=MAX_DT_S)
    if args.out is not None:
        from bmfcp.boundary.output_paths import check_writable
        check_writable(args.out, field="--out", what="the CSV file")
    return w20, exc, n


def run_turbulence_args(args) -> int:
    """Run a parsed ``bmfcp turbulence`` command; 0 on success; raises InputError (exit 2)."""
    import numpy as np

    from bmfcp.environment.turbulence import turbulence_parameters, turbulence_spec
    w20, exc, n = _check(args)
    params = turbulence_parameters(args.model, args.altitude_m, w20, exc)
    spec = turbulence_spec(args.model, params, airspeed_mps=args.airspeed_mps, span_m=args.span_m,
                           duration_s=args.duration_s, dt_s=args.dt_s)
    assert spec.n == n, (spec.n, n)           # (the grid checked is the grid drawn)
    if args.params_json:
        d = params.as_dict()
        d.update({"model": args.model, "altitude_m": args.altitude_m, "airspeed_mps": args.airspeed_mps,
                  "wind20_mps": w20, "exceedance": exc, "span_m": args.span_m, "grid_points": spec.n,
                  "grid_dt_s": spec.dt})
        print(json.dumps(d, indent=1))
    if args.out is not None:
        n_rows = int(math.floor(args.duration_s / args.dt_s + 1e-9)) + 1
        values = np.asarray(spec.field(args.seed).values[:n_rows])
        t = np.arange(n_rows) * args.dt_s
        header = "time_s,u_g_mps,v_g_mps,w_g_mps,p_g_radps,q_g_radps,r_g_radps"
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)      # (checked before: it can be made)
        np.savetxt(args.out, np.column_stack([t, values]), delimiter=",", header=header, comments="", fmt="%.17g")
        if not args.params_json:
            print(f"wrote {n_rows} samples to {args.out}")
    return 0


__all__ = ["configure_parser", "run_turbulence_args"]
