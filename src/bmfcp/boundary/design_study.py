"""A take-off design study: lift-off time over power-to-weight and wing loading, one batch.

``bmfcp takeoff-study SCENARIO --power-scale LO:HI:N --wing-area-scale LO:HI:N --target-s 15
--out DIR`` flies the take-off scenario (a water take-off from rest, e.g. ``seaplane-takeoff``)
for every combination of the installed power (the propeller force's ``power_max_w``, scaled)
and the wing area (the aerodynamic force's ``wing_area``, scaled; at the aircraft's mass this is
the wing loading W/S, inversely), all runs as one vmapped program (``simulate_batch``), each
design from its own initial condition as the scenario defines it (its rest state, the controls
of its own climb trim: a design whose trim fails is reported, not counted), and writes:

* ``study.csv``: power [W], wing area [m^2], P/W [W/N], W/S [N/m^2], lift-off time [s] (the
  hull's last upward crossing of the water surface, ``hull_depth_m``, interpolated; empty if
  the run never lifts off for good) and the run's height and flight-path angle at its end;
* ``study.json``: the same, the nominal design, the target and, for the designs on the target's
  contour, the full-throttle steady climb angle at the scenario's climb-trim speed (a trim per
  design, ``gamma`` solved with the throttle at 1);
* ``plots/takeoff_study.png``: filled contours of the lift-off time over (P/W, W/S) with the
  target's contour drawn, the nominal design marked, and the climb angles written along it.

The design space is the aircraft's own model: the same hull, drag polar (scaled with the area),
propellers (scaled with the power) and controls. See ``docs/seaplane.md``.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from bmfcp.params.errors import InputError


#: the scales of the nominal design a study may try: an order of magnitude either way. Beyond it the
#: design is another aircraft, which the scaled model (the same hull, propellers and drag polar)
#: does not describe; a scale of 1e300 is a typo (it overflowed and left every lift-off time NaN)
MIN_SCALE, MAX_SCALE = 0.1, 10.0
#: the most points along one axis of the grid (N)
MAX_POINTS = 64


def _grid(text: str, flag: str) -> np.ndarray:
    try:
        lo, hi, n = text.split(":")
        lo, hi, n = float(lo), float(hi), int(n)
    except ValueError:
        raise InputError("expected LO:HI:N (scales, N points)", field=flag, value=text,
                         allowed="e.g. 0.8:2.4:9") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and MIN_SCALE <= lo < hi <= MAX_SCALE and 2 <= n <= MAX_POINTS):
        raise InputError("out of range", field=flag, value=text,
                         allowed=f"LO:HI:N with {MIN_SCALE:g} <= LO < HI <= {MAX_SCALE:g} (scales of the nominal "
                                 f"design, an order of magnitude either way) and 2 <= N <= {MAX_POINTS}")
    return np.linspace(lo, hi, n)


def liftoff_times(t, depth, valid) -> np.ndarray:
    """Per run (rows): the time of the last upward crossing of ``depth`` (from > 0 to <= 0),
    interpolated between its two samples; NaN when the hull never leaves the water for good or
    ends in it."""
    t = np.asarray(t, dtype=float)
    out = np.full(depth.shape[0], np.nan)
    for i in range(depth.shape[0]):
        d = np.where(valid[i], depth[i], np.nan)
        ok = np.isfinite(d)
        dd, tt = d[ok], t[ok]
        if len(dd) < 2 or dd[-1] > 0.0:
            continue
        hit = np.nonzero((dd[:-1] > 0.0) & (dd[1:] <= 0.0))[0]
        if len(hit):
            k = hit[-1]
            out[i] = tt[k] + (tt[k + 1] - tt[k]) * dd[k] / (dd[k] - dd[k + 1])
    return out


def run_study(scenario, power_scales, area_scales, *, target_s=15.0, out_dir=None, progress=print, overrides=()):
    """The study (see the module doc) as a dict; files under ``out_dir`` when given."""
    from bmfcp.boundary import api
    from bmfcp.boundary.batch import simulate_batch
    from bmfcp.boundary.runner import check_events
    from bmfcp.boundary.scenario import (events as scenario_events, initial_condition, input_signals, load_scenario,
                                         load_scenario_aircraft)
    from bmfcp.environment import STANDARD_GRAVITY
    sc = load_scenario(scenario, overrides)
    aircraft = load_scenario_aircraft(sc)
    labels = dict(zip(aircraft.forces.labels, aircraft.forces.forces))
    eng = [k for k, f in labels.items() if hasattr(f, "power_max_w")]
    aero = [k for k, f in labels.items() if hasattr(f, "wing_area")]
    if len(eng) != 1 or len(aero) != 1:
        raise InputError("the study needs one propeller force (power_max_w) and one aerodynamic force (wing_area)",
                         file=str(sc.file), field="aircraft", value=aircraft.name)
    if "hull_depth_m" not in api.output_names(aircraft):
        raise InputError("the study times the lift-off from the water: the aircraft needs a hull",
                         file=str(sc.file), field="aircraft", value=aircraft.name)
    evs = check_events(sc, scenario_events(sc, aircraft), api.output_names(aircraft), aircraft)
    sig = input_signals(sc, aircraft)
    from bmfcp.boundary.batch import resolve_parameter, with_parameters
    from bmfcp.motion.trim import TrimError
    P0, S0 = float(labels[eng[0]].power_max_w), float(labels[aero[0]].wing_area)
    W = float(aircraft.mass) * STANDARD_GRAVITY
    PP, SS = np.meshgrid(power_scales * P0, area_scales * S0, indexing="ij")
    n = PP.size
    specs = (resolve_parameter(aircraft, f"forces.{eng[0]}.power_max_w"),
             resolve_parameter(aircraft, f"forces.{aero[0]}.wing_area"))
    # each design starts as the scenario says for it: its own rest state and the controls of its
    # own climb trim (the scenario's [initial]), found before the batch
    if progress:
        progress(f"{sc.name}: the initial condition of each of {n} designs ...")
    c0s, u0s, trim_failed = [], [], []
    c_nom = u_nom = None
    for P, S in zip(PP.ravel(), SS.ravel()):
        try:
            _, c0, u0 = initial_condition(sc, with_parameters(aircraft, specs, (float(P), float(S))), api.trim)
            c0s.append(np.asarray(c0, dtype=float)), u0s.append(np.asarray(u0, dtype=float)), trim_failed.append(None)
            if c_nom is None:
                c_nom, u_nom = c0s[-1], u0s[-1]
        except (TrimError, InputError) as e:
            c0s.append(None), u0s.append(None), trim_failed.append(str(e))
    if c_nom is None:
        raise InputError("no design of the grid has an initial condition (every trim failed)", file=str(sc.file),
                         field="initial", value=trim_failed[0])
    c0s = np.stack([c if c is not None else c_nom for c in c0s])     # (failed: flown, then not counted)
    u0s = np.stack([u if u is not None else u_nom for u in u0s])
    if progress:
        progress(f"{sc.name}: {n} take-offs ({len(power_scales)} powers x {len(area_scales)} wing areas) "
                 f"as one batch ...")
    ds = simulate_batch(aircraft, c0s, inputs=sig or None,
                        params={f"forces.{eng[0]}.power_max_w": PP.ravel(), f"forces.{aero[0]}.wing_area": SS.ravel()},
                        duration=sc.duration, dt=sc.dt, output_dt=sc.output_dt, controls=u0s,
                        events=evs, keep=["hull_depth_m", "altitude_m", "gamma_rad"])
    t = ds["time"].values if "time" in ds.coords else ds["time_s"].values[0]
    valid = ds["valid"].values
    t_lo = liftoff_times(t, ds["hull_depth_m"].values, valid)
    t_lo[[f is not None for f in trim_failed]] = np.nan
    last = np.array([np.max(np.nonzero(v)[0]) for v in valid])
    h_end = ds["altitude_m"].values[np.arange(n), last]
    g_end = np.degrees(ds["gamma_rad"].values[np.arange(n), last])
    rows = [{"power_w": float(p), "wing_area_m2": float(s), "power_to_weight_w_per_n": float(p) / W,
             "wing_loading_n_per_m2": W / float(s), "liftoff_time_s": None if not np.isfinite(x) else float(x),
             "end_altitude_m": float(h), "end_gamma_deg": float(gm), "initial_condition_failed": fail}
            for p, s, x, h, gm, fail in zip(PP.ravel(), SS.ravel(), t_lo, h_end, g_end, trim_failed)]
    # the designs on the target's contour, and their steady full-throttle climb
    climb = _climbs_on_contour(sc, aircraft, eng[0], aero[0], PP, SS, t_lo.reshape(PP.shape), target_s, progress)
    nominal = {"power_w": P0, "wing_area_m2": S0, "power_to_weight_w_per_n": P0 / W, "wing_loading_n_per_m2": W / S0}
    k0 = np.argmin(np.abs(PP.ravel() - P0) + np.abs(SS.ravel() - S0) * P0 / S0)
    if abs(PP.ravel()[k0] - P0) <= 1e-9 * P0 and abs(SS.ravel()[k0] - S0) <= 1e-9 * S0:   # on the grid
        nominal["liftoff_time_s"] = rows[k0]["liftoff_time_s"]
    study = {"scenario": sc.name, "aircraft": aircraft.name, "weight_n": W, "target_liftoff_s": target_s,
             "nominal": nominal, "runs": rows, "on_target_contour": climb}
    if out_dir is not None:
        _write(Path(out_dir), study, PP / W, W / SS, t_lo.reshape(PP.shape), target_s, nominal)
    return study


def _climbs_on_contour(sc, aircraft, eng, aero, PP, SS, T, target_s, progress):
    """For each wing area of the grid: the power at which the lift-off time crosses the target
    (linear in between grid powers), and the steady climb there at full throttle."""
    from bmfcp.boundary import api
    from bmfcp.boundary.batch import resolve_parameter, with_parameters
    t = sc.initial
    ct = t.table("controls_trim") if t.has("controls_trim") else None
    speed = ct.number("speed_mps") if ct is not None else 30.0
    alt = ct.number("altitude_m", default=10.0) if ct is not None else 10.0
    out = []
    specs = (resolve_parameter(aircraft, f"forces.{eng}.power_max_w"), resolve_parameter(aircraft, f"forces.{aero}.wing_area"))
    for j in range(SS.shape[1]):
        col = T[:, j]
        p = PP[:, j]
        k = [i for i in range(len(col) - 1) if np.isfinite(col[i]) and np.isfinite(col[i + 1])
             and (col[i] - target_s) * (col[i + 1] - target_s) <= 0.0]
        if not k:
            continue
        i = k[0]
        f = (target_s - col[i]) / (col[i + 1] - col[i]) if col[i + 1] != col[i] else 0.0
        P = float(p[i] + f * (p[i + 1] - p[i]))
        S = float(SS[0, j])
        ac = with_parameters(aircraft, specs, (P, S))
        try:
            tp = api.trim(ac, speed=speed, altitude=alt, throttle=1.0)
            gamma = float(tp.to_dict()["gamma_deg"])
        except Exception as e:                     # a design that cannot fly steadily at that speed
            gamma = None
            if progress:
                progress(f"  trim at P = {P:.4g} W, S = {S:.4g} m^2 failed: {e}")
        out.append({"power_w": P, "wing_area_m2": S, "climb_gamma_deg": gamma, "climb_speed_mps": speed})
    return out


def _write(out: Path, study: dict, pw, ws, T, target_s, nominal):
    import csv
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "study.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(study["runs"][0]))
        w.writeheader()
        for r in study["runs"]:
            w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    (out / "study.json").write_text(json.dumps(study, indent=2))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    (out / "plots").mkdir(exist_ok=True)
    fig, ax = plt.subplots(figsize=(8.0, 5.6), layout="constrained")
    Tm = np.ma.masked_invalid(T)
    cs = ax.contourf(pw, ws, Tm, levels=14, cmap="viridis_r")
    fig.colorbar(cs, ax=ax, label="lift-off time [s]")
    if np.isfinite(T).any() and np.nanmin(T) <= target_s <= np.nanmax(T):    # (no All-NaN warning)
        c = ax.contour(pw, ws, Tm, levels=[target_s], colors="white", linewidths=2.0)
        ax.clabel(c, fmt=lambda v: f"{v:g} s (target)", fontsize=8)
    failed = np.array([r["initial_condition_failed"] is not None for r in study["runs"]]).reshape(T.shape)
    never = ~np.isfinite(T) & ~failed
    if never.any():
        ax.scatter(pw[never], ws[never], marker="x", color="red", s=18, label="no lift-off in the run")
    if failed.any():
        ax.scatter(pw[failed], ws[failed], marker="o", facecolors="none", edgecolors="gray", s=22,
                   label="no climb trim (the scenario's controls): not flown")
    t_nom = nominal.get("liftoff_time_s")
    ax.plot(nominal["power_to_weight_w_per_n"], nominal["wing_loading_n_per_m2"], "r*", ms=14,
            label="nominal design" + (f" (lift-off {t_nom:.1f} s)" if t_nom is not None else ""))
    W = study["weight_n"]
    for d in study["on_target_contour"]:
        if d["climb_gamma_deg"] is not None:
            ax.annotate(f"{d['climb_gamma_deg']:.1f} deg", (d["power_w"] / W, W / d["wing_area_m2"]), fontsize=7,
                        color="white", xytext=(4, 4), textcoords="offset points")
    ax.set_xlabel("power-to-weight P/W [W/N]")
    ax.set_ylabel("wing loading W/S [N/m^2]")
    ax.set_title(f"{study['scenario']}: lift-off time; along the {target_s:g} s contour the steady "
                 f"full-throttle climb angle", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    fig.savefig(out / "plots" / "takeoff_study.png", dpi=110)
    plt.close(fig)


def configure_parser(p: argparse.ArgumentParser):
    p.add_argument("scenario", help="a water take-off scenario (built-in name or TOML), e.g. seaplane-takeoff")
    p.add_argument("--power-scale", default="0.8:2.4:9",
                   help=f"installed power scales LO:HI:N (default 0.8:2.4:9; {MIN_SCALE:g} <= LO < HI <= "
                        f"{MAX_SCALE:g}, 2 <= N <= {MAX_POINTS})")
    p.add_argument("--wing-area-scale", default="0.6:1.4:5", help="wing area scales LO:HI:N (default 0.6:1.4:5; "
                                                                    "the same limits)")
    p.add_argument("--target-s", type=float, default=15.0,
                   help="the lift-off time to meet [s] (the paper's: 15; at most the scenario's duration)")
    p.add_argument("--out", default=None, help="output folder (default out/<scenario>-study)")


def study_main(args) -> int:
    from bmfcp.boundary.runner import prepare_out_dir
    from bmfcp.boundary.scenario import load_scenario
    pw, sa = _grid(args.power_scale, "--power-scale"), _grid(args.wing_area_scale, "--wing-area-scale")
    if not (math.isfinite(args.target_s) and args.target_s > 0.0):
        raise InputError("must be a positive time", field="--target-s", value=args.target_s)
    sc = load_scenario(args.scenario)
    if args.target_s > sc.duration:
        raise InputError("the target lift-off time is longer than the scenario's run: no design can meet it "
                         "within the run", field="--target-s", value=args.target_s,
                         allowed=f"> 0 and <= the scenario's duration_s ({sc.duration:g} s, {sc.file})")
    out = Path(args.out or Path("out") / f"{sc.name}-study")
    prepare_out_dir(out, field="--out", files=(out / "study.csv", out / "study.json"))
    study = run_study(args.scenario, pw, sa, target_s=args.target_s, out_dir=out)
    nom = study["nominal"]
    print(f"{sc.name}: nominal P/W {nom['power_to_weight_w_per_n']:.3g} W/N, W/S {nom['wing_loading_n_per_m2']:.4g} "
          f"N/m^2, lift-off {nom.get('liftoff_time_s')} s")
    for d in study["on_target_contour"]:
        climb = "no steady climb" if d["climb_gamma_deg"] is None else f"{d['climb_gamma_deg']:.2f} deg"
        print(f"  lift-off in {args.target_s:g} s: P = {d['power_w']:.4g} W, S = {d['wing_area_m2']:.4g} m^2, "
              f"steady climb at full throttle {climb}")
    print(f"wrote {out}/study.csv, study.json, plots/takeoff_study.png")
    return 0


__all__ = ["run_study", "liftoff_times", "configure_parser", "study_main"]
