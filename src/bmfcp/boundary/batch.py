"""Batched simulation: N runs of one aircraft as ONE vmapped, compiled program.

The runs may differ in their initial states, their control schedules, their winds and in
named parameters of the aircraft (mass, inertia, CM position, any array leaf of the aircraft
pytree). :func:`simulate_batch` stacks the per-run data along a leading ``run`` axis and maps
:func:`bmfcp.motion.integrate.run_fixed_step` over it with ``jax.vmap`` inside one
``eqx.filter_jit``; the numbers are traced, so a second batch of the same size and structure
with other numbers reuses the compiled program. Memory grows with the output samples kept
(``output_dt``, ``keep``), not with the integration steps; ``chunk_size`` bounds it further.

The result is an ``xarray.Dataset`` with dims ``(run, time)``: one variable per output
channel (SI units and radians, as :class:`~bmfcp.boundary.results.SimulationResult`: the
Python API is SI; every variable and coordinate has a ``units`` attribute), the samples after
a run stopped set to NaN (``valid`` says which are real), the per-run parameters as
coordinates on ``run``, ``stop_code``/``stop_reason``/``stop_time_s`` per run, and the
run loop's data-range records (``outside_data.<model>.<input>.*``) as one value per run.

The files written (:func:`write_dataset`, :func:`summary_table`) follow the convention of every
file bmfcp writes (the run's ``timeseries.csv``): angles in degrees, named ``_deg`` / ``_dps``
(:func:`bmfcp.boundary.results.display_name`), every other quantity SI, a ``units`` attribute
on every variable and coordinate; :func:`file_dataset` is the dataset as the files hold it and
:func:`run_result` reads either form back to SI.

``batch_main(argv)`` is the command line ``bmfcp batch SCENARIO --runs N --seed S
--disperse NAME=normal(MEAN,STD) ...``: it flies a scenario file N times with dispersed
values and writes ``DIR/batch.nc`` (or ``batch.parquet``) and ``DIR/summary.csv``.
See ``docs/batch.md``.
"""
from __future__ import annotations

import argparse
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from bmfcp.boundary.results import STOP_TEXT, display_name, unit_of
from bmfcp.environment import ConstantWind
from bmfcp.forces.base import ResultantForce
from bmfcp.motion.aircraft import Aircraft
from bmfcp.motion.inputs import ControlSchedule
from bmfcp.motion.integrate import (DATA_RANGE_PREFIX, STOP_NAMES, data_range_channels, data_range_models,
                                    output_grid, run_fixed_step, split_unit)
from bmfcp.motion.system import Stop
from bmfcp.motion.trim import TrimPoint
from bmfcp.params.errors import InputError

# ----------------------------------------------------------------------------------------------
# per-run aircraft parameters
# ----------------------------------------------------------------------------------------------

#: the named parameters ``simulate_batch(params=...)`` knows besides dotted paths
PARAMETERS = {
    "mass": "total mass [kg] (Aircraft.mass; alias mass_kg)",
    "inertia_scale": "factor on the whole inertia tensor (1 = as in the file)",
    "xcg_mac": "CM position along the MAC, fraction positive aft (Aircraft.x_cg_mac, the file's [mass] "
               "cg_mac, read by force models with a moment reference along the MAC, e.g. the DAVE-ML "
               "body-axis aerodynamics of the F-16; alias x_cg_mac)",
}
_ALIASES = {"mass_kg": "mass", "x_cg_mac": "xcg_mac"}


class ParamSpec(NamedTuple):
    """How one named parameter reaches the aircraft: leaves at ``paths``, set or scaled."""
    name: str
    paths: tuple          # tuple of paths; a path is a tuple of str (attribute / force label) or int
    mode: str             # "set" | "scale"


def _walk(obj, path):
    for seg in path:
        if isinstance(seg, int):
            obj = obj[seg]
        elif isinstance(obj, ResultantForce) and seg in obj.labels:
            obj = obj.by_label(seg)
        elif isinstance(obj, dict):
            obj = obj[seg]
        else:
            obj = getattr(obj, seg)
    return obj


def _parse_path(text: str) -> tuple:
    """``"forces.aero.span"``, ``"forces.forces[1].span"`` or ``"forces.forces.1.span"``."""
    segs = []
    for part in text.split("."):
        m = re.fullmatch(r"([A-Za-z_]\w*)((?:\[\d+\])*)", part)
        if m is None:
            if part.isdigit():
                segs.append(int(part))
                continue
            raise InputError("not a path into the aircraft (dotted attribute names, force labels, [index])",
                             field="params", value=text)
        segs.append(m.group(1))
        segs += [int(k) for k in re.findall(r"\[(\d+)\]", m.group(2))]
    return tuple(segs)


def resolve_parameter(aircraft: Aircraft, name: str) -> ParamSpec:
    """The :class:`ParamSpec` of a parameter name (see :data:`PARAMETERS`) or a dotted path
    into the aircraft pytree to an array leaf (``environment.gravity.g``, ``forces.aero.span``,
    force labels allowed)."""
    key = _ALIASES.get(name, name)
    if key == "mass":
        return ParamSpec(name, (("mass",),), "set")
    if key == "inertia_scale":
        return ParamSpec(name, (("inertia_b",),), "scale")
    if key == "xcg_mac":
        if not aircraft.forces.reads_cg_mac():
            raise InputError(f"aircraft {aircraft.name!r} has no force model that reads the CM position along the "
                             "MAC (x_cg_mac)", field="params", value=name,
                             allowed=", ".join(sorted(set(PARAMETERS) - {"xcg_mac"})) + ", or a dotted path")
        return ParamSpec(name, (("x_cg_mac",),), "set")
    if "." not in name and not hasattr(aircraft, name):
        raise InputError("unknown parameter", field="params", value=name,
                         allowed=", ".join(sorted(PARAMETERS)) + ", mass_kg, x_cg_mac, or a dotted path into the "
                         "aircraft (e.g. environment.gravity.g, environment.atmosphere.delta_temperature)")
    path = _parse_path(name)
    try:
        leaf = _walk(aircraft, path)
    except (AttributeError, KeyError, IndexError, TypeError):
        raise InputError("the path does not lead to anything in the aircraft", field="params", value=name) from None
    if not eqx.is_array(leaf):
        raise InputError("the path does not end at a numeric (array) leaf of the aircraft", field="params",
                         value=name, allowed="an array field such as mass, inertia_b, forces.<label>.<field>")
    return ParamSpec(name, (path,), "set")


def parameter_check(aircraft: Aircraft, spec: ParamSpec):
    """How the values of a batch parameter are checked, as the aircraft file's value would be:
    ``(ok(values) -> bool array, allowed text)``; ``values`` have shape (N,) or (N, *leaf shape).
    The ranges are those of :mod:`bmfcp.params.ranges`: the named parameters' (mass, CM),
    :data:`~bmfcp.params.ranges.LEAF_RANGES` by the leaf's name (``g``, ``wing_area``, ``span``,
    ``thrust_max_n``...), a coefficient's under a model's ``coefficients``, the scaled or given
    inertia tensor's principal moments and the control limits' by the control's kind; a leaf with
    none declared keeps the aircraft's sign within a factor of 1000 of its value
    (:func:`~bmfcp.params.ranges.relative_range`), and one whose value is 0 gives no scale: refused."""
    from bmfcp.params import ranges
    path = spec.paths[0]
    name = spec.name
    if path == ("mass",):
        r = ranges.MASS_KG
        return r.contains, r.allowed(name)
    if path == ("x_cg_mac",):
        r = ranges.MAC_FRACTION
        return r.contains, r.allowed(name)
    if path == ("inertia_b",):
        J = np.asarray(aircraft.inertia_b, dtype=float)
        ev = np.linalg.eigvalsh(J)
        r = ranges.INERTIA_KGM2
        if spec.mode == "scale":
            def ok_scale(v):
                v = np.asarray(v, dtype=float)
                with np.errstate(invalid="ignore", over="ignore"):
                    return (v > 0) & r.contains(v * ev[0]) & r.contains(v * ev[-1])
            return ok_scale, (f"a factor > 0 that keeps the principal moments ({ev[0]:.6g} .. {ev[-1]:.6g} kg m^2) "
                              f"within {r.allowed('I')}: {r.lo / ev[0]:.3g} .. {r.hi / ev[-1]:.3g}")

        def ok_tensor(v):
            v = np.asarray(v, dtype=float).reshape(-1, 3, 3)
            out = np.zeros(len(v), dtype=bool)
            for k, M in enumerate(v):
                if not (np.all(np.isfinite(M)) and np.allclose(M, M.T, rtol=1e-9, atol=1e-12 * np.max(np.abs(M)))):
                    continue
                e = np.linalg.eigvalsh(M)
                out[k] = e[0] > 0 and e[0] + e[1] >= e[2] * (1 - 1e-9) and bool(np.all(r.contains(e)))
            return out
        return ok_tensor, ("a symmetric, positive definite tensor whose principal moments satisfy the triangle "
                           f"inequality, each within {r.allowed('I')}")
    if path and path[0] == "controls":
        kinds = np.asarray([u == "rad" for u in aircraft.control_units])
        ang, sett = ranges.CONTROL_ANGLE_DEG.scaled(math.pi / 180.0, "rad"), ranges.CONTROL_SETTING

        def ok_control(v):
            v = np.asarray(v, dtype=float)
            return np.where(kinds, ang.contains(v), sett.contains(v)) if v.shape[-1:] == kinds.shape else \
                ang.contains(v) & sett.contains(v)
        return ok_control, f"each control's limit or default as the file's: {ang.allowed()} for an angle, " \
                           f"{sett.allowed()} for a setting"
    strs = [seg for seg in path if isinstance(seg, str)]
    for seg in reversed(strs[-2:]):           # the leaf's name (a named point: points_b.<name>)
        if seg in ranges.LEAF_RANGES:
            r = ranges.LEAF_RANGES[seg]
            return r.contains, r.allowed(name)
    if ranges.COEFFICIENT_SUBTREE in strs:
        r = ranges.COEFFICIENT
        return r.contains, r.allowed(name)
    value = np.asarray(_walk(aircraft, path), dtype=float)
    rel = [ranges.relative_range(x) for x in value.reshape(-1)]
    if any(x is None for x in rel):
        def ok_none(v):
            return np.zeros(np.shape(v), dtype=bool)
        return ok_none, ("a field with a declared range (docs/batch.md); this one has none and the aircraft's value "
                         "is 0, which gives no scale for the fallback rule (within a factor of "
                         f"{ranges.RELATIVE_FACTOR:g} of the aircraft's value, of its sign)")
    lo = np.asarray([x.lo for x in rel]).reshape(value.shape)
    hi = np.asarray([x.hi for x in rel]).reshape(value.shape)

    def ok_rel(v):
        v = np.asarray(v, dtype=float)
        with np.errstate(invalid="ignore"):
            return (v >= lo) & (v <= hi)
    return ok_rel, rel[0].allowed(name) if value.size == 1 else (
        f"no physical range is declared for this field: each element within a factor of {ranges.RELATIVE_FACTOR:g} "
        f"of the aircraft's value {value.tolist()}, of its sign")


