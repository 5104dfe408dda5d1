"""NESC atmospheric check cases 11 to 16 (NASA/TM-2015-218675): the F-16 with its DAVE-ML
autopilots over the WGS-84 rotating Earth (scenarios nesc-11 .. nesc-16, docs/nesc_f16_cases.md).

No reference time histories of these cases are in shared/ (only cases 1-10), so each run is
checked against what the case's definition (Initial_Conditions.xlsx, sheet Atmos, columns
O..W) and the F16_package README say it shows, with bounds derived from the physics or from the
autopilot files' own gains (each assertion says which). Every scenario is flown once; each
starts from the sheet's own state (``[initial] trim = "longitudinal"``), which the last tests
check against the sheet's text dump, read here.
"""
import math
import re
from pathlib import Path

import numpy as np
import pytest

import bmfcp  # noqa: F401  (float64)
from bmfcp.boundary import api
from bmfcp.boundary.runner import run_scenario
from bmfcp.boundary.scenario import initial_condition, load_scenario, load_scenario_aircraft
from bmfcp.params.errors import InputError

FT, KT, NMI = 0.3048, 1852.0 / 3600.0, 1852.0
G = 9.80665
OMEGA_E = 7.292115e-5                    # WGS-84 Earth rotation [rad/s]
#: a trim's unbalanced acceleration this small (0.1 % g) or smaller is a good trim
TRIM_RESIDUAL_MPS2 = 1e-2


def phugoid_bound_m(speed_mps):
    """The largest height swing an unbalanced vertical acceleration of TRIM_RESIDUAL_MPS2
    excites in the phugoid: a / w_p^2, w_p = sqrt(2) g / V (Lanchester)."""
    w = math.sqrt(2.0) * G / speed_mps
    return TRIM_RESIDUAL_MPS2 / w ** 2


_RUNS: dict = {}


def run(name):
    if name not in _RUNS:
        r, extra = run_scenario(name, write=False, progress=None)
        _RUNS[name] = (r.channels, extra, r)
    return _RUNS[name]


@pytest.fixture(scope="module", autouse=True)
def _forget():
    yield
    _RUNS.clear()


def _deg(x):
    return np.degrees(np.asarray(x))


# ---------------------------------------------------------------------------------------------
# 11, 12: trimmed straight and level, unaugmented
# ---------------------------------------------------------------------------------------------

def test_case_11_trim_holds_over_kffa():
    """Column O: 10,013 ft over KFFA (36.0191667 N, 75.6744444 W), V_N = V_E = 400 ft/s,
    heading 45 deg, SAS off, 180 s: 'Test of trim solution'."""
    c, extra, r = run("nesc-11")
    assert c["airspeed_mps"][0] / FT == pytest.approx(400.0 * math.sqrt(2.0), abs=1e-9)    # still air
    assert extra["trim"]["mode"] == "longitudinal"
    # README Table 11 pitch 2.6538 deg comes from a constant 32.174 ft/s^2; the sheet's J2
    # gravitation less the spin's centripetal part is 0.38 % lighter here (9.770 m/s^2), which
    # lowers the trim alpha by about 0.015 deg: within 0.03 deg
    assert _deg(c["theta_rad"][0]) == pytest.approx(2.6538, abs=0.03)
    # SAS and autopilot off: the file gives back its trimmed stick and throttle, the
    # longitudinal controls never move; the trim is longitudinal (README: elevator, throttle,
    # pitch), so aileron and rudder are 0 throughout, and the file, which has no lateral trim
    # inputs, keeps them there
    for k in ("elevator_rad", "throttle"):
        assert np.max(np.abs(c[k] - c[k][0])) < 1e-12
    for k in ("aileron_rad", "rudder_rad"):
        assert np.all(c[k] == 0.0)
    assert np.max(np.abs(c["altitude_m"] - c["altitude_m"][0])) < phugoid_bound_m(172.42)
    assert np.max(np.abs(c["airspeed_mps"] - c["airspeed_mps"][0])) < G * phugoid_bound_m(172.42) / 172.42
    assert np.max(np.abs(_deg(c["phi_rad"]))) < 0.5
    assert 0.0 < _heading_change_deg(c) < _side_force_turn_deg(36.0191667, 121.92, 180.0)


