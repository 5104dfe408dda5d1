"""The ranges of the physical quantities bmfcp accepts: one table, used everywhere a value enters.

Every physical quantity a user gives (an aircraft or scenario file's field, a ``--set`` value, a
CLI option, a ``--disperse`` draw, an argument of the Python API) is checked against one of the
:class:`Range` objects below before any work, and refused with an :class:`InputError` naming the
file, the field, the value and the range, with its reason. The readers pass them to
:meth:`bmfcp.params.schema.Table.number` (``range=``); the CLI options, the batch dispersions and
the API's arguments call :meth:`Range.check` or :meth:`Range.contains` on the same objects, so a
value the CLI refuses the API refuses too, with the same words.

The bounds are wide: they say what no vehicle bmfcp can fly has, not what a typical aircraft has
(a limit is one to three orders of magnitude beyond the largest or smallest value that exists),
so they change no result a real file gives; what they stop is the typo and the fuzz value
(``1e300``, ``1e-300``, a negative mass) that would otherwise overflow deep inside a trim or a
run. Each range states its reason (``why``), which the error message repeats and
``docs/aircraft_files.md`` and ``docs/batch.md`` tabulate.

Altitudes are not here: their range is the atmosphere model's (``environment.atmosphere.
altitude_range``: -5 km .. 86 km for the U.S. Standard Atmosphere 1976), checked with the
aircraft (``motion.trim.check_altitude``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bmfcp.params.errors import InputError


@dataclass(frozen=True)
class Range:
    """A closed (or half-open) interval of a quantity in one unit, with the reason for it."""
    lo: float
    hi: float
    unit: str
    why: str
    lo_open: bool = False      # lo itself excluded (a mass > 0)
    symmetric: bool = False    # shown as |x| <= hi (lo == -hi)

    def contains(self, x):
        """True where ``x`` (a number or an array) lies in the range; False for NaN."""
        a = np.asarray(x, dtype=float)
        with np.errstate(invalid="ignore"):
            ok = (a > self.lo) if self.lo_open else (a >= self.lo)
            ok = ok & (a <= self.hi)
        return bool(ok) if ok.ndim == 0 else ok

    def bounds_text(self, name="x") -> str:
        u = f" {self.unit}" if self.unit and self.unit != "1" else ""
        if self.symmetric:
            return f"|{name}| <= {self.hi:g}{u}"
        if self.lo > 0.0:              # a positive quantity: say so first
            return f"{name} > 0, within {self.lo:g} .. {self.hi:g}{u}"
        return f"{self.lo:g} {'<' if self.lo_open else '<='} {name} <= {self.hi:g}{u}"

    def allowed(self, name="x") -> str:
        """What the error message says is allowed: the bounds, then the reason."""
        return f"{self.bounds_text(name)} ({self.why})"

    def scaled(self, factor: float, unit: str) -> "Range":
        """The same range in another unit (``factor`` > 0: the new unit per old unit), e.g. degrees
        to radians; the reason is kept."""
        return Range(self.lo * factor, self.hi * factor, unit, self.why, self.lo_open, self.symmetric)

    def check(self, value, *, file=None, field=None, name="x", shown=None) -> float:
        """``value`` (a number) as a float if it lies in the range, else an InputError naming
        ``file`` and ``field``; ``shown``: the value as the user gave it (e.g. in degrees)."""
        v = float(value)
        if not math.isfinite(v):
            raise InputError("must be finite", file=file, field=field, value=v if shown is None else shown,
                             allowed=self.allowed(name))
        if not self.contains(v):
            raise InputError("out of range", file=file, field=field, value=v if shown is None else shown,
                             allowed=self.allowed(name))
        return v


def _sym(hi, unit, why):
    return Range(-hi, hi, unit, why, symmetric=True)


# ----------------------------------------------------------------------------------------------
# the vehicle: mass properties, size, propulsion
# ----------------------------------------------------------------------------------------------

#: [kg]: from 10 mg, below the lightest machine that has flown (the RoboBee, 80 mg: Ma et al.,
#: Science 340, 2013) to 1e7 kg, over three times the Saturn V at lift-off (2.9e6 kg) and fifteen
#: times the heaviest aeroplane (An-225, 640 t)
MASS_KG = Range(1e-5, 1e7, "kg", "from 10 mg, below the lightest machine that has flown (80 mg), to 1e7 kg, over "
                "three times a Saturn V at lift-off and fifteen times the An-225")
#: a principal moment of inertia [kg m^2]: the MASS_KG bounds times the LENGTH_M bounds squared,
#: about (1e-5 kg x (0.3 mm)^2 .. 1e7 kg x (1 km)^2)
INERTIA_KGM2 = Range(1e-12, 1e13, "kg m^2", "a principal moment: the mass range times the size range squared "
                     "(10 mg at 0.3 mm .. 1e7 kg at 1 km)")
#: a product of inertia [kg m^2]: at most the largest principal moment
PRODUCT_OF_INERTIA_KGM2 = _sym(1e13, "kg m^2", "a product of inertia is smaller than the largest principal moment")
#: a reference (wing) area [m^2]: 1 mm^2 .. 1e4 m^2, ten times the largest wing that has flown
#: (Hughes H-4 Hercules, 1,062 m^2)
AREA_M2 = Range(1e-6, 1e4, "m^2", "1 mm^2 .. ten times the largest wing that has flown (Hughes H-4, 1,062 m^2)")
#: a size (span, chord, diameter) [m]: 1 mm .. 1 km, over eight times the widest span that has flown
#: (Stratolaunch, 117 m)
LENGTH_M = Range(1e-3, 1e3, "m", "1 mm .. 1 km, over eight times the widest span that has flown (Stratolaunch, "
                 "117 m)")
#: a body-axis position from the CM (a named point, an engine, a moment reference) [m], each
#: component: within the largest size LENGTH_M allows
BODY_POSITION_M = _sym(1e3, "m", "a point on the vehicle lies within its size (at most 1 km)")
#: a thrust [N]: 0 .. 1e8 N, three times the Saturn V's first stage (35 MN)
THRUST_N = Range(0.0, 1e8, "N", "0 .. three times the thrust of the Saturn V's first stage (35 MN)")
#: a shaft power [W]: 0 .. 1e8 W, nine times the most powerful turboprop (Kuznetsov NK-12, 11 MW)
POWER_W = Range(0.0, 1e8, "W", "0 .. nine times the most powerful turboprop (Kuznetsov NK-12, 11 MW)")
#: a dimensionless aerodynamic coefficient or derivative (per rad where it is one): the largest
#: magnitude in the built-in models is 68.6 (a term of the F-18's Cmq polynomial, Chakraborty et
#: al. 2011); 1000 is beyond any airframe's
COEFFICIENT = _sym(1e3, "1", "aerodynamic coefficients and derivatives are of order 1 to 100 (the largest of the "
                   "built-in models: 68.6)")
#: the CM (or a moment reference) along the MAC, a fraction of it from its leading edge: a point
#: within one chord ahead of the MAC's leading edge to one behind its trailing edge
MAC_FRACTION = Range(-1.0, 2.0, "1", "within one chord ahead of the MAC's leading edge to one behind its trailing "
                     "edge")
#: an engine's thrust lapse exponent (T ~ sigma^n): 0 (no lapse) .. 2; measured: n = 0.7 - 1.05
#: (turbojets and turbofans, NASA TM-4240 Fig. 4)
LAPSE_EXPONENT = Range(0.0, 2.0, "1", "thrust ~ sigma^n; measured n = 0.7 .. 1.05 (NASA TM-4240)")
#: a propeller's efficiency: 0.3 (a poor fixed-pitch propeller far off its design point) .. 1 (no loss)
PROPELLER_EFFICIENCY = Range(0.3, 1.0, "1", "a propeller's efficiency: 0.3 (poor, off design) .. 1 (no loss)")
#: an engine's idle power or thrust as a fraction of its maximum: 0 .. 0.5
IDLE_FRACTION = Range(0.0, 0.5, "1", "idle is a small fraction of the maximum, at most half")
#: the number of identical engines one force table stands for: 1 .. 16 (the most engines an
#: aircraft has flown with: 12 on the Dornier Do X, 10 on the B-36 with jets)
ENGINE_COUNT = Range(1.0, 16.0, "1", "1 .. 16 engines (the Do X flew with 12)")
#: an engine's installation angle [deg]: a thrust line within 45 deg of the body x axis
INSTALLATION_ANGLE_DEG = _sym(45.0, "deg", "a thrust line within 45 deg of the body x axis")

# ----------------------------------------------------------------------------------------------
# the controls
# ----------------------------------------------------------------------------------------------

#: an angle control's limits and default [deg]: within half a turn (an angle beyond +-180 deg is
#: the deflection of one within it: a limit of 370 deg is a typo)
CONTROL_ANGLE_DEG = _sym(180.0, "deg", "a deflection within half a turn; beyond it an angle repeats one within it")
#: a dimensionless setting's limits and default (a throttle, a flap or gear position): a fraction
#: of the control's travel, 0 .. 1 (idle .. full, up .. down) or -1 .. 1 (full reverse .. full
#: forward); the force models read it as such (the engine maps 0 .. 1 to idle .. maximum thrust)
CONTROL_SETTING = _sym(1.0, "1", "a setting is a fraction of the control's travel: 0 .. 1 (idle .. full) or -1 .. 1")
#: a mixer gain (``drives``) or a trim gain: the control's share in a force-model input, of order
#: 1 (0.5 for each half of a split elevator)
MIXER_GAIN = _sym(10.0, "1", "a control's share of a force-model input is of order 1 (0.5 for a split elevator)")

# ----------------------------------------------------------------------------------------------
# the environment
# ----------------------------------------------------------------------------------------------

#: the uniform gravity [m/s^2]: from Titan's 1.35 (where a rotorcraft, Dragonfly, is to fly) and
#: the Moon's 1.62 to Jupiter's 24.8 at its cloud tops, the largest of the planets'; Earth's is
#: 9.78 .. 9.83
GRAVITY_MPS2 = Range(1.0, 25.0, "m/s^2", "from below Titan's 1.35 and the Moon's 1.62 to Jupiter's 24.8, the largest "
                     "planet's; Earth's is 9.78 .. 9.83")
#: the temperature offset of the U.S. 1976 atmosphere [K]: the air ever measured lies within
#: about 80 K of the standard (-89 C at Vostok, 3,488 m: 81 K below the standard's -8 C there;
#: 57 C at sea level: 42 K above its 15 C)
DELTA_TEMPERATURE_K = _sym(80.0, "K", "the air ever measured lies within about 80 K of the standard atmosphere "
                           "(-89 C at Vostok, 3,488 m; 57 C at sea level)")
#: the water's density [kg/m^3]: fresh water (998) to ocean water (1,020 .. 1,030), with margin
WATER_DENSITY_KGM3 = Range(900.0, 1100.0, "kg/m^3", "fresh water 998 .. ocean water 1,020 - 1,030, with margin")

#: a round Earth's sphere radius [m]: the Earth's, between its polar (6,356.8 km) and equatorial
#: (6,378.1 km) radii, with margin (the NESC sphere: 6,371.007 km)
EARTH_RADIUS_M = Range(6.0e6, 6.6e6, "m", "the Earth's radius, polar 6,356.8 km .. equatorial 6,378.1 km, with margin")
#: the water depth under waves [m]: > 0, at most the deepest ocean (Challenger Deep, 10,935 m)
WATER_DEPTH_M = Range(0.0, 11000.0, "m", "> 0, at most the deepest ocean (Challenger Deep, 10,935 m)", lo_open=True)

# ----------------------------------------------------------------------------------------------
# the flight: speeds, rates, positions
# ----------------------------------------------------------------------------------------------

#: an airspeed or a velocity component [m/s]: below 4 km/s, over the fastest air-breathing flight
#: (X-43A, Mach 9.6, about 3.0 km/s) and about half of the orbital speed (7.9 km/s), beyond which
#: a flat Earth misses a quarter of the weight (V^2 / R) and continuum aerodynamics fails
SPEED_MPS = _sym(4000.0, "m/s", "above the fastest air-breathing flight (X-43A, about 3.0 km/s) and about half the "
                 "orbital speed (7.9 km/s)")
#: a trim speed [m/s]: > 0, at most SPEED_MPS's bound
TRIM_SPEED_MPS = Range(0.0, 4000.0, "m/s", SPEED_MPS.why, lo_open=True)
#: a body angular rate [deg/s]: ten turns a second, five times the fastest roll of an aerobatic
#: aircraft (about 400 - 700 deg/s); a tumbling body of the NESC cases turns at 10 - 30 deg/s
RATE_DPS = _sym(3600.0, "deg/s", "ten turns a second, five times the fastest roll of an aerobatic aircraft")
RATE_RADPS = RATE_DPS.scaled(math.pi / 180.0, "rad/s")
#: an airspeed [m/s] (a dispersed initial airspeed: 0 is at rest), at most SPEED_MPS's bound
AIRSPEED_MPS = Range(0.0, 4000.0, "m/s", SPEED_MPS.why)
#: a ship's speed [m/s]: 0 .. 25 (48.6 kt), above any carrier's (about 30 kt+: a bound against typos)
SHIP_SPEED_MPS = Range(0.0, 25.0, "m/s", "48.6 kt, above any carrier's speed")
#: the norm of a state's attitude quaternion: 1 (the models normalise it where they use it);
#: far from 1 (0, 1e300) it is no rotation, and its square overflows or divides by zero
QUATERNION_NORM = Range(0.5, 2.0, "1", "an attitude quaternion has norm 1")
#: a horizontal position of the local frame (north, east) [m]: within half the Earth's meridian
#: (20,004 km), the farthest any point of the Earth lies along its surface from the origin
POSITION_M = _sym(2.0e7, "m", "within half the Earth's meridian (20,004 km) of the origin")

#: the ranges of the batch parameters and dotted paths into the aircraft by their leaf's name
#: (SI, as the pytree holds them): ``simulate_batch(params=...)`` and ``--disperse`` check a
#: value as the file's would be. A leaf not named here has no declared physical range:
#: :func:`relative_range` gives the fallback rule.
LEAF_RANGES = {
    "mass": MASS_KG,
    "g": GRAVITY_MPS2,
    "wing_area": AREA_M2,
    "span": LENGTH_M,
    "chord": LENGTH_M,
    "diameter_m": LENGTH_M,
    "thrust_max_n": THRUST_N,
    "thrust_idle_n": THRUST_N,
    "power_max_w": POWER_W,
    "x_cg_mac": MAC_FRACTION,
    "x_mrc_mac": MAC_FRACTION,
    "delta_temperature": DELTA_TEMPERATURE_K,
    "density": WATER_DENSITY_KGM3,
    "lapse_exponent": LAPSE_EXPONENT,
    "efficiency": PROPELLER_EFFICIENCY,
    "idle_fraction": IDLE_FRACTION,
    "count": ENGINE_COUNT,
    "installation_angle": INSTALLATION_ANGLE_DEG.scaled(math.pi / 180.0, "rad"),
    "r_eng_b": BODY_POSITION_M,
    "r_thrust_b": BODY_POSITION_M,
    "r_ref_b": BODY_POSITION_M,
    "reference_point_b": BODY_POSITION_M,
    "points_b": BODY_POSITION_M,
    "speed_mps": SHIP_SPEED_MPS,          # the deck observer's carrier (boundary/carrier_env.py)
    "alpha_min_rad": CONTROL_ANGLE_DEG.scaled(math.pi / 180.0, "rad"),
    "alpha_max_rad": CONTROL_ANGLE_DEG.scaled(math.pi / 180.0, "rad"),
}
#: a leaf under a force model's ``coefficients`` (an aerodynamic coefficient, a derivative, a
#: polynomial term) not named in LEAF_RANGES has the range of a coefficient
COEFFICIENT_SUBTREE = "coefficients"

#: the factor by which a dispersed leaf without a declared range may differ from the aircraft's value
RELATIVE_FACTOR = 1e3


def relative_range(value: float) -> Range | None:
    """The fallback range of a leaf with no declared range (a hydrodynamic model's tuning factor,
    a coefficient table's entry): values of the aircraft's sign within a factor of
    :data:`RELATIVE_FACTOR` of its value (a change of sign turns a damping into a driving term;
    three orders of magnitude are beyond any uncertainty of a model parameter). ``None`` for a
    value of 0, which gives no scale: such a leaf cannot be dispersed."""
    v = float(value)
    if v == 0.0 or not math.isfinite(v):
        return None
    lo, hi = sorted((v / RELATIVE_FACTOR, v * RELATIVE_FACTOR))
    why = (f"no physical range is declared for this field: within a factor of {RELATIVE_FACTOR:g} of the "
           f"aircraft's value {v:g}, of the same sign")
    return Range(lo, hi, "", why)