def parameter_ok(aircraft: Aircraft, spec: ParamSpec):
    """``(ok(values) -> (N,) bool, allowed text)``: :func:`parameter_check` per run, for values of
    shape (N,) (one number per run, broadcast to the leaf's shape as :func:`with_parameters`
    does) or (N, *leaf shape)."""
    ok_fn, allowed = parameter_check(aircraft, spec)
    leaf = tuple(_leaf_shapes(aircraft, spec)[0]) if spec.mode == "set" else ()

    def ok(values):
        v = np.atleast_1d(np.asarray(values, dtype=float))
        if leaf and v.shape[1:] != leaf:
            v = np.broadcast_to(v.reshape(v.shape[:1] + (1,) * len(leaf)), v.shape[:1] + leaf)
        return np.asarray(ok_fn(v), dtype=bool).reshape(v.shape[0], -1).all(axis=1)
    return ok, allowed


def check_parameter_values(aircraft: Aircraft, spec: ParamSpec, values, *, field: str, first: int = 0):
    """Refuse (InputError) values of a batch parameter (shape (N,) or (N, *leaf shape)) that leave
    its range (:func:`parameter_check`, the aircraft file's), naming ``field``, the first run
    (``first`` + its row) that would fly a bad value, the value and the range."""
    ok_fn, allowed = parameter_ok(aircraft, spec)
    v = np.atleast_1d(np.asarray(values, dtype=float))
    ok = ok_fn(v)
    if ok.all():
        return
    r = int(np.argmax(~ok))
    x = float(v[r]) if v.ndim == 1 else v[r].tolist()
    raise InputError(f"run {first + r} would fly {spec.name} = {x!r}, outside its range", field=field, value=x,
                     allowed=allowed)


def _leaf_shapes(aircraft, spec: ParamSpec):
    return [jnp.shape(_walk(aircraft, p)) for p in spec.paths]


def with_parameters(aircraft: Aircraft, specs: tuple, values: tuple) -> Aircraft:
    """``aircraft`` with each spec's leaves set to (or scaled by) its value (one run's values)."""
    for spec, v in zip(specs, values):
        for path in spec.paths:
            old = _walk(aircraft, path)
            new = old * v if spec.mode == "scale" else jnp.broadcast_to(v, jnp.shape(old)).astype(jnp.result_type(old))
            aircraft = eqx.tree_at(lambda a, p=path: _walk(a, p), aircraft, new)
    return aircraft


# ----------------------------------------------------------------------------------------------
# the compiled program
# ----------------------------------------------------------------------------------------------

_TRACES = {"batch": 0}


def trace_count() -> int:
    """How many times the batch program has been traced (= compiled) in this process."""
    return _TRACES["batch"]


@eqx.filter_jit
def _batch_program(aircraft, specs, values, c0s, schedules, winds, wind_batched, controller, *, dt, n_outputs,
                   steps_per_output, events, keep, t0):
    _TRACES["batch"] += 1   # Python side effect: runs once per trace

    def one(vals, c0, sched, wind):
        ac = with_parameters(aircraft, specs, vals)
        ys, c_end, stop, t_stop = run_fixed_step(ac, c0, sched, wind, controller, t0=t0, dt=dt, n_outputs=n_outputs,
                                                 steps_per_output=steps_per_output, events=events)
        # the data-range records are cumulative: the run's record is their value at its last
        # valid sample (the valid samples are a prefix: sample 0 always, none after the stop),
        # as SimulationResult reads them; one value per run leaves the program
        last = jnp.sum(ys["valid"].astype(jnp.int32)) - 1
        records = {k: ys.pop(k)[last] for k in tuple(ys) if k.startswith(DATA_RANGE_PREFIX)}
        if keep is not None:
            ys = {k: ys[k] for k in keep + ("time_s", "valid")}
        return ys, records, c_end, stop, t_stop

    return jax.vmap(one, in_axes=(0, 0, 0, 0 if wind_batched else None))(values, c0s, schedules, winds)


# ----------------------------------------------------------------------------------------------
# assembling the per-run inputs
# ----------------------------------------------------------------------------------------------

def _stack(trees, what):
    s0 = jax.tree_util.tree_structure(trees[0])
    for k, t in enumerate(trees[1:], 1):
        if jax.tree_util.tree_structure(t) != s0:
            raise InputError(f"all runs' {what} must have the same structure (same kinds of signals, same "
                             f"table lengths); run {k} differs from run 0", field=what)
    shapes0 = [jnp.shape(x) for x in jax.tree_util.tree_leaves(trees[0])]
    for k, t in enumerate(trees[1:], 1):
        if [jnp.shape(x) for x in jax.tree_util.tree_leaves(t)] != shapes0:
            raise InputError(f"all runs' {what} must have arrays of the same shapes; run {k} differs from run 0",
                             field=what)
    return jax.tree_util.tree_map(lambda *xs: jnp.stack([jnp.asarray(x) for x in xs]), *trees)


def _broadcast_tree(tree, n):
    return jax.tree_util.tree_map(lambda x: jnp.broadcast_to(jnp.asarray(x), (n,) + jnp.shape(x)), tree)


def _initial_states(aircraft, initials, controls):
    """(N, n_states) states and (N, n_controls) base controls from the ``initials`` argument."""
    if isinstance(initials, TrimPoint):
        initials = [initials]
    if isinstance(initials, (list, tuple)) and initials and all(isinstance(x, TrimPoint) for x in initials):
        c0 = np.stack([np.asarray(tp.state, dtype=float) for tp in initials])
        u0 = np.stack([np.asarray(tp.controls, dtype=float) for tp in initials])
        if controls is not None:
            u0 = np.broadcast_to(np.asarray(controls, dtype=float), u0.shape).copy()
    else:
        c0 = np.asarray(initials, dtype=float)
        if c0.ndim == 1:
            c0 = c0[None]
        if controls is None:
            raise InputError("explicit initial states need the base controls", field="controls",
                             allowed=f"an array ({aircraft.n_controls},) or (N, {aircraft.n_controls})")
        u0 = np.asarray(controls, dtype=float)
        u0 = np.broadcast_to(u0, (c0.shape[0], aircraft.n_controls)).copy() if u0.ndim == 1 else u0
    if c0.ndim != 2 or c0.shape[1] != aircraft.n_states:
        raise InputError("initial states have the wrong shape", field="initials", value=c0.shape,
                         allowed=f"(N, {aircraft.n_states}) ({', '.join(aircraft.state_names)}) or a list of TrimPoints")
    if u0.ndim != 2 or u0.shape[1] != aircraft.n_controls:
        raise InputError("base controls have the wrong shape", field="controls", value=u0.shape,
                         allowed=f"(N, {aircraft.n_controls}) ({', '.join(aircraft.control_names)})")
    if not np.all(np.isfinite(c0)):
        bad = int(np.argwhere(~np.all(np.isfinite(c0), axis=1))[0, 0])
        raise InputError("initial state must be finite", field=f"initials[{bad}]", value=c0[bad].tolist())
    from bmfcp.environment.atmosphere import altitude_range
    lo, hi, src = altitude_range(aircraft)
    h = -c0[:, 2]
    if not np.all((h >= lo) & (h <= hi)):
        bad = int(np.argwhere(~((h >= lo) & (h <= hi)))[0, 0])
        raise InputError("initial altitude outside the atmosphere model's range", field=f"initials[{bad}] (altitude)",
                         value=float(h[bad]), allowed=f"{lo:g} .. {hi:g} m ({src})")
    from bmfcp.boundary.value_checks import check_controls, check_state
    check_state(aircraft, c0, field="initials")            # speeds, rates, positions: params/ranges.py
    if not np.all(np.isfinite(u0)):
        bad = int(np.argwhere(~np.all(np.isfinite(u0), axis=1))[0, 0])
        raise InputError("base controls must be finite", field=f"controls[{bad}]", value=u0[bad].tolist())
    check_controls(aircraft, u0, field="controls")          # within the aircraft's limits
    return c0, u0


def _broadcast_runs(arr, n, field):
    if arr.shape[0] == n:
        return arr
    if arr.shape[0] == 1:
        return np.repeat(arr, n, axis=0)
    raise InputError("number of runs disagrees", field=field, value=arr.shape[0], allowed=f"1 or {n}")


def _schedules(aircraft, u0, inputs, n):
    from bmfcp.boundary.api import make_schedule
    if isinstance(inputs, ControlSchedule):
        return _broadcast_tree(inputs, n)
    if inputs is None or isinstance(inputs, dict):
        return make_schedule(aircraft, u0, inputs)        # all runs at once, stacked
    else:
        per_run = list(inputs)
        if len(per_run) != n:
            raise InputError("need one input schedule per run", field="inputs", value=len(per_run), allowed=str(n))
    scheds = []
    for k in range(n):
        inp = per_run[k]
        scheds.append(make_schedule(aircraft, u0[k], dict(inp) if isinstance(inp, dict) else inp))
    return _stack(scheds, "inputs")


