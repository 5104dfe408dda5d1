"""The ``water`` summary (boundary/summaries.py) on a constructed landing whose answers are known
by construction: a first touchdown, a skip longer than the impact window, and a harder second
touchdown at its end; the second hit is reported (the skip's own window, the whole landing's
peak) and the first window's numbers are the first hit's."""
import math
from types import SimpleNamespace

import numpy as np

from bmfcp.boundary import summaries


class _Result:
    def __init__(self, t, **channels):
        self.time = t
        self.channels = dict(channels)

    def __getitem__(self, name):
        return self.channels[name]


def _landing():
    t = np.round(np.arange(0.0, 40.0 + 1e-9, 0.05), 10)
    wet = ((t >= 5.0) & (t < 6.0)) | (t >= 5.0 + 1.0 + summaries.IMPACT_WINDOW_S + 2.0)   # back at 18 s
    a_cm = np.zeros_like(t)
    a_cm[np.isclose(t, 5.2)] = 1.1                  # the first hit
    a_cm[np.isclose(t, 18.3)] = -0.4
    a_cm[np.isclose(t, 18.5)] = 2.9                 # the second, harder (outside the first window)
    a_bow = 1.5 * a_cm
    a_bow[np.isclose(t, 30.0)] = -5.0               # a wave slam on the run-out, past both windows
    depth = np.where(wet, 0.3, -1.0 - 0.1 * np.sin(math.pi * (t - 6.0) / 12.0))
    r = _Result(t, water_contact=wet.astype(float), accel_cm_g=a_cm, accel_bow_g=a_bow, hull_depth_m=depth,
                theta_rad=np.zeros_like(t))
    return r, SimpleNamespace(file="constructed.toml")


def test_a_skip_longer_than_the_impact_window_keeps_its_second_touchdown():
    r, sc = _landing()
    out, marks = summaries.water(r, sc, None)
    assert out["touchdown_time_s"] == 5.0 and out["liftoff_time_s"] is None and out["ends_afloat"]
    assert out["impact_peak_accel_cm_g"] == 1.1 and out["impact_peak_accel_cm_g_time_s"] == 5.2
    (skip,) = out["skips"]
    assert (skip["leaves_s"], skip["returns_s"]) == (6.0, 18.0)
    assert abs(skip["max_clearance_m"] - 1.1) < 1e-12
    assert skip["impact_peak_accel_cm_g"] == 2.9 and skip["impact_peak_accel_cm_g_time_s"] == 18.5
    assert skip["impact_peak_accel_bow_g"] == 1.5 * 2.9
    assert out["landing_peak_accel_cm_g"] == 2.9 and out["landing_peak_accel_cm_g_time_s"] == 18.5
    assert out["landing_peak_accel_bow_g"] == -5.0 and out["landing_peak_accel_bow_g_time_s"] == 30.0
    assert marks == {"touchdown": 5.0, "back after longest skip": 18.0}


def test_a_skips_window_ends_when_the_hull_leaves_again():
    """Two skips: the first ends with a touch of 0.5 s, then a long skip whose touchdown is the
    hard one; the first skip's window is that touch alone (the hard hit belongs to the second)."""
    t = np.round(np.arange(0.0, 40.0 + 1e-9, 0.05), 10)
    wet = ((t >= 2.0) & (t < 2.5)) | ((t >= 3.0) & (t < 3.5)) | (t >= 8.0)
    a = np.zeros_like(t)
    a[np.isclose(t, 3.1)] = 0.3
    a[np.isclose(t, 8.2)] = 2.0
    out, marks = summaries.water(_Result(t, water_contact=wet.astype(float), accel_cm_g=a), SimpleNamespace(file="x"),
                                 None)
    first, second = out["skips"]
    assert (first["returns_s"], second["leaves_s"], second["returns_s"]) == (3.0, 3.5, 8.0)
    assert first["impact_peak_accel_cm_g"] == 0.3 and first["impact_peak_accel_cm_g_time_s"] == 3.1
    assert second["impact_peak_accel_cm_g"] == 2.0 and second["impact_peak_accel_cm_g_time_s"] == 8.2
    assert out["impact_peak_accel_cm_g"] == 2.0         # the first touchdown's 10 s window reaches 8.2 s
    assert marks == {"touchdown": 2.0, "back after longest skip": 8.0}


def test_a_landing_with_no_skip_has_one_touchdown_mark():
    t = np.arange(0.0, 20.0 + 1e-9, 0.1)
    wet = t >= 3.0
    a = np.where(np.isclose(t, 3.5), -0.7, 0.0)
    out, marks = summaries.water(_Result(t, water_contact=wet.astype(float), accel_cm_g=a), SimpleNamespace(file="x"),
                                 None)
    assert out["skips"] == [] and marks == {"touchdown": 3.0}
    assert out["landing_peak_accel_cm_g"] == out["impact_peak_accel_cm_g"] == -0.7


def test_a_takeoffs_water_run_peaks_end_at_the_liftoff():
    """Starting afloat: the peaks of the water run (start to lift-off), not of the flight after."""
    t = np.round(np.arange(0.0, 30.0 + 1e-9, 0.05), 10)
    wet = t < 20.0
    a = np.zeros_like(t)
    a[np.isclose(t, 12.0)] = -1.3                 # a slam on the run
    a[np.isclose(t, 25.0)] = 3.0                  # in the air, after the lift-off (a gust, say)
    out, marks = summaries.water(_Result(t, water_contact=wet.astype(float), accel_bow_g=a), SimpleNamespace(file="x"),
                                 None)
    assert out["liftoff_time_s"] == 20.0 and out["touchdown_time_s"] is None and marks == {"liftoff": 20.0}
    assert out["takeoff_run_peak_accel_bow_g"] == -1.3 and out["takeoff_run_peak_accel_bow_g_time_s"] == 12.0
    assert "landing_peak_accel_bow_g" not in out
    stays = summaries.water(_Result(t, water_contact=np.ones_like(t), accel_bow_g=a), SimpleNamespace(file="x"), None)[0]
    assert stays["liftoff_time_s"] is None and stays["takeoff_run_peak_accel_bow_g"] == 3.0      # all of it on the water