def _side_force_turn_deg(lat_deg, v_east, duration):
    """The most the heading can turn [deg] under the side force the wings-level start leaves
    unbalanced: it holds its heading relative to the local frame (body rates relative to it 0),
    which turns relative to the great circle at v_E tan(lat) / R, and the Coriolis force
    2 Omega sin(lat) V pushes right; the two together turn the track right at most at
    v_E tan(lat) / R + 2 Omega sin(lat), over the whole run (R: the Earth's 6.39e6 m)."""
    lat = math.radians(lat_deg)
    return math.degrees((v_east * math.tan(lat) / 6.39e6 + 2 * OMEGA_E * math.sin(lat)) * duration)


def _heading_change_deg(c):
    return float(_deg(c["psi_rad"][-1] - c["psi_rad"][0]))


def test_case_12_supersonic_trim_beyond_the_models_data():
    """Column P: 30,013 ft, 2,000 ft/s (Mach 2.0), SAS off, 180 s. The NESC F-16 is subsonic
    (README: 'Flight envelope is limited to the vicinity of 10,000 ft MSL and 287.8 KEAS'):
    the engine's tables stop at Mach 1 and are held there, which the run reports; its aero
    tables have no Mach input."""
    c, extra, r = run("nesc-12")
    assert extra["trim"]["converged"]
    # the atmosphere there, from the U.S. Standard Atmosphere 1976's own definition: geopotential
    # height H = r0 z / (r0 + z) (r0 = 6,356,766 m), T = 288.15 K - 6.5 K/km H below 11 km, the
    # speed of sound sqrt(gamma R* T / M0) (gamma 1.4, R* = 8.31432 J/(mol K), M0 = 28.9644 g/mol)
    z = 30013.0 * FT
    T = 288.15 - 6.5e-3 * (6356766.0 * z / (6356766.0 + z))
    a = math.sqrt(1.4 * 8.31432 / 28.9644e-3 * T)
    assert c["speed_of_sound_mps"][0] == pytest.approx(a, rel=1e-6)
    assert c["mach"][0] == pytest.approx(2000.0 * FT / a, rel=1e-6)          # Mach 2.0105
    # the engine's tables end at Mach 1 and are held there (DAVE-ML's extrapolate="neither",
    # tests/test_daveml.py), which the run reports
    assert "engine: mach" in r.message and "outside the data's 0..1" in r.message
    # 'Test of trim solution': the trimmed F-16 holds its height within the comparison's 1 ft
    # altitude floor (issue 26: SIM04 and SIM05 hold within 1 ft; the great-circle trim, which
    # left out the pitch damping of the Earth's curve, drifted 32 ft: docs/nesc_f16_cases.md)
    assert np.max(np.abs(c["altitude_m"] - c["altitude_m"][0])) < 1.0 * FT
    for k in ("elevator_rad", "throttle"):
        assert np.max(np.abs(c[k] - c[k][0])) < 1e-12
    assert 0.0 < _heading_change_deg(c) < _side_force_turn_deg(36.0191667, 1414.2135623730949 * FT, 180.0)


# ---------------------------------------------------------------------------------------------
# 13.1 .. 13.4: the F16_control.dml autopilot
# ---------------------------------------------------------------------------------------------
# The law is Type 0 (README, "A note on initial closed-loop responses": no integrators, "a
# small steady offset once steady-state behavior is achieved a few seconds after"). Bounds: 10 ft
# of altitude (0.5 deg of pitch through the file's -0.05 deg/ft), 1 kt (the file's throttle gain
# is 0.997 per kt: 1 kt is the throttle's whole travel), 1 deg of track (0.1 of the 10 deg of
# bank per deg of track error the file commands), 10 s after the command.

def test_case_13p1_altitude_step():
    """Column Q: at t = 5 s command 100 ft more; 20 s."""
    c, _, _ = run("nesc-13p1")
    t, h = c["time_s"], c["altitude_m"] / FT
    cmd = c["ap_altitudeMslCommand_m"] / FT
    assert np.all(cmd[t < 5.0 - 1e-9] == pytest.approx(10013.0, abs=1e-6))
    assert np.all(cmd[t >= 5.0] == pytest.approx(10113.0, abs=1e-6))
    assert np.max(np.abs(h[t < 5.0] - 10013.0)) < 1.0           # trimmed: holds before the step
    assert np.max(np.abs(h[t >= 15.0] - 10113.0)) < 10.0
    eas = c["equivalent_airspeed_mps"] / KT
    assert np.max(np.abs(eas[t >= 15.0] - eas[0])) < 1.0       # the speed loop holds the trim's