def _winds(wind, n):
    """(stacked wind pytree, batched?) from None, a 3-vector, an (N, 3) array, a model, or N models."""
    if wind is None:
        return ConstantWind(), False
    if isinstance(wind, (list, tuple)) and wind and all(isinstance(w, eqx.Module) for w in wind):
        if len(wind) != n:
            raise InputError("need one wind model per run", field="wind", value=len(wind), allowed=str(n))
        return _stack(list(wind), "wind"), True
    if isinstance(wind, eqx.Module):
        return wind, False
    if callable(wind):
        return wind, False
    w = np.asarray(wind, dtype=float)
    if w.shape == (3,):
        w = w[None]
    if w.ndim != 2 or w.shape[1] != 3 or not np.all(np.isfinite(w)):
        raise InputError("wind must be three finite numbers (north, east, down) m/s, an (N, 3) array, a wind "
                         "model or a list of N wind models", field="wind", value=w.shape)
    from bmfcp.boundary.api import check_wind_vector
    check_wind_vector(w, field="wind")          # each run's wind speed <= MAX_WIND_MPS, as bmfcp.simulate's
    w = _broadcast_runs(w, n, "wind")
    return ConstantWind(jnp.asarray(w)), True


# ----------------------------------------------------------------------------------------------
# the public function
# ----------------------------------------------------------------------------------------------

