"""Physics tests of the seaplane water forces (bmfcp.forces.hydro).

Each tolerance says why it is what it is. "Exact" checks compare two float64 evaluations of the
same closed-form quantity along different routes; their tolerance covers rounding only.
"""
import jax

jax.config.update("jax_enable_x64", True)

import math  # noqa: E402

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from bmfcp.coords.rotations import dcm_from_euler  # noqa: E402
from bmfcp.environment import CalmWater, Environment  # noqa: E402
from bmfcp.forces.base import FlightCondition  # noqa: E402
from bmfcp.forces.hydro import (Buoyancy, HullGeometry, HullSegment, PlaningHydrodynamics,  # noqa: E402
                                floating_equilibrium, immerse)
from bmfcp.forces.hydro import impact as wedge  # noqa: E402
from bmfcp.forces.hydro import savitsky as sav  # noqa: E402

RHO = 1025.0        # CalmWater default density
NU = 1.19e-6        # CalmWater default kinematic viscosity
G = 9.80665


def make_fc(pos, phi=0.0, theta=0.0, psi=0.0, v_b=(0.0, 0.0, 0.0), omega=(0.0, 0.0, 0.0), mass=1000.0,
            current=(0.0, 0.0, 0.0)):
    z = jnp.asarray(0.0)
    v_b = jnp.asarray(v_b, dtype=float)
    env = Environment(water=CalmWater(current_ltp=current))
    return FlightCondition(
        t=z, position_ltp=jnp.asarray(pos, dtype=float), R_b_from_ltp=dcm_from_euler(phi, theta, psi), v_b=v_b,
        omega_b=jnp.asarray(omega, dtype=float), wind_ltp=jnp.zeros(3), v_air_b=v_b, airspeed=z, alpha=z, beta=z,
        qbar=z, mach=z, altitude=-jnp.asarray(pos, dtype=float)[2], density=z + 1.225, temperature=z + 288.15,
        pressure=z + 101325.0, speed_of_sound=z + 340.3, mass=jnp.asarray(mass, dtype=float), controls={},
        environment=env)


def prism(hb, beta_deg, x0, x1, keel_z, deck_z, y=0.0, name="forebody"):
    b = math.radians(beta_deg)
    return HullSegment(x_m=[x0, x1], keel_z_m=[keel_z, keel_z], half_beam_m=[hb, hb], deadrise_rad=[b, b],
                       deck_z_m=[deck_z, deck_z], y_m=y, name=name)


def planing_only(hull, **kw):
    """All terms off unless switched on in kw (the energy/impact tests build on this)."""
    base = dict(planing_scale=0.0, friction_scale=0.0, hump_resistance_ratio=0.0, heave_damping_ratio=0.0,
                cross_flow_cd=0.0, impact_scale=0.0)
    base.update(kw)
    return PlaningHydrodynamics(hull=hull, **base)


def horizontal_motion(theta, V):
    """Body velocity of a body pitched by theta moving horizontally (north) at V."""
    return jnp.stack([V * math.cos(theta), 0.0 * V, V * math.sin(theta)])


