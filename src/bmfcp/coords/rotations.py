"""Rotations: elementary frame rotations, z-y-x Euler angles, quaternions, DCMs.

Convention: ``rot_z(a)`` is the *frame* rotation matrix that expresses a vector given in the
old frame in a frame rotated by ``a`` about z (a passive rotation), so for z-y-x Euler angles
``R_b_from_ltp = rot_x(phi) @ rot_y(theta) @ rot_z(psi)``.
"""
from __future__ import annotations

import jax.numpy as jnp


def rot_x(a):
    """Frame rotation by angle ``a`` [rad] about x."""
    c, s = jnp.cos(a), jnp.sin(a)
    o, z = jnp.ones_like(a), jnp.zeros_like(a)
    return jnp.array([[o, z, z], [z, c, s], [z, -s, c]])


def rot_y(a):
    """Frame rotation by angle ``a`` [rad] about y."""
    c, s = jnp.cos(a), jnp.sin(a)
    o, z = jnp.ones_like(a), jnp.zeros_like(a)
    return jnp.array([[c, z, -s], [z, o, z], [s, z, c]])


def rot_z(a):
    """Frame rotation by angle ``a`` [rad] about z."""
    c, s = jnp.cos(a), jnp.sin(a)
    o, z = jnp.ones_like(a), jnp.zeros_like(a)
    return jnp.array([[c, s, z], [-s, c, z], [z, z, o]])


def matvec3(M, v):
    """``M @ v`` for a 3x3 matrix, written out: XLA fuses it with its neighbours instead of
    launching a small dot kernel (a flight step has a dozen of them)."""
    return jnp.stack([M[i, 0] * v[0] + M[i, 1] * v[1] + M[i, 2] * v[2] for i in range(3)])


def mat_t_vec3(M, v):
    """``M.T @ v`` for a 3x3 matrix, written out."""
    return jnp.stack([M[0, i] * v[0] + M[1, i] * v[1] + M[2, i] * v[2] for i in range(3)])


def cross3(a, b):
    """``a x b``, written out."""
    return jnp.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def solve3(J, b):
    """``J^-1 b`` for a 3x3 matrix by cofactors (Cramer's rule): elementwise, no LU loop; exact
    for the well-conditioned inertia tensors it serves."""
    a, bb, c = J[0, 0], J[0, 1], J[0, 2]
    d, e, f = J[1, 0], J[1, 1], J[1, 2]
    g, h, i = J[2, 0], J[2, 1], J[2, 2]
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * A + bb * B + c * C
    x0 = A * b[0] + (c * h - bb * i) * b[1] + (bb * f - c * e) * b[2]
    x1 = B * b[0] + (a * i - c * g) * b[1] + (c * d - a * f) * b[2]
    x2 = C * b[0] + (bb * g - a * h) * b[1] + (a * e - bb * d) * b[2]
    return jnp.stack([x0, x1, x2]) / det


def skew(v):
    """Cross-product matrix: ``skew(a) @ b == cross(a, b)``."""
    return jnp.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def dcm_from_euler(phi, theta, psi):
    """``R_b_from_ltp`` from z-y-x Euler angles (psi about z, then theta about y, then phi about x)."""
    return rot_x(phi) @ rot_y(theta) @ rot_z(psi)


def euler_from_dcm(R):
    """z-y-x Euler angles ``(phi, theta, psi)`` of ``R_b_from_ltp``; theta in [-pi/2, pi/2]."""
    phi = jnp.arctan2(R[1, 2], R[2, 2])
    theta = -jnp.arcsin(jnp.clip(R[0, 2], -1.0, 1.0))
    psi = jnp.arctan2(R[0, 1], R[0, 0])
    return jnp.stack([phi, theta, psi])


def quat_from_euler(phi, theta, psi):
    """Scalar-first unit quaternion of the body-from-LTP rotation (z-y-x Euler angles)."""
    cf, sf = jnp.cos(phi / 2), jnp.sin(phi / 2)
    ct, st = jnp.cos(theta / 2), jnp.sin(theta / 2)
    cp, sp = jnp.cos(psi / 2), jnp.sin(psi / 2)
    return jnp.stack([
        cf * ct * cp + sf * st * sp,
        sf * ct * cp - cf * st * sp,
        cf * st * cp + sf * ct * sp,
        cf * ct * sp - sf * st * cp,
    ])