def simulate_batch(aircraft: Aircraft, initials, inputs=None, params=None, duration=60.0, dt=0.01, output_dt=None,
                   wind=None, *, controls=None, controller=None, events=(), keep=None, chunk_size=None, t0=0.0,
                   coords=None, devices=None, shapes_only=False, on_flown=None):
    """Fly N runs of ``aircraft`` as one vmapped, compiled program; return an ``xarray.Dataset``.

    ``initials``: a list of N :class:`TrimPoint` (states and base controls), one TrimPoint
    (shared), or an array (N, n_states) with ``controls`` (n_controls,) or (N, n_controls).
    ``inputs``: None (hold the base controls), one ``dict`` / :class:`ControlSchedule` for all
    runs, or a list of N of them (same structure: same signal kinds and table lengths; a dict
    adds its signals to each run's base controls, as :func:`bmfcp.boundary.api.make_schedule`).
    ``params``: ``{name: array (N,)}`` with names from :data:`PARAMETERS` (``mass``,
    ``inertia_scale``, ``xcg_mac``) or dotted paths to array leaves of the aircraft
    (``forces.aero.wing_area``, ``environment.atmosphere.delta_temperature``); a leaf that is
    not a scalar takes values of shape (N, *leaf.shape).
    ``wind``: None, a 3-vector (LTP, m/s), an (N, 3) array, one wind model or a list of N.
    ``keep``: output channel names to keep (default all; the data-range records, one value per
    run, are always kept); ``chunk_size``: run the batch in
    chunks of this many runs (the last one padded, one compilation; default on a CPU 128 runs
    per device, whose working set stays in the caches: 1,000 F-16 runs 5.2 s in one piece,
    4.3 s in chunks of 256 on 2 cores; elsewhere all runs at once); ``coords``: extra
    per-run coordinates ``{name: array (N,)}`` (e.g. the dispersed values) for the dataset.
    ``devices``: the devices to split the runs over (default ``jax.devices()``: with more than
    one, e.g. several GPUs or CPU devices made by ``XLA_FLAGS=--xla_force_host_platform_device_count``,
    the run axis is sharded over them).

    The Dataset is SI, as the rest of the Python API (radians, ``alpha_rad``, ``p_radps``; a
    ``units`` attribute on every variable and coordinate): one ``(run, time)`` variable per
    output channel, ``valid``, ``stop_code``, ``stop_reason``, ``stop_time_s``,
    ``final_state (run, state)`` (its units per state in the ``state_units`` coordinate), the
    parameters and ``coords`` as coordinates on ``run``, and one ``(run,)`` variable per
    data-range record of the run loop (``outside_data.<model>.<input>.first_s``,
    ``.excursion<unit>``, ``.worst_time_s``: the run's record, the value at its last valid
    sample; 0 for a run that stayed inside the model's data; attributes ``model``, ``input``,
    ``data_min``, ``data_max``). The files (:func:`write_dataset`) hold it in display units
    (degrees), :func:`file_dataset`.

    ``on_flown``: a function called (without arguments) once the compiled programs have run,
    before the Dataset is assembled (a campaign lets its next chunk fly from then on).

    ``shapes_only=True`` returns the Dataset's structure without running anything: the same
    variables, dims, dtypes, coordinates and attributes, the outputs zeros (the program is traced
    by ``jax.eval_shape``, not compiled or run; :func:`trace_count` does not count it). A
    campaign (:mod:`bmfcp.boundary.campaign`) lays out its Zarr store from it.
    """
    import xarray as xr
    from bmfcp.boundary.api import check_batch_arguments, check_timing

    check_batch_arguments(aircraft, initials, inputs=inputs, params=params, wind=wind, controls=controls,
                          controller=controller, events=events, keep=keep, chunk_size=chunk_size, coords=coords,
                          devices=devices, shapes_only=shapes_only, on_flown=on_flown)    # the arguments' form
    if not shapes_only:
        from bmfcp.boundary.config import warn_if_unconfigured
        warn_if_unconfigured()      # a process without bmfcp.configure(): say what it costs
    duration, dt, output_dt, t0 = check_timing(duration, dt, output_dt, t0)
    c0, u0 = _initial_states(aircraft, initials, controls)
    params = dict(params or {})
    sizes = {"initials": c0.shape[0], "controls": u0.shape[0]}
    for k, v in params.items():
        if np.ndim(v) >= 1:
            sizes[f"params.{k}"] = np.shape(v)[0]
    if isinstance(inputs, (list, tuple)):
        sizes["inputs"] = len(inputs)
    if isinstance(wind, (list, tuple)) and wind and isinstance(wind[0], eqx.Module):
        sizes["wind"] = len(wind)
    elif wind is not None and not callable(wind) and np.ndim(wind) == 2:
        sizes["wind"] = np.shape(wind)[0]
    counts = set(sizes.values()) - {1}
    if len(counts) > 1:
        raise InputError("the per-run arguments disagree on the number of runs", field="initials/inputs/params/wind",
                         value=sizes)
    n = counts.pop() if counts else 1
    c0, u0 = _broadcast_runs(c0, n, "initials"), _broadcast_runs(u0, n, "controls")

    output_dt, spo, n_out = output_grid(duration, dt, output_dt)
    from bmfcp.boundary.api import check_output_memory, output_names
    names = output_names(aircraft, data_range=True)         # every channel the runs will have
    records = tuple(k for k in names if k.startswith(DATA_RANGE_PREFIX))
    if keep is not None:
        if isinstance(keep, str):
            keep = (keep,)
        keep = tuple(dict.fromkeys(k for k in keep if k not in ("time_s", "valid") + records))
        unknown = [k for k in keep if k not in names]
        if unknown:
            raise InputError("unknown output channel", field="keep", value=unknown,
                             allowed=", ".join(k for k in names[1:] if k not in records))
    # the program holds every kept channel at every sample (the records too, reduced to one
    # value per run at its end); time_s is the first of the names
    n_channels = len(names) if keep is None else 1 + len(keep) + len(records)
    check_output_memory(n_out + 1, n_channels, n, field="initials/duration/dt/output_dt",
                        value={"runs": n, "duration": duration, "dt": dt, "output_dt": output_dt})

    specs, values, coord_vals = [], [], {}
    for name, v in params.items():
        spec = resolve_parameter(aircraft, name)
        shapes = _leaf_shapes(aircraft, spec)
        arr = np.asarray(v, dtype=float)
        if arr.ndim == 0:
            arr = arr[None]
        leaf_shape = shapes[0] if spec.mode == "set" else ()
        if arr.shape[1:] not in ((), leaf_shape):
            raise InputError("parameter values have the wrong shape", field=f"params.{name}", value=arr.shape,
                             allowed=f"(N,) or (N, {', '.join(map(str, leaf_shape))})")
        if not np.all(np.isfinite(arr)):
            raise InputError("parameter values must be finite", field=f"params.{name}")
        check_parameter_values(aircraft, spec, arr, field=f"params.{name}")    # as the file's value: params/ranges.py
        arr = _broadcast_runs(arr, n, f"params.{name}")
        specs.append(spec)
        values.append(jnp.asarray(arr))
        if arr.ndim == 1:
            coord_vals[name] = arr
    specs = tuple(specs)

    schedules = _schedules(aircraft, u0, inputs, n)
    winds, wind_batched = _winds(wind, n)

    devs = jax.devices() if devices is None else list(devices)
    if not chunk_size and devs[0].platform == "cpu":
        chunk_size = 128 * len(devs)
    chunk = n if not chunk_size else max(1, min(int(chunk_size), n))
    shard = None
    if len(devs) > 1:
        # split the run axis over the devices (on a CPU: XLA_FLAGS=--xla_force_host_platform_device_count=K
        # makes K devices, one per core); the chunk is padded to a multiple of their number
        from jax.sharding import Mesh, NamedSharding, PartitionSpec
        chunk = -(-chunk // len(devs)) * len(devs)
        shard = NamedSharding(Mesh(np.asarray(devs), ("run",)), PartitionSpec("run"))
    pieces = []
    for start in range(0, n, chunk):
        stop_ = min(start + chunk, n)
        idx = np.arange(start, start + chunk).clip(max=n - 1)    # the last chunk padded with its last run
        take = lambda tree: jax.tree_util.tree_map(lambda x: x[idx], tree)
        args = (tuple(v[idx] for v in values), jnp.asarray(c0[idx]), take(schedules),
                take(winds) if wind_batched else winds)
        if shard is not None:
            args = tuple(jax.device_put(a, shard) if k < 3 or wind_batched else a for k, a in enumerate(args))
        kw = dict(dt=float(dt), n_outputs=n_out, steps_per_output=spo, events=tuple(events), keep=keep, t0=float(t0))
        if shapes_only:
            traced = _TRACES["batch"]
            out = eqx.filter_eval_shape(_batch_program, aircraft, specs, *args, wind_batched, controller, **kw)
            _TRACES["batch"] = traced                      # traced for its shapes only: nothing compiled
            out = jax.tree_util.tree_map(lambda x: np.zeros((stop_ - start,) + tuple(x.shape[1:]), x.dtype), out)
            pieces.append(out)
            break
        out = _batch_program(aircraft, specs, *args, wind_batched, controller, **kw)
        out = jax.tree_util.tree_map(lambda x: np.asarray(x)[: stop_ - start], out)
        pieces.append(out)
    if on_flown is not None:       # the compiled programs are done: the rest is assembling the Dataset
        on_flown()
    # one writable copy per channel (kept output can be hundreds of MB: no extra passes)
    join = lambda *xs: np.concatenate(xs) if len(xs) > 1 else (xs[0] if xs[0].flags.writeable else xs[0].copy())
    ys, recs, c_end, stop, t_stop = (jax.tree_util.tree_map(join, *[p[i] for p in pieces]) for i in range(5))
    if shapes_only and n > chunk:                          # the structure of all n runs (zeros)
        ys, recs, c_end, stop, t_stop = jax.tree_util.tree_map(
            lambda x: np.zeros((n,) + x.shape[1:], x.dtype), (ys, recs, c_end, stop, t_stop))

    valid = np.asarray(ys.pop("valid"), dtype=bool)
    ys.pop("time_s")
    time = float(t0) + np.arange(n_out + 1) * float(output_dt)
    data = {}
    stopped = ~valid
    any_stopped = bool(stopped.any())
    for k, v in ys.items():
        a = np.asarray(v)
        if a.dtype.kind == "f" and any_stopped:
            a[stopped] = np.nan
        data[k] = (("run", "time"), a, {"units": _unit(k)})
    data.update(_record_variables(aircraft, recs))
    data["valid"] = (("run", "time"), valid, {"units": "1", "long_name": "sample taken before the run stopped"})
    data["stop_code"] = (("run",), np.asarray(stop, dtype=np.int32),
                         {"units": "1", "long_name": "why the run stopped: "
                          + "; ".join(f"{k}: {v}" for k, v in STOP_TEXT.items()),
                          "flag_values": np.asarray(sorted(STOP_NAMES), dtype=np.int32),
                          "flag_meanings": " ".join(STOP_NAMES[k] for k in sorted(STOP_NAMES))})
    data["stop_reason"] = (("run",), np.asarray([STOP_TEXT[int(s)] for s in stop], dtype=object),
                           {"units": "1", "long_name": "why the run stopped (text)"})
    data["stop_time_s"] = (("run",), np.asarray(t_stop, dtype=float),
                           {"units": "s", "long_name": "time the run stopped (inf: it reached its end)"})
    data["final_state"] = (("run", "state"), np.asarray(c_end, dtype=float),
                           {"units": "SI, per state: state_units", "long_name": "state vector at the run's end"})
    cds = {"run": ("run", np.arange(n), {"units": "1", "long_name": "run index"}),
           "time": ("time", time, {"units": "s", "long_name": "time"}),
           "state": ("state", list(aircraft.state_names), {"units": "1", "long_name": "state vector element"}),
           "state_units": ("state", [_unit(_state_si_name(nm)) for nm in aircraft.state_names],
                           {"units": "1", "long_name": "unit of each state vector element"})}
    taken = set(data) | {display_name(k)[0] for k in data}     # names in memory and in the files
    for k, v in coord_vals.items():
        cds[k if k not in taken else f"{k}_dispersed"] = ("run", np.asarray(v), _parameter_attrs(k))
    for k, v in (coords or {}).items():
        cds[k if k not in taken else f"{k}_dispersed"] = ("run", np.asarray(v), {"units": _unit(k)})
    ds = xr.Dataset(data, coords=cds, attrs={
        "aircraft": aircraft.name, "dt_s": float(dt), "output_dt_s": float(output_dt), "duration_s": float(duration),
        "integrator": "fixed-step RK4 (bmfcp.motion.integrate.run_fixed_step), vmapped over runs",
        "parameters": ", ".join(params) or "none",
        "units_convention": "SI, angles in radians (the Python API); the files bmfcp writes hold angles in "
                            "degrees (_deg, _dps)"})
    return ds


#: units of names whose suffix :func:`bmfcp.boundary.results.unit_of` does not know (it names
#: those of the run CSV, in display units): SI radians
_MORE_UNITS = (("_radps", "rad/s"), ("_rad", "rad"))
#: the rigid-body states' SI channel names (their units in the name, as the output channels)
_RIGID_STATE_NAMES = {"north": "north_m", "east": "east_m", "down": "down_m", "u": "u_mps", "v": "v_mps",
                      "w": "w_mps", "p": "p_radps", "q": "q_radps", "r": "r_radps"}


def _unit(name: str) -> str:
    """The ``units`` attribute of a channel, coordinate or state from its name's unit suffix
    (``alpha_rad`` rad, ``alpha_deg`` deg, ``mass_kg`` kg, a ``_dispersed`` copy as its name,
    ``1`` without a unit)."""
    base = name[: -len("_dispersed")] if name.endswith("_dispersed") else name
    for suf, unit in _MORE_UNITS:
        if base.endswith(suf):
            return unit
    return unit_of(base)


def _state_si_name(state: str) -> str:
    """``p`` -> ``p_radps``, ``q0`` -> ``q0``, ``engine.power_pct`` as it is."""
    return _RIGID_STATE_NAMES.get(state, state)


def _parameter_attrs(name: str) -> dict:
    key = _ALIASES.get(name, name)
    if key in PARAMETERS:
        return {"units": {"mass": "kg"}.get(key, "1"), "long_name": PARAMETERS[key]}
    unit = _unit(name.split(".")[-1])
    return {"units": unit if unit != "1" else "SI (as the aircraft field)", "long_name": f"aircraft field {name}"}


def _record_variables(aircraft, recs: dict) -> dict:
    """The data-range records of the runs (``{channel: (N,)}``) as ``(run,)`` variables with
    their units, the model, the input (SI name) and the range of the model's data (SI)."""
    out = {}
    for label, _, _, dr in data_range_models(aircraft):
        lo, hi = np.ravel(np.asarray(dr.lo, dtype=float)), np.ravel(np.asarray(dr.hi, dtype=float))
        for j, nm in enumerate(dr.names):
            c_first, c_exc, c_worst = data_range_channels(label, nm)
            if c_exc not in recs:
                continue
            base = split_unit(nm)[0]
            common = {"model": label, "input": nm, "data_min": lo[j], "data_max": hi[j]}
            out[c_first] = (("run",), np.asarray(recs[c_first], dtype=float), {
                "units": "s", "long_name": f"{label}: first time {base} was outside the model's data (0: never)",
                **common})
            out[c_exc] = (("run",), np.asarray(recs[c_exc], dtype=float), {
                "units": _unit(c_exc), "long_name": f"{label}: worst excursion of {base} beyond the model's data "
                "(data_min..data_max), negative below, positive above, 0: never outside", **common})
            out[c_worst] = (("run",), np.asarray(recs[c_worst], dtype=float), {
                "units": "s", "long_name": f"{label}: time of the worst excursion of {base} (0: never outside)",
                **common})
    return out


def run_result(ds, k: int):
    """Run ``k`` of a batch as a dict of numpy arrays in SI units over its valid samples
    (``time_s`` included), the same keys as ``SimulationResult.channels``; ``ds`` is the
    Dataset of :func:`simulate_batch` or a file it was written to (``xarray.open_dataset`` of
    ``batch.nc``, in degrees: read back to SI through each variable's ``si_name``). A
    data-range record (``outside_data.*``) is the run's record, one value, which is the last
    sample of the running record ``SimulationResult.channels`` holds."""
    valid = np.asarray(ds["valid"].values[k], dtype=bool)
    n = int(valid.sum())
    out = {"time_s": np.asarray(ds["time"].values[:n], dtype=float)}
    for name, var in ds.data_vars.items():
        si = var.attrs.get("si_name", name)
        f = display_name(si)[1] if "si_name" in var.attrs else 1.0
        if var.dims == ("run", "time") and name != "valid":
            out[si] = var.values[k, :n] / f if f != 1.0 else var.values[k, :n]
        elif var.dims == ("run",) and si.startswith(DATA_RANGE_PREFIX):
            out[si] = np.asarray(var.values[k] / f)
    return out


def file_dataset(ds):
    """The Dataset of :func:`simulate_batch` as the files hold it (:func:`write_dataset`): the
    convention of every file bmfcp writes (the run's ``timeseries.csv``): angle channels in
    degrees, renamed ``_deg`` / ``_dps`` by :func:`bmfcp.boundary.results.display_name` (their
    SI name kept in an ``si_name`` attribute, so :func:`run_result` reads them back), the mass
    parameter as ``mass_kg`` (one mass, its unit in its name, as ``--disperse mass_kg``), the
    final state as one ``(run,)`` variable per state (``final_state.<name>``, e.g.
    ``final_state.p_dps``, each in one unit), a ``units`` attribute on every variable and
    coordinate; ``stop_reason`` as text, ``valid`` as int8."""
    import xarray as xr

    def convert(name, var):
        dn, f = display_name(name)
        attrs = dict(var.attrs)
        values = var.values
        if f != 1.0:
            values = values * f
            attrs["si_name"] = name
            for a in ("data_min", "data_max"):
                if a in attrs:
                    attrs[a] = float(attrs[a]) * f
            attrs["units"] = _unit(dn)
        else:
            attrs.setdefault("units", _unit(dn))
        return dn, (var.dims, values, attrs)

    data = {}
    for name, var in ds.data_vars.items():
        if name == "final_state" and "state" in var.dims:
            for j, st in enumerate(ds["state"].values):
                si = _state_si_name(str(st))
                dn, (_, values, attrs) = convert(si, xr.Variable(("run",), var.values[:, j]))
                attrs["long_name"] = f"state {st} at the run's end"
                if "si_name" in attrs:
                    attrs["si_name"] = f"final_state.{si}"
                data[f"final_state.{dn}"] = (("run",), values, attrs)
            continue
        dn, v = convert(name, var)
        data[dn] = v
    if "stop_reason" in data:
        dims, values, attrs = data["stop_reason"]
        data["stop_reason"] = (dims, np.asarray(values).astype(str), attrs)
    if "valid" in data:
        dims, values, attrs = data["valid"]
        data["valid"] = (dims, np.asarray(values).astype(np.int8), attrs)
    file_names = {v: k for k, v in PARAM_FIELDS.items()}      # mass -> mass_kg (the --disperse names)
    coords = {}
    for name, c in ds.coords.items():
        if name in ("state", "state_units") and "final_state" in ds.data_vars:
            continue
        target = file_names.get(name, name)
        if target != name and target in ds.coords:
            if np.array_equal(ds[target].values, c.values):
                continue                                       # the same values twice: keep mass_kg
            target = name
        dn, (dims, values, attrs) = convert(target, c.variable)
        if dn in data:
            dn = f"{dn}_dispersed"
        coords[dn] = (dims, values, attrs)
    attrs = dict(ds.attrs)
    attrs["units_convention"] = ("angles in degrees (names _deg, _dps), every other quantity SI, as every file "
                                 "bmfcp writes; units attribute on each variable; bmfcp.boundary.batch.run_result "
                                 "reads a run back in SI")
    return xr.Dataset(data, coords=coords, attrs=attrs)


def long_table(ds):
    """The ``(run, time)`` channels of a batch (the Dataset of :func:`simulate_batch`) as one
    long ``pandas.DataFrame`` in display units (:func:`file_dataset`): columns ``run``,
    ``time_s``, the per-run coordinates, then one per channel (``alpha_deg``, ``p_dps``...) and
    ``valid``; what ``batch.parquet`` holds."""
    import pandas as pd
    fds = file_dataset(ds)
    nr, nt = fds.sizes["run"], fds.sizes["time"]
    cols = {"run": np.repeat(fds["run"].values, nt), "time_s": np.tile(fds["time"].values, nr)}
    for name, c in fds.coords.items():
        if c.dims == ("run",) and name != "run":
            cols[name] = np.repeat(c.values, nt)
    for name, var in fds.data_vars.items():
        if var.dims == ("run", "time"):
            cols[name] = np.asarray(var.values).reshape(-1)
    return pd.DataFrame(cols)


# ----------------------------------------------------------------------------------------------
# the command line: bmfcp batch SCENARIO --runs N --seed S --disperse NAME=normal(MEAN,STD)
# ----------------------------------------------------------------------------------------------

_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_DIST = re.compile(rf"^\s*([A-Za-z_][\w.\[\]]*)\s*=\s*(normal|uniform)\s*\(\s*({_NUM})\s*,\s*({_NUM})\s*\)\s*$")
_CONST = re.compile(rf"^\s*([A-Za-z_][\w.\[\]]*)\s*=\s*({_NUM})\s*$")
_RUN = re.compile(r"^\s*([A-Za-z_][\w.\[\]]*)\s*=\s*run\s*$")
DISPERSE_FORMS = ("NAME=normal(MEAN,STD) (STD >= 0), NAME=uniform(LO,HI) (LO <= HI), NAME=VALUE or NAME=run "
                  "(the run's index k: turbulence_seed=run)")
#: the largest --seed (numpy's SeedSequence takes any whole number >= 0; 2^63 - 1 is the largest
#: a campaign manifest's JSON and every reader's 64-bit integer hold); batch.nc keeps it as text
MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class Dispersion:
    name: str
    kind: str        # normal | uniform | constant | run (the run's index)
    a: float         # mean | low | value
    b: float = 0.0   # std | high

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.kind == "normal":
            return rng.normal(self.a, self.b, n)
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b, n)
        return np.full(n, self.a)

    def __str__(self):
        return {"normal": f"normal({self.a:g},{self.b:g})", "uniform": f"uniform({self.a:g},{self.b:g})",
                "constant": f"{self.a:g}", "run": "run"}[self.kind]