# ----------------------------------------------------------------------------- buoyancy
@pytest.mark.parametrize("T", [0.10, 0.30, 0.55])
def test_level_prismatic_v_hull_buoyancy_is_rho_g_v_at_centre_of_buoyancy(T):
    hb, beta, x0, x1, kz = 0.5, 20.0, -1.2, 2.8, 0.9
    hull = HullGeometry([prism(hb, beta, x0, x1, kz, deck_z=-0.6)])
    fc = make_fc([0.0, 0.0, T - kz])                     # keel depth T below the surface, level
    B = Buoyancy(hull)
    w = B.wrench(fc)
    # independent hand calculation: V section (triangle) below the chine, rectangle above
    hc = hb * math.tan(math.radians(beta))
    if T <= hc:
        A, zc = T * T / math.tan(math.radians(beta)), kz - 2.0 * T / 3.0
    else:
        a1, a2 = hb * hc, 2.0 * hb * (T - hc)
        A = a1 + a2
        zc = (a1 * (kz - 2.0 * hc / 3.0) + a2 * (kz - hc - 0.5 * (T - hc))) / A
    L = x1 - x0
    V = A * L
    F = np.array([0.0, 0.0, -RHO * G * V])               # level: body z = LTP z, force up
    r_B = np.array([0.5 * (x0 + x1), 0.0, zc])
    # exact geometry, section area constant in x so Simpson is exact: rounding only
    np.testing.assert_allclose(np.asarray(w.force_b), F, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(np.asarray(w.moment_b), np.cross(r_B, F), rtol=1e-12, atol=1e-8)
    np.testing.assert_allclose(np.asarray(immerse(hull, fc).centre_of_buoyancy), r_B, rtol=1e-12, atol=1e-12)
    out = B.outputs(fc, None)
    assert float(out["draft_m"]) == pytest.approx(T, abs=1e-12)
    assert float(out["water_contact"]) == 1.0
    assert float(out["buoy_fz_n"]) == pytest.approx(F[2], rel=1e-12)


def _box_hull(B_beam=2.0, L=4.0, T=0.5):
    # flat bottom (deadrise 0), CM (origin) on the waterline at mid-length and mid-beam
    return HullGeometry([prism(0.5 * B_beam, 0.0, -0.5 * L, 0.5 * L, keel_z=T, deck_z=T - 1.5, name="box")])


def test_heeled_box_restoring_moment_matches_wall_sided_formula():
    Bm, L, T = 2.0, 4.0, 0.5
    hull = _box_hull(Bm, L, T)
    vol = Bm * L * T
    KB, BM, KG = T / 2.0, Bm * Bm / (12.0 * T), T
    for phi_deg in (3.0, 10.0, -7.0):
        phi = math.radians(phi_deg)
        w = Buoyancy(hull).wrench(make_fc([0.0, 0.0, 0.0], phi=phi))
        # wall-sided formula (exact while neither the deck edge nor the bilge crosses the water):
        # GZ = sin(phi) (GM + BM tan^2(phi) / 2); heel to starboard (phi > 0) rolls back: M_x < 0
        GZ = math.sin(phi) * (KB + BM - KG + 0.5 * BM * math.tan(phi) ** 2)
        assert float(immerse(hull, make_fc([0.0, 0.0, 0.0], phi=phi)).volume) == pytest.approx(vol, rel=1e-12)
        # exact geometry (sections are exact, area constant along x): rounding only
        assert float(w.moment_b[0]) == pytest.approx(-RHO * G * vol * GZ, rel=1e-10)
        assert math.copysign(1.0, float(w.moment_b[0])) == -math.copysign(1.0, phi_deg)
        assert abs(float(w.moment_b[1])) < 1e-8 and abs(float(w.moment_b[2])) < 1e-8


def test_trimmed_box_restoring_moment_matches_wall_sided_formula():
    Bm, L, T = 2.0, 4.0, 0.5
    hull = _box_hull(Bm, L, T)
    vol = Bm * L * T
    KB, BML, KG = T / 2.0, L * L / (12.0 * T), T
    for th_deg in (2.0, 5.0, -4.0):
        th = math.radians(th_deg)
        w = Buoyancy(hull).wrench(make_fc([0.0, 0.0, 0.0], theta=th))
        GZ = math.sin(th) * (KB + BML - KG + 0.5 * BML * math.tan(th) ** 2)
        # section area is linear in x when trimmed: Simpson is exact, so rounding only
        assert float(w.moment_b[1]) == pytest.approx(-RHO * G * vol * GZ, rel=1e-10)
        assert float(w.moment_b[1]) * th_deg < 0.0          # bow up (theta > 0) is pushed down
        F_ltp = np.asarray(dcm_from_euler(0.0, th, 0.0)).T @ np.asarray(w.force_b)
        np.testing.assert_allclose(F_ltp, [0.0, 0.0, -RHO * G * vol], rtol=1e-12, atol=1e-8)


def test_v_hull_heel_restoring_moment_by_independent_polygon_clipping():
    # a V hull heeled 8 deg with the chine and side wetted on one side only: compare with an
    # independent exact clip of the section (Sutherland-Hodgman vertex-list clip in numpy)
    # CM 0.3 m above the keel (metacentric height ~0.3 m); with the CM 0.9 m up this narrow hull
    # would capsize, which is why flying boats carry wing floats
    hb, beta, kz, dz = 0.6, 22.0, 0.3, -1.0
    hull = HullGeometry([prism(hb, beta, -2.0, 2.0, kz, dz)])
    phi, zc = math.radians(8.0), 0.15
    fc = make_fc([0.0, 0.0, zc], phi=phi)
    w = Buoyancy(hull).wrench(fc)
    hc = hb * math.tan(math.radians(beta))
    poly = [(0.0, kz), (-hb, kz - hc), (-hb, dz), (hb, dz), (hb, kz - hc)]
    R = np.asarray(dcm_from_euler(phi, 0.0, 0.0))
    n = R[:, 2]

    def depth(p):
        return zc + n[1] * p[0] + n[2] * p[1]

    clipped = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        da, db = depth(a), depth(b)
        if da > 0:
            clipped.append(a)
        if (da > 0) != (db > 0):
            t = da / (da - db)
            clipped.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
    P = np.array(clipped)
    x, y = P[:, 0], P[:, 1]
    cr = x * np.roll(y, -1) - np.roll(x, -1) * y
    A = 0.5 * cr.sum()
    cy = ((x + np.roll(x, -1)) * cr).sum() / (6 * A)
    cz = ((y + np.roll(y, -1)) * cr).sum() / (6 * A)
    F = -RHO * G * A * 4.0 * n
    M = np.cross([0.0, cy, cz], F)
    np.testing.assert_allclose(np.asarray(w.force_b), F, rtol=1e-12, atol=1e-8)   # rounding only
    np.testing.assert_allclose(np.asarray(w.moment_b), M, rtol=1e-11, atol=1e-7)
    assert M[0] < 0.0                                   # restoring (positive metacentric height)


def test_wing_floats_make_the_tall_narrow_hull_stable_in_heel():
    # the Lake-like hull floats with its CM ~0.65 m above the water on a 1.1 m beam: alone it is
    # unstable in roll (negative metacentric height); the tip float that touches at ~3 deg of
    # heel (0.25 m clearance at y = 4.35 m) gives the restoring moment
    full = _lake_like_hull()
    hull_only = HullGeometry(full.segments[:2])
    fc = make_fc([0.0, 0.0, -0.649], phi=math.radians(6.0), theta=math.radians(1.97))
    m_full = float(Buoyancy(full).wrench(fc).moment_b[0])
    m_hull = float(Buoyancy(hull_only).wrench(fc).moment_b[0])
    assert m_hull > 0.0                  # heel to starboard grows: capsizing moment
    assert m_full < 0.0                  # the starboard float is in: restoring
    imm = immerse(full, fc)
    right = imm.sec.segment == 3
    assert float(jnp.sum(imm.sec.weight[right] * imm.area[right])) > 0.0
    assert float(jnp.sum(imm.sec.weight[imm.sec.segment == 2] * imm.area[imm.sec.segment == 2])) == 0.0


def test_floating_equilibrium_of_a_box_is_archimedes():
    # box 2 m x 4 m, CM on the centreline 0.8 m above the keel: draft T = m / (rho B L), level
    hull = HullGeometry([prism(1.0, 0.0, -2.0, 2.0, 0.8, -0.7, name="box")])
    m = 3000.0
    r = floating_equilibrium(Buoyancy(hull), m)
    T = m / (RHO * 2.0 * 4.0)
    # Newton on exact (piecewise-linear in draft) hydrostatics: converged to rounding
    assert r["down_m"] == pytest.approx(T - 0.8, abs=1e-12)
    assert abs(r["theta_rad"]) < 1e-12 and r["draft_m"] == pytest.approx(T, abs=1e-12)
    # an extra nose-down moment trims the box bow-down by dM / (rho g V GM_L), GM_L = KB + BM_L - KG
    dM = -500.0
    r2 = floating_equilibrium(Buoyancy(hull), m, pitch_moment_nm=dM)
    GML = T / 2 + 16.0 / (12 * T) - 0.8
    # small-angle estimate; the wall-sided correction is O(theta^3): 1e-3 relative
    assert r2["theta_rad"] == pytest.approx(dM / (RHO * G * (m / RHO) * GML), rel=1e-3)


# ----------------------------------------------------------------------------- Savitsky relations
# The relations themselves (lambda, L_K, L_C, C_L0, C_Lbeta, l_p, V_m, C_F, wetted area, D_F,
# B33, the force and moment, wet and dry chines, Savitsky's 1964 worked example among them) are
# checked against an independent implementation, openplaning: tests/test_planing_openplaning.py.
# Here: how the force splits Savitsky's load between itself and Buoyancy.


def test_planing_force_reproduces_savitsky_in_steady_planing():
    hb, beta, tau, d, V = 0.55, 20.0, 5.0, 0.25, 20.0
    b = 2 * hb
    hull = HullGeometry([prism(hb, beta, -0.3, 4.0, 1.1, -0.45)])   # forebody, step at x = -0.3
    P = PlaningHydrodynamics(hull=hull)
    th = math.radians(tau)
    r_step = np.array([-0.3, 0.0, 1.1])
    z_cm = d - (np.asarray(dcm_from_euler(0.0, th, 0.0)).T @ r_step)[2]   # keel draft d at the step
    fc = make_fc([0.0, 0.0, z_cm], theta=th, v_b=horizontal_motion(th, V))
    w = P.wrench(fc)
    R = np.asarray(dcm_from_euler(0.0, th, 0.0))
    F_ltp = R.T @ np.asarray(w.force_b)
    # independent Savitsky numbers
    cv = V / math.sqrt(G * b)                                  # 6.09: fully planing (w = 1)
    lam = d / (b * math.sin(th)) - math.tan(math.radians(beta)) / (2 * math.pi * math.tan(th))   # 1.945
    c_dyn = 0.012 * lam ** 0.5 * tau ** 1.1
    c_tot = c_dyn + 0.0055 * lam ** 2.5 * tau ** 1.1 / cv ** 2
    r_beta = (c_tot - 0.0065 * beta * c_tot ** 0.6) / c_tot
    q = 0.5 * RHO * V ** 2 * b ** 2
    load_total = q * c_tot * r_beta                            # Savitsky's Delta for this lambda
    lift_dyn = q * c_dyn * r_beta
    c0 = c_dyn
    vm = V * math.sqrt(1 - (c0 - 0.0065 * beta * c0 ** 0.6) / (lam * math.cos(th)))
    cf = 0.075 / (math.log10(vm * lam * b / NU) - 2) ** 2 + 0.0004
    DF = 0.5 * RHO * vm ** 2 * cf * lam * b ** 2 / math.cos(math.radians(beta))   # wet chines: S = lam b^2 / cos(beta)
    # steady: no heave/pitch rate (damping, impact zero), w = 1 (no displacement part): the only
    # differences are rounding, so 1e-9. Friction along the keel, pressure normal to it: Savitsky's
    # R = Delta tan(tau) + D_F / cos(tau) with Delta the net vertical load (lift - D_F sin(tau))
    load_net = load_total - DF * math.sin(th)
    assert -F_ltp[0] == pytest.approx(load_total * math.tan(th) + DF * math.cos(th), rel=1e-9)
    assert -F_ltp[0] == pytest.approx(float(sav.resistance(load_net, tau, DF)), rel=1e-9)
    assert -F_ltp[2] == pytest.approx(lift_dyn - DF * math.sin(th), rel=1e-9)   # dynamic lift only: buoyancy counted once
    assert abs(F_ltp[1]) < 1e-9
    # pitch moment from the centre of pressure (Savitsky l_p) and the friction line, at the wetted
    # bottom's centroid height: (b/4) tan(beta) (L_C + x_s/3) / (L_C + x_s/2) with wet chines
    lp = lam * b * (0.75 - 1.0 / (5.21 * cv ** 2 / lam ** 2 + 2.39))
    kb = np.array([1.0, 0.0, 0.0])
    x_s = b / math.pi * math.tan(math.radians(beta)) / math.tan(th)
    L_C = d / math.sin(th) - x_s
    h_f = 0.25 * b * math.tan(math.radians(beta)) * (L_C + x_s / 3) / (L_C + x_s / 2)
    r_cp = r_step + lp * kb
    r_f = r_step + 0.5 * lam * b * kb + h_f * np.array([0.0, 0.0, -1.0])
    n = R[:, 2]
    e_v = R @ np.array([1.0, 0.0, 0.0])
    F_p = -(lift_dyn * n + load_total * math.tan(th) * e_v)
    F_f = -DF * kb
    M = np.cross(r_cp, F_p) + np.cross(r_f, F_f)
    np.testing.assert_allclose(np.asarray(w.moment_b), M, rtol=1e-9, atol=1e-6)


def test_resistance_vanishes_smoothly_at_rest_and_hydro_adds_nothing_static():
    hull = HullGeometry([prism(0.55, 20.0, -0.3, 3.0, 1.1, -0.45), prism(0.5, 22.0, -3.5, -0.3, 1.02, -0.4, name="aft")])
    P = PlaningHydrodynamics(hull=hull, surfaces=(0, 1))
    th = math.radians(3.0)

    @jax.jit
    def fx(V):
        return P.wrench(make_fc([0.0, 0.0, -0.7], theta=th, v_b=horizontal_motion(th, V))).force_b

    f0 = np.asarray(fx(0.0))
    assert np.all(f0 == 0.0)                                     # floating at rest: buoyancy alone
    for V in (1e-4, 1e-2):
        # every resistance term is O(V^2) (hump ~ V^2, ITTC friction ~ V^2 at floored Re): |F| / V -> 0
        assert np.linalg.norm(np.asarray(fx(V))) < 2e3 * V * V
    J = np.asarray(jax.jacfwd(fx)(0.0))
    # finite, and no linear drag at rest beyond |v| regularised with 1e-6 m/s: slope <= K * 1e-6
    # with the quadratic coefficient K < 2e3 N s^2/m^2 bounded just above
    assert np.all(np.isfinite(J)) and np.all(np.abs(J) <= 2e3 * 1e-6)


# ----------------------------------------------------------------------------- continuity, gradients
def _lake_like_hull():
    return HullGeometry([
        HullSegment(x_m=[-0.3, 0.4, 1.2, 2.0, 2.6, 3.0], keel_z_m=[1.1, 1.1, 1.08, 0.98, 0.8, 0.55],
                    half_beam_m=[0.55, 0.55, 0.54, 0.48, 0.36, 0.10],
                    deadrise_rad=np.radians([20, 20, 22, 26, 32, 40]),
                    deck_z_m=[-0.45, -0.45, -0.45, -0.3, -0.1, 0.1], name="forebody"),
        HullSegment(x_m=[-3.7, -2.6, -1.5, -0.3], keel_z_m=[0.603, 0.738, 0.873, 1.02],
                    half_beam_m=[0.2, 0.34, 0.46, 0.53], deadrise_rad=np.radians([28, 25, 22, 20]),
                    deck_z_m=[-0.25, -0.3, -0.4, -0.45], name="afterbody"),
        prism(0.17, 25.0, -0.5, 1.1, 0.40, 0.05, y=-4.35, name="float_left"),
        prism(0.17, 25.0, -0.5, 1.1, 0.40, 0.05, y=4.35, name="float_right"),
    ])


def test_blend_is_continuous_with_continuous_slope_across_the_regimes():
    hull = _lake_like_hull()
    P = PlaningHydrodynamics(hull=hull, surfaces=(0, 1))
    b = 1.1
    th = math.radians(4.0)

    @jax.jit
    def F(V):
        fc = make_fc([0.0, 0.0, -0.75], theta=th, v_b=jnp.stack([V * jnp.cos(th), 0.0 * V, V * jnp.sin(th)]))
        w = P.wrench(fc)
        return jnp.concatenate([w.force_b, w.moment_b])

    dF = jax.jit(jax.jacfwd(F))
    for cv_edge in (1.5, 3.0):
        Ve = cv_edge * math.sqrt(G * b)
        h = 1e-7
        lo, hi = np.asarray(F(Ve - h)), np.asarray(F(Ve + h))
        slope = np.maximum(np.abs(np.asarray(dF(Ve - h))), np.abs(np.asarray(dF(Ve + h))))
        # continuity: the jump across the edge is no more than the slope times the step (+ rounding)
        assert np.all(np.abs(hi - lo) <= 2 * h * slope * 1.01 + 1e-9 * (1 + np.abs(lo)))
        # C1 (smootherstep is C2): slopes on both sides agree to O(h * curvature)
        assert np.allclose(np.asarray(dF(Ve - h)), np.asarray(dF(Ve + h)), rtol=1e-4, atol=1e-2)
    # a fine sweep through both regimes: finite everywhere, no jump larger than slope * step
    Vs = np.linspace(0.0, 14.0, 1401)
    vals = np.stack([np.asarray(F(v)) for v in Vs])
    slopes = np.stack([np.abs(np.asarray(dF(v))) for v in Vs])
    assert np.all(np.isfinite(vals)) and np.all(np.isfinite(slopes))
    jumps = np.abs(np.diff(vals, axis=0))
    bound = (Vs[1] - Vs[0]) * np.maximum(slopes[:-1], slopes[1:]) * 1.5 + 1e-6 * (1 + np.abs(vals[:-1]))
    assert np.all(jumps <= bound)


@pytest.mark.parametrize("V", [0.0, 25.0])
def test_zero_immersion_is_continuous_and_differentiable(V):
    hull = _lake_like_hull()
    B, P = Buoyancy(hull), PlaningHydrodynamics(hull=hull, surfaces=(0, 1))
    th = math.radians(5.0)
    r_low = np.array([-0.3, 0.0, 1.1])                 # the step keel: the lowest point at 5 deg trim
    z_touch = -(np.asarray(dcm_from_euler(0.0, th, 0.0)).T @ r_low)[2]

    def total(dz, wz):
        fc = make_fc(jnp.stack([0.0 * dz, 0.0 * dz, z_touch + dz]), theta=th,
                     v_b=jnp.asarray(horizontal_motion(th, V)) + jnp.asarray(dcm_from_euler(0.0, th, 0.0)) @ jnp.stack([0.0 * wz, 0.0 * wz, wz]),
                     mass=1220.0)
        wb, wp = B.wrench(fc), P.wrench(fc)
        return jnp.concatenate([wb.force_b + wp.force_b, wb.moment_b + wp.moment_b])

    f = jax.jit(total)
    J = jax.jit(jax.jacfwd(total, argnums=(0, 1)))
    # dry: nothing but rounding (XLA fuses a*b - c*d into FMAs, so exact zeros become ~1e-11)
    assert np.max(np.abs(np.asarray(f(-1e-3, 1.0)))) < 1e-9
    for dz in (-1e-6, 0.0, 1e-9, 1e-6):
        vals = np.asarray(f(dz, 1.0))
        jz, jw = (np.asarray(a) for a in J(dz, 1.0))
        assert np.all(np.isfinite(vals)) and np.all(np.isfinite(jz)) and np.all(np.isfinite(jw))
    # continuous at first contact: force after 1 um of immersion is tiny (~ grows with depth)
    assert np.max(np.abs(np.asarray(f(1e-6, 1.0)))) < 1.0
    assert np.max(np.abs(np.asarray(f(1e-6, 1.0)))) < np.max(np.abs(np.asarray(f(1e-3, 1.0))))


def test_gradients_finite_at_rest_floating():
    hull = _lake_like_hull()
    B, P = Buoyancy(hull), PlaningHydrodynamics(hull=hull, surfaces=(0, 1))

    def total(s):
        fc = make_fc(s[0:3], phi=s[3], theta=s[4], psi=s[5], v_b=s[6:9], omega=s[9:12], mass=1220.0)
        wb, wp = B.wrench(fc), P.wrench(fc)
        return jnp.concatenate([wb.force_b + wp.force_b, wb.moment_b + wp.moment_b])

    s0 = jnp.array([0.0, 0.0, -0.65, 0.0, math.radians(2.0), 0.0, 0, 0, 0, 0, 0, 0], dtype=float)
    J = np.asarray(jax.jit(jax.jacfwd(total))(s0))
    Jr = np.asarray(jax.jit(jax.jacrev(total))(s0))
    assert np.all(np.isfinite(J)) and np.all(np.isfinite(Jr))
    np.testing.assert_allclose(J, Jr, rtol=1e-9, atol=1e-6)   # forward and reverse mode agree
    assert J[2, 2] < 0.0                                      # sinking deeper -> more upward force


# ----------------------------------------------------------------------------- energy
def _heave_pitch_sim(forces, mass, Iyy, s0, dt, n_steps):
    """RK4 on (z, theta, z_dot, q): heave + pitch only (x, y, roll, yaw held by constraints)."""

    def fc_of(s):
        R = dcm_from_euler(0.0, s[1], 0.0)
        return make_fc(jnp.stack([0.0 * s[0], 0.0 * s[0], s[0]]), theta=s[1],
                       v_b=R @ jnp.stack([0.0 * s[2], 0.0 * s[2], s[2]]), omega=jnp.stack([0.0 * s[3], s[3], 0.0 * s[3]]),
                       mass=mass)

    def rhs(s):
        fc = fc_of(s)
        F = jnp.zeros(3)
        M = jnp.zeros(3)
        for f in forces:
            w = f.wrench(fc)
            F, M = F + w.force_b, M + w.moment_b
        F_ltp = fc.R_b_from_ltp.T @ F
        return jnp.stack([s[2], s[3], G + F_ltp[2] / mass, M[1] / Iyy])

    def energy(s):
        fc = fc_of(s)
        pe = -mass * G * s[0] + forces[0].potential_energy(fc)
        return 0.5 * mass * s[2] ** 2 + 0.5 * Iyy * s[3] ** 2 + pe

    def step(s, _):
        k1 = rhs(s)
        k2 = rhs(s + 0.5 * dt * k1)
        k3 = rhs(s + 0.5 * dt * k2)
        k4 = rhs(s + dt * k3)
        s = s + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return s, (energy(s), s)

    run = jax.jit(lambda s: jax.lax.scan(step, s, None, length=n_steps))
    _, (E, traj) = run(s0)
    return float(energy(s0)), np.asarray(E), np.asarray(traj)


def _drop_hull():
    # prismatic hull, CM 0.8 m above the keel, hull centre 0.2 m ahead of the CM (couples pitch)
    return HullGeometry([prism(0.5, 20.0, -1.8, 2.2, 0.8, -0.6)])


def test_drop_without_dissipation_conserves_energy():
    hull = _drop_hull()
    m, Iyy = 1000.0, 1500.0
    s0 = jnp.array([-1.0, math.radians(2.0), 0.0, 0.0])     # keel 0.2 m above the water, at rest
    drop = m * G * 0.2 * 2                                    # energy scale: ~ the fall into the water
    errs = []
    for dt in (4e-3, 2e-3):
        E0, E, traj = _heave_pitch_sim([Buoyancy(hull)], m, Iyy, s0, dt, int(round(4.0 / dt)))
        errs.append(np.max(np.abs(E - E0)) / drop)
        assert np.all(np.isfinite(E))
    # not a trivial test: the hull falls in (keel well below the surface), bobs and pitches
    assert np.max(traj[:, 0]) > -1.0 + 0.4 and np.ptp(traj[:, 1]) > math.radians(1.0)
    # RK4 error only: small (measured 1.7e-8 of the drop energy at dt = 2 ms), and it shrinks as
    # dt falls (at least 4x per halving: the force is C1, piecewise smooth at water entry, so
    # better than second order but not always fourth; measured 7x)
    assert errs[1] < 1e-6
    assert errs[1] < errs[0] / 4.0


def test_drop_with_damping_loses_energy():
    hull = _drop_hull()
    m, Iyy = 1000.0, 1500.0
    s0 = jnp.array([-1.0, math.radians(2.0), 0.0, 0.0])
    forces = [Buoyancy(hull), planing_only(hull, heave_damping_ratio=0.15, impact_scale=1.0, cross_flow_cd=1.0)]
    E0, E, _ = _heave_pitch_sim(forces, m, Iyy, s0, 2e-3, 2000)
    drop = m * G * 0.2
    # energy never rises by more than the integration error of the conservative run (1e-5 of drop)
    assert np.all(np.diff(E) <= 1e-5 * drop)
    # and a clear share of the drop energy is gone after 4 s (damping ratio 0.15 + impact)
    assert E[-1] < E0 - 0.5 * drop


# ----------------------------------------------------------------------------- impact
def test_wedge_impact_matches_von_karman_momentum_theory():
    beta, L, M, V0 = 20.0, 2.0, 200.0, 3.0
    hull = HullGeometry([prism(3.0, beta, -1.0, 1.0, 0.0, -3.0)])    # chine far away: pure wedge
    P = planing_only(hull, impact_scale=1.0, impact_gamma=1.0)

    def fz(s):
        fc = make_fc(jnp.stack([0.0 * s[0], 0.0 * s[0], s[0]]), v_b=jnp.stack([0.0 * s[1], 0.0 * s[1], s[1]]), mass=M)
        return P.wrench(fc).force_b[2]

    dt, n = 2e-6, 30000

    def step(s, _):
        def rhs(s):
            return jnp.stack([s[1], fz(s) / M])
        k1 = rhs(s)
        k2 = rhs(s + 0.5 * dt * k1)
        k3 = rhs(s + 0.5 * dt * k2)
        k4 = rhs(s + dt * k3)
        s = s + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return s, fz(s)

    s_end, F = jax.jit(lambda s: jax.lax.scan(step, s, None, length=n))(jnp.array([0.0, V0]))
    k = float(wedge.added_mass_coefficient(RHO, math.radians(beta)))
    Fmax = float(wedge.peak_force(V0, M / L, k)) * L
    # the peak 0.518 V0^2 sqrt(k M') (independently: 2/(sqrt5 1.2^3) = 0.51755); sampling the
    # peak every 2 us (its width ~ 10 ms) and RK4 at that step: 1e-4
    assert -float(np.min(np.asarray(F))) == pytest.approx(Fmax, rel=1e-4)
    assert 2.0 / (math.sqrt(5.0) * 1.2 ** 3) == pytest.approx(0.518, abs=5e-4)
    # momentum: M V0 = (M + m_a) z_dot with m_a = k z^2 L (RK4 error far below 1e-6)
    z, zd = float(s_end[0]), float(s_end[1])
    assert zd == pytest.approx(V0 * M / (M + k * z * z * L), rel=1e-6)


# ----------------------------------------------------------------------------- current, outputs, params
def test_current_enters_as_relative_velocity():
    hull = _lake_like_hull()
    P = PlaningHydrodynamics(hull=hull, surfaces=(0, 1))
    th = math.radians(3.0)
    moving = P.wrench(make_fc([0, 0, -0.7], theta=th, v_b=horizontal_motion(th, 6.0), omega=(0.0, 0.05, 0.0)))
    drifting = P.wrench(make_fc([0, 0, -0.7], theta=th, v_b=(0.0, 0.0, 0.0), omega=(0.0, 0.05, 0.0),
                                current=(-6.0, 0.0, 0.0)))
    # same water-relative kinematics: identical up to rounding
    np.testing.assert_allclose(np.asarray(moving.force_b), np.asarray(drifting.force_b), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(np.asarray(moving.moment_b), np.asarray(drifting.moment_b), rtol=1e-12, atol=1e-9)


def test_output_channels():
    hull = _lake_like_hull()
    P = PlaningHydrodynamics(hull=hull, surfaces=(0, 1))
    B = Buoyancy(hull)
    dry = make_fc([0, 0, -3.0])
    for f in (P, B):
        out = f.outputs(dry, None)
        assert float(out["draft_m"]) == 0.0 and float(out["water_contact"]) == 0.0
    wet = make_fc([0, 0, -0.7], theta=math.radians(2.0), v_b=horizontal_motion(math.radians(2.0), 8.0))
    o = P.outputs(wet, None)
    for key in ("hydro_fx_n", "hydro_fy_n", "hydro_fz_n"):
        assert key in o
    np.testing.assert_allclose([o["hydro_fx_n"], o["hydro_fy_n"], o["hydro_fz_n"]], np.asarray(P.wrench(wet).force_b))
    ob = B.outputs(wet, None)
    np.testing.assert_allclose([ob["buoy_fx_n"], ob["buoy_fy_n"], ob["buoy_fz_n"]], np.asarray(B.wrench(wet).force_b))
    r = np.asarray(dcm_from_euler(0.0, math.radians(2.0), 0.0)).T @ np.array([-0.3, 0.0, 1.1])
    assert float(o["draft_m"]) == pytest.approx(-0.7 + r[2], abs=1e-12)
    assert float(o["water_contact"]) == 1.0 and float(ob["draft_m"]) == float(o["draft_m"])


def test_changing_a_number_does_not_recompile():
    hull = _lake_like_hull()
    traces = []

    @jax.jit
    def f(force, fc):
        traces.append(1)
        return force.wrench(fc).force_b

    fc = make_fc([0, 0, -0.7], theta=0.03, v_b=(8.0, 0.0, 0.0))
    a = f(PlaningHydrodynamics(hull=hull, hump_cv=2.5), fc)
    b = f(PlaningHydrodynamics(hull=hull, hump_cv=3.0), fc)
    assert len(traces) == 1 and not np.allclose(np.asarray(a), np.asarray(b))


HULL_TABLE = {"segments": [{"name": "forebody", "x_m": [-0.3, 3.0], "keel_z_m": [1.1, 1.1], "half_beam_m": [0.55, 0.5],
                            "deadrise_deg": [20.0, 25.0], "deck_z_m": [-0.45, -0.45]}]}


def test_from_params_builds_and_validates():
    B = Buoyancy.from_params({"hull": HULL_TABLE})
    P = PlaningHydrodynamics.from_params({"hull": HULL_TABLE, "hump_cv": 2.8, "planing_surfaces": ["forebody"]})
    assert float(P.hump_cv) == 2.8 and P.surfaces == (0,) and len(B.hull.segments) == 1
    with pytest.raises(ValueError, match="'hull'"):
        Buoyancy.from_params({})
    with pytest.raises(ValueError, match=r"'hump_cv'.*\[1.0, 6.0\]"):
        PlaningHydrodynamics.from_params({"hull": HULL_TABLE, "hump_cv": 0.2})
    with pytest.raises(ValueError, match="unknown key"):
        PlaningHydrodynamics.from_params({"hull": HULL_TABLE, "hump": 2.5})
    bad = {"segments": [dict(HULL_TABLE["segments"][0], x_m=[3.0, -0.3])]}
    with pytest.raises(ValueError, match="'x_m'.*increasing"):
        Buoyancy.from_params({"hull": bad})
    bad = {"segments": [{k: v for k, v in HULL_TABLE["segments"][0].items() if k != "deadrise_deg"}]}
    with pytest.raises(ValueError, match="'deadrise_deg'"):
        Buoyancy.from_params({"hull": bad})
    bad = {"segments": [dict(HULL_TABLE["segments"][0], deck_z_m=[1.2, 1.2])]}
    with pytest.raises(ValueError, match="'deck_z_m'"):
        Buoyancy.from_params({"hull": bad})
    with pytest.raises(ValueError, match="no segment named"):
        PlaningHydrodynamics.from_params({"hull": HULL_TABLE, "planing_surfaces": ["afterbody"]})


# ----------------------------------------------------------------------------- the program's form
def _nc4_hydro():
    import tomllib
    from pathlib import Path

    import bmfcp
    hull = tomllib.loads((Path(bmfcp.__file__).parent / "params/data/seaplane/hull.toml").read_text())
    return PlaningHydrodynamics.from_params({"hull": hull, "planing_surfaces": ["forebody", "afterbody"]})


def test_stacked_planing_surfaces_equal_each_surface_alone():
    """The planing surfaces are evaluated together, over their stacked parameters, the shorter
    keel padded with its bow point (``planing.PlaningSurface``). A zero-length edge adds exact
    zeros to the wetted keel chord, so each surface's stacked state is its state evaluated alone
    up to rounding. NC-4: a 6-station forebody and a 4-station afterbody, both wetted at 8 deg
    trim (step 0.15 m deep, afterbody tail 0.09 m)."""
    P = _nc4_hydro()
    th = math.radians(8.0)
    fc = make_fc([0.0, 0.0, -2.2], theta=th, v_b=horizontal_motion(th, 20.0), omega=(0.01, 0.02, -0.01),
                 mass=12927.0)
    both = P.surface_states(fc)
    for i, k in enumerate(P.surfaces):
        alone = P.surface_state(fc, k)
        assert float(alone.draft) > 0.05 and float(alone.L_K) > 0.1          # the surface is wetted
        for name in ("draft", "tau_deg", "L_K", "lam", "lift_dyn", "drag_p", "D_F", "B33", "r_cp", "r_f", "e_f"):
            np.testing.assert_allclose(np.asarray(getattr(both, name)[i]), np.asarray(getattr(alone, name)),
                                       rtol=1e-12, atol=1e-12, err_msg=f"{P.hull.segments[k].name}.{name}")


def test_water_forces_trace_without_matrix_products():
    """No matrix product in the water forces (their vector algebra is written out, ``hull.dot3``,
    ``hull.rows_times``, ``hull.integrate``): XLA's CPU backend makes a dot a library call of its
    own, and one such call in a step keeps the run's integration loop from being compiled as one
    kernel (the small-while-loop option, ``bmfcp.boundary.config``), which doubled the seaplane's
    step time (benchmarks/RESULTS.md, "The seaplane's water forces as arrays")."""
    P = _nc4_hydro()
    B = Buoyancy(hull=P.hull)
    th = math.radians(5.0)
    fc = make_fc([0.0, 0.0, -2.2], theta=th, v_b=horizontal_motion(th, 15.0), mass=12927.0)

    def primitives(jaxpr, seen):
        for e in jaxpr.eqns:
            seen.add(e.primitive.name)
            for v in e.params.values():
                for s in (v if isinstance(v, (list, tuple)) else [v]):
                    if isinstance(s, jax.extend.core.ClosedJaxpr):
                        primitives(s.jaxpr, seen)
                    elif isinstance(s, jax.extend.core.Jaxpr):
                        primitives(s, seen)
        return seen

    for name, f in (("buoyancy", lambda fc: B.wrench(fc)), ("planing", lambda fc: P.wrench(fc)),
                    ("planing outputs", lambda fc: P.outputs(fc, None))):
        prims = primitives(jax.make_jaxpr(f)(fc).jaxpr, set())
        assert "dot_general" not in prims, name
