"""Run a scenario and write its results: DIR/timeseries.csv, DIR/summary.json, DIR/plots/*.png.

Everything that can be checked without flying is checked first, in this order, and refused as
an :class:`~bmfcp.params.errors.InputError` (exit status 2 at the CLI) before the trim or the
run starts: the scenario file (:func:`~bmfcp.boundary.scenario.load_scenario`), the output
folder (created and test-written), the aircraft, the inputs, wind and events, the summary kind,
the memory the output will need, and the plot channels (the output names come from one trace
of the output map, :func:`bmfcp.boundary.api.output_names`; a controller's own channels from
probing it once its trim is known).
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from bmfcp.boundary import api
from bmfcp.boundary.scenario import (events, initial_condition, input_signals, load_scenario,
                                     load_scenario_aircraft, wind_model)
from bmfcp.motion.inputs import Controller
from bmfcp.params.errors import InputError

DEFAULT_PLOTS = [["altitude_m"], ["theta_deg"], ["alpha_deg"], ["gamma_deg"], ["track_speed_mps"]]

# post-processing hooks by [summary] kind: fn(result, scenario, trim_point) -> (extra summary, marks)
from bmfcp.boundary.summaries import KINDS as _KINDS  # noqa: E402

SUMMARIES: dict = dict(_KINDS)
#: the output channels each summary kind reads (checked before the run)
SUMMARY_NEEDS: dict = {"water": ("water_contact",)}


def register_summary(kind, fn, needs=()):
    """Add a ``[summary] kind``: ``fn(result, scenario, trim_point) -> (extra, marks)``, reading
    the output channels ``needs`` (a scenario whose aircraft lacks one is refused before the run)."""
    SUMMARIES[kind] = fn
    SUMMARY_NEEDS[kind] = tuple(needs)


def prepare_out_dir(out, *, field="--out", files=()):
    """Make the output folder ``out`` (and the folders of ``files``) and prove it writable by
    writing and removing a file in each, before any run: a path that is a file, lies under a
    file (``/dev/null/x``), or cannot be written is an InputError naming ``field``. ``files``
    that exist as folders are refused too. Every path is checked first, before anything is made
    (:func:`bmfcp.boundary.output_paths.check_writable`: not in /proc or /sys, not under a file)."""
    from bmfcp.boundary.output_paths import check_writable
    check_writable(out, field=field, kind="folder")
    for f in files:
        check_writable(f, field=field, kind="file")
    out = Path(out)
    folders = [out] + sorted({Path(f).parent for f in files} - {out})
    for d in folders:
        if d.exists() and not d.is_dir():
            raise InputError("exists and is not a folder", file=str(d), field=field, value=str(out),
                             allowed="a folder that can be created and written")
        try:
            d.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=".bmfcp-write-test-", dir=d)
            os.close(fd)
            os.remove(tmp)
        except OSError as e:
            raise InputError(f"cannot write the output folder: {e.strerror or e}", file=str(d), field=field,
                             value=str(out), allowed="a folder that can be created and written") from None
    for f in files:
        if Path(f).is_dir():
            raise InputError("an output file's path is a folder", file=str(f), field=field, value=str(out))
    return out


def check_out_file(path, *, field="-o/--output"):
    """The same for one output file: checked (:func:`bmfcp.boundary.output_paths.check_writable`),
    then its folder created and test-written."""
    from bmfcp.boundary.output_paths import check_writable
    p = check_writable(path, field=field, kind="file")
    if str(p) == os.devnull:
        return p
    prepare_out_dir(p.parent if str(p.parent) else Path("."), field=field)
    return p


def plot_channel_names(output_names, controller=None, aircraft_name="") -> set | None:
    """The names a plot may use (the CSV's: ``_deg`` for angles): the outputs' display names and
    those of a controller's channels. None when the controller's channels cannot be probed."""
    from bmfcp.boundary.results import SimulationResult, display_name
    names = {display_name(n)[0] for n in output_names}
    if isinstance(controller, Controller):
        probe = SimulationResult({n: np.zeros(1) for n in output_names}, aircraft_name, 0, 0.0, None)
        try:
            names |= {display_name(n)[0] for n in controller.channels(probe)}
        except Exception:  # a controller whose channels need a real run: checked after it (exit 2 still)
            return None
    return names


def sea_channel_names(aircraft) -> tuple:
    """The channels of the sea along the track that a run over waves gets (none over calm water)."""
    from bmfcp.environment import CalmWater
    if isinstance(aircraft.environment.water, CalmWater):
        return ()
    return ("wave_elevation_m", "water_north_mps", "water_east_mps", "water_down_mps")


def sea_channels(aircraft, result) -> dict:
    """Over waves: the surface elevation and the water's velocity under the CM along the run
    (``bmfcp.environment.waves.track_channels``), for files and plots; none over calm water."""
    if not sea_channel_names(aircraft):
        return {}
    from bmfcp.environment.waves import track_channels
    ch = track_channels(aircraft.environment.water, result.time, result["north_m"], result["east_m"])
    return {k: np.asarray(v) for k, v in ch.items()}


def check_plot_channels(sc, allowed: set):
    """Every channel named in ``[plots] channels`` must be one the result will have."""
    for i, panel in enumerate(sc.plots):
        for nm in (panel if isinstance(panel, list) else [panel]):
            if nm not in allowed:
                raise InputError("unknown plot channel", file=str(sc.file), field=f"plots.channels[{i}]", value=nm,
                                 allowed=", ".join(sorted(allowed)))


def check_events(sc, evs, output_names, aircraft=None):
    """The scenario's events checked against the aircraft's outputs and controls (before any trim)
    and resolved to control indices (:func:`bmfcp.boundary.api.check_events`)."""
    if aircraft is None:       # (channels only)
        for k, e in enumerate(evs):
            if e.channel not in ("time_s",) + tuple(output_names[1:]):
                raise InputError("unknown event channel", file=str(sc.file), field=f"events[{k}].channel",
                                 value=e.channel, allowed=", ".join(("time_s",) + tuple(output_names[1:])))
        return tuple(evs)
    from bmfcp.boundary.scenario import law_names
    laws = law_names(sc)
    return api.check_events(tuple(evs), output_names, aircraft, n_laws=len(laws) or None, file=str(sc.file))


def build_laws(sc, aircraft, tp):
    """The scenario's controller: its ``[controller]`` law, or, when an event switches the law, a
    :class:`~bmfcp.motion.inputs.SwitchedController` of main, the ``[controllers.*]`` and off
    (:func:`bmfcp.boundary.scenario.law_names`); None without a ``[controller]``."""
    if sc.controller is None:
        return None
    from bmfcp.boundary.scenario import law_names
    from bmfcp.gnc.registry import build_controller
    from bmfcp.motion.inputs import OpenLoop, SwitchedController
    main = build_controller(sc.controller, aircraft, tp)
    names = law_names(sc)
    if not names:
        return main
    laws = [main] + [build_controller(sc.controllers[n], aircraft, tp) for n in names[1:-1]] + [OpenLoop()]
    return SwitchedController(tuple(laws))


def check_memory(sc, n_channels: int, n_runs: int = 1, runs_field=None):
    """Refuse a scenario whose output (``n_runs`` x samples x channels x 8 bytes) would not fit."""
    from bmfcp.motion.integrate import output_grid
    _, _, n_out = output_grid(sc.duration, sc.dt, sc.output_dt)
    field = "duration_s/dt_s/output_dt_s" + (f" and {runs_field}" if runs_field else "")
    value = {"duration_s": sc.duration, "dt_s": sc.dt, "output_dt_s": sc.output_dt}
    if runs_field:
        value[runs_field] = n_runs
    api.check_output_memory(n_out + 1, n_channels, n_runs, file=str(sc.file), field=field, value=value,
                            allowed="a larger output_dt_s, a shorter duration_s" + (" or fewer runs" if runs_field else ""))


def check_summary_kind(sc, output_names=None):
    kind = sc.extra.get("kind")
    if kind is not None and kind not in SUMMARIES:
        raise InputError("unknown summary kind", file=str(sc.file), field="summary.kind", value=kind,
                         allowed=", ".join(sorted(SUMMARIES)))
    missing = [n for n in SUMMARY_NEEDS.get(kind, ()) if output_names is not None and n not in output_names]
    if missing:
        raise InputError(f"summary kind {kind!r} reads the output channel {missing[0]!r}, which this aircraft does "
                         "not have (for 'water': a hydrodynamic force model)", file=str(sc.file), field="summary.kind",
                         value=kind)
    return kind


def preload_programs(sc, aircraft, sig, wind, evs) -> list:
    """Start getting ready (a thread) the compiled run of a nonlinear scenario without a law: its
    key does not depend on the trim's numbers, so it loads while the trim runs (the seaplane's
    takes 2 s to load), or on a first run is compiled beside the trim's own compilation (some
    20 s each for the seaplane; ``motion.program_cache.preload``). Returns the threads to join."""
    if sc.model == "linear" or sc.controller is not None:
        return []
    thread = api.preload_simulate(aircraft, duration=sc.duration, dt=sc.dt, inputs=sig, wind=wind,
                                  output_dt=sc.output_dt, events=evs)
    return [] if thread is None else [thread]


def run_scenario(name_or_path, out_dir=None, *, write=True, progress=print, out_field="out_dir", overrides=(),
                 plotter=None, status=None):
    """Fly a scenario file and write its results; ``overrides``: ``(path, value)`` pairs that
    replace fields of the scenario or (``aircraft.PATH``) its aircraft file (``--set``);
    ``plotter``: a :class:`bmfcp.boundary.plotting.PlotWorker` that draws the figure while the
    CSV and the summary are written (the figure is drawn here if it cannot); ``status``: a
    :class:`bmfcp.boundary.progress.Status` told each phase (trimming, flying, writing)."""
    from bmfcp.boundary.progress import QUIET
    status = QUIET if status is None else status
    sc = load_scenario(name_or_path, overrides)
    out = Path(out_dir or Path("out") / sc.name)
    plot_file = out / "plots" / f"{sc.name}.png"
    if write:
        prepare_out_dir(out, field=out_field, files=(out / "timeseries.csv", out / "summary.json", plot_file))
    if sc.model == "linear":
        from bmfcp.boundary.linear_runner import check_linear_scenario
        check_linear_scenario(sc)
    aircraft = load_scenario_aircraft(sc)
    if sc.model == "linear":
        from bmfcp.motion.round_earth import is_round
        if is_round(aircraft):
            raise InputError("the linear model is the flat-Earth linearization", file=str(sc.file), field="model",
                             value=sc.model, allowed='"nonlinear" over a round Earth, or [environment] earth = "flat"')
    names = api.output_names(aircraft)
    kind = check_summary_kind(sc, names)
    sig = input_signals(sc, aircraft)
    wind = wind_model(sc)
    evs = check_events(sc, events(sc, aircraft), names, aircraft)
    check_memory(sc, len(api.output_names(aircraft, data_range=True)))   # every channel the run will have
    if write and sc.controller is None:
        check_plot_channels(sc, plot_channel_names(tuple(names) + sea_channel_names(aircraft)))
    preloading = preload_programs(sc, aircraft, sig, wind, evs)
    try:
        status.phase("trimming" if sc.initial.data.get("type") == "trim" else "setting up")
        tp, c0, u0 = initial_condition(sc, aircraft, api.trim)
        controller = None
        if sc.controller is not None:
            controller = build_laws(sc, aircraft, tp)
            allowed = plot_channel_names(tuple(names) + sea_channel_names(aircraft), controller, aircraft.name)
            if write and allowed is not None:
                check_plot_channels(sc, allowed)
        status.phase(f"flying {sc.duration:g} s of flight{' (linear model)' if sc.model == 'linear' else ''}"
                     " (a first run compiles it first)")
        if sc.model == "linear":
            from bmfcp.boundary.linear_runner import run_linear_scenario as run_linear
            result = run_linear(sc, aircraft, tp, sig, wind, controller, evs)
        else:
            result = api.simulate(aircraft, tp if tp is not None else c0, duration=sc.duration, dt=sc.dt,
                                  inputs=sig, wind=wind, controller=controller, output_dt=sc.output_dt,
                                  events=evs, controls=None if tp is not None else u0)
    finally:
        for thread in preloading:
            thread.join()              # (a failed trim: no thread left loading at exit)
    extra = {"scenario": sc.name, "description": sc.description}
    if tp is not None:
        extra["trim"] = tp.to_dict()
    for k, v in sea_channels(aircraft, result).items():
        result.add_channel(k, v)
    marks = {}
    if isinstance(controller, Controller):
        for k, v in controller.channels(result).items():
            result.add_channel(k, v)
        extra.update(controller.summary(result))
    if kind is not None:
        more, marks = SUMMARIES[kind](result, sc, tp)
        extra.update(more)
    if write:
        status.phase("writing the CSV, summary and plot")
        chans = sc.plots or DEFAULT_PLOTS
        check_plot_channels(sc, plot_channel_names(tuple(result.channels)))   # (a controller not probed before)
        (out / "plots").mkdir(parents=True, exist_ok=True)
        spec = result.figure_spec(chans, title=f"{sc.name}: {sc.description}", marks=marks)
        job = plotter.submit(plot_file, **spec) if plotter is not None else None
        result.to_csv(out / "timeseries.csv")
        result.write_summary(out / "summary.json", extra)
        if job is None or not plotter.wait(job):
            from bmfcp.boundary.plotting import save_stacked
            save_stacked(plot_file, **spec)
        status.clear()
        if progress:
            progress(f"{sc.name}: {result.message}; {len(result.time)} samples to {out}/")
    return result, extra