def parse_dispersion(text: str) -> Dispersion:
    """``"mass_kg=normal(9300,150)"`` -> :class:`Dispersion`; raises :class:`InputError`."""
    m = _DIST.match(text)
    if m is None:
        r = _RUN.match(text)
        if r is not None:
            return Dispersion(r.group(1), "run", 0.0)
        c = _CONST.match(text)
        if c is not None:
            return Dispersion(c.group(1), "constant", float(c.group(2)))
        raise InputError("cannot read the dispersion", field="--disperse", value=text, allowed=DISPERSE_FORMS)
    name, kind, a, b = m.group(1), m.group(2), float(m.group(3)), float(m.group(4))
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError("dispersion numbers must be finite", field="--disperse", value=text)
    if kind == "normal" and b < 0:
        raise InputError("the standard deviation must be >= 0", field="--disperse", value=text,
                         allowed="normal(MEAN,STD) with STD >= 0")
    if kind == "uniform" and b < a:
        raise InputError("the upper bound is below the lower bound", field="--disperse", value=text,
                         allowed="uniform(LO,HI) with LO <= HI")
    return Dispersion(name, kind, a, b)


# dispersible names (besides aircraft parameters and dotted paths); angles in degrees at this edge
STATE_FIELDS = {"north_m": 0, "east_m": 1, "altitude_m": 2, "u_mps": 7, "v_mps": 8, "w_mps": 9,
                "p_dps": 10, "q_dps": 11, "r_dps": 12}
EULER_FIELDS = ("phi_deg", "theta_deg", "psi_deg")
AIR_FIELDS = ("airspeed_mps", "alpha_deg", "beta_deg")
WIND_FIELDS = ("wind_north_mps", "wind_east_mps", "wind_down_mps")
PARAM_FIELDS = {"mass_kg": "mass", "inertia_scale": "inertia_scale", "xcg_mac": "xcg_mac"}
#: names that draw the scenario's wind per run (BatchSetup.wind_for_runs): the seed of its
#: turbulence (a [wind] of kind "turbulence" or "carrier_airwake"), a whole number >= 0
RUN_WIND_FIELDS = ("turbulence_seed",)


def _refuse_draws(d: Dispersion, v, ok, allowed: str, first: int = 0):
    """InputError if dispersion ``d`` can leave the flyable range: ``ok(values) -> bool array``
    says which values can be flown. A uniform's bounds are checked (its draws reach them), a
    constant is its one value; a normal's support is unbounded, so its actual draws are checked:
    the first bad one is named with its run index (``first`` + its position) and how many are bad."""
    if d.kind == "uniform":
        ends = np.array([d.a, d.b])
        good = np.asarray(ok(ends), dtype=bool)
        if not good.all():
            x = float(ends[int(np.argmax(~good))])
            raise InputError(f"the uniform draws values the model cannot fly: its bound {x:g} is outside the "
                             "range (its draws reach it)", field="--disperse", value=f"{d.name}={d}", allowed=allowed)
    v = np.asarray(v, dtype=float)
    good = np.asarray(ok(v), dtype=bool)
    if not good.all():
        i = int(np.argmax(~good))
        raise InputError(f"the dispersion draws {int((~good).sum())} of {good.size} values the model cannot fly "
                         f"(the first: run {first + i} draws {v[i]:g})", field="--disperse",
                         value=f"{d.name}={d}", allowed=allowed)


def dispersible_names(aircraft) -> list[str]:
    from bmfcp.boundary import control_fields
    ctl = list(control_fields.keys(aircraft))
    return (list(PARAM_FIELDS) + list(WIND_FIELDS) + list(STATE_FIELDS) + list(EULER_FIELDS) + list(AIR_FIELDS)
            + ctl + ["<dotted path into the aircraft, e.g. environment.atmosphere.delta_temperature>"])


