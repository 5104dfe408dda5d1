"""Batched simulation (boundary/batch.py): N runs as one vmapped compiled program.

No timing assertions here: speed lives in benchmarks/.
"""
import math

import equinox as eqx
import jax.numpy as jnp
import jax
import numpy as np
import pytest
import xarray as xr

import bmfcp
from bmfcp.boundary import batch
from bmfcp.boundary.batch import (batch_main, parse_dispersion, resolve_parameter, run_result, simulate_batch,
                                  trace_count)
from bmfcp.motion.inputs import Doublet
from bmfcp.params.errors import InputError


def _close(a, b, tol=1e-12):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    err = np.max(np.abs(a - b) / (1.0 + np.abs(b))) if a.size else 0.0
    assert err <= tol, err


def test_batch_equals_single_runs(f18, f18_level_trim):
    """Three runs that differ in initial state, elevator doublet, mass and wind: each equals
    the single ``bmfcp.simulate`` run with the same data, channel by channel, to 1e-12."""
    tp = f18_level_trim
    m0 = float(f18.mass)
    masses = [m0, 1.05 * m0, 0.97 * m0]
    amps = [math.radians(1.0), math.radians(-2.0), 0.0]
    winds = np.array([[0.0, 0.0, 0.0], [3.0, -1.0, 0.5], [-2.0, 2.0, 0.0]])
    c0 = np.repeat(np.asarray(tp.state)[None], 3, axis=0)
    c0[1, 11] = math.radians(2.0)     # q
    c0[2, 8] = 1.0                    # v
    inputs = [{"elevator_left": Doublet(1.0, 0.5, a), "elevator_right": Doublet(1.0, 0.5, a)} for a in amps]
    ds = simulate_batch(f18, c0, inputs=inputs, params={"mass": masses}, duration=4.0, dt=0.01, output_dt=0.05,
                        wind=winds, controls=tp.controls)
    assert dict(ds.sizes) == {"run": 3, "time": 81, "state": 13}
    assert list(ds["mass"].values) == masses
    assert list(ds["stop_code"].values) == [0, 0, 0]
    for k in range(3):
        ac = eqx.tree_at(lambda a: a.mass, f18, jnp.asarray(masses[k]))
        inp = {"elevator_left": Doublet(1.0, 0.5, amps[k]), "elevator_right": Doublet(1.0, 0.5, amps[k])}
        r = bmfcp.simulate(ac, c0[k], duration=4.0, dt=0.01, output_dt=0.05, inputs=inp, wind=winds[k],
                           controls=tp.controls)
        got = run_result(ds, k)
        assert set(r.channels) == set(got)
        for ch in r.channels:
            if ch.startswith("outside_data."):     # the batch keeps the run's record: the last value
                _close(got[ch], r.channels[ch][-1])
            else:
                _close(got[ch], r.channels[ch])
        _close(ds["final_state"].values[k], r.final_state)


def test_heavier_aircraft_at_the_same_trim_controls_sinks(f18, f18_level_trim):
    m0 = float(f18.mass)
    ds = simulate_batch(f18, f18_level_trim, params={"mass_kg": [m0, 1.1 * m0, 0.9 * m0]}, duration=10.0, dt=0.01,
                        output_dt=0.5)
    h = ds["altitude_m"].values
    assert np.max(np.abs(h[0] - 1000.0)) < 0.05          # the trimmed mass holds its height
    assert h[1, -1] < 1000.0 - 3.0                        # heavier: lift < weight, it sinks
    assert h[2, -1] > 1000.0 + 3.0                        # lighter: it climbs
    assert "mass_kg" in ds.coords