def test_case_13p2_speed_step():
    """Column R: at t = 5 s command 5 kt less equivalent airspeed; 20 s."""
    c, _, _ = run("nesc-13p2")
    t, eas = c["time_s"], c["equivalent_airspeed_mps"] / KT
    cmd = c["ap_equivalentAirspeedCommand_mps"] / KT
    assert cmd[-1] == pytest.approx(eas[0] - 5.0, abs=1e-9)
    assert np.max(np.abs(eas[t >= 15.0] - cmd[t >= 15.0])) < 1.0
    assert np.max(np.abs(c["altitude_m"] / FT - 10013.0)) < 10.0


def test_case_13p3_heading_step():
    """Column S: at t = 15 s command 15 deg right; 30 s; the lateral deviation held at 0."""
    c, _, _ = run("nesc-13p3")
    t = c["time_s"]
    chi_est = _deg(c["psi_rad"] + c["beta_rad"])               # the file's track estimate
    assert np.max(np.abs(chi_est[t < 15.0] - 45.0)) < 0.1
    assert np.max(np.abs(chi_est[t >= 25.0] - 60.0)) < 1.0
    assert np.max(_deg(c["phi_rad"])) > 20.0                   # a right turn (the file banks up to 30 deg)
    assert abs(_deg(c["phi_rad"][-1])) < 2.0
    assert np.max(np.abs(c["altitude_m"] / FT - 10013.0)) < 10.0


def test_case_13p4_lateral_sidestep():
    """Column T: at t = 20 s a 2,000 ft lateral course offset; 60 s. README: the F-16 'banks
    right to a new intercept heading, then gradually returns to the original heading to follow
    the new ground track, 2,000 ft to the right of and parallel with the original one'."""
    c, _, _ = run("nesc-13p4")
    t = c["time_s"]
    xt = c["cross_track_m"] / FT                               # from the moved line, + right
    assert abs(xt[np.searchsorted(t, 20.0)] + 2000.0) < 5.0    # the step: 2,000 ft left of the new line
    assert np.max(_deg(c["phi_rad"][(t > 20.0) & (t < 25.0)])) > 20.0   # banks right
    assert abs(xt[-1]) < 100.0                                 # on the new line (5 % of the step)
    assert abs(_deg(c["chi_rad"][-1]) - 45.0) < 1.0            # parallel to the old one


# ---------------------------------------------------------------------------------------------
# 15, 16: the F16_gnc.dml circumnavigator, 3 nmi counter-clockwise circles
# ---------------------------------------------------------------------------------------------
# The file measures its distance with 60 nmi per degree (deg_to_ft = 60 x 6,076.12 ft): its
# 'lateralDeviation' is that distance less 3 nmi. A circle centred on the target keeps it
# constant; the Type-0 law holds the circle's bank (atan(V^2 / g R) = 28 deg) through a standing
# offset outside it: 0.1 deg of bank per ft of offset plus the turn's heading offset, a few
# hundred feet, less than 600 ft (the 30 deg bank limit at a zero heading offset needs 300 ft,
# and the heading offset of a coordinated circle is under 3 deg = 300 ft). README: 'These
# circles take approximately 3.5 minutes at 10,000 ft and 287 KEAS' (+-10 %).
CAPTURED_S = 60.0


def _circle_checks(c, angle_deg):
    t = c["time_s"]
    late = t >= CAPTURED_S
    dev = c["ap_lateralDeviation_m"][late] / FT
    assert 0.0 < np.min(dev) and np.max(dev) < 600.0
    ang = np.unwrap(np.radians(angle_deg[late]))
    rate = np.polyfit(t[late], ang, 1)[0]
    assert rate > 0.0                                          # counter-clockwise, seen from above
    assert 2 * math.pi / rate / 60.0 == pytest.approx(3.5, rel=0.10)
    assert np.max(np.abs(c["altitude_m"] / FT - 10000.0)) < 10.0
    eas = c["equivalent_airspeed_mps"] / KT
    assert np.max(np.abs(eas - eas[0])) < 1.0
    return dev