def run_generator(seed: int, k: int) -> np.random.Generator:
    """The random generator of run ``k`` of a batch or campaign with seed ``seed``: numpy's
    ``default_rng(SeedSequence(seed, spawn_key=(k,)))``, the k-th child of ``SeedSequence(seed)``
    (``SeedSequence(seed).spawn(k + 1)[k]``: independent streams, one per run), so run k's draws
    depend on the seed and k only, not on the number of runs, the chunking, the workers or a
    resume."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(k),)))


def draw_values(dispersions, seed, n: int, first: int = 0) -> dict:
    """``{name: (n,) values}`` of runs ``first .. first + n - 1``: run k draws each dispersion
    once, in the order given, from :func:`run_generator` ``(seed, k)``; ``seed`` may instead be
    a ``numpy.random.Generator``, from which all n values of each dispersion are drawn in turn
    (run k's values then depend on n)."""
    if isinstance(seed, np.random.Generator):
        return {d.name: (first + np.arange(n, dtype=float)) if d.kind == "run" else d.draw(seed, n)
                for d in dispersions}
    out = {d.name: np.empty(n) for d in dispersions}
    for j in range(n):
        g = run_generator(seed, first + j)
        for d in dispersions:     # (a "run" dispersion draws nothing: the others' draws stay the same)
            out[d.name][j] = float(first + j) if d.kind == "run" else d.draw(g, 1)[0]
    return out


def draw_dispersions(aircraft, dispersions, seed, n, *, first=0) -> dict:
    """Draw the dispersions of runs ``first .. first + n - 1``, ``{name: (n,) values}`` in their
    units (degrees for angles; :func:`draw_values`: run k from :func:`run_generator`, or all
    from one ``numpy.random.Generator`` passed as ``seed``), and
    refuse, before anything is trimmed or flown, a name that cannot be dispersed, a name given
    twice, and draws the model cannot fly, checked as the file's or scenario's value would be
    (:func:`_dispersion_check`: the ranges of :mod:`bmfcp.params.ranges` for mass, inertia,
    speeds, rates, positions and the aircraft's fields by dotted path; Euler angles beyond
    +-360 deg (theta +-90), alpha beyond +-180, beta +-90, a wind component over
    :data:`bmfcp.boundary.api.MAX_WIND_MPS`, an altitude outside the atmosphere model's range,
    a control outside the aircraft's limits): a uniform's bounds, a constant's value, a
    normal's actual draws (the first bad one named with its run index)."""
    from bmfcp.boundary import control_fields
    ctl_fields = control_fields.keys(aircraft)        # <name>_deg for an angle, <name> for a setting
    seen = set()
    for d in dispersions:
        if d.name in seen:
            raise InputError("dispersed twice", field="--disperse", value=d.name)
        seen.add(d.name)
        if d.kind == "run" and d.name not in RUN_WIND_FIELDS:
            raise InputError("only a seed can be the run's index", field="--disperse", value=f"{d.name}=run",
                             allowed=", ".join(f"{n}=run" for n in RUN_WIND_FIELDS))
        if not (d.name in PARAM_FIELDS or d.name in WIND_FIELDS or d.name in STATE_FIELDS or d.name in EULER_FIELDS
                or d.name in AIR_FIELDS or d.name in ctl_fields or d.name in RUN_WIND_FIELDS or "." in d.name):
            raise InputError("cannot disperse this name", field="--disperse", value=d.name,
                             allowed=", ".join(dispersible_names(aircraft)))
        if d.name in PARAM_FIELDS:
            resolve_parameter(aircraft, PARAM_FIELDS[d.name])   # refuses xcg_mac where the aircraft lacks it
        elif "." in d.name:
            resolve_parameter(aircraft, d.name)
    drawn = draw_values(dispersions, seed, n, first)
    for d in dispersions:
        ok, allowed = _dispersion_check(aircraft, d)
        _refuse_draws(d, drawn[d.name], ok, allowed, first)
    return drawn


def _dispersion_check(aircraft, d: Dispersion):
    """``(ok(values) -> bool array, allowed text)`` of a dispersed name, in its unit (degrees
    where it ends in ``_deg``/``_dps``): the range the file's or the scenario's value has
    (:mod:`bmfcp.params.ranges`, the atmosphere's altitudes, the aircraft's control limits)."""
    from bmfcp.boundary.api import MAX_WIND_MPS
    from bmfcp.boundary.scenario import control_limits
    from bmfcp.environment.atmosphere import altitude_range
    from bmfcp.boundary import control_fields
    from bmfcp.params import ranges
    ctl_fields = control_fields.keys(aircraft)        # <name>_deg for an angle, <name> for a setting
    name = d.name
    if name in PARAM_FIELDS or "." in name:
        spec = resolve_parameter(aircraft, PARAM_FIELDS.get(name, name))
        return parameter_ok(aircraft, spec._replace(name=name))
    rng = {"north_m": ranges.POSITION_M, "east_m": ranges.POSITION_M, "u_mps": ranges.SPEED_MPS,
           "v_mps": ranges.SPEED_MPS, "w_mps": ranges.SPEED_MPS, "p_dps": ranges.RATE_DPS, "q_dps": ranges.RATE_DPS,
           "r_dps": ranges.RATE_DPS, "airspeed_mps": ranges.AIRSPEED_MPS}.get(name)
    if rng is not None:
        return rng.contains, rng.allowed(name)
    if name in WIND_FIELDS:
        return (lambda v: np.abs(v) <= MAX_WIND_MPS), f"|{name}| <= {MAX_WIND_MPS:g} m/s"
    if name in RUN_WIND_FIELDS:
        return (lambda v: (v >= 0) & (v == np.floor(v)) & (v < 2.0 ** 53)), "whole numbers >= 0"
    if name == "altitude_m":
        lo, hi, src = altitude_range(aircraft)
        return (lambda v: (v >= lo) & (v <= hi)), f"{lo:g} .. {hi:g} m ({src})"
    if name in EULER_FIELDS:
        lim = 90.0 if name == "theta_deg" else 360.0
        return (lambda v: np.abs(v) <= lim), f"|{name}| <= {lim:g} deg"
    if name in AIR_FIELDS:
        lim = 90.0 if name == "beta_deg" else 180.0
        return (lambda v: np.abs(v) <= lim), f"|{name}| <= {lim:g} deg"
    k = ctl_fields[name]
    cname = aircraft.control_names[k]
    lo, hi = control_limits(aircraft)
    angle = control_fields.is_angle(aircraft, cname)

    def ok_control(v):
        vr = np.radians(v) if angle else np.asarray(v)
        return (vr >= lo[k]) & (vr <= hi[k])
    return ok_control, f"the aircraft's {cname} limits, {control_fields.limits_text(aircraft, cname)}"


def apply_drawn(aircraft, c0, u0, base_wind, drawn: dict, n):
    """Apply drawn values (:func:`draw_dispersions`) to the base state and controls; return
    (states (N, ns), controls (N, nu), params, wind (N, 3) or None); ``params`` are keyed by the
    dispersed names (``mass_kg``, ``xcg_mac``..., which :func:`resolve_parameter` knows), so the
    batch holds each dispersed parameter once, under its name."""
    from bmfcp.coords import euler_from_quat, quat_from_euler, velocity_body_from_air_data
    from bmfcp.coords import alpha_beta_from_velocity
    from bmfcp.motion.state import QUAT, VEL
    c = np.repeat(np.asarray(c0, dtype=float)[None], n, axis=0)
    u = np.repeat(np.asarray(u0, dtype=float)[None], n, axis=0)
    params, wind = {}, None
    euler = {}
    air = {}
    from bmfcp.boundary import control_fields
    ctl_fields = control_fields.keys(aircraft)
    for name, v in drawn.items():
        if name in PARAM_FIELDS:
            params[name] = v
        elif name in WIND_FIELDS:
            if wind is None:
                w = np.zeros(3) if base_wind is None else np.asarray(base_wind, dtype=float)
                wind = np.repeat(w[None], n, axis=0)
            wind[:, WIND_FIELDS.index(name)] = v
        elif name in STATE_FIELDS:
            k = STATE_FIELDS[name]
            c[:, k] = -v if name == "altitude_m" else (np.radians(v) if name.endswith("_dps") else v)
        elif name in EULER_FIELDS:
            euler[EULER_FIELDS.index(name)] = np.radians(v)
        elif name in AIR_FIELDS:
            air[name] = v
        elif name in ctl_fields:
            k = ctl_fields[name]
            u[:, k] = np.radians(v) if control_fields.is_angle(aircraft, aircraft.control_names[k]) else v
        elif name in RUN_WIND_FIELDS:          # the wind of each run (BatchSetup.runs)
            continue
        else:
            params[name] = v
    if euler:
        for r in range(n):
            e = np.array(euler_from_quat(jnp.asarray(c[r, QUAT])))
            for k, val in euler.items():
                e[k] = val[r]
            c[r, QUAT] = np.asarray(quat_from_euler(*[jnp.asarray(x) for x in e]))
    if air:
        for r in range(n):
            vb = c[r, VEL]
            V = float(np.linalg.norm(vb))
            a, b = (float(x) for x in alpha_beta_from_velocity(jnp.asarray(vb)))
            V = air["airspeed_mps"][r] if "airspeed_mps" in air else V
            a = math.radians(air["alpha_deg"][r]) if "alpha_deg" in air else a
            b = math.radians(air["beta_deg"][r]) if "beta_deg" in air else b
            c[r, VEL] = np.asarray(velocity_body_from_air_data(V, a, b))
    return c, u, params, wind


def apply_dispersions(aircraft, c0, u0, base_wind, dispersions, seed, n):
    """Draw the dispersions (:func:`draw_dispersions`: ``seed`` an int or a Generator); return
    (states (N, ns), controls (N, nu), params, wind (N, 3) or None, drawn values {name: (N,)})."""
    drawn = draw_dispersions(aircraft, dispersions, seed, n)
    return (*apply_drawn(aircraft, c0, u0, base_wind, drawn, n), drawn)


def _parser(prog="bmfcp batch"):
    p = argparse.ArgumentParser(prog=prog, description="fly a scenario N times with dispersed values, as one "
                                "batched compiled program; writes DIR/batch.nc and DIR/summary.csv (with "
                                "--workers or --scheduler: a resumable campaign on Dask, DIR/batch.zarr)")
    configure_parser(p)
    return p


def configure_parser(p: argparse.ArgumentParser):
    """Add the ``bmfcp batch`` arguments to ``p`` (for a subparser of the main CLI)."""
    from bmfcp.boundary import campaign
    p.add_argument("scenario", nargs="?", default=None,
                   help="built-in scenario name or path to a scenario TOML (not with --resume/--status)")
    p.add_argument("--runs", type=int, default=None, help="number of runs N (required unless --resume/--status)")
    p.add_argument("--seed", type=int, default=0,
                   help="random seed of the dispersions: run k draws from numpy default_rng(SeedSequence(seed, "
                        "spawn_key=(k,)))")
    p.add_argument("--disperse", action="append", default=[], metavar="NAME=DIST",
                   help="NAME=normal(MEAN,STD) | NAME=uniform(LO,HI) | NAME=VALUE, in NAME's unit; NAME: mass_kg, "
                        "inertia_scale, xcg_mac, wind_north_mps/east/down, north_m, east_m, altitude_m, u_mps, "
                        "v_mps, w_mps, p_dps, q_dps, r_dps, phi_deg, theta_deg, psi_deg, airspeed_mps, alpha_deg, "
                        "beta_deg, <control>_deg (an angle) or <control> (a setting, e.g. throttle), or a dotted path "
                        "into the aircraft; repeatable")
    from bmfcp.params.overrides import SET_HELP
    p.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", dest="overrides",
                   help=SET_HELP + " (the same in every run; a campaign keeps them in DIR/campaign.json)")
    p.add_argument("--out", default=None, help="output folder (default out/<scenario>-batch)")
    p.add_argument("--format", choices=["netcdf", "parquet"], default="netcdf", help="time-history file format")
    p.add_argument("--chunk", type=int, default=None,
                   help="runs per compiled chunk (bounds memory); a campaign's chunk = one task (default 128)")
    g = p.add_argument_group("campaigns on Dask (docs/campaigns.md)")
    g.add_argument("--workers", type=int, nargs="?", const=campaign.ALL_CORES, default=None, metavar="K",
                   help="run as a campaign on a local Dask cluster of K worker processes (no K: one per core; "
                        "0: in this process, without Dask)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run as a campaign on an existing Dask scheduler (e.g. tcp://127.0.0.1:8786) whose "
                        "workers have bmfcp installed")
    g.add_argument("--resume", default=None, metavar="DIR",
                   help="finish the campaign in DIR: run only its chunks not yet complete")
    g.add_argument("--status", default=None, metavar="DIR", help="say how far the campaign in DIR got")
    g.add_argument("--connect-timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for --scheduler (default 10)")
    return p


