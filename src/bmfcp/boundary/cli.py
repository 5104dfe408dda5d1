"""The command-line actor: ``bmfcp aircraft list | trim | run | scenarios list``.

Angles are degrees at the CLI and every flag names its unit. Exit status 0 on success, 2 for
bad input (the message names file, field, value and what is allowed), 1 for a run or trim that
fails (with its reason). Never a traceback.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys


#: (command, help, module, function that adds its arguments to a subparser)
_LAZY_COMMANDS = (
    ("sensitivity", "a scenario metric's gradient w.r.t. parameters by autodiff through the whole run, checked "
                    "by central finite differences", "bmfcp.boundary.sensitivity", "configure_parser"),
    ("takeoff-study", "lift-off time of a water take-off over power-to-weight and wing loading (one batch), "
                      "with a contour plot", "bmfcp.boundary.design_study", "configure_parser"),
    ("batch", "run a scenario many times with dispersed parameters (one vmapped program; --workers/--scheduler: "
              "a campaign on Dask)", "bmfcp.boundary.batch", "configure_parser"),
    ("turbulence", "MIL-F-8785C / MIL-HDBK-1797 turbulence time series (CSV) and parameters",
     "bmfcp.boundary.turbulence_cli", "configure_parser"),
    ("export-fmu", "export an aircraft as an FMU (FMI 3.0 ME+CS, or 2.0 CS)", "bmfcp.boundary.fmu.export",
     "add_export_fmu_arguments"),
    ("serve", "keep bmfcp and JAX imported in a resident process that later commands fork from (docs/server.md)",
     "bmfcp.boundary.server", "configure_parser"),
)


#: the subcommands that a running ``bmfcp serve`` runs (bmfcp.boundary.server.SERVED)
_SERVED = ("trim", "run", "linearize", "verify", "batch", "takeoff-study", "sensitivity", "turbulence", "export-fmu")


def _command(argv) -> str | None:
    """The subcommand named in ``argv`` (its first word that is not an option), or None."""
    for a in (sys.argv[1:] if argv is None else argv):
        if not a.startswith("-"):
            return a
    return None


def _parser(command=None):
    p = argparse.ArgumentParser(prog="bmfcp", description="BMFCP flight-simulation dynamics core")
    sub = p.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("aircraft", help="built-in aircraft")
    a.add_argument("action", choices=["list"])
    s = sub.add_parser("scenarios", help="built-in scenarios")
    s.add_argument("action", choices=["list"])
    t = sub.add_parser("trim", help="trim steady straight flight")
    t.add_argument("aircraft", help="built-in name or path to an aircraft TOML")
    t.add_argument("--speed-mps", type=float, required=True)
    t.add_argument("--gamma-deg", type=float, default=0.0)
    t.add_argument("--altitude-m", type=float, default=0.0)
    t.add_argument("--heading-deg", type=float, default=0.0)
    t.add_argument("--throttle", type=float, default=None,
                   help="hold the thrust controls at this setting (within their limits) and solve gamma")
    t.add_argument("--hold", action="append", default=[], metavar="CONTROL=VALUE",
                   help="hold a control at VALUE (degrees for an angle, e.g. rudder_deg=2 or rudder=2; a setting "
                        "as is, e.g. throttle_4=0: an engine out), off its trim axis; repeatable")
    t.add_argument("--xcg-mac", type=float, default=None, help="CM position as a fraction of the MAC")
    tg = t.add_mutually_exclusive_group()
    tg.add_argument("--turn-rate-dps", type=float, default=None, help="steady coordinated turn at this rate")
    tg.add_argument("--bank-deg", type=float, default=None, help="steady coordinated turn at this bank")
    tg.add_argument("--pitch-rate-dps", type=float, default=None, help="steady wings-level pull-up")
    t.add_argument("--json", action="store_true")
    v = sub.add_parser("verify", help="verify a model file against its own check cases")
    v.add_argument("kind", choices=["daveml"])
    v.add_argument("file", help="a DAVE-ML .dml file")
    l = sub.add_parser("linearize", help="trim, then exact Jacobians A, B (paper Eq. 14-17)")
    l.add_argument("aircraft")
    l.add_argument("--speed-mps", type=float, required=True)
    l.add_argument("--gamma-deg", type=float, default=0.0)
    l.add_argument("--altitude-m", type=float, default=0.0)
    l.add_argument("--heading-deg", type=float, default=0.0)
    l.add_argument("--states", nargs="+", default=None, help="state names (default: the paper's 9)")
    l.add_argument("--inputs", nargs="+", default=None, help="input names (default: the aircraft's controls and the three winds; the F-18's are the paper's 8)")
    l.add_argument("--json", action="store_true")
    r = sub.add_parser("run", help="run a scenario")
    r.add_argument("scenario", help="built-in name or path to a scenario TOML")
    r.add_argument("--out", default=None, help="output folder (default out/<scenario>)")
    r.add_argument("--flightgear", metavar="HOST:PORT", default=None,
                   help="stream the run to FlightGear (native FDM v24 over UDP)")
    r.add_argument("--realtime", action="store_true", help="pace the FlightGear stream to real time")
    r.add_argument("--fg-rate-hz", type=float, default=None, help="FlightGear packet rate (default 60)")
    r.add_argument("--origin-lat-deg", type=float, default=None, help="latitude of the LTP origin (FlightGear, a flat-Earth run; a round-Earth run sends its own)")
    r.add_argument("--origin-lon-deg", type=float, default=None, help="longitude of the LTP origin (FlightGear, a flat-Earth run; a round-Earth run sends its own)")
    r.add_argument("--nesc-csv", metavar="FILE", default=None,
                   help="also write the run in the NESC check-case column names and US units (time, "
                        "eiPosition_ft_X.., gePosition_ft_X.., feVelocity_ft_s_X.., altitudeMsl_ft, latitude_deg, "
                        "eulerAngle_deg_Yaw.., bodyAngularRateWrtEi_deg_s_Roll.., airDensity_slug_ft3, ...; "
                        "NASA/TM-2015-218675): a column for each channel the run has (a flat-Earth run has no "
                        "latitude, longitude, ECEF, ECI, gravity or atmosphere columns; stdout names what was "
                        "left out); the path is checked before the run")
    from bmfcp.params.overrides import SET_HELP
    r.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", dest="overrides", help=SET_HELP)
    r.add_argument("--quiet", action="store_true",
                   help="no live status line (trimming, flying, writing) on the terminal's stderr")
    # The commands whose options live in their own modules: those modules import JAX, so they are
    # imported only for the command being run (``bmfcp --help``, ``aircraft list`` and
    # ``scenarios list`` then start in a fraction of a second, without JAX).
    for name, text, module, fn in _LAZY_COMMANDS:
        sp = sub.add_parser(name, help=text)
        if name == command:
            getattr(__import__(module, fromlist=[fn]), fn)(sp)
    return p


def _fmt_trim(d: dict) -> str:
    lines = [f"trim of {d['aircraft']}: converged={d['converged']} residual_norm={d['residual_norm']:.3e} "
             f"({d['iterations']} Newton iterations)"]
    for k, v in d.items():
        if k in ("aircraft", "converged", "residual_norm", "iterations", "residuals"):
            continue
        lines.append(f"  {k:22s} {v:.6g}" if isinstance(v, float) else f"  {k:22s} {v}")
    return "\n".join(lines)


TRIM_FLAGS = {"speed": "--speed-mps", "gamma": "--gamma-deg", "altitude": "--altitude-m", "heading": "--heading-deg",
              "throttle": "--throttle", "turn_rate": "--turn-rate-dps", "bank": "--bank-deg",
              "pitch_rate": "--pitch-rate-dps", "hold": "--hold"}
FG_OPTIONS = ("realtime", "fg_rate_hz", "origin_lat_deg", "origin_lon_deg")


def _finite_flags(args, flags):
    from bmfcp.params.errors import InputError
    for flag in flags:
        v = getattr(args, flag)
        if v is not None and not math.isfinite(v):
            raise InputError("must be a finite number", field="--" + flag.replace("_", "-"), value=v)


def _trim_arguments(args, ac) -> dict:
    """The trim flags in SI units and radians, checked against the aircraft (speed > 0,
    |gamma| <= 90 deg, |bank| < 90 deg, heading within one turn, throttle within its limits,
    altitude within the atmosphere model's range) before any trim starts."""
    from bmfcp.motion.trim import check_trim_arguments
    rad = lambda x: None if x is None else math.radians(x)
    hold = _hold_flags(getattr(args, "hold", None) or [], ac)
    return check_trim_arguments(
        ac, speed=args.speed_mps, gamma=math.radians(args.gamma_deg), altitude=args.altitude_m,
        heading=math.radians(args.heading_deg), throttle=getattr(args, "throttle", None),
        turn_rate=rad(getattr(args, "turn_rate_dps", None)), bank=rad(getattr(args, "bank_deg", None)),
        pitch_rate=rad(getattr(args, "pitch_rate_dps", None)), hold=hold or None, fields=TRIM_FLAGS)


def _hold_flags(items, ac) -> dict:
    """``--hold CONTROL=VALUE`` flags as control name -> SI value: an angle in degrees
    (``rudder_deg=2`` or ``rudder=2``), a setting as is (``throttle_4=0``)."""
    from bmfcp.boundary import control_fields
    from bmfcp.params.errors import InputError
    out = {}
    for item in items:
        name, sep, val = item.partition("=")
        name = name.strip()
        base = name[:-4] if name.endswith("_deg") and name[:-4] in ac.control_names else name
        if not sep or base not in ac.control_names:
            raise InputError("not CONTROL=VALUE with a control of the aircraft", field="--hold", value=item,
                             allowed=", ".join(f"{control_fields.key(ac, n)}=VALUE" for n in ac.control_names)
                             or "(the aircraft has no controls)")
        if name != base and not control_fields.is_angle(ac, base):
            raise InputError(f"{base} is a setting, not an angle (no _deg)", field="--hold", value=item,
                             allowed=f"{base}=VALUE")
        try:
            x = float(val)
        except ValueError:
            raise InputError("the value must be a number", field="--hold", value=item) from None
        if not math.isfinite(x):
            raise InputError("the value must be finite", field="--hold", value=item)
        out[base] = control_fields.to_si(ac, base, x)
    return out


def _check_names(given, known, flag, what):
    """``--states`` / ``--inputs``: known names, each once."""
    from bmfcp.params.errors import InputError
    if given is None:
        return
    seen = set()
    for n in given:
        if n not in known:
            raise InputError(f"unknown {what}", field=flag, value=n, allowed=", ".join(known))
        if n in seen:
            raise InputError(f"{what} named twice", field=flag, value=n, allowed="each name once")
        seen.add(n)


def _flightgear_target(args):
    """Check ``--flightgear HOST:PORT`` and its options before the run; return (host, port)."""
    import socket
    from bmfcp.params.errors import InputError
    if not args.flightgear:
        given = [o for o in FG_OPTIONS if (getattr(args, o) is True if o == "realtime" else getattr(args, o) is not None)]
        if given:
            raise InputError("a FlightGear option without --flightgear HOST:PORT", field="--" + given[0].replace("_", "-"),
                             value=getattr(args, given[0]), allowed="--flightgear HOST:PORT first")
        return None
    from bmfcp.boundary.flightgear import parse_host_port
    text = str(args.flightgear).strip()
    if ":" not in text or not text.rpartition(":")[2].strip():
        raise InputError("needs a UDP port", field="--flightgear", value=args.flightgear,
                         allowed="HOST:PORT, e.g. 127.0.0.1:5500 (fgfs --native-fdm=socket,in,60,,5500,udp)")
    host, port = parse_host_port(text)
    try:
        socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)
    except (socket.gaierror, UnicodeError, OSError) as e:
        raise InputError(f"cannot resolve the host: {e}", field="--flightgear", value=args.flightgear,
                         allowed="HOST:PORT with a host name or IP address that resolves") from None
    rate = 60.0 if args.fg_rate_hz is None else args.fg_rate_hz
    if not (math.isfinite(rate) and 0 < rate <= 1000):
        raise InputError("out of range", field="--fg-rate-hz", value=rate, allowed="0 < rate <= 1000")
    for flag, lim in (("origin_lat_deg", 90.0), ("origin_lon_deg", 180.0)):
        v = getattr(args, flag)
        if v is not None and not (math.isfinite(v) and -lim <= v <= lim):
            raise InputError("out of range", field="--" + flag.replace("_", "-"), value=v, allowed=f"-{lim:g} .. {lim:g} deg")
    return host, port


