"""Aerodynamic and flight-path frames (paper Eq. 3-6)."""
from __future__ import annotations

import jax.numpy as jnp

from bmfcp.coords.rotations import rot_y, rot_z


def alpha_beta_from_velocity(v_air_b):
    """Angle of attack and sideslip [rad] from the air-relative velocity in body axes (Eq. 4).

    alpha = atan2(w, u), beta = asin(v / |v_a|). ``atan2`` keeps alpha right for u < 0 (a tail
    slide or the brick tumbling). A tiny floor on |v_a| keeps beta finite at rest.
    """
    u, v, w = v_air_b[0], v_air_b[1], v_air_b[2]
    V2 = u * u + v * v + w * w
    # at rest (|v_a| < 1 um/s) alpha = beta = 0; the double `where` keeps the derivatives finite
    # there (a trim at rest differentiates through this point)
    still = V2 < 1e-12
    us, vs, ws = jnp.where(still, 1.0, u), jnp.where(still, 0.0, v), jnp.where(still, 0.0, w)
    Vs = jnp.sqrt(jnp.where(still, 1.0, V2))
    alpha = jnp.where(still, 0.0, jnp.arctan2(ws, us))
    beta = jnp.where(still, 0.0, jnp.arcsin(jnp.clip(vs / Vs, -1.0, 1.0)))
    return alpha, beta


def speed(v):
    """|v| with a finite derivative at v = 0 (where it is 0)."""
    v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]  # written out: jnp.sum is a reduce kernel
    still = v2 < 1e-24
    return jnp.where(still, 0.0, jnp.sqrt(jnp.where(still, 1.0, v2)))


def gamma_chi_from_velocity(v_ltp):
    """Flight-path (track inclination) angle gamma and track azimuth chi [rad] (Eq. 6)."""
    vn, ve, vd = v_ltp[0], v_ltp[1], v_ltp[2]
    V = jnp.sqrt(vn * vn + ve * ve + vd * vd)
    gamma = jnp.arcsin(jnp.clip(-vd / jnp.maximum(V, 1e-12), -1.0, 1.0))
    chi = jnp.arctan2(ve, vn)
    return gamma, chi


def R_wind_from_body(alpha, beta):
    """``R_a_from_b``: body to aerodynamic (wind) frame, Eq. 3: R_z(beta) R_y(-alpha).

    The x axis of the result lies along the air-relative velocity.
    """
    ca, sa, cb, sb = jnp.cos(alpha), jnp.sin(alpha), jnp.cos(beta), jnp.sin(beta)
    # the product written out (two matrix products would be dot kernels of their own)
    return jnp.stack([jnp.stack([cb * ca, sb, cb * sa]),
                      jnp.stack([-sb * ca, cb, -sb * sa]),
                      jnp.stack([-sa, 0.0 * ca, ca])])


def R_path_from_ltp(gamma, chi):
    """``R_k_from_ltp``: LTP to flight-path frame, Eq. 5: R_y(gamma) R_z(chi)."""
    return rot_y(gamma) @ rot_z(chi)


def velocity_body_from_air_data(V, alpha, beta):
    """Body-axis velocity with magnitude V at angle of attack alpha and sideslip beta."""
    return V * jnp.stack([jnp.cos(alpha) * jnp.cos(beta), jnp.sin(beta), jnp.sin(alpha) * jnp.cos(beta)])
