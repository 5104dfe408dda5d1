"""The plotting process (boundary/plotting.py): the figure it saves is the figure drawn in this
process, byte for byte; a worker that fails or dies costs no figure; it ends when closed."""
import os
import signal

import numpy as np
import pytest

from bmfcp.boundary import plotting
from bmfcp.boundary.plotting import PlotWorker, save_stacked

pytestmark = pytest.mark.skipif(plotting._spare_cores() < 1, reason="the worker needs a second core")


def _spec():
    t = np.linspace(0.0, 10.0, 201)
    cols = {"time_s": t, "theta_deg": 5.0 * np.sin(t), "psi_deg": (40.0 * t + 170.0 + 180.0) % 360.0 - 180.0,
            "altitude_m": 100.0 + 3.0 * t}
    return dict(columns=cols, channels=[["theta_deg", "psi_deg"], "altitude_m"], title="a test: " + "long " * 30,
                marks={"event": 4.2, "none": None}, overlay={"altitude_m": [("other", t, 99.0 + 3.1 * t)]})


def test_the_workers_figure_is_this_process_figure(tmp_path):
    with PlotWorker.start() as w:
        jobs = [w.submit(tmp_path / f"w{k}.png", **_spec()) for k in range(2)]
        assert all(w.wait(j) for j in jobs[::-1])            # answers in any order
    save_stacked(tmp_path / "here.png", **_spec())
    here = (tmp_path / "here.png").read_bytes()
    assert len(here) > 10000
    assert (tmp_path / "w0.png").read_bytes() == here and (tmp_path / "w1.png").read_bytes() == here


def test_a_failing_figure_is_reported_not_saved(tmp_path):
    spec = _spec()
    spec["channels"] = ["no_such_channel"]
    with PlotWorker.start() as w:
        assert w.wait(w.submit(tmp_path / "bad.png", **spec)) is False
        assert w.wait(w.submit(tmp_path / "good.png", **_spec())) is True      # and goes on
    assert not (tmp_path / "bad.png").exists() and (tmp_path / "good.png").exists()


def test_a_dead_worker_costs_no_figure(tmp_path):
    w = PlotWorker.start()
    try:
        os.kill(w._proc.pid, signal.SIGKILL)
        w._proc.wait()
        assert w.submit(tmp_path / "x.png", **_spec()) is None
        assert w.wait(None) is False
    finally:
        w.close()
    assert w._proc.returncode is not None


def test_a_scenario_run_keeps_its_figure_when_the_worker_dies(tmp_path, monkeypatch):
    """run_scenario with a worker killed before the figure: the figure is drawn in this process."""
    from bmfcp.boundary.runner import run_scenario
    w = PlotWorker.start()
    os.kill(w._proc.pid, signal.SIGKILL)
    w._proc.wait()
    try:
        run_scenario("brick-tumble", tmp_path / "o", progress=None, plotter=w)
    finally:
        w.close()
    assert (tmp_path / "o" / "plots" / "brick-tumble.png").stat().st_size > 10000


def test_close_ends_an_idle_worker_and_keeps_a_figure_it_was_sent(tmp_path):
    """close() with nothing outstanding ends the worker (no figure to lose); with a figure sent
    and not waited for, the figure is still saved, and it is this process's figure."""
    idle = PlotWorker.start()
    idle.close()
    assert idle._proc.returncode is not None
    w = PlotWorker.start()
    job = w.submit(tmp_path / "sent.png", **_spec())
    assert job is not None
    w.close()
    assert w._proc.returncode == 0
    save_stacked(tmp_path / "here.png", **_spec())
    assert (tmp_path / "sent.png").read_bytes() == (tmp_path / "here.png").read_bytes()


def test_off_switch(monkeypatch):
    monkeypatch.setenv("BMFCP_PLOT_WORKER", "off")
    assert PlotWorker.start() is None


def test_every_published_channel_has_its_unit():
    """Each output channel of the built-in aircraft, by its display name, has a unit in plots and
    files, except the dimensionless ones (coefficients, Mach number, settings, flags)."""
    import bmfcp
    from bmfcp.boundary import api
    from bmfcp.boundary.results import display_name
    dimensionless = {"CD", "CL", "Cm", "CX", "CY", "CZ", "mach", "quat_norm", "throttle", "gear", "water_contact"}
    seen = set()
    for name in ("seaplane", "f18harv_pa_flaps", "f16", "nesc_brick"):
        for si in api.output_names(bmfcp.load_aircraft(name)):
            dn = display_name(si)[0]
            seen.add(dn)
            assert (plotting.unit_of(dn) == "1") == (dn in dimensionless), dn
    assert {"accel_cm_g", "engines_power_w", "buoy_volume_m3"} <= seen
    assert (plotting.unit_of("accel_cm_g"), plotting.unit_of("engines_power_w"), plotting.unit_of("buoy_volume_m3")) == \
        ("g", "W", "m3")