def _nesc_csv_target(args):
    """Check ``--nesc-csv FILE`` before the run (its folder made and test-written, not a
    folder, not one of the run's own files); return the path or None."""
    if args.nesc_csv is None:
        return None
    from pathlib import Path
    from bmfcp.boundary.nesc_csv import check_nesc_csv_path
    from bmfcp.params.errors import InputError
    p = check_nesc_csv_path(args.nesc_csv, field="--nesc-csv")
    if args.out is not None:
        own = {(Path(args.out) / f).resolve() for f in ("timeseries.csv", "summary.json")}
        if p.resolve() in own:
            raise InputError("is one of the run's own output files", field="--nesc-csv", value=args.nesc_csv,
                             allowed="a file other than --out's timeseries.csv and summary.json")
    return p


def main(argv=None) -> int:
    words = sys.argv[1:] if argv is None else list(argv)
    command = _command(words)
    if command in _SERVED:
        from bmfcp.boundary.server import forward
        code = forward(words)          # a running `bmfcp serve`: a forked process runs it (docs/server.md)
        if code is not None:
            return code
    args = _parser(command).parse_args(argv)
    if args.cmd == "serve":
        from bmfcp.boundary.exit_codes import run_reporting_errors
        from bmfcp.boundary.server import main_serve
        return run_reporting_errors(main_serve, args)
    if args.cmd not in ("aircraft", "scenarios"):      # (listing computes nothing: no JAX)
        from bmfcp.boundary.config import configure
        configure()        # XLA options, CPU devices, compilation cache (bmfcp/boundary/config.py)
    from bmfcp.boundary.exit_codes import run_reporting_errors
    return run_reporting_errors(_dispatch, args)