def test_second_call_with_other_numbers_does_not_recompile(f18, f18_level_trim):
    m0 = float(f18.mass)
    run = lambda ms, w: simulate_batch(f18, f18_level_trim, params={"mass": ms}, duration=1.0, dt=0.01,
                                       output_dt=0.1, wind=w)
    a = run([m0, 1.1 * m0], [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    n = trace_count()
    b = run([0.95 * m0, 1.2 * m0], [[2.0, 1.0, 0.0], [-1.0, 0.0, 0.3]])
    assert trace_count() == n
    assert not np.allclose(a["altitude_m"].values, b["altitude_m"].values)
    # another batch size is another program (shapes), as expected; a batch is padded to a
    # multiple of the devices it is split over, so take one that pads to another size
    k = 2 * len(jax.devices()) + 1
    run([m0] * k, [[0.0, 0.0, 0.0]] * k)
    assert trace_count() == n + 1


def test_chunks_give_the_same_runs_with_one_compilation(f18, f18_level_trim):
    m0 = float(f18.mass)
    ms = m0 * np.array([1.0, 1.02, 0.98, 1.05, 0.95])
    whole = simulate_batch(f18, f18_level_trim, params={"mass": ms}, duration=1.0, dt=0.01, output_dt=0.1)
    n = trace_count()
    chunked = simulate_batch(f18, f18_level_trim, params={"mass": ms[::-1][::-1]}, duration=1.0, dt=0.01,
                             output_dt=0.1, chunk_size=2)
    assert trace_count() == n + 1          # one program for all three chunks (the last one padded)
    _close(chunked["altitude_m"].values, whole["altitude_m"].values)


def test_inertia_scale_and_dotted_paths(f18, f18_level_trim):
    """Twice the inertia: the same elevator doublet gives a smaller pitch rate. A dotted path
    reaches any array leaf (here the atmosphere's temperature offset)."""
    amp = math.radians(2.0)
    inp = {"elevator_left": Doublet(0.5, 0.5, amp), "elevator_right": Doublet(0.5, 0.5, amp)}
    ds = simulate_batch(f18, f18_level_trim, inputs=inp, params={"inertia_scale": [1.0, 2.0]}, duration=1.5,
                        dt=0.01, output_dt=0.05)
    q = np.abs(ds["q_radps"].values).max(axis=1)
    assert q[1] < 0.8 * q[0]
    spec = resolve_parameter(f18, "environment.atmosphere.delta_temperature")
    assert spec.paths == (("environment", "atmosphere", "delta_temperature"),)
    assert resolve_parameter(f18, "forces.aero.span").paths == (("forces", "aero", "span"),)
    with pytest.raises(InputError, match="x_cg_mac"):
        resolve_parameter(f18, "xcg_mac")           # the F-18's aero model has no CM-along-MAC input
    with pytest.raises(InputError, match="unknown parameter"):
        resolve_parameter(f18, "wingspan")
    with pytest.raises(InputError, match="does not lead"):
        resolve_parameter(f18, "forces.nosuchforce.g")


def test_f16_xcg_mac_resolves():
    ac = bmfcp.load_aircraft("f16")
    spec = resolve_parameter(ac, "xcg_mac")
    assert len(spec.paths) == 1 and spec.paths[0][-1] == "x_cg_mac"
    new = batch.with_parameters(ac, (spec,), (jnp.asarray(0.3),))
    assert float(batch._walk(new, spec.paths[0])) == 0.3


def test_bad_batch_arguments(f18, f18_level_trim):
    with pytest.raises(InputError, match="number of runs"):
        simulate_batch(f18, f18_level_trim, params={"mass": [1.0, 2.0]}, wind=np.zeros((3, 3)), duration=1.0)
    with pytest.raises(InputError, match="wrong shape"):
        simulate_batch(f18, np.zeros((2, 5)), controls=f18_level_trim.controls, duration=1.0)
    with pytest.raises(InputError, match="base controls"):
        simulate_batch(f18, np.zeros((2, 13)), duration=1.0)
    with pytest.raises(InputError, match="same structure"):
        simulate_batch(f18, f18_level_trim, inputs=[{"elevator_left": Doublet(1.0, 0.5, 0.01)}, {}], duration=1.0)
    with pytest.raises(InputError, match="whole multiple"):
        simulate_batch(f18, f18_level_trim, duration=1.0, dt=0.01, output_dt=0.015)


@pytest.mark.parametrize("text,expect", [
    ("mass_kg=normal(9300,150)", ("mass_kg", "normal", 9300.0, 150.0)),
    (" xcg_mac = uniform(0.2, 0.35) ", ("xcg_mac", "uniform", 0.2, 0.35)),
    ("wind_north_mps=normal(-1.5e0,2)", ("wind_north_mps", "normal", -1.5, 2.0)),
    ("forces.aero.x_cg_mac=uniform(.25,.3)", ("forces.aero.x_cg_mac", "uniform", 0.25, 0.3)),
    ("altitude_m=3000", ("altitude_m", "constant", 3000.0, 0.0)),
])
def test_parse_dispersion(text, expect):
    d = parse_dispersion(text)
    assert (d.name, d.kind, d.a, d.b) == expect


@pytest.mark.parametrize("text,msg", [
    ("mass_kg=normal(9300,-1)", "standard deviation"),
    ("mass_kg=uniform(2,1)", "upper bound"),
    ("mass_kg=gauss(1,2)", "cannot read"),
    ("mass_kg=normal(1)", "cannot read"),
    ("mass_kg", "cannot read"),
    ("=normal(1,2)", "cannot read"),
    ("mass_kg=normal(a,b)", "cannot read"),
])
def test_parse_dispersion_rejects(text, msg):
    with pytest.raises(InputError, match=msg) as e:
        parse_dispersion(text)
    assert "--disperse" in str(e.value)


def test_cli_rejects_bad_input_with_exit_2(capsys):
    assert batch_main(["f18-level", "--runs", "3", "--disperse", "mass_kg=normal(1,-2)"]) == 2
    assert "standard deviation" in capsys.readouterr().err
    assert batch_main(["f18-level", "--runs", "0"]) == 2
    assert batch_main(["no-such-scenario", "--runs", "2"]) == 2
    with pytest.raises(SystemExit) as e:          # argparse: missing --runs
        batch_main(["f18-level"])
    assert e.value.code == 2


def _run_draws(seed, k, laws):
    """Run k's dispersed values as docs/batch.md defines them: one draw per dispersion, in order,
    from numpy's default generator seeded by SeedSequence(seed, spawn_key=(k,))."""
    g = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k,)))
    return [g.normal(a, b) if kind == "normal" else g.uniform(a, b) for kind, a, b in laws]


