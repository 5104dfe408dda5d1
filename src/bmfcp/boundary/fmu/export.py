"""Export an aircraft's dynamics as an FMU (FMI 3.0 Model Exchange + Co-Simulation, or FMI 2.0).

The FMU is a zip of ``modelDescription.xml``, ``binaries/<platform>/<modelIdentifier>.so``
(the C shim of ``shim.c``, compiled here with gcc) and ``resources/bmfcp_fmu.json`` (the
aircraft, the variable table, and the Python the FMU was built against).  At run time the
shim hands every FMI call to :mod:`bmfcp.boundary.fmu.runtime`, i.e. the FMU runs the real
bmfcp: the host needs a Python with bmfcp installed (see ``docs/boundary.md``).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import uuid
import zipfile
from pathlib import Path

import numpy as np

from bmfcp.boundary.fmu.model_description import (build_variables, identifier, model_description_fmi2,
                                                  model_description_fmi3)
from bmfcp.boundary.fmu.runtime import CONFIG_NAME
from bmfcp.params.errors import InputError

KINDS = ("ModelExchange", "CoSimulation")
FMI_VERSIONS = ("3.0", "2.0")
SHIM_SOURCE = Path(__file__).with_name("shim.c")
TRIM_KEYS = ("speed", "gamma", "altitude", "heading", "throttle")


#: the Co-Simulation RK4 step [s]: at most a scenario's dt_s limit (1 s: beyond the RK4 stability
#: of these models' short-period and roll modes); at least a microsecond: doStep(h) takes
#: ceil(h / step_size) RK4 steps, 10^4 for a 10 ms communication step at 1 us, and no rigid-body,
#: actuator or contact dynamics of the models needs a finer step (a 1e-300 s step never returns)
MIN_STEP_SIZE_S = 1e-6
#: the DefaultExperiment's stop time [s]: at most a scenario's duration_s limit (ten hours)
from bmfcp.boundary.scenario import MAX_DT_S as MAX_STEP_SIZE_S, MAX_DURATION_S as MAX_STOP_TIME_S  # noqa: E402


def check_experiment(step_size, stop_time, fields=("step_size", "stop_time")):
    """``step_size`` and ``stop_time`` [s] (None: the default) within their ranges
    (:data:`MIN_STEP_SIZE_S` .. :data:`MAX_STEP_SIZE_S`, 0 < stop time <= :data:`MAX_STOP_TIME_S`,
    the step no longer than the stop time); an InputError naming ``fields`` otherwise."""
    step_range = (f"{MIN_STEP_SIZE_S:g} .. {MAX_STEP_SIZE_S:g} s (at most a scenario's dt_s; doStep(h) takes "
                  "ceil(h / step) RK4 steps, already 10^4 for a 10 ms communication step at the least)")
    stop_range = f"> 0 and <= {MAX_STOP_TIME_S:g} s (a scenario's duration_s limit)"
    for nm, v, ok, allowed in ((fields[0], step_size, lambda x: MIN_STEP_SIZE_S <= x <= MAX_STEP_SIZE_S, step_range),
                               (fields[1], stop_time, lambda x: 0.0 < x <= MAX_STOP_TIME_S, stop_range)):
        if v is None:
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError("must be a finite number of seconds", field=nm, value=v, allowed=allowed)
        if not ok(v):
            raise InputError("out of range", field=nm, value=v, allowed=allowed)
    if step_size is not None and stop_time is not None and step_size > stop_time:
        raise InputError("the step is longer than the experiment", field=fields[0], value=step_size,
                         allowed=f"<= {fields[1]} ({stop_time:g} s)")


class FmuBuildError(RuntimeError):
    """The FMU could not be built (no C compiler, no Python headers, unsupported platform)."""


# ---------------------------------------------------------------------------------------------
# the Python the FMU will run
# ---------------------------------------------------------------------------------------------
def python_info() -> dict:
    """Interpreter, libpython, headers and import paths of the running Python (recorded in the FMU)."""
    import importlib.util
    import site

    ver = f"{sys.version_info[0]}.{sys.version_info[1]}"
    cfg = sysconfig.get_config_var
    libdirs = [d for d in (cfg("LIBDIR"), cfg("LIBPL"), "/usr/lib/" + (cfg("MULTIARCH") or ""), "/usr/lib64",
                           "/usr/lib", "/usr/local/lib") if d]
    names = [n for n in (cfg("INSTSONAME"), cfg("LDLIBRARY"), f"libpython{ver}.so.1.0", f"libpython{ver}.so")
             if n and ".so" in n]   # not a static libpython*.a
    libpython = None
    for d in libdirs:
        for n in names:
            p = Path(d) / n
            if p.is_file():
                libpython = str(p)
                break
        if libpython:
            break
    if libpython is None:
        import ctypes.util
        libpython = ctypes.util.find_library(f"python{ver}") or f"libpython{ver}.so.1.0"
    src_root = str(Path(importlib.util.find_spec("bmfcp").origin).resolve().parents[1])
    paths = []
    for p in list(site.getsitepackages()) + [src_root]:
        if p not in paths and Path(p).is_dir():
            paths.append(p)
    return {
        "version": list(sys.version_info[:3]),
        "executable": sys.executable,          # not resolved: a venv's bin/python makes its prefix the venv
        "prefix": sys.prefix,
        "base_prefix": sys.base_prefix,
        "libpython": libpython,
        "include": sysconfig.get_paths()["include"],
        "sys_path": paths,
        "bmfcp_version": _bmfcp_version(),
    }


def _bmfcp_version():
    try:
        from importlib.metadata import version
        return version("bmfcp")
    except Exception:  # pragma: no cover - not installed as a distribution
        return "unknown"


def platform_folder(fmi_version: str) -> str:
    if sys.platform != "linux":
        raise FmuBuildError(f"FMU export builds Linux binaries only (this is {sys.platform})")
    m = platform.machine().lower()
    if m in ("x86_64", "amd64"):
        return "x86_64-linux" if fmi_version == "3.0" else "linux64"
    if m in ("aarch64", "arm64") and fmi_version == "3.0":
        return "aarch64-linux"
    raise FmuBuildError(f"no FMI {fmi_version} platform folder for machine {m!r}")


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def check_build_tools(py: dict, cc: str | None = None) -> tuple[str, Path]:
    """(the C compiler's path, the Python headers' folder), or :class:`FmuBuildError` (exit 1)
    when one is missing: checked before the trim, so that a build cannot fail after it for that."""
    cc = cc or os.environ.get("CC") or "gcc"
    exe = shutil.which(cc)
    if exe is None:
        raise FmuBuildError(f"C compiler {cc!r} not found: FMU export compiles a small C shim "
                            f"(install gcc, or set CC)")
    inc = Path(py["include"])
    if not (inc / "Python.h").is_file():
        raise FmuBuildError(f"Python headers not found in {inc} (install the python3-dev package of this Python)")
    return exe, inc


def compile_shim(out_so: Path, fmi_version: str, py: dict, cc: str | None = None) -> list[str]:
    """Compile ``shim.c`` into ``out_so``; returns the command line."""
    exe, inc = check_build_tools(py, cc)
    cmd = [exe, "-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wno-format-truncation",
           f"-DBMFCP_FMI={fmi_version[0]}", f"-DBMFCP_LIBPYTHON={_c_string(py['libpython'])}",
           f"-DBMFCP_PYTHON_EXE={_c_string(py['executable'])}", f"-I{inc}", str(SHIM_SOURCE), "-o", str(out_so),
           "-ldl"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise FmuBuildError(f"compiling the FMU shim failed ({' '.join(cmd)}):\n{r.stderr}")
    return cmd


# ---------------------------------------------------------------------------------------------
# the initial condition
# ---------------------------------------------------------------------------------------------
def _check_trim_dict(trim) -> dict:
    if not isinstance(trim, dict):
        raise InputError("trim must be a dict of speed [m/s], gamma [rad], altitude [m], heading [rad], "
                         "throttle [0..1]", field="trim", value=trim)
    bad = sorted(set(trim) - set(TRIM_KEYS))
    if bad:
        raise InputError("unknown trim keys", field="trim", value=bad, allowed=", ".join(TRIM_KEYS))
    if "speed" not in trim:
        raise InputError("the trim needs a speed [m/s]", field="trim.speed")
    out = {}
    for k, v in trim.items():
        if v is None:
            continue
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise InputError("must be a number", field=f"trim.{k}", value=v) from None
        if not math.isfinite(x):
            raise InputError("must be a finite number", field=f"trim.{k}", value=v)
        out[k] = x
    if out["speed"] <= 0:
        raise InputError("must be > 0 m/s", field="trim.speed", value=out["speed"])
    if abs(out.get("gamma", 0.0)) > math.pi / 2:
        raise InputError("flight-path angle is in radians and must be within +-pi/2", field="trim.gamma",
                         value=out["gamma"])
    return out


def _initial(aircraft_name_or_path, scenario, trim):
    """-> (aircraft ref, Aircraft, c0, u0, wind0, info dict, scenario or None)."""
    from bmfcp.boundary.assembly import load_aircraft
    from bmfcp.motion.trim import trim as flight_trim

    if scenario is not None and trim is not None:
        raise InputError("give a trim or a scenario, not both (the scenario has its own initial condition)",
                         field="trim")
    if scenario is None and trim is None:
        raise InputError("the FMU needs an initial condition: a trim dict(speed=..., gamma=..., altitude=...) "
                         "or a scenario", field="trim")
    sc = None
    ref = aircraft_name_or_path
    if scenario is not None:
        from bmfcp.boundary.scenario import load_scenario
        sc = load_scenario(scenario)
        if ref is None:
            ref = sc.aircraft
        else:
            a = load_aircraft(ref)
            b = load_aircraft(sc.aircraft)
            if a.name != b.name:
                raise InputError(f"scenario {sc.name!r} flies {b.name!r}", field="aircraft", value=str(ref),
                                 allowed=f"{b.name} (or leave the aircraft out)")
    if ref is None:
        raise InputError("no aircraft given", field="aircraft")
    ref_s = str(ref)
    if ref_s.endswith(".toml"):
        p = Path(ref_s)
        if not p.is_file():
            raise InputError("aircraft file not found", file=ref_s)
        ref_s = str(p.resolve())
    aircraft = load_aircraft(ref_s)
    from bmfcp.motion.round_earth import is_round
    round_sc = sc is not None and sc.earth.get("earth", "flat") != "flat"
    if is_round(aircraft) or round_sc:
        raise InputError("the FMU flies the flat-Earth equations; this aircraft or scenario is over a round Earth",
                         file=str(sc.file) if round_sc else ref_s, field="environment.earth",
                         value=sc.earth.get("earth") if round_sc else aircraft.environment.earth.kind,
                         allowed='earth = "flat" (the default)')
    if sc is not None:
        from bmfcp.boundary.scenario import initial_condition, wind_model
        tp, c0, u0 = initial_condition(sc, aircraft, flight_trim)
        w = wind_model(sc)
        wind0 = np.asarray(w(0.0, np.asarray(c0)[:3]), dtype=float)
        info = {"source": "scenario", "scenario": sc.name, "scenario_file": str(sc.file)}
        if tp is not None:
            info["trim"] = tp.to_dict()
    else:
        from bmfcp.motion.trim import check_trim_arguments
        t = _check_trim_dict(trim)
        kw = dict(speed=t["speed"], gamma=t.get("gamma", 0.0), altitude=t.get("altitude", 0.0),
                  heading=t.get("heading", 0.0), throttle=t.get("throttle"))
        # the aircraft's limits (the throttle within its thrust controls'), named as the caller gave them
        check_trim_arguments(aircraft, **kw, fields={k: f"trim.{k}" for k in kw}, file=None)
        tp = flight_trim(aircraft, **kw)
        c0, u0 = np.asarray(tp.state), np.asarray(tp.controls)
        wind0 = np.zeros(3)
        info = {"source": "trim", "trim_request": t, "trim": tp.to_dict()}
    return ref_s, aircraft, np.asarray(c0, dtype=float), np.asarray(u0, dtype=float), wind0, info, sc


def output_channels(aircraft) -> list[str]:
    """The scalar channels of h(c, d, i), less the echoes of the inputs (controls, wind)."""
    import jax
    import jax.numpy as jnp

    from bmfcp.motion.equations import outputs, update_disc_states

    c = jnp.zeros(aircraft.n_states).at[3].set(1.0).at[7].set(100.0).at[2].set(-1000.0)
    u = jnp.zeros(aircraft.n_controls)

    order = []   # the order of h's dict (eval_shape's result comes back with sorted keys)

    def h(c, u):
        fc = update_disc_states(aircraft, 0.0, c, u, jnp.zeros(3))
        y = outputs(aircraft, fc, c, u)
        order.extend(y)
        return y

    shapes = jax.eval_shape(h, c, u)
    echoes = {aircraft.controls.channel(k) for k in range(aircraft.n_controls)}
    echoes |= {"wind_north_mps", "wind_east_mps", "wind_down_mps"}
    return [k for k in order if k not in echoes and tuple(shapes[k].shape) == ()]


# ---------------------------------------------------------------------------------------------
# export
# ---------------------------------------------------------------------------------------------
def export_fmu(aircraft_name_or_path, out_path, *, scenario=None, fmi_version="3.0",
               kinds=KINDS, trim=None, step_size=None, stop_time=None, model_identifier=None, cc=None) -> Path:
    """Write an FMU of the aircraft's 6-DOF dynamics to ``out_path`` and return its path.

    ``aircraft_name_or_path``: a built-in aircraft or a TOML path (may be None with a scenario).
    ``scenario``: a scenario name or file whose initial condition (trim or state), aircraft and
    wind at t = 0 become the FMU's start values (its programmed inputs, controller and events
    are not exported: the host drives the inputs).
    ``trim``: ``dict(speed=m/s, gamma=rad, altitude=m[, heading=rad, throttle=0..1])`` when there
    is no scenario.  ``fmi_version``: "3.0" (Model Exchange and/or Co-Simulation) or "2.0".
    ``kinds``: a subset of ("ModelExchange", "CoSimulation").  ``step_size``: the
    Co-Simulation RK4 step [s] (default: the scenario's dt, else 0.01), also an FMU parameter.
    ``stop_time``: the DefaultExperiment's stop time (default: the scenario's duration, else 30 s).
    Bad input raises :class:`InputError`; a trim that fails, ``TrimError``; a missing compiler
    or Python headers, :class:`FmuBuildError`.
    """
    fmi_version = str(fmi_version)
    if fmi_version in ("3", "2"):
        fmi_version += ".0"
    if fmi_version not in FMI_VERSIONS:
        raise InputError("unsupported FMI version", field="fmi_version", value=fmi_version,
                         allowed=", ".join(FMI_VERSIONS))
    if isinstance(kinds, str):
        kinds = (kinds,)
    kinds = tuple(kinds)
    if not kinds or any(k not in KINDS for k in kinds):
        raise InputError("unknown FMU kind", field="kinds", value=list(kinds), allowed=", ".join(KINDS))
    kinds = tuple(k for k in KINDS if k in kinds)
    out = Path(out_path)
    if out.suffix != ".fmu":
        raise InputError("the FMU file name must end with .fmu", field="out_path", value=str(out))
    check_experiment(step_size, stop_time)
    if model_identifier is not None and identifier(model_identifier) != model_identifier:
        raise InputError("must be a C identifier", field="model_identifier", value=model_identifier)
    plat = platform_folder(fmi_version)             # what the build needs, before the trim
    py = python_info()
    check_build_tools(py, cc)

    ref, aircraft, c0, u0, wind0, info, sc = _initial(aircraft_name_or_path, scenario, trim)
    if step_size is None:
        step_size = float(sc.dt) if sc is not None else 0.01
    if stop_time is None:
        stop_time = float(sc.duration) if sc is not None else 30.0
    check_experiment(step_size, stop_time, fields=("step_size (or the scenario's dt_s)",
                                                   "stop_time (or the scenario's duration_s)"))
    mid = model_identifier or identifier(f"bmfcp_{aircraft.name}")
    out_names = output_channels(aircraft)
    vs = build_variables(aircraft, c0, u0, wind0, step_size, out_names)
    token = "{" + str(uuid.uuid4()) + "}"
    when = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    if info["source"] == "trim":
        t = info["trim_request"]
        ic = (f"trim at {t['speed']:g} m/s, gamma {math.degrees(t.get('gamma', 0.0)):g} deg, "
              f"altitude {t.get('altitude', 0.0):g} m")
    else:
        ic = f"initial condition of scenario {info['scenario']}"
    desc = (f"bmfcp 6-DOF dynamics of {aircraft.name}"
            + (f" ({aircraft.description})" if aircraft.description else "") + f"; start: {ic}")
    tool = f"bmfcp {py['bmfcp_version']} (bmfcp.boundary.fmu)"
    md_args = dict(model_name=f"bmfcp.{aircraft.name}", model_identifier=mid, token=token, kinds=kinds,
                   description=desc, generation_tool=tool, generation_time=when, start_time=0.0,
                   stop_time=float(stop_time), step_size=float(step_size))
    xml = (model_description_fmi3 if fmi_version == "3.0" else model_description_fmi2)(vs, **md_args)
    config = {
        "format": 1, "token": token, "fmi_version": fmi_version, "kinds": list(kinds), "model_identifier": mid,
        "aircraft": ref, "aircraft_name": aircraft.name, "control_names": list(aircraft.control_names),
        "n_controls": aircraft.n_controls, "state_names": list(aircraft.state_names), "output_names": out_names,
        "initial": {**info, "state": c0.tolist(), "controls": u0.tolist(), "wind_ltp_mps": wind0.tolist()},
        "python": py, "generated": when, "variables": [v.to_dict() for v in vs],
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bmfcp_fmu_") as tmp:
        so = Path(tmp) / f"{mid}.so"
        cmd = compile_shim(so, fmi_version, py, cc)
        config["build"] = {"command": cmd}
        tmp_fmu = Path(tmp) / out.name
        with zipfile.ZipFile(tmp_fmu, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", xml)
            z.write(so, f"binaries/{plat}/{mid}.so")
            z.writestr(f"resources/{CONFIG_NAME}", json.dumps(config, indent=1, default=float))
        shutil.move(str(tmp_fmu), out)
    return out


# ---------------------------------------------------------------------------------------------
# CLI: bmfcp export-fmu
# ---------------------------------------------------------------------------------------------
def add_export_fmu_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Arguments of ``bmfcp export-fmu`` (degrees at the CLI, as everywhere)."""
    p.add_argument("aircraft", nargs="?", default=None,
                   help="built-in aircraft or path to an aircraft TOML (optional with --scenario)")
    p.add_argument("--scenario", default=None, help="take the initial condition (and aircraft) from a scenario")
    p.add_argument("--fmi", default="3.0", help="FMI version: 3.0 (default) or 2.0")
    p.add_argument("--kind", default="both", help="me, cs or both (default)")
    p.add_argument("--speed-mps", type=float, default=None, help="trim speed (needed without --scenario)")
    p.add_argument("--gamma-deg", type=float, default=0.0)
    p.add_argument("--altitude-m", type=float, default=0.0)
    p.add_argument("--heading-deg", type=float, default=0.0)
    p.add_argument("--throttle", type=float, default=None, help="hold this throttle (0..1) and solve gamma")
    p.add_argument("--step-size-s", type=float, default=None,
                   help=f"Co-Simulation RK4 step (default 0.01 s; {MIN_STEP_SIZE_S:g} .. {MAX_STEP_SIZE_S:g} s)")
    p.add_argument("--stop-time-s", type=float, default=None,
                   help=f"DefaultExperiment stop time (> 0, <= {MAX_STOP_TIME_S:g} s)")
    p.add_argument("-o", "--output", required=True, help="the .fmu file to write")
    return p