def _dispatch(args) -> int:
    from bmfcp.params.errors import InputError
    if args.cmd == "aircraft":
        from bmfcp.params.aircraft_list import builtin_descriptions as aircraft_descriptions
        for n, ac_desc in aircraft_descriptions():
            print(f"{n:12s} {ac_desc}")
        return 0
    if args.cmd == "scenarios":
        from bmfcp.boundary.scenario_list import builtin_descriptions
        for n, desc in builtin_descriptions():
            print(f"{n:28s} {desc}")
        return 0
    for dest, flag in (("out", "--out"), ("output", "-o/--output"), ("nesc_csv", "--nesc-csv")):
        v = getattr(args, dest, None)
        if isinstance(v, str) and not v.strip():       # (an empty --out is not "the default folder")
            raise InputError("empty: no path", field=flag, value=v, allowed="a path (or leave the option out)")
    import bmfcp
    if args.cmd == "trim":
        from bmfcp.boundary.scenario import check_path_argument
        _finite_flags(args, ("speed_mps", "gamma_deg", "altitude_m", "heading_deg", "throttle", "xcg_mac",
                             "turn_rate_dps", "bank_deg", "pitch_rate_dps"))
        check_path_argument(args.aircraft, "aircraft", "AIRCRAFT")
        ac = bmfcp.load_aircraft(args.aircraft)
        a = _trim_arguments(args, ac)
        if args.xcg_mac is not None:
            from bmfcp.boundary.api import set_cg_mac
            ac = set_cg_mac(ac, args.xcg_mac)
        tp = bmfcp.trim(ac, **a)
        d = tp.to_dict()
        if args.xcg_mac is not None:
            d["xcg_mac"] = args.xcg_mac
        print(json.dumps(d, indent=2) if args.json else _fmt_trim(d))
        return 0
    if args.cmd == "verify":
        from pathlib import Path
        from bmfcp.params import daveml
        if not args.file.strip() or Path(args.file).is_dir():
            raise InputError("empty or a folder, not a DAVE-ML file", file=args.file, field="FILE",
                             allowed="a DAVE-ML .dml file")
        if not Path(args.file).exists():
            raise InputError("file not found", file=args.file)
        try:
            rows = daveml.verify(args.file)
        except daveml.DaveMLError as e:          # (its detail: the file is named here, once)
            raise InputError(e.detail, file=args.file) from None
        if not rows:
            print(f"{args.file}: no check cases (staticShot) in the file")
            return 0
        print(f"{'case':28s} {'signal':36s} {'expected':>16s} {'got':>16s} {'error':>10s} {'tol':>9s}  result")
        worst = {}
        for r in rows:
            print(f"{r.case[:28]:28s} {r.signal[:36]:36s} {r.expected:16.9g} {r.got:16.9g} {r.abs_error:10.3g} "
                  f"{r.tol:9.3g}  {'pass' if r.passed else 'FAIL'}")
            w = worst.get(r.signal)
            if w is None or r.abs_error / max(r.tol, 1e-300) > w.abs_error / max(w.tol, 1e-300):
                worst[r.signal] = r
        n_fail = sum(not r.passed for r in rows)
        print(f"\nworst error per signal (as a fraction of its tolerance):")
        for sig, r in worst.items():
            print(f"  {sig:36s} {r.abs_error:10.3g} / {r.tol:9.3g} = {r.abs_error / max(r.tol, 1e-300):.3g}")
        print(f"\n{len(rows) - n_fail} passed, {n_fail} failed")
        return 1 if n_fail else 0
    if args.cmd == "linearize":
        from bmfcp.boundary.scenario import check_path_argument
        from bmfcp.motion.linearize import PAPER_STATES, full_input_names, full_state_names, linearize
        _finite_flags(args, ("speed_mps", "gamma_deg", "altitude_m", "heading_deg"))
        check_path_argument(args.aircraft, "aircraft", "AIRCRAFT")
        ac = bmfcp.load_aircraft(args.aircraft)
        _check_names(args.states, full_state_names(ac), "--states", "state")
        _check_names(args.inputs, full_input_names(ac), "--inputs", "input")
        tp = bmfcp.trim(ac, **_trim_arguments(args, ac))
        lm = linearize(ac, tp, states=tuple(args.states or PAPER_STATES), inputs=tuple(args.inputs) if args.inputs else None)
        modes = [m.to_dict() for m in lm.modes()]
        if args.json:
            print(json.dumps({"aircraft": ac.name, "trim": tp.to_dict(), "state_names": list(lm.state_names),
                              "input_names": list(lm.input_names), "A": lm.A.tolist(), "B": lm.B.tolist(),
                              "modes": modes}, indent=1))
        else:
            import numpy as np
            with np.printoptions(precision=5, suppress=True, linewidth=160):
                print(f"states: {', '.join(lm.state_names)}\ninputs: {', '.join(lm.input_names)}")
                print("A =\n" + str(lm.A) + "\nB =\n" + str(lm.B))
            for m in modes:
                print(f"  {m['name']:28s} {m['real']:+.4f} {m['imag']:+.4f}j  wn {m['frequency_radps']:.4f} rad/s  "
                      f"zeta {m['damping']:+.3f}")
        return 0
    if args.cmd == "batch":
        from bmfcp.boundary.batch import run_batch_args
        return run_batch_args(args)
    if args.cmd == "takeoff-study":
        from bmfcp.boundary.design_study import study_main
        from bmfcp.boundary.scenario import check_path_argument
        check_path_argument(args.scenario, "scenario", "SCENARIO")
        return study_main(args)
    if args.cmd == "sensitivity":
        from bmfcp.boundary.scenario import check_path_argument
        from bmfcp.boundary.sensitivity import sensitivity_main
        check_path_argument(args.scenario, "scenario", "SCENARIO")
        return sensitivity_main(args)
    if args.cmd == "turbulence":
        from bmfcp.boundary.turbulence_cli import run_turbulence_args
        return run_turbulence_args(args)
    if args.cmd == "export-fmu":
        from bmfcp.boundary.fmu.export import run_export_fmu
        from bmfcp.boundary.runner import check_out_file
        from bmfcp.boundary.scenario import check_path_argument
        if args.aircraft is not None:
            check_path_argument(args.aircraft, "aircraft", "AIRCRAFT")
        if args.scenario is not None:
            check_path_argument(args.scenario, "scenario", "--scenario")
        check_out_file(args.output, field="-o/--output")
        if args.scenario is None and args.aircraft is not None and args.speed_mps is not None:
            _finite_flags(args, ("speed_mps", "gamma_deg", "altitude_m", "heading_deg", "throttle"))
            _trim_arguments(args, bmfcp.load_aircraft(args.aircraft))     # flag names in the messages
        return run_export_fmu(args)
    if args.cmd == "run":
        from bmfcp.boundary.plotting import PlotWorker
        with contextlib.ExitStack() as stack:
            # the figure's process imports matplotlib on the other core while this one flies
            plotter = PlotWorker.start()
            if plotter is not None:
                stack.enter_context(plotter)
            from bmfcp.boundary.runner import run_scenario
            target = _flightgear_target(args)          # bad HOST:PORT or options fail before the run
            nesc_path = _nesc_csv_target(args)         # so does a bad --nesc-csv path
            from bmfcp.params.overrides import parse_assignment
            overrides = tuple(parse_assignment(a) for a in args.overrides)
            from pathlib import Path

            from bmfcp.boundary.progress import Status
            status = stack.enter_context(Status(Path(args.scenario).stem, enabled=None if not args.quiet else False))
            result, _ = run_scenario(args.scenario, args.out, out_field="--out", overrides=overrides,
                                     plotter=plotter, status=status)
        if nesc_path is not None:
            from bmfcp.boundary.nesc_csv import write_nesc_csv
            print(write_nesc_csv(result, nesc_path, field="--nesc-csv").note())
        if target is not None:
            from bmfcp.boundary.flightgear import DEFAULT_LAT0_DEG, DEFAULT_LON0_DEG, is_round_earth, stream_result
            from bmfcp.boundary.scenario import load_scenario, load_scenario_aircraft
            aircraft = load_scenario_aircraft(load_scenario(args.scenario, overrides))    # its declared controls
            lat = DEFAULT_LAT0_DEG if args.origin_lat_deg is None else args.origin_lat_deg
            lon = DEFAULT_LON0_DEG if args.origin_lon_deg is None else args.origin_lon_deg
            if is_round_earth(result) and (args.origin_lat_deg is not None or args.origin_lon_deg is not None):
                print("note: a round-Earth run: FlightGear gets the run's own latitude and longitude; "
                      "--origin-lat-deg/--origin-lon-deg are not used")
            n = stream_result(result, *target, rate_hz=60.0 if args.fg_rate_hz is None else args.fg_rate_hz,
                              realtime=args.realtime, lat0_deg=lat, lon0_deg=lon, aircraft=aircraft)
            print(f"streamed {n} FlightGear packets to {args.flightgear}")
        return 1 if result.diverged else 0
    return 2


if __name__ == "__main__":
    sys.exit(main())