def test_cli_end_to_end(tmp_path, capsys):
    sc = tmp_path / "short.toml"
    sc.write_text('name = "short"\naircraft = "f18harv"\nduration_s = 1.0\ndt_s = 0.01\noutput_dt_s = 0.1\n'
                  '[initial]\ntype = "trim"\nspeed_mps = 80.0\naltitude_m = 1000.0\n')
    out = tmp_path / "out"
    rc = batch_main([str(sc), "--runs", "4", "--seed", "7", "--disperse", "mass_kg=normal(15000,300)",
                     "--disperse", "wind_north_mps=uniform(-2,2)", "--disperse", "theta_deg=normal(14,0.5)",
                     "--out", str(out)])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "4 runs" in printed and "mass_kg" in printed
    ds = xr.open_dataset(out / "batch.nc")
    assert ds.sizes["run"] == 4 and ds.sizes["time"] == 11
    # run k draws each dispersion once, in the order given, from its own generator (docs/batch.md)
    draws = [_run_draws(7, k, [("normal", 15000, 300), ("uniform", -2, 2), ("normal", 14, 0.5)]) for k in range(4)]
    np.testing.assert_allclose(ds["mass_kg"].values, [d[0] for d in draws])
    np.testing.assert_allclose(ds["wind_north_mps"].values[:, 0], [d[1] for d in draws])
    theta = np.array([d[2] for d in draws])
    np.testing.assert_allclose(ds["theta_deg"].values[:, 0], theta, atol=1e-9)      # the file is in degrees
    np.testing.assert_allclose(ds["theta_deg_dispersed"].values, theta)             # the drawn value, beside it
    assert "mass" not in ds.variables                 # the mass once, its unit in its name
    assert ds["mass_kg"].attrs["units"] == "kg" and "mass_kg=normal(15000,300)" in ds["mass_kg"].attrs["long_name"]
    ds.close()
    import pandas as pd
    table = pd.read_csv(out / "summary.csv")
    assert list(table["run"]) == [0, 1, 2, 3] and "final_altitude_m" in table
    # a name that cannot be dispersed: exit 2, names the allowed ones
    assert batch_main([str(sc), "--runs", "2", "--disperse", "wingspan=normal(1,1)", "--out", str(out)]) == 2
    assert "allowed" in capsys.readouterr().err
    assert batch_main([str(sc), "--runs", "2", "--disperse", "xcg_mac=normal(0.3,0.01)", "--out", str(out)]) == 2


# ----------------------------------------------------------------------------------------------
# files in display units (degrees), one mass, the data-range records one value per run
# ----------------------------------------------------------------------------------------------

def _alpha_runs(f18, tp, alphas_deg):
    """Initial states at the trim with the airspeed kept and alpha set per run."""
    c0 = np.repeat(np.asarray(tp.state)[None], len(alphas_deg), axis=0)
    V = float(np.linalg.norm(c0[0, 7:10]))
    for k, a in enumerate(alphas_deg):
        c0[k, 7], c0[k, 9] = V * math.cos(math.radians(a)), V * math.sin(math.radians(a))
    return c0