def test_case_15_circles_the_north_pole():
    """Column V: 89.95 N, 45 W, 10,000 ft, V_E = 563.643 ft/s, heading east; autopilot engaged
    at the first step; 180 s."""
    c, _, _ = run("nesc-15")
    assert _deg(c["latitude_rad"][0]) == pytest.approx(89.95, abs=1e-9)
    dev = _circle_checks(c, _deg(c["longitude_rad"]))          # about the pole: longitude grows eastward
    assert np.ptp(dev) < 10.0                                  # a circle centred on the pole (to 10 ft)
    assert np.min(_deg(c["latitude_rad"])) > 89.94


def test_case_16_circles_the_equator_dateline_intersection():
    """Column W: 0 N, 179.95 W, 10,000 ft, V_N = 563.643 ft/s, heading north; autopilot engaged
    at the first step; 180 s. The circle crosses the date line and the equator."""
    c, _, _ = run("nesc-16")
    lat, lon = _deg(c["latitude_rad"]), _deg(c["longitude_rad"])
    east_of_idl = np.where(lon > 0.0, lon - 180.0, lon + 180.0)     # degrees east of the date line
    assert np.min(lat) < 0.0 < np.max(lat) and np.min(east_of_idl) < 0.0 < np.max(east_of_idl)
    dev = _circle_checks(c, np.degrees(np.arctan2(lat, east_of_idl * np.cos(np.radians(lat)))))
    # the file's flat approximation of the target's neighbourhood bends the circle a little:
    # the offset stays within 100 ft of its mean
    assert np.ptp(dev) < 100.0


# ---------------------------------------------------------------------------------------------
# the start: the sheet's own state (Initial_Conditions.xlsx, sheet Atmos, read from its dump)
# ---------------------------------------------------------------------------------------------
SHEET = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "nesc" / "Initial_Conditions_dump.txt"
needs_sheet = pytest.mark.skipif(not SHEET.is_file(), reason=f"the NESC case table's dump not found at {SHEET}")
#: scenario -> the sheet's case label (its header row: E:1 .. W:16)
CASES = {"nesc-11": "11", "nesc-12": "12", "nesc-13p1": "13.1", "nesc-13p2": "13.2", "nesc-13p3": "13.3",
         "nesc-13p4": "13.4", "nesc-15": "15", "nesc-16": "16"}


def _atmos_sheet() -> dict:
    """{(section, row): {case label: the number's text as printed}} of the dump's Atmos sheet
    (sheet1). A row is ``A:<symbol> | B:<name> | C:<unit> | E:<case 1> | ...``; a line with only
    an A cell opens a section ('ECEF Geodetic coordinates', 'Earth-relative velocity in NED
    frame', 'Rates w.r.t. local frame in body axis')."""
    text = SHEET.read_text().split("===== xl/worksheets/sheet2.xml")[0]
    rows, section, cases = {}, None, None
    for line in text.splitlines():
        cells = dict(c.split(":", 1) for c in re.split(r" \| (?=[A-Z]{1,2}:)", line.strip()) if ":" in c)
        if cells.get("A") == "Initial conditions":
            cases = {col: v for col, v in cells.items() if col not in "ABCD"}
        elif "A" in cells and "B" not in cells:
            section = cells["A"].strip()
        elif "B" in cells and cases is not None:
            rows[(section, cells["B"].strip())] = {cases[col]: v.strip() for col, v in cells.items() if col in cases}
    return rows


