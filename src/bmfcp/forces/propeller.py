"""Propeller thrust from shaft power by actuator-disk (Rankine-Froude momentum) theory.

A propeller of disk area A absorbing the shaft power P at axial speed V accelerates the air
through the disk by the induced velocity v_i. Momentum and energy give (e.g. McCormick,
*Aerodynamics, Aeronautics and Flight Mechanics*, 2nd ed. 1995, Sec. 6.2; Glauert, *The
Elements of Aerofoil and Airscrew Theory*, 1926, ch. XVI)

    T = 2 rho A v_i (V + v_i),        eta P = T (V + v_i)

where eta <= 1 lumps the losses that the ideal disk does not have (blade profile drag, swirl,
tip losses, blockage): it plays the part of the figure of merit at rest and of the ratio of the
real to the ideal propulsive efficiency in flight. With u = V + v_i the two equations give the
cubic u^2 (u - V) = eta P / (2 rho A), which has exactly one root u > V for V >= 0. Then

    T = eta P / u,      T(0) = (eta P)^(2/3) (2 rho A)^(1/3),      T -> eta P / V  (V >> v_i)

so the thrust is finite at rest and falls with speed as a real propeller's does, from the
static value to the familiar eta P / V. Shaft power follows the throttle and the air density:

    P = P_max (f_idle + throttle (1 - f_idle)) (rho / rho_0)^n

(n about 1 for a normally aspirated piston engine: power ~ density, Gagg & Ferrar's rule is
n = 1.13 sigma - 0.13; n = 1 is the usual simplification). ``count`` identical propellers act at
``position_m`` (their thrust centroid), along body x turned by the installation angle (nose-up
positive, thrust tilted up), so

    F_b = count T (cos e, 0, -sin e),   M_b = r x F_b.

V is the axial component of the air-relative velocity (body x), floored at 0 (taxiing backward
is outside the model). The cubic is solved by Newton's method from above (the cubic is convex
there, so the iteration decreases monotonically to the root); 30 fixed iterations reach machine
precision for every speed and power of interest and keep the force differentiable.
"""
from __future__ import annotations

import math
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp

from bmfcp.forces.base import FlightCondition, Force, Wrench
from bmfcp.forces.propulsion import RHO_SL, thrust_wrench
from bmfcp.params.errors import InputError
from bmfcp.params import ranges


def disk_velocity(V, c, iterations: int = 30):
    """The root u > V of u^2 (u - V) = c (c > 0): the air speed through an actuator disk."""
    V = jnp.maximum(V, 0.0)
    u0 = V + jnp.cbrt(c)          # f(u0) = k((V+k)^2 - k^2) >= 0 with k = c^(1/3): at or above the root

    def step(u, _):
        f = u * u * (u - V) - c
        df = 3.0 * u * u - 2.0 * V * u
        return u - f / df, None

    u, _ = jax.lax.scan(step, u0, None, length=iterations)
    return u


def actuator_disk_thrust(power_w, V, rho, disk_area_m2, efficiency):
    """Thrust [N] of one propeller absorbing ``power_w`` at axial speed ``V`` (momentum theory)."""
    c = efficiency * power_w / (2.0 * rho * disk_area_m2)
    u = disk_velocity(V, c)
    return efficiency * power_w / u


class PropellerEngine(Force):
    """Piston engine(s) and propeller(s): shaft power to thrust by momentum theory (module doc)."""

    power_max_w: jnp.ndarray = eqx.field(converter=jnp.asarray)          # per engine, throttle 1, sea level
    diameter_m: jnp.ndarray = eqx.field(converter=jnp.asarray)
    efficiency: jnp.ndarray = eqx.field(converter=jnp.asarray, default=0.8)
    idle_fraction: jnp.ndarray = eqx.field(converter=jnp.asarray, default=0.05)
    lapse_exponent: jnp.ndarray = eqx.field(converter=jnp.asarray, default=1.0)
    count: jnp.ndarray = eqx.field(converter=jnp.asarray, default=1.0)
    r_eng_b: jnp.ndarray = eqx.field(converter=lambda v: jnp.asarray(v, dtype=float), default=(0.0, 0.0, 0.0))
    installation_angle: jnp.ndarray = eqx.field(converter=jnp.asarray, default=0.0)   # rad
    throttle_control: str = eqx.field(static=True, default="throttle")
    label: str = eqx.field(static=True, default="engine")

    def control_inputs(self) -> tuple[str, ...]:
        return (self.throttle_control,)

    def control_axes(self) -> dict[str, str]:
        return {self.throttle_control: "thrust"}

    def shaft_power(self, fc: FlightCondition):
        tau = fc.controls[self.throttle_control]
        sigma = fc.density / RHO_SL
        return self.power_max_w * (self.idle_fraction + tau * (1.0 - self.idle_fraction)) * sigma ** self.lapse_exponent

    def thrust(self, fc: FlightCondition):
        """Total thrust of all ``count`` propellers [N]."""
        area = 0.25 * jnp.pi * self.diameter_m ** 2
        V = fc.v_air_b[0]
        return self.count * actuator_disk_thrust(self.shaft_power(fc), V, fc.density, area, self.efficiency)

    def wrench(self, fc: FlightCondition) -> Wrench:
        return thrust_wrench(self.thrust(fc), self.installation_angle, self.r_eng_b)

    def outputs(self, fc, x):
        return {f"{self.label}_thrust_n": self.thrust(fc), f"{self.label}_power_w": self.count * self.shaft_power(fc)}


def build_propeller(t, base: Path) -> Force:
    """Builder for ``type = "engine_propeller"`` tables (register it in ``FORCE_TYPES``).

    Keys: ``power_max_w`` (shaft power of one engine at throttle 1, sea level), ``diameter_m``,
    ``efficiency`` [0.8] (0.3..1), ``idle_fraction`` [0.05], ``lapse_exponent`` [1.0], ``count``
    [1] (identical engines acting at ``position_m``), ``position_m`` [0, 0, 0],
    ``installation_angle_deg`` [0], ``throttle_control`` ["throttle"] (the name of the control
    input the engines read: the aircraft's mixer gives it its value, ``[controls.<name>] drives``;
    four engines on four throttles read ``throttle_1`` .. ``throttle_4``), ``label``."""
    name = t.string("throttle_control", default="throttle")
    if not name.isidentifier():
        raise InputError("a control input name is a word of letters, digits and _", file=t.file,
                         field=t._field("throttle_control"), value=name, allowed="e.g. throttle, throttle_1")
    return PropellerEngine(
        power_max_w=t.number("power_max_w", min_exclusive=0.0, range=ranges.POWER_W),
        diameter_m=t.number("diameter_m", max=10.0, range=ranges.LENGTH_M),
        efficiency=t.number("efficiency", default=0.8, range=ranges.PROPELLER_EFFICIENCY),
        idle_fraction=t.number("idle_fraction", default=0.05, range=ranges.IDLE_FRACTION),
        lapse_exponent=t.number("lapse_exponent", default=1.0, range=ranges.LAPSE_EXPONENT),
        count=t.number("count", default=1.0, range=ranges.ENGINE_COUNT),
        r_eng_b=t.vector("position_m", default=[0.0, 0.0, 0.0], range=ranges.BODY_POSITION_M),
        installation_angle=math.radians(t.number("installation_angle_deg", default=0.0,
                                                 range=ranges.INSTALLATION_ANGLE_DEG)),
        throttle_control=name,
        label=t.string("label", default="engine") or "engine",
    )