def test_files_hold_degrees_with_units_and_read_back_to_si(f18, f18_level_trim, tmp_path):
    """The Dataset of the API is SI (alpha_rad, units rad); the file written from it holds the
    angle channels in degrees under the run CSV's names (results.display_name), the mass as
    mass_kg, the final state per state in one unit each, a units attribute on every variable
    and coordinate; run_result reads a run of the file back to the API's SI channels."""
    from bmfcp.boundary.results import display_name, unit_of
    tp = f18_level_trim
    m0 = float(f18.mass)
    amp = math.radians(2.0)
    inp = {"elevator_left": Doublet(0.5, 0.5, amp), "elevator_right": Doublet(0.5, 0.5, amp)}
    ds = simulate_batch(f18, _alpha_runs(f18, tp, [14.0, -3.0]), controls=tp.controls, inputs=inp,
                        params={"mass": [m0, 1.02 * m0]}, coords={"bank_offset_rad": [0.0, 0.1]}, duration=2.0,
                        dt=0.01, output_dt=0.1)
    assert ds["alpha_rad"].attrs["units"] == "rad" and ds["p_radps"].attrs["units"] == "rad/s"   # the API: SI
    assert "mass" in ds.coords and ds["mass"].attrs["units"] == "kg"
    assert all("units" in ds[v].attrs for v in ds.variables), [v for v in ds.variables if "units" not in ds[v].attrs]
    path = batch.write_dataset(ds, tmp_path)
    with xr.open_dataset(path) as f:
        assert not [v for v in f.variables if v.endswith(("_rad", "_radps"))]
        assert not [v for v in f.variables if "units" not in f[v].attrs]
        assert "mass" not in f.variables and list(f["mass_kg"].values) == [m0, 1.02 * m0]
        assert f["mass_kg"].attrs["units"] == "kg"
        for si in ("alpha_rad", "theta_rad", "p_radps", "q_radps", "elevator_left_rad",
                   "outside_data.aero.alpha.excursion_rad"):
            dn, factor = display_name(si)
            assert f[dn].attrs["units"] == unit_of(dn) and f[dn].attrs["si_name"] == si
            np.testing.assert_allclose(f[dn].values, ds[si].values * factor, rtol=1e-15, atol=0)
        np.testing.assert_allclose(f["bank_offset_deg"].values, [0.0, math.degrees(0.1)])
        exc = f["outside_data.aero.alpha.excursion_deg"]
        assert exc.dims == ("run",) and exc.attrs["data_min"] == 0.0 and abs(exc.attrs["data_max"] - 60.0) < 1e-12
        np.testing.assert_allclose(f["final_state.q_dps"].values, np.degrees(ds["final_state"].sel(state="q").values))
        assert f["final_state.q_dps"].attrs["units"] == "deg/s" and f["final_state.north_m"].attrs["units"] == "m"
        assert f["time"].attrs["units"] == "s" and f["stop_time_s"].attrs["units"] == "s"
        assert "degrees" in f.attrs["units_convention"]
        for k in range(2):
            back, mem = run_result(f, k), run_result(ds, k)
            assert set(back) == set(mem)
            for ch in mem:
                _close(back[ch], mem[ch])
    table = batch.long_table(ds)                                # what batch.parquet holds
    assert {"run", "time_s", "mass_kg", "alpha_deg", "p_dps", "valid"} <= set(table.columns)
    assert not [c for c in table.columns if c.endswith(("_rad", "_radps")) or c == "mass"]
    np.testing.assert_allclose(table["alpha_deg"].to_numpy(), np.degrees(ds["alpha_rad"].values).reshape(-1))
    summary = batch.summary_table(ds)
    assert "bank_offset_deg" in summary and "mass_kg" in summary and "mass" not in summary
    np.testing.assert_allclose(summary["bank_offset_deg"], [0.0, math.degrees(0.1)])
    assert not [c for c in summary.columns if c.endswith(("_rad", "_radps"))]