# What "the sheet's number" allows: each printed number is the definition (400 is 400 ft/s, not
# 399.5..400.5; 1414.2135623730949 is the double nearest 2,000/sqrt(2)), so the start must equal
# it to the round-off of carrying the state through the ECI frame and back (float64, 2.2e-16
# relative, on an ECI position of 6.4e6 m and velocity of 500 m/s): 1e-9 ft/s, 1e-6 ft of height,
# 1e-12 deg of latitude and longitude (0.1 um), 1e-9 deg of attitude, 1e-12 deg/s of rate.
START_CHECKS = (  # (section, row, channel, channel -> the sheet's unit, tolerance)
    ("ECEF Geodetic coordinates", "Latitude", "latitude_rad", np.degrees, 1e-12),
    ("ECEF Geodetic coordinates", "Longitude", "longitude_rad", np.degrees, 1e-12),
    ("ECEF Geodetic coordinates", "Altitude MSL", "altitude_m", lambda x: x / FT, 1e-6),
    ("Earth-relative velocity in NED frame", "V_n", "v_north_mps", lambda x: x / FT, 1e-9),
    ("Earth-relative velocity in NED frame", "V_e", "v_east_mps", lambda x: x / FT, 1e-9),
    ("Earth-relative velocity in NED frame", "V_d", "v_down_mps", lambda x: x / FT, 1e-9),
    ("ECEF Geodetic coordinates", "Euler roll angle", "phi_rad", np.degrees, 1e-9),
    ("ECEF Geodetic coordinates", "Euler yaw angle", "psi_rad", np.degrees, 1e-9),
    ("Rates w.r.t. local frame in body axis", "Roll rate", "p_radps", np.degrees, 1e-12),
    ("Rates w.r.t. local frame in body axis", "Pitch rate", "q_radps", np.degrees, 1e-12),
    ("Rates w.r.t. local frame in body axis", "Yaw rate", "r_radps", np.degrees, 1e-12),
)


@needs_sheet
@pytest.mark.parametrize("name", list(CASES))
def test_each_case_starts_from_the_sheets_state(name):
    """Issue 26: at t = 0 each run is the sheet's state, every number the sheet gives: position,
    velocity relative to the Earth in NED, roll and yaw, body rates relative to the local frame.
    The sheet's pitch (0) is not a state the F-16 can hold: the README's trim solves the pitch
    attitude ('trimming for wings-level, horizontal, un-accelerated flight using elevator,
    throttle, and pitch attitude/angle of attack'), so theta is the trim's, and at zero
    flight-path angle the angle of attack equals it with no sideslip."""
    sheet = _atmos_sheet()
    c, extra, _ = run(name)
    case = CASES[name]
    for section, row, channel, conv, tol in START_CHECKS:
        want = float(sheet[(section, row)][case])
        got = float(conv(c[channel][0]))
        assert abs(got - want) <= tol, f"{name}: {row} = {got!r}, the sheet's {want!r} (+- {tol:g})"
    tr = extra["trim"]
    assert tr["mode"] == "longitudinal"
    assert _deg(c["theta_rad"][0]) == pytest.approx(tr["theta_deg"], abs=1e-9)
    assert _deg(c["alpha_rad"][0]) == pytest.approx(tr["theta_deg"], abs=1e-9)
    assert abs(_deg(c["beta_rad"][0])) < 1e-9
    # trimmed: the longitudinal accelerations of the round Earth's equations vanish at the start
    # (to Newton's tolerance, 1e-10); the great-circle trim left 2e-3 m/s^2 and 2.4e-4 rad/s^2
    # at case 12 (the pitch damping of the local frame's turn, docs/nesc_f16_cases.md)
    rates = tr["rates_of_change"]
    assert abs(rates["u_dot"]) < 1e-10 and abs(rates["w_dot"]) < 1e-10 and abs(rates["q_dot"]) < 1e-10


# ---------------------------------------------------------------------------------------------
# the longitudinal trim's fields: refused with the field named, before any trim
# ---------------------------------------------------------------------------------------------
_BASE = '''name = "longitudinal-trim-fields"
description = "bad fields"
aircraft = "f16_nesc_sim"
duration_s = 1.0
dt_s = 0.01

[environment]
earth = "wgs84"
latitude_deg = 36.0
longitude_deg = -75.0

[initial]
type = "trim"
'''


def _write_scenario(d: Path, initial: str) -> Path:
    p = d / "s.toml"
    p.write_text(_BASE + initial)
    return p


@pytest.fixture(scope="module")
def f16_round(tmp_path_factory):
    """The F-16 over the scenario's WGS-84 Earth (a good longitudinal-trim scenario's aircraft)."""
    path = _write_scenario(tmp_path_factory.mktemp("f16"),
                           'trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, 0.0]\n')
    return load_scenario_aircraft(load_scenario(path))