@dataclass
class BatchSetup:
    """What a batch needs before its runs, everything checked: the scenario's aircraft, its
    initial state and base controls (trimmed once), inputs, wind, events, controller, the
    dispersions and seed. :meth:`runs` gives the ``simulate_batch`` arguments of any runs."""
    name: str
    file: str
    aircraft: object
    c0: np.ndarray
    u0: np.ndarray
    inputs: object
    wind: object
    events: tuple
    controller: object
    dispersions: tuple
    seed: int
    n_runs: int
    duration: float
    dt: float
    output_dt: float
    #: ``drawn -> n wind fields``: the scenario's wind of each run, from the drawn values (its
    #: turbulence seed for ``--disperse turbulence_seed=...``, a ship's dispersed speed), or None
    wind_for_runs: object = None
    #: the ``--set PATH=VALUE`` texts the scenario was loaded with (the same in every run)
    overrides: tuple = ()

    def drawn(self, first: int, n: int) -> dict:
        """The drawn values of runs ``first .. first + n - 1`` (checked)."""
        return draw_dispersions(self.aircraft, self.dispersions, self.seed, n, first=first)

    def runs(self, first: int, n: int, drawn: dict | None = None) -> dict:
        """The keyword arguments of :func:`simulate_batch` for runs ``first .. first + n - 1``."""
        drawn = self.drawn(first, n) if drawn is None else drawn
        base_wind = np.asarray(self.wind.wind_ltp) if isinstance(self.wind, ConstantWind) else None
        c, u, params, wind_n = apply_drawn(self.aircraft, self.c0, self.u0, base_wind, drawn, n)
        if self.wind_for_runs is not None:
            wind_n = self.wind_for_runs(drawn)
        return dict(initials=c, inputs=self.inputs, params=params, duration=self.duration, dt=self.dt,
                    output_dt=self.output_dt, wind=self.wind if wind_n is None else wind_n, controls=u,
                    controller=self.controller, events=self.events,
                    coords={k: v for k, v in drawn.items() if k not in params})

    def label(self, ds):
        """Add the batch's attributes to a Dataset of its runs (scenario, seed, dispersions, how
        each dispersed value was drawn), as ``bmfcp batch`` writes them."""
        disp = self.dispersions
        ds.attrs.update({"scenario": self.name, "seed": int(self.seed), "dispersions": "; ".join(
            f"{d.name}={d}" for d in disp) or "none", "overrides": "; ".join(self.overrides) or "none"})
        for d in disp:
            for k in (d.name, f"{d.name}_dispersed"):
                if k in ds.coords:
                    what = ds[k].attrs.get("long_name")
                    drawn_by = f"drawn by --disperse {d.name}={d} (seed {self.seed})"
                    ds[k].attrs["long_name"] = f"{what}; {drawn_by}" if what else drawn_by
        return ds


def check_batch_arguments(args):
    """The checks of ``bmfcp batch``'s numbers and dispersions (before any file is read)."""
    if args.runs is None:
        raise InputError("required (the number of runs)", field="--runs", allowed="a whole number >= 1")
    if args.runs < 1:
        raise InputError("must be a whole number >= 1", field="--runs", value=args.runs)
    if args.chunk is not None and args.chunk < 1:
        raise InputError("must be a whole number >= 1", field="--chunk", value=args.chunk)
    if not 0 <= args.seed <= MAX_SEED:
        raise InputError("out of range", field="--seed", value=args.seed, allowed=f"0 .. {MAX_SEED} (2^63 - 1)")
    from bmfcp.boundary.campaign import check_connect_timeout
    check_connect_timeout(getattr(args, "connect_timeout", 10.0))
    if getattr(args, "format", "netcdf") == "parquet":
        check_parquet_writer()
    return [parse_dispersion(s) for s in args.disperse]


def check_parquet_writer():
    """``--format parquet`` needs a Parquet engine of pandas (pyarrow or fastparquet; not a core
    dependency): refused before the runs, not after them."""
    import importlib.util
    if not any(importlib.util.find_spec(m) is not None for m in ("pyarrow", "fastparquet")):
        raise InputError("writing Parquet needs pyarrow (pip install pyarrow)", field="--format", value="parquet",
                         allowed="netcdf (the default), or parquet with pyarrow installed")


def parse_overrides(texts) -> tuple:
    """``--set`` texts as (path, value) pairs (the form of each checked now)."""
    from bmfcp.params.overrides import parse_assignment
    return tuple(parse_assignment(a) for a in texts)


def load_batch_scenario(scenario, overrides=()):
    """The scenario of a batch, with ``overrides`` ((path, value) pairs of ``--set``) applied."""
    from bmfcp.boundary.scenario import load_scenario
    sc = load_scenario(scenario, overrides)
    if sc.model != "nonlinear":
        raise InputError("batch runs fly the nonlinear model only", file=str(sc.file), field="model", value=sc.model)
    return sc


def prepare_batch(sc, disp, n_runs: int, seed: int, *, memory_runs: int | None = None, overrides=()) -> BatchSetup:
    """Load, check and trim what a batch of ``n_runs`` of scenario ``sc`` needs (the dispersions
    drawn and checked for all runs first); ``memory_runs``: the runs held at once (a chunk);
    ``overrides``: the ``--set`` texts ``sc`` was loaded with (recorded in the files' attributes)."""
    from bmfcp.boundary import api
    from bmfcp.boundary.runner import check_events, check_memory
    from bmfcp.boundary.scenario import events as scenario_events
    from bmfcp.boundary.scenario import initial_condition, input_signals, load_scenario_aircraft, wind_model
    from bmfcp.environment import ScheduledWind
    aircraft = load_scenario_aircraft(sc)
    names = api.output_names(aircraft)                 # events may watch these
    check_memory(sc, len(api.output_names(aircraft, data_range=True)), memory_runs or n_runs, runs_field="--runs")
    sig = input_signals(sc, aircraft)
    wind = wind_model(sc)
    evs = check_events(sc, scenario_events(sc, aircraft), names, aircraft)   # (set-actions resolved)
    from bmfcp.environment import ConstantWind
    if any(d.name in WIND_FIELDS for d in disp) and not (wind is None or isinstance(wind, ConstantWind)):
        kind = "a table" if isinstance(wind, ScheduledWind) else f"a {type(wind).__name__} field"
        raise InputError(f"the scenario's wind is {kind}; the wind dispersions (north/east/down) replace a constant "
                         "wind and would drop it", file=str(sc.file), field="wind",
                         allowed="[wind] north_mps/east_mps/down_mps (a constant wind), or no wind dispersion")
    wind_for_runs = None
    from bmfcp.boundary.carrier_env import SHIP_SPEED_PATH, seeded_winds
    kind = sc.wind.data.get("kind") if sc.wind is not None else None
    if any(d.name in RUN_WIND_FIELDS for d in disp) and kind not in ("turbulence", "carrier_airwake"):
        raise InputError("turbulence_seed: the scenario's wind has no turbulence seed", file=str(sc.file),
                         field="wind.kind", value=kind, allowed='"turbulence" or "carrier_airwake" with [wind.free_air]')
    if any(d.name in RUN_WIND_FIELDS or (d.name == SHIP_SPEED_PATH and kind == "carrier_airwake") for d in disp):
        wind_for_runs = lambda drawn, _sc=sc: seeded_winds(_sc, drawn)     # noqa: E731
    drawn = draw_dispersions(aircraft, disp, seed, n_runs)    # every run's draws checked before the trim
    if any(d.name in WIND_FIELDS for d in disp):      # and the wind they make with the scenario's
        w = np.repeat(np.asarray(wind.wind_ltp if isinstance(wind, ConstantWind) else np.zeros(3), dtype=float)
                      .reshape(1, 3), n_runs, axis=0)
        for d in disp:
            if d.name in WIND_FIELDS:
                w[:, WIND_FIELDS.index(d.name)] = drawn[d.name]
        api.check_wind_vector(w, field="--disperse (the wind of a run)")
    tp, c0, u0 = initial_condition(sc, aircraft, api.trim)
    controller = None
    if sc.controller is not None:
        from bmfcp.gnc.registry import build_controller
        controller = build_controller(sc.controller, aircraft, tp)
    return BatchSetup(sc.name, str(sc.file), aircraft, np.asarray(c0, dtype=float), np.asarray(u0, dtype=float), sig,
                      wind, tuple(evs), controller, tuple(disp), int(seed), int(n_runs), float(sc.duration),
                      float(sc.dt), float(sc.output_dt), wind_for_runs, tuple(overrides))