def dcm_from_quat(q):
    """``R_b_from_ltp`` from a scalar-first quaternion (normalised here)."""
    q = quat_normalize(q)
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    return jnp.array([
        [q0*q0 + q1*q1 - q2*q2 - q3*q3, 2*(q1*q2 + q0*q3), 2*(q1*q3 - q0*q2)],
        [2*(q1*q2 - q0*q3), q0*q0 - q1*q1 + q2*q2 - q3*q3, 2*(q2*q3 + q0*q1)],
        [2*(q1*q3 + q0*q2), 2*(q2*q3 - q0*q1), q0*q0 - q1*q1 - q2*q2 + q3*q3],
    ])


def euler_from_quat(q):
    """z-y-x Euler angles ``(phi, theta, psi)`` from a scalar-first quaternion."""
    return euler_from_dcm(dcm_from_quat(q))


def quat_from_dcm(R):
    """Scalar-first quaternion (q0 >= 0) of ``R_b_from_ltp``, by Shepperd's method.

    The branch with the largest diagonal term is taken so the result is accurate for every
    rotation; ``jnp.where`` keeps it traceable.
    """
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    cands = jnp.stack([tr, R[0, 0], R[1, 1], R[2, 2]])
    k = jnp.argmax(cands)

    def from0():
        s = 2.0 * jnp.sqrt(jnp.maximum(1.0 + tr, 1e-300))
        return jnp.stack([0.25 * s, (R[1, 2] - R[2, 1]) / s, (R[2, 0] - R[0, 2]) / s, (R[0, 1] - R[1, 0]) / s])

    def from1():
        s = 2.0 * jnp.sqrt(jnp.maximum(1.0 + R[0, 0] - R[1, 1] - R[2, 2], 1e-300))
        return jnp.stack([(R[1, 2] - R[2, 1]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])

    def from2():
        s = 2.0 * jnp.sqrt(jnp.maximum(1.0 - R[0, 0] + R[1, 1] - R[2, 2], 1e-300))
        return jnp.stack([(R[2, 0] - R[0, 2]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])

    def from3():
        s = 2.0 * jnp.sqrt(jnp.maximum(1.0 - R[0, 0] - R[1, 1] + R[2, 2], 1e-300))
        return jnp.stack([(R[0, 1] - R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])

    allq = jnp.stack([from0(), from1(), from2(), from3()])
    q = allq[k]
    return q * jnp.where(q[0] < 0, -1.0, 1.0)


def quat_normalize(q):
    # the squared norm written out: jnp.sum would be a reduce kernel of its own
    return q / jnp.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])


def quat_derivative(q, omega_b, gain=0.0):
    """dq/dt for the body-from-LTP quaternion and body rates ``omega_b = (p, q, r)`` [rad/s].

    ``gain`` > 0 adds the usual norm-restoring term ``gain * (1 - |q|^2) q``; the default 0 keeps
    the exact kinematics (RK4 then holds the norm to truncation error).
    """
    p, qq, r = omega_b[0], omega_b[1], omega_b[2]
    # 0.5 * Omega(omega) q, written out
    qdot = 0.5 * jnp.stack([-p * q[1] - qq * q[2] - r * q[3], p * q[0] + r * q[2] - qq * q[3],
                            qq * q[0] - r * q[1] + p * q[3], r * q[0] + qq * q[1] - p * q[2]])
    if isinstance(gain, (int, float)) and gain == 0.0:  # the default: skip the norm term (a reduce kernel)
        return qdot
    return qdot + gain * (1.0 - jnp.sum(q * q)) * q


def euler_kinematic_matrix(phi, theta):
    """Matrix mapping body rates to Euler-angle rates, the paper's ``D_f^{-1}``.

    ``(phi_dot, theta_dot, psi_dot) = euler_kinematic_matrix(phi, theta) @ (p, q, r)``.
    Singular at theta = +-90 deg (gimbal lock): integrate quaternions, use this for outputs
    and for the linear model.
    """
    sf, cf = jnp.sin(phi), jnp.cos(phi)
    tt, ct = jnp.tan(theta), jnp.cos(theta)
    return jnp.array([
        [1.0, sf * tt, cf * tt],
        [0.0, cf, -sf],
        [0.0, sf / ct, cf / ct],
    ])


def euler_rates_from_body_rates(phi, theta, omega_b):
    return euler_kinematic_matrix(phi, theta) @ omega_b


def body_rates_from_euler_rates(phi, theta, euler_rates):
    """The paper's ``D_f``: body rates from Euler-angle rates."""
    sf, cf = jnp.sin(phi), jnp.cos(phi)
    st, ct = jnp.sin(theta), jnp.cos(theta)
    D = jnp.array([
        [1.0, 0.0, -st],
        [0.0, cf, sf * ct],
        [0.0, -sf, cf * ct],
    ])
    return D @ euler_rates
