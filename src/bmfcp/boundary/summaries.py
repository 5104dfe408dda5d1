"""Post-processing of scenario results by ``[summary] kind`` (events found in the channels).

``water``: a vehicle that floats, taxis, lifts off and touches down. It reads the
``water_contact`` channel (1 while any part of the hull is wetted) and reports the first
contact, the lift-off (contact ends for good) and the touchdown (contact after flight), each
with the track speed and the CM height then; after a touchdown, the impact: the excursions of
theta and alpha in the ``IMPACT_WINDOW_S`` seconds after it (peak to peak, and the largest
departure from their values at contact) and the peak vertical accelerations (``accel_*_g``),
and every skip (the hull leaving the water after the touchdown and coming back: when, how
high its lowest point rose, and the peak accelerations of the touchdown that ends it, in the
``IMPACT_WINDOW_S`` after it or until the hull leaves again); over the whole landing (first
contact to the end of the run) the peak of each ``accel_*_g`` channel and its time
(``landing_peak_*``); for a run that starts on the water, the same peaks over its water run,
from the start to the lift-off (``takeoff_run_peak_*``); the plot gets phase marks (the
touchdown, the return from the longest skip, the lift-off).

``touchdown``: a carrier landing (a scenario with a ``[ship]``). It reads the deck-relative
hook channels and reports ``touchdown_x_m`` (along the landing-area centreline from the ramp),
``touchdown_y_m`` (starboard), ``sink_rate_mps`` (relative to the deck), ``hook_ramp_clearance_m``,
the attitude and the ``outcome`` (``environment/deck_geometry.py: touchdown``).
"""
from __future__ import annotations

import numpy as np

from bmfcp.params.errors import InputError


#: the time after first contact over which the impact's excursions are measured [s]
IMPACT_WINDOW_S = 10.0


def _accel_channels(result) -> list:
    return [name for name in sorted(result.channels) if name.startswith("accel_") and name.endswith("_g")]


def _peaks(result, w, prefix: str) -> dict:
    """The signed peak (largest |value|) of each ``accel_*_g`` channel over the samples ``w``, and
    when it came (``<prefix><channel>`` and ``<prefix><channel>_time_s``)."""
    t = np.asarray(result.time)[w]
    out = {}
    for name in _accel_channels(result):
        a = np.asarray(result[name], dtype=float)[w]
        j = int(np.argmax(np.abs(a)))
        out[f"{prefix}{name}"] = float(a[j])
        out[f"{prefix}{name}_time_s"] = float(t[j])
    return out


def _impact(result, k: int) -> dict:
    """Excursions of theta and alpha in the window after sample ``k`` (touchdown), and the peak
    |vertical accelerations| there (degrees and g, as the files give them)."""
    t = np.asarray(result.time)
    w = (t >= t[k]) & (t <= t[k] + IMPACT_WINDOW_S)
    out = {"impact_window_s": IMPACT_WINDOW_S}
    for name in ("theta", "alpha"):
        if f"{name}_rad" not in result.channels:
            continue
        y = np.degrees(np.asarray(result[f"{name}_rad"], dtype=float))
        out[f"impact_{name}_excursion_deg"] = float(np.ptp(y[w]))
        out[f"impact_{name}_max_departure_deg"] = float(np.max(np.abs(y[w] - y[k])))
    out.update(_peaks(result, w, "impact_peak_"))
    return out


def _skips(result, wet, k: int) -> list:
    """After the first contact at sample ``k``: each time the hull leaves the water and comes back
    (a skip, a bounce), when, and how high its lowest point rose (``hull_depth_m``, if given)."""
    t = np.asarray(result.time)
    depth = np.asarray(result["hull_depth_m"], dtype=float) if "hull_depth_m" in result.channels else None
    out = []
    i = k
    n = len(wet)
    while i < n:
        dry = np.nonzero(~wet[i:])[0]
        if not len(dry):
            break
        a = i + int(dry[0])
        back = np.nonzero(wet[a:])[0]
        if not len(back):
            break                      # left for good: a lift-off, not a skip
        b = a + int(back[0])
        rec = {"leaves_s": float(t[a]), "returns_s": float(t[b])}
        if depth is not None:
            rec["max_clearance_m"] = float(-np.min(depth[a:b]))
        # the hull's touchdown at the skip's end: its own impact window (a skip can outlast the
        # first touchdown's), up to IMPACT_WINDOW_S or until the hull leaves the water again
        again = np.nonzero(~wet[b:])[0]
        end = t[b + int(again[0])] if len(again) else np.inf
        rec.update(_peaks(result, (t >= t[b]) & (t <= t[b] + IMPACT_WINDOW_S) & (t < end), "impact_peak_"))
        out.append(rec)
        i = b
    return out


def _at(result, k, name):
    return float(result[name][k]) if name in result.channels else None


def water(result, scenario, trim_point):
    if "water_contact" not in result.channels:
        raise InputError("summary kind 'water' needs a 'water_contact' channel (a hydro force model)",
                         file=str(scenario.file), field="summary.kind")
    t = np.asarray(result.time)
    wet = np.asarray(result["water_contact"]) > 0.5
    out, marks = {}, {}
    idx_wet = np.nonzero(wet)[0]
    k_first = None
    if len(idx_wet) and not wet[0]:
        k_first = int(idx_wet[0])
        out["first_water_contact_time_s"] = float(t[k_first])
        out["touchdown_time_s"] = float(t[k_first])
        out["touchdown_track_speed_mps"] = _at(result, k_first, "track_speed_mps")
        out["touchdown_h_cm_m"] = _at(result, k_first, "h_cm_m")
        out.update(_impact(result, k_first))
        out["skips"] = _skips(result, wet, k_first)
        # the whole landing, every touchdown of it: from first contact to the end of the run
        out.update(_peaks(result, t >= t[k_first], "landing_peak_"))
        marks["touchdown"] = float(t[k_first])
        if out["skips"]:
            longest = max(out["skips"], key=lambda r: r["returns_s"] - r["leaves_s"])
            marks["back after longest skip"] = longest["returns_s"]
    else:
        out["first_water_contact_time_s"] = None if not len(idx_wet) else float(t[0])
        out["touchdown_time_s"] = None
    if len(idx_wet) and idx_wet[-1] + 1 < len(t) and wet[0]:
        k = int(idx_wet[-1] + 1)
        out["liftoff_time_s"] = float(t[k])
        out["liftoff_track_speed_mps"] = _at(result, k, "track_speed_mps")
        out["liftoff_h_cm_m"] = _at(result, k, "h_cm_m")
        marks["liftoff"] = float(t[k])
    else:
        out["liftoff_time_s"] = None
    if wet[0]:
        # a take-off's water run, from the start to the lift-off (or the end, if it stays on)
        end = out["liftoff_time_s"] if out["liftoff_time_s"] is not None else np.inf
        out.update(_peaks(result, t <= end, "takeoff_run_peak_"))
    out["ends_afloat"] = bool(wet[-1])
    return out, marks


def touchdown(result, scenario, trim_point):
    """``touchdown``: a carrier landing's touchdown point, sink rate, hook-to-ramp clearance,
    attitude and outcome (wire 1-4, bolter, ramp strike; boundary/carrier_env.py)."""
    from bmfcp.boundary.carrier_env import touchdown_summary
    return touchdown_summary(result, scenario, trim_point)


KINDS = {"water": water, "touchdown": touchdown}