def run_batch_args(args, progress=print) -> int:
    """Run a parsed ``bmfcp batch`` command; 0 on success, 1 if a run diverged; raises InputError.
    With ``--workers``, ``--scheduler``, ``--resume`` or ``--status``: a campaign
    (:func:`bmfcp.boundary.campaign.run_campaign_args`)."""
    if (getattr(args, "workers", None) is not None or getattr(args, "scheduler", None) is not None
            or getattr(args, "resume", None) is not None or getattr(args, "status", None) is not None):
        from bmfcp.boundary.campaign import run_campaign_args
        return run_campaign_args(args, progress=progress)
    from bmfcp.boundary.runner import prepare_out_dir
    if args.scenario is None:
        raise InputError("required (a built-in scenario name or a scenario TOML)", field="SCENARIO")
    disp = check_batch_arguments(args)
    sc = load_batch_scenario(args.scenario, parse_overrides(getattr(args, "overrides", ())))
    out = Path(args.out or Path("out") / f"{sc.name}-batch")
    prepare_out_dir(out, field="--out", files=(out / ("batch.parquet" if args.format == "parquet" else "batch.nc"),
                                               out / "summary.csv"))
    setup = prepare_batch(sc, disp, args.runs, args.seed, overrides=getattr(args, "overrides", ()))
    drawn = setup.drawn(0, args.runs)
    kw = setup.runs(0, args.runs, drawn)
    try:
        ds = simulate_batch(setup.aircraft, kw.pop("initials"), chunk_size=args.chunk, **kw)
    except KeyError as e:
        raise InputError(str(e).strip('"'), file=str(sc.file), field="events") from None
    setup.label(ds)
    out.mkdir(parents=True, exist_ok=True)
    series = write_dataset(ds, out, args.format)
    table = summary_table(ds, drawn)
    extra_text = None
    if sc.extra.get("kind") == "touchdown":     # a carrier landing: the landing statistics (carrier_env.py)
        from bmfcp.boundary.carrier_env import batch_landing_statistics
        table, extra_text = batch_landing_statistics(ds, table, sc, out)
    table.to_csv(out / "summary.csv", index=False, float_format="%.10g")
    if progress:
        progress(format_summary(ds, table, sc.name))
        if extra_text:
            progress(extra_text)
        progress(f"{sc.name}: {args.runs} runs to {series} and {out / 'summary.csv'}")
    return 1 if np.any(ds["stop_code"].values == Stop.DIVERGED) else 0


def write_dataset(ds, out_dir: Path, fmt="netcdf") -> Path:
    """Write the batch (the Dataset of :func:`simulate_batch`) in display units, as every file
    bmfcp writes (:func:`file_dataset`: degrees, ``_deg`` / ``_dps``, ``units`` attributes):
    ``batch.nc`` (netCDF4 / h5netcdf, else netCDF3 via scipy) or ``batch.parquet`` (the long
    table of :func:`long_table`: run, time_s, the per-run coordinates, one column per channel)."""
    out_dir = Path(out_dir)
    if fmt == "parquet":
        path = out_dir / "batch.parquet"
        try:
            long_table(ds).to_parquet(path, index=False)
        except ImportError:
            raise InputError("writing Parquet needs pyarrow (pip install pyarrow)", field="--format",
                             value="parquet") from None
        return path
    path = out_dir / "batch.nc"
    fds = file_dataset(ds)
    # the seed as decimal text: the writer of the core dependencies is scipy's netCDF3, whose
    # attributes have no 64-bit integer (netCDF3 classic: 32-bit at most; NC_INT64 is netCDF-4 /
    # CDF-5 only), so a seed above 2^31 - 1 failed after the runs; text is the same in every writer
    if "seed" in fds.attrs:
        fds.attrs["seed"] = str(int(fds.attrs["seed"]))
    errors = []
    for engine in ("netcdf4", "h5netcdf", "scipy"):
        try:
            fds.to_netcdf(path, engine=engine)
            return path
        except (ValueError, ImportError, ModuleNotFoundError) as e:
            errors.append(f"{engine}: {e}")
            continue
    raise RuntimeError("no netCDF writer could write batch.nc (" + "; ".join(errors) + ")")


def data_range_records(ds) -> list:
    """The data-range records of a batch (the Dataset of :func:`simulate_batch`), one dict per
    model input: ``model``, ``input`` (SI name), the three ``(run,)`` variable names
    (``first``, ``excursion``, ``worst_time``) and the data's ``data_min``, ``data_max`` (SI)."""
    out = []
    for name, var in ds.data_vars.items():
        if var.dims != ("run",) or "model" not in var.attrs or not name.startswith(DATA_RANGE_PREFIX):
            continue
        first, exc, worst = data_range_channels(var.attrs["model"], var.attrs["input"])
        if name == exc and first in ds and worst in ds:
            out.append({"model": var.attrs["model"], "input": var.attrs["input"], "first": first, "excursion": exc,
                        "worst_time": worst, "data_min": float(var.attrs["data_min"]),
                        "data_max": float(var.attrs["data_max"])})
    return out


def summary_table(ds, drawn: dict | None = None):
    """One row per run of a batch (the Dataset of :func:`simulate_batch`), in display units as
    every file bmfcp writes (degrees, ``_deg`` names): the dispersed values, the other per-run
    coordinates, the stop code and reason, the end time, final values, and where the run left a
    model's data: ``outside_data.<model>`` (True if any of the model's inputs was outside its
    data) and per input ``outside_data.<model>.<input>.excursion<unit>`` (0 inside), ``.first_s``
    and ``.worst_time_s`` (empty where the run stayed inside)."""
    import pandas as pd
    n = ds.sizes["run"]
    cols = {"run": np.arange(n)}
    for k, v in (drawn or {}).items():
        cols[k] = np.asarray(v)
    file_names = {v: k for k, v in PARAM_FIELDS.items()}       # mass -> mass_kg
    for k in ds.coords:
        if ds[k].dims != ("run",) or k == "run":
            continue
        dn, f = display_name(file_names.get(k, k))
        if k in cols or dn in cols or (k.endswith("_dispersed") and k[: -len("_dispersed")] in cols):
            continue
        cols[dn] = np.asarray(ds[k].values) * f if f != 1.0 else ds[k].values
    cols["stop_code"] = ds["stop_code"].values
    cols["stop_reason"] = ds["stop_reason"].values
    valid = ds["valid"].values
    last = np.maximum(valid.sum(axis=1) - 1, 0)
    cols["end_time_s"] = ds["time"].values[last]
    for ch in ("altitude_m", "airspeed_mps", "alpha_rad", "theta_rad", "gamma_rad", "phi_rad", "psi_rad",
               "north_m", "east_m"):
        if ch in ds:
            dn, f = display_name(ch)
            vals = ds[ch].values[np.arange(n), last] * f
            cols[f"final_{dn}"] = vals
            if ch == "altitude_m":
                cols["min_altitude_m"] = np.nanmin(ds[ch].values, axis=1)
    records = data_range_records(ds)
    for model in dict.fromkeys(r["model"] for r in records):
        cols[f"{DATA_RANGE_PREFIX}{model}"] = np.any(
            [ds[r["excursion"]].values != 0.0 for r in records if r["model"] == model], axis=0)
    for r in records:
        exc = ds[r["excursion"]].values
        dn, f = display_name(r["excursion"])
        cols[dn] = exc * f
        for c in (r["first"], r["worst_time"]):
            cols[c] = np.where(exc != 0.0, ds[c].values, np.nan)
    return pd.DataFrame(cols)


def outside_data_text(ds, table) -> str:
    """One line: how many runs of the batch went outside each model's data range, which inputs,
    and the worst value reached (display units), '' where no model states its data's range."""
    records = data_range_records(ds)
    if not records:
        return ""
    n = len(table)
    parts = []
    for model in dict.fromkeys(r["model"] for r in records):
        k = int(np.sum(table[f"{DATA_RANGE_PREFIX}{model}"]))
        detail = []
        for r in (r for r in records if r["model"] == model):
            exc = np.asarray(ds[r["excursion"]].values, dtype=float)
            m = int(np.sum(exc != 0.0))
            if not m:
                continue
            j = int(np.argmax(np.abs(exc)))
            worst = (r["data_min"] if exc[j] < 0 else r["data_max"]) + exc[j]
            dn, f = display_name(r["input"])
            unit = unit_of(dn)
            u = "" if unit == "1" else f" {unit}"
            detail.append(f"{split_unit(r['input'])[0]} in {m}, worst {worst * f:.4g}{u} (run {j} at "
                          f"t = {float(ds[r['worst_time']].values[j]):.2f} s) beyond the data's "
                          f"{r['data_min'] * f:.4g}..{r['data_max'] * f:.4g}{u}")
        parts.append(f"{model} {k} of {n} runs" + (f" ({'; '.join(detail)})" if detail else ""))
    return "outside the models' data: " + ", ".join(parts)


def format_summary(ds, table, name="") -> str:
    n = len(table)
    lines = [f"batch {name}: {n} runs of {ds.attrs.get('aircraft', '')}, "
             f"{ds.attrs['duration_s']:g} s at dt {ds.attrs['dt_s']:g} s; "
             + ", ".join(f"{int((table.stop_code == k).sum())} {t}" for k, t in STOP_TEXT.items()
                         if (table.stop_code == k).any())]
    if ds.attrs.get("overrides", "none") != "none":
        lines.append(f"--set {ds.attrs['overrides']} (every run)")
    text = outside_data_text(ds, table)
    if text:
        lines.append(text)
    num = table.drop(columns=["run", "stop_code", "stop_reason"]
                     + [c for c in table.columns if c.startswith(DATA_RANGE_PREFIX)]).select_dtypes("number")
    stats = num.describe().T[["mean", "std", "min", "max"]]
    import pandas as pd
    with pd.option_context("display.width", 160, "display.max_columns", 20, "display.float_format", "{:.6g}".format):
        lines.append(stats.to_string())
        if n <= 20:
            lines.append(table.to_string(index=False))
    return "\n".join(lines)


def batch_main(argv=None) -> int:
    """``bmfcp batch ...`` (argv without the word ``batch``). Exit 0 ok, 1 a run diverged or failed,
    2 bad input (argparse errors exit 2 too)."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.resume is None and args.status is None and args.runs is None:
        parser.error("the following arguments are required: --runs")
    from bmfcp.boundary.config import configure
    configure()
    from bmfcp.boundary.exit_codes import run_reporting_errors
    return run_reporting_errors(run_batch_args, args)


__all__ = ["simulate_batch", "run_result", "resolve_parameter", "with_parameters", "PARAMETERS", "trace_count",
           "parse_dispersion", "Dispersion", "apply_dispersions", "draw_dispersions", "draw_values", "run_generator",
           "apply_drawn", "BatchSetup", "prepare_batch", "batch_main", "configure_parser", "run_batch_args",
           "summary_table", "write_dataset", "file_dataset", "long_table", "data_range_records",
           "outside_data_text"]