def test_data_range_records_are_one_value_per_run_and_counted(f18, f18_level_trim):
    """Run 1 starts at alpha -3 deg, below the F-18 aero data's 0..60 deg, and pitches further
    down until an event stops it (alpha < -8 deg, at 3.45 s): the batch holds each data-range
    record once per run, the value at the run's last valid sample, equal to the single run's
    record; the summary counts the runs outside."""
    from bmfcp.motion.integrate import Event
    tp = f18_level_trim
    c0 = _alpha_runs(f18, tp, [14.0, -3.0, 14.0])
    ev = (Event("alpha_rad", "<", math.radians(-8.0)),)
    ds = simulate_batch(f18, c0, controls=tp.controls, duration=4.0, dt=0.01, output_dt=0.1, events=ev,
                        keep=("altitude_m", "alpha_rad"))                   # the records are kept anyway
    names = ["outside_data.aero.alpha.first_s", "outside_data.aero.alpha.excursion_rad",
             "outside_data.aero.alpha.worst_time_s"]
    for nm in names:
        assert ds[nm].dims == ("run",)
    assert list(ds["stop_code"].values) == [0, 1, 0]                         # run 1 stopped by the event
    for k in range(3):
        r = bmfcp.simulate(f18, c0[k], controls=tp.controls, duration=4.0, dt=0.01, output_dt=0.1, events=ev)
        for nm in names:
            _close(ds[nm].values[k], r.channels[nm][-1])
    exc = ds["outside_data.aero.alpha.excursion_rad"].values
    assert exc[0] == 0.0 and exc[2] == 0.0 and math.radians(-8.5) < exc[1] < math.radians(-8.0)   # -8.04 deg
    assert ds["stop_time_s"].values[1] == pytest.approx(3.45)
    assert ds["outside_data.aero.alpha.first_s"].values[1] == 0.0            # outside from the start
    table = batch.summary_table(ds)
    assert list(table["outside_data.aero"]) == [False, True, False]
    np.testing.assert_allclose(table["outside_data.aero.alpha.excursion_deg"], np.degrees(exc))
    assert np.isnan(table["outside_data.aero.alpha.first_s"][0]) and table["outside_data.aero.alpha.first_s"][1] == 0.0
    text = batch.format_summary(ds, table, "t")
    assert "outside the models' data: aero 1 of 3 runs (alpha in 1, worst -" in text
    assert "beyond the data's 0..60 deg" in text


def test_memory_estimate_counts_every_channel_the_runs_have(f18, f18_level_trim, monkeypatch, tmp_path, capsys):
    """The output count given to check_output_memory is the number of channels a run has,
    the data-range records included (they were left out: the estimate ran low)."""
    from bmfcp.boundary import api
    r = bmfcp.simulate(f18, f18_level_trim, duration=0.1, dt=0.01)
    seen = []
    real = api.check_output_memory
    monkeypatch.setattr(api, "check_output_memory", lambda s, c, n=1, **kw: seen.append(c) or real(s, c, n, **kw))
    simulate_batch(f18, f18_level_trim, params={"mass": [15000.0, 15100.0]}, duration=0.2, dt=0.01)
    assert seen == [len(r.channels)]
    seen.clear()
    simulate_batch(f18, f18_level_trim, params={"mass": [15000.0, 15100.0]}, duration=0.2, dt=0.01,
                   keep=("altitude_m",))
    assert seen == [1 + 1 + 3]                       # time_s, altitude_m, the three records of aero's alpha
    seen.clear()
    sc = tmp_path / "short.toml"
    sc.write_text('name = "short"\naircraft = "f18harv"\nduration_s = 0.2\ndt_s = 0.01\n'
                  '[initial]\ntype = "trim"\nspeed_mps = 80.0\naltitude_m = 1000.0\n')
    assert batch_main([str(sc), "--runs", "2", "--out", str(tmp_path / "o")]) == 0
    assert seen == [len(r.channels)] * 2              # the scenario check and simulate_batch
    assert set(api.output_names(f18, data_range=True)) == set(r.channels)
    assert not [n for n in api.output_names(f18) if n.startswith("outside_data.")]    # events and plots: h's only
    with pytest.raises(InputError, match="unknown output channel"):
        simulate_batch(f18, f18_level_trim, duration=0.2, dt=0.01, keep=("altitude",))