@pytest.mark.parametrize(("initial", "field", "words"), [
    ('trim = "sideways"\nspeed_mps = 100.0\n', "initial.trim", "unknown value"),
    ('velocity_ned_mps = [100.0, 0.0, 0.0]\n', "initial.velocity_ned_mps", "longitudinal trim"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, 0.0]\nspeed_mps = 100.0\n',
     "initial.velocity_ned_mps", "either"),
    ('trim = "longitudinal"\naltitude_m = 100.0\n', "initial.velocity_ned_mps", "either"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0]\n', "initial.velocity_ned_mps", "3 numbers"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, "x"]\n', "initial.velocity_ned_mps", "3 numbers"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, inf]\n', "initial.velocity_ned_mps", "finite"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [1e300, 0.0, 0.0]\n', "initial.velocity_ned_mps", "out of range"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [0.0, 0.0, 0.0]\n', "initial.velocity_ned_mps", "positive"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [0.0, 0.0, -50.0]\n', "initial.heading_deg", "vertical"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, 0.0]\ngamma_deg = 1.0\n', "initial.gamma_deg",
     "comes from velocity_ned_mps"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, 0.0]\nthrottle = 0.5\n', "initial.throttle",
     "solves the thrust"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, 0.0]\nhold = { rudder_deg = 1.0 }\n', "initial.hold",
     "solves the thrust"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, 0.0]\nheading_deg = 400.0\n', "initial.heading_deg",
     "out of range"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, 0.0]\naltitude_m = 1e7\n', "initial.altitude_m",
     "atmosphere"),
    ('trim = "longitudinal"\nspeed_mps = -5.0\n', "initial.speed_mps", "out of range"),
    ('trim = "longitudinal"\nvelocity_ned_mps = [100.0, 0.0, 0.0]\nbank_deg = 5.0\n', "initial.bank_deg",
     "unknown key"),
])
def test_longitudinal_trim_fields_are_checked_before_the_trim(tmp_path, f16_round, monkeypatch, initial, field,
                                                              words):
    """A bad field is an InputError naming the file and the field, raised before any trim (the
    trim's compiled program is replaced by one that fails the test)."""
    from bmfcp.motion import trim as trim_module

    def no_trim(*a, **k):
        raise AssertionError("the trim started")
    monkeypatch.setattr(trim_module.program_cache, "call", no_trim)
    monkeypatch.setattr(api, "trim", no_trim)
    path = _write_scenario(tmp_path, initial)
    with pytest.raises(InputError) as e:
        initial_condition(load_scenario(path), f16_round, api.trim)
    assert e.value.field == field and Path(e.value.file).resolve() == path.resolve(), str(e.value)
    assert words in str(e.value), str(e.value)


def test_longitudinal_trim_over_the_flat_earth_is_readme_table_11():
    """Over the flat Earth (f16_nesc_sim: the README's constant 32.174 ft/s^2) the longitudinal
    trim at Table 11's condition (565.6854 ft/s, 10,013 ft, level) is Table 11: pitch 2.6538 deg,
    tail -3.2410 deg, throttle 13.9019 %, to the bounds of tests/test_f16.py's flat trim (0.02 deg;
    5e-4 of throttle, 0.05 % of power); wings level, no sideslip, aileron and rudder 0."""
    from bmfcp.boundary.assembly import load_aircraft
    from bmfcp.motion.trim import trim_longitudinal
    ac = load_aircraft("f16_nesc_sim")
    tp = trim_longitudinal(ac, velocity_ned=[0.0, 565.6854 * FT, 0.0], altitude=10013.0 * FT)
    assert tp.converged and tp.mode == "longitudinal"
    assert math.degrees(tp.theta) == pytest.approx(2.6538, abs=0.02)
    assert tp.alpha == pytest.approx(tp.theta, abs=1e-12) and abs(tp.beta) < 1e-12
    assert math.degrees(tp.psi) == pytest.approx(90.0, abs=1e-12)          # the velocity's course
    assert math.degrees(tp.control("elevator")) == pytest.approx(-3.2410, abs=0.02)
    assert tp.control("throttle") == pytest.approx(0.139019, abs=5e-4)
    assert tp.control("aileron") == 0.0 and tp.control("rudder") == 0.0
    # symmetric flight over the flat Earth: the lateral accelerations vanish too
    for k in ("v_dot", "p_dot", "r_dot"):
        assert abs(tp.extra["rates_of_change"][k]) < 1e-9
