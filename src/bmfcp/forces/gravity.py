"""Uniform gravity (paper Eq. 10): weight m g along LTP down, resolved in body axes."""
from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from bmfcp.coords import matvec3
from bmfcp.forces.base import FlightCondition, Force, Wrench

STANDARD_GRAVITY = 9.80665  # m/s^2, CGPM 1901 / ISO 80000-3


class UniformGravity(Force):
    """Weight acting at the CM, so no moment.

    The paper writes (0, 0, -m g) with its own z sign; with the LTP z axis pointing down the
    weight is +m g along z_LTP.
    """

    g: float = eqx.field(converter=jnp.asarray, default=STANDARD_GRAVITY)

    def wrench(self, fc: FlightCondition) -> Wrench:
        w_ltp = jnp.stack([0.0, 0.0, fc.mass * self.g])
        # matvec3, written out: `@` is a dot kernel of its own
        return Wrench(matvec3(fc.R_b_from_ltp, w_ltp), jnp.zeros(3))