def test_cli_batch_file_in_degrees_with_one_mass(tmp_path, capsys):
    """bmfcp batch with mass_kg dispersed: one mass coordinate (mass_kg) in batch.nc and
    summary.csv, degrees in both, the data-range record one value per run, the count printed."""
    import pandas as pd
    sc = tmp_path / "short.toml"
    sc.write_text('name = "short"\naircraft = "f18harv"\nduration_s = 0.5\ndt_s = 0.01\noutput_dt_s = 0.1\n'
                  '[initial]\ntype = "trim"\nspeed_mps = 80.0\naltitude_m = 1000.0\n')
    out = tmp_path / "o"
    assert batch_main([str(sc), "--runs", "3", "--disperse", "mass_kg=normal(15000,100)", "--disperse",
                       "alpha_deg=uniform(-5,20)", "--seed", "3", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    draws = [_run_draws(3, k, [("normal", 15000, 100), ("uniform", -5, 20)]) for k in range(3)]
    masses, alphas = np.array([d[0] for d in draws]), np.array([d[1] for d in draws])
    n_out = int(np.sum(alphas < 0))
    assert 0 < n_out < 3
    assert f"outside the models' data: aero {n_out} of 3 runs" in printed
    with xr.open_dataset(out / "batch.nc") as f:
        assert [v for v in f.variables if "mass" in v] == ["mass_kg"]
        np.testing.assert_allclose(f["mass_kg"].values, masses)
        np.testing.assert_allclose(f["alpha_deg"].values[:, 0], alphas, atol=1e-9)
        exc = f["outside_data.aero.alpha.excursion_deg"]
        assert exc.dims == ("run",) and exc.attrs["units"] == "deg"
        assert list(exc.values < 0) == list(alphas < 0)
        assert not [v for v in f.variables if v.endswith(("_rad", "_radps")) or "units" not in f[v].attrs]
    table = pd.read_csv(out / "summary.csv")
    assert [c for c in table.columns if "mass" in c] == ["mass_kg"]
    assert list(table["outside_data.aero"]) == list(alphas < 0)
    assert "final_alpha_deg" in table and not [c for c in table.columns if c.endswith(("_rad", "_radps"))]


def test_cli_batch_set_is_the_edited_file(tmp_path, capsys):
    """``bmfcp batch --set`` flies exactly the runs of the scenario file edited to say the same
    (every variable's bits; scenario and aircraft fields), records the texts in the file's
    attributes, and refuses a bad path or value with exit 2 before any run."""
    base = ('name = "short"\naircraft = "f18harv"\nduration_s = 0.5\ndt_s = 0.01\noutput_dt_s = 0.1\n'
            '[initial]\ntype = "trim"\nspeed_mps = 80.0\naltitude_m = 1000.0\n')
    sc, edited = tmp_path / "short.toml", tmp_path / "edited.toml"
    sc.write_text(base)
    edited.write_text(base.replace("speed_mps = 80.0", "speed_mps = 95.0").replace("duration_s = 0.5",
                                                                                   "duration_s = 0.3"))
    args = ["--runs", "3", "--seed", "4", "--disperse", "mass_kg=normal(15000,200)"]
    assert batch_main([str(sc), *args, "--set", "initial.speed_mps=95", "--set", "duration_s=0.3",
                       "--out", str(tmp_path / "set")]) == 0
    assert "--set initial.speed_mps=95; duration_s=0.3 (every run)" in capsys.readouterr().out
    assert batch_main([str(edited), *args, "--out", str(tmp_path / "file")]) == 0
    with xr.open_dataset(tmp_path / "set" / "batch.nc") as a, xr.open_dataset(tmp_path / "file" / "batch.nc") as b:
        assert a.sizes["time"] == 4 and sorted(a.variables) == sorted(b.variables)
        for k in a.variables:
            np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
        assert a.attrs["overrides"] == "initial.speed_mps=95; duration_s=0.3" and b.attrs["overrides"] == "none"
        assert abs(float(a["airspeed_mps"].values[0, 0]) - 95.0) < 1e-9
    # an aircraft field: the same as the heavier aircraft's file would fly (the mass not dispersed)
    assert batch_main([str(sc), "--runs", "1", "--set", "aircraft.mass.mass_kg=16000", "--out", str(tmp_path / "m")]) == 0
    with xr.open_dataset(tmp_path / "m" / "batch.nc") as m:
        assert m.attrs["overrides"] == "aircraft.mass.mass_kg=16000"
    capsys.readouterr()
    assert batch_main([str(sc), "--runs", "2", "--set", "initial.speed_mps=-3", "--out", str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err
    assert str(sc) in err and "initial.speed_mps" in err and "-3" in err
    assert not any((tmp_path / "bad").iterdir())          # (the folder, proved writable, holds nothing)
    assert batch_main([str(sc), "--runs", "2", "--set", "speed", "--out", str(tmp_path / "bad2")]) == 2
    assert "--set" in capsys.readouterr().err and not (tmp_path / "bad2").exists()     # refused before any file