def run_export_fmu(args, print_fn=print) -> int:
    """Run ``bmfcp export-fmu`` from parsed arguments; raises InputError for bad input."""
    kinds = {"me": ("ModelExchange",), "cs": ("CoSimulation",), "both": KINDS}.get(str(args.kind).lower())
    if kinds is None:
        raise InputError("unknown FMU kind", field="--kind", value=args.kind, allowed="me, cs, both")
    if str(args.fmi) not in ("3.0", "3", "2.0", "2"):
        raise InputError("unsupported FMI version", field="--fmi", value=args.fmi, allowed="3.0, 2.0")
    for flag in ("speed_mps", "gamma_deg", "altitude_m", "heading_deg", "throttle", "step_size_s", "stop_time_s"):
        v = getattr(args, flag)
        if v is not None and not math.isfinite(v):
            raise InputError("must be a finite number", field="--" + flag.replace("_", "-"), value=v)
    check_experiment(args.step_size_s, args.stop_time_s, fields=("--step-size-s", "--stop-time-s"))
    if Path(args.output).suffix != ".fmu":
        raise InputError("the FMU file name must end with .fmu", field="-o/--output", value=args.output)
    trim = None
    if args.scenario is None:
        if args.aircraft is None:
            raise InputError("give an aircraft (or --scenario)", field="AIRCRAFT")
        if args.speed_mps is None:
            raise InputError("a trim speed is needed without --scenario", field="--speed-mps")
        trim = {"speed": args.speed_mps, "gamma": math.radians(args.gamma_deg), "altitude": args.altitude_m,
                "heading": math.radians(args.heading_deg), "throttle": args.throttle}
    elif args.speed_mps is not None:
        raise InputError("--speed-mps (a trim) and --scenario exclude each other", field="--speed-mps")
    path = export_fmu(args.aircraft, args.output, scenario=args.scenario, fmi_version=args.fmi, kinds=kinds,
                      trim=trim, step_size=args.step_size_s, stop_time=args.stop_time_s)
    if print_fn:
        print_fn(f"wrote {path} (FMI {str(args.fmi)[0]}.0 {' + '.join(kinds)})")
    return 0


def main_export_fmu(argv=None) -> int:
    """``bmfcp export-fmu`` as a stand-alone entry: exit 0 ok, 2 bad input, 1 failed trim/build."""
    from bmfcp.boundary.exit_codes import run_reporting_errors
    p = add_export_fmu_arguments(argparse.ArgumentParser(prog="bmfcp export-fmu",
                                                         description="export an aircraft as an FMU"))
    return run_reporting_errors(run_export_fmu, p.parse_args(argv))
