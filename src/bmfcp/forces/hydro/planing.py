"""Hydrodynamic force on a flying-boat hull: planing (Savitsky), displacement/hump, friction,
damping and impact, summed as one wrench about the CM.

Buoyancy is *not* here: :class:`~bmfcp.forces.hydro.buoyancy.Buoyancy` counts the hydrostatic
lift once, exactly, from the submerged volume. This force adds

1. **Planing** (weight w, see 3), per planing surface (the forebody ahead of the step; the
   afterbody too, wetted at trims above its 6-8 deg rise). At the surface's trailing edge (the
   step): keel draft d, trim tau (angle of the surface's keel to the water), horizontal
   water-relative speed V, C_V = V/sqrt(g b). Wetted lengths give lambda (capped at the surface
   length); Savitsky's lift split as

       C_L0 = tau^1.1 (0.012 lambda^0.5  +  0.0055 lambda^2.5 / C_V^2)
                        dynamic             hydrostatic (already in Buoyancy)

   with the deadrise reduction C_Lb / C_L0 = 1 - 0.0065 beta C_L0^-0.4 applied to both parts.
   The force adds the *dynamic* lift 0.5 rho V^2 b^2 C_L0,dyn (C_Lb/C_L0) vertically, and the
   pressure drag Delta_S tan(tau) of Savitsky's *whole* load Delta_S (dynamic + hydrostatic:
   the hydrostatic pressure on a planing bottom with a dry transom has a drag component that an
   Archimedes force, vertical by construction, lacks), at the centre of pressure l_p forward of
   the step; Savitsky's friction D_F = 0.5 rho V_m^2 (C_F + dC_F) S on the wetted bottom S
   (lambda b^2 / cos(beta) with wet chines; with dry chines, L_K < x_s = (b/pi) tan(beta)/tan(tau),
   the spray-root triangle L_K^2 b / (2 x_s cos(beta)); C1 across chine wetting), tangential to the
   bottom (along the keel in straight running), at the wetted bottom's centroid height above the
   keel; and the planing heave damping B33 = 0.5 rho V b^2 dC_Lbeta/dtau (Faltinsen 2005),
   dC_Lbeta/dtau = (1 - 0.0039 beta C_L0^-0.4) dC_L0,dyn/dtau, on the normal velocity at the centre
   of pressure (which also damps pitch). With the pressure force normal to the keel and the
   friction along it, the horizontal force is Savitsky's R = Delta tan(tau) + D_F / cos(tau), with
   Delta the net vertical load (``savitsky.resistance``).
2. **Displacement regime** (weight 1 - w), at the centre of buoyancy: a residuary (wave and
   spray) resistance R_r = Delta_B r(C_V), r = r_h (C_V/C_Vh)^2 exp(1 - (C_V/C_Vh)^2), the hump
   of R/Delta ~ 0.15 at C_V ~ 2.5 seen in flying-boat tank tests, and ITTC-57 friction on the
   wetted surface of the submerged hull. Delta_B = rho g V_sub. Both vanish as V^2 at rest.
3. **Blend** w = smootherstep(C_V; 1.5, 3) (C2), so the force is continuous with continuous
   derivatives across the regimes; Savitsky is used only where w > 0 (C_V > 1.5).
4. **Damping** on every immersed strip (all segments, floats included), all speeds:
   heave/pitch/roll by a strip damping pressure -c w_n with c = 2 zeta rho sqrt(g T) (T the
   strip's mean draft) over the waterline chord (c A_wp is then 2 zeta sqrt(k m) of a hull of
   mass rho V and heave stiffness rho g A_wp); sway/yaw by cross-flow drag
   0.5 rho C_Dc T_max |v| v per unit length.
5. **Impact** on every strip entering the water: von Karman/Wagner wedge momentum
   F' = z_dot^2 dm_a/dz / (1 + m_a,total / m), z_dot the strip's own entry velocity (its
   heave and pitch motion; the forward-speed part of the added-mass flux is Savitsky's lift).

Every term can be switched off by its parameter (``planing_scale``, ``friction_scale``,
``hump_resistance_ratio``, ``heave_damping_ratio``, ``cross_flow_cd``, ``impact_scale``),
which the energy tests use. Water-relative velocities subtract the water's velocity at each point
(a current; the orbital velocity of waves, read per strip).
"""
from __future__ import annotations

import math
from typing import ClassVar, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from bmfcp.coords import cross3
from bmfcp.forces.base import FlightCondition, Force, Wrench
from bmfcp.forces.hydro import impact as wedge
from bmfcp.forces.hydro import savitsky as sav
from bmfcp.forces.hydro._smooth import (relu_smooth, safe_div, safe_norm, safe_pow, safe_sqrt, smooth_max,
                                        smooth_min, smootherstep, sqrt_regularised)
from bmfcp.forces.hydro.buoyancy import contact_outputs
from bmfcp.forces.hydro.friction import ittc57_cf_floored, planing_friction
from bmfcp.forces.hydro.hull import HullGeometry, Immersion, dot3, immerse, integrate, point_depth, rows_times
from bmfcp.forces.hydro.params import check_keys, gravity_moved, number

_DEG = math.pi / 180.0


def _relu_c2(x, eps):
    """C2 positive part, exact outside (0, eps): x * smootherstep(x; 0, eps). The deadrise ratio is
    clipped with it so that its derivative, which scales B33, is still C1 at the clip."""
    return x * smootherstep(x, 0.0, eps)
_V_EPS = 1e-6      # m/s: regularises |v| so that v/|v| is finite at rest (terms using it vanish as V^2)


def _cross(a, b):
    """``a x b`` for arrays of 3-vectors (..., 3), broadcast, written out (``jnp.cross`` traces
    into several times as many operations)."""
    return jnp.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                      a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                      a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


class PlaningSurface(NamedTuple):
    """The parameters of a planing surface (one hull segment), from its stations; stacked over
    the surfaces (a leading axis on every field) they are evaluated together
    (:meth:`PlaningHydrodynamics.surface_states`)."""
    keel: jnp.ndarray       # (N, 3) keel points from the trailing edge (the step) to the bow [m]; a
                            # keel padded to a longer one's N repeats its bow point (a zero-length
                            # edge, which adds nothing to the wetted chord)
    half_beam: jnp.ndarray  # chine half-beam at the trailing edge [m]
    deadrise: jnp.ndarray   # deadrise at the trailing edge [rad]
    length: jnp.ndarray     # trailing edge to bow along x [m] (caps the wetted length)


class PlaningSurfaceState(eqx.Module):
    """Savitsky's quantities of one planing surface at one instant (body axes, SI; from the CM);
    from :meth:`PlaningHydrodynamics.surface_states`, with a leading axis over the surfaces."""
    r_te: jnp.ndarray       # trailing edge of the keel (the step) [m]
    k: jnp.ndarray          # unit vector forward along the wetted keel chord
    b: jnp.ndarray          # beam [m]
    draft: jnp.ndarray      # depth of the trailing edge below the water [m]
    tau_deg: jnp.ndarray    # trim of the equivalent prismatic surface [deg]
    V: jnp.ndarray          # water-relative speed along the surface [m/s]
    v_h: jnp.ndarray        # water-relative velocity in the water plane [m/s]
    cv: jnp.ndarray         # speed coefficient V / sqrt(g b)
    L_K: jnp.ndarray        # keel wetted length [m]
    L_C: jnp.ndarray        # L_K - x_s: the chine wetted length when positive, < 0 with dry chines [m]
    lam: jnp.ndarray        # mean wetted length-beam ratio (L_K + max(L_C, 0)) / (2 b)
    cl0: jnp.ndarray        # Savitsky's C_L0 (dynamic + hydrostatic)
    clbeta: jnp.ndarray     # C_Lbeta = C_L0 - 0.0065 beta C_L0^0.6 (clipped at 0)
    lift_dyn: jnp.ndarray   # dynamic lift [N]
    load_hs: jnp.ndarray    # hydrostatic lift [N]
    drag_p: jnp.ndarray     # pressure drag [N]
    area: jnp.ndarray       # wetted bottom area [m^2]
    cf: jnp.ndarray         # friction coefficient C_F + dC_F
    D_F: jnp.ndarray        # friction drag [N]
    V_m: jnp.ndarray        # mean velocity over the bottom [m/s]
    e_f: jnp.ndarray        # direction of the water's friction on the bottom (unit, body axes)
    r_cp: jnp.ndarray       # centre of pressure [m]
    r_f: jnp.ndarray        # point of action of the friction [m]
    B33: jnp.ndarray        # heave damping [N s/m]


class PlaningHydrodynamics(Force):
    """Planing + displacement/hump + friction + damping + impact on the hull (see module doc).

    ``surfaces``: indices of the hull segments that act as planing surfaces; each one's aft-most
    station is its trailing edge (the step for the forebody). ``surfaces[0]`` is the main one:
    its C_V sets the regime blend and its step gives ``draft_m``.
    """

    #: the surface whose contact this model makes (the motion layer does not stop a run there)
    contact_surfaces: ClassVar[tuple[str, ...]] = ("water",)

    hull: HullGeometry
    surfaces: tuple = eqx.field(static=True, default=(0,))
    planing_scale: jnp.ndarray = eqx.field(converter=jnp.asarray, default=1.0)
    friction_scale: jnp.ndarray = eqx.field(converter=jnp.asarray, default=1.0)
    roughness_cf: jnp.ndarray = eqx.field(converter=jnp.asarray, default=0.0004)
    hump_cv: jnp.ndarray = eqx.field(converter=jnp.asarray, default=2.5)
    hump_resistance_ratio: jnp.ndarray = eqx.field(converter=jnp.asarray, default=0.15)
    blend_cv_low: jnp.ndarray = eqx.field(converter=jnp.asarray, default=1.5)
    blend_cv_high: jnp.ndarray = eqx.field(converter=jnp.asarray, default=3.0)
    heave_damping_ratio: jnp.ndarray = eqx.field(converter=jnp.asarray, default=0.1)
    cross_flow_cd: jnp.ndarray = eqx.field(converter=jnp.asarray, default=1.0)
    impact_scale: jnp.ndarray = eqx.field(converter=jnp.asarray, default=1.0)
    impact_gamma: jnp.ndarray = eqx.field(converter=jnp.asarray, default=1.0)
    impact_min_deadrise: jnp.ndarray = eqx.field(converter=jnp.asarray, default=5.0 * _DEG)
    tau_floor_deg: jnp.ndarray = eqx.field(converter=jnp.asarray, default=1.0)

    # ------------------------------------------------------------------ kinematics helpers
    @staticmethod
    def _rel_velocity(fc: FlightCondition, r_b):
        """Water-relative velocity of body point(s) r_b (..., 3), body axes: the point's velocity
        less the water's at the point's horizontal position (a current, the orbital velocity of
        waves: ``environment.water.current``), so that each strip meets its own wave."""
        p = fc.position_ltp + rows_times(r_b, fc.R_b_from_ltp)         # (..., 3) NED of the points
        v_water_ltp = fc.environment.water.current(p[..., 0], p[..., 1], fc.t)
        return fc.v_b + _cross(fc.omega_b, r_b) - rows_times(v_water_ltp, fc.R_b_from_ltp.T)

    # ------------------------------------------------------------------ the planing surfaces
    def surface_parameters(self, k: int, n_points: int | None = None) -> PlaningSurface:
        """The :class:`PlaningSurface` of hull segment ``k``, its keel padded to ``n_points``."""
        seg = self.hull.segments[k]
        n = int(np.shape(seg.x_m)[0])
        keel = jnp.stack([seg.x_m, jnp.broadcast_to(seg.y_m, seg.x_m.shape), seg.keel_z_m], axis=-1)   # (N, 3)
        if n_points is not None and n_points > n:
            keel = keel[np.minimum(np.arange(n_points), n - 1)]
        return PlaningSurface(keel=keel, half_beam=seg.half_beam_m[0], deadrise=seg.deadrise_rad[0],
                              length=seg.x_m[-1] - seg.x_m[0])

    def surface_states(self, fc: FlightCondition) -> "PlaningSurfaceState":
        """Savitsky quantities of all the planing surfaces at this instant, stacked in the order
        of ``surfaces``: one evaluation of :meth:`surface_state_of` over their stacked parameters."""
        n_points = max(int(np.shape(self.hull.segments[k].x_m)[0]) for k in self.surfaces)
        params = [self.surface_parameters(k, n_points) for k in self.surfaces]
        stacked = jax.tree_util.tree_map(lambda *leaves: jnp.stack(leaves), *params)
        return jax.vmap(lambda p: self.surface_state_of(fc, p))(stacked)

    def surface_state(self, fc: FlightCondition, k: int) -> "PlaningSurfaceState":
        """Savitsky quantities of planing surface ``k`` (segment index) at this instant."""
        return self.surface_state_of(fc, self.surface_parameters(k))

    # ------------------------------------------------------------------ one planing surface
    def surface_state_of(self, fc: FlightCondition, surface: PlaningSurface) -> "PlaningSurfaceState":
        """Savitsky quantities of one planing surface (its :class:`PlaningSurface`) at this instant."""
        rho = fc.environment.water.density
        nu = fc.environment.water.kinematic_viscosity
        n = fc.R_b_from_ltp[:, 2]
        keel = surface.keel                                          # (N, 3)
        r_te = keel[0]
        # wetted keel chord: from the trailing edge forward along the keel polyline while it is
        # wet, to where it leaves the water (or to the bow). Its angle to the water is Savitsky's
        # trim of the equivalent prismatic surface (exactly the keel trim on a straight keel);
        # on a rising forefoot it grows, which gives a curved bow its dynamic lift.
        D = point_depth(fc, keel)
        e = keel[1:] - keel[:-1]
        run = jnp.cumprod((D > 0.0).astype(D.dtype))
        t_x = jnp.clip(safe_div(D[:-1], D[:-1] - D[1:]), 0.0, 1.0)
        frac = run[:-1] * jnp.where(run[1:] > 0.0, 1.0, t_x)
        floor = np.zeros(frac.shape[0])
        floor[0] = 1e-6
        frac = jnp.maximum(frac, floor)                              # keeps a direction at zero wetting
        chord = jnp.sum(frac[:, None] * e, axis=0)
        drop = jnp.sum(frac * (D[:-1] - D[1:]))
        chord_len = jnp.linalg.norm(chord)
        kv = chord / chord_len                                       # forward along the wetted keel
        up = jnp.stack([kv[2], 0.0 * kv[1], -kv[0]])                # (0, 1, 0) x k: keel normal, up, symmetry plane
        b = 2.0 * surface.half_beam
        beta = surface.deadrise
        beta_deg = beta / _DEG
        lam_max = surface.length / b

        d = D[0]
        tau = jnp.arcsin(jnp.clip(drop / chord_len, -1.0, 1.0))
        tau_deg = tau / _DEG
        tau_g = smooth_max(tau_deg, self.tau_floor_deg, 0.5)       # wetted-length geometry [deg]
        tau_l = relu_smooth(tau_deg, 0.2)                           # lift: none at or below zero trim
        v = self._rel_velocity(fc, r_te)
        v_h = v - dot3(v, n) * n
        V = safe_norm(v_h, _V_EPS)
        cv = V / jnp.sqrt(fc.environment.gravity.g * b)

        d_p = relu_smooth(d, 1e-4)
        tg = tau_g * _DEG
        L_K = d_p / jnp.sin(tg)
        x_s = sav.spray_root_length(b, tau_g, beta_deg)              # spray root reaches the chine
        L_C = L_K - x_s                                               # < 0: dry chines
        lam = smooth_min((L_K + relu_smooth(L_C, 1e-3)) / (2.0 * b), lam_max, 0.05)

        t11 = safe_pow(tau_l, 1.1)
        c_dyn = 0.012 * sqrt_regularised(lam, 0.05) * t11           # C_L0 dynamic part
        c_hs = 0.0055 * safe_pow(lam, 2.5) * t11                    # C_L0 hydrostatic part * C_V^2
        c_tot = c_dyn + c_hs / (cv * cv + 1e-12)

        def beta_ratio(c):                                          # C_Lbeta / C_L0, clipped at zero lift
            return _relu_c2(1.0 - 0.0065 * beta_deg * safe_pow(jnp.maximum(c, 1e-12), -0.4), 1e-3)

        r_beta = beta_ratio(c_tot)
        c_beta = c_tot * r_beta
        _, dclb_dcl0 = jax.jvp(lambda c: c * beta_ratio(c), (c_tot,), (jnp.ones_like(c_tot),))
        q_b2 = 0.5 * rho * V * V * b * b
        lift_dyn = q_b2 * c_dyn * r_beta
        load_hs = 0.5 * rho * fc.environment.gravity.g * b ** 3 * c_hs * r_beta       # Savitsky's hydrostatic lift
        drag_p = (lift_dyn + load_hs) * jnp.tan(tau_l * _DEG)

        # friction: Savitsky's D_F = 0.5 rho V_m^2 C_F S on the wetted bottom S: lambda b^2 / cos(beta)
        # with wet chines, the spray-root triangle L_K^2 b / (2 x_s cos(beta)) with dry chines (C1
        # across chine wetting); capped at the surface's length like lambda
        sec_b = b / jnp.cos(beta)
        area = smooth_min(sec_b * sav.wetted_bottom_length(L_K, x_s), lam_max * b * sec_b, 0.05 * b * sec_b)
        lam_s = jnp.maximum(lam, 1e-6)
        c_m = c_dyn - 0.0065 * beta_deg * safe_pow(c_dyn, 0.6)
        vm_arg = jnp.clip(1.0 - safe_div(c_m, lam_s * jnp.cos(tau)), 0.25, 1.0)
        V_m = V * jnp.sqrt(vm_arg)
        cf = ittc57_cf_floored(V_m * lam * b / nu) + self.roughness_cf
        D_F = planing_friction(rho, V_m, area, cf)
        # ... tangential to the bottom: the water-relative velocity's part in the plane of the wetted
        # keel and the beam (along the keel in straight running, as Savitsky and Faltinsen take it)
        v_t = v_h - dot3(v_h, up) * up
        e_f = v_t / safe_norm(v_t, _V_EPS)

        lp = lam * b * sav.centre_of_pressure_ratio(lam, cv)
        r_cp = r_te + lp * kv
        r_f = r_te + 0.5 * lam * b * kv + sav.friction_line_height(L_K, b, tau_g, beta_deg) * up
        # heave damping: B33 = 0.5 rho V b^2 dC_Lbeta/dtau, dC_Lbeta/dtau = dC_Lbeta/dC_L0 * dC_L0,dyn/dtau
        # (the dynamic lift responds to the flow angle; dC_Lbeta/dC_L0 = 1 - 0.0039 beta C_L0^-0.4)
        dcl_dtau = 1.1 * 0.012 * sqrt_regularised(lam, 0.05) * safe_pow(tau_l, 0.1) * dclb_dcl0 / _DEG
        B33 = sav.heave_damping(rho, V, b, dcl_dtau)
        return PlaningSurfaceState(r_te=r_te, k=kv, b=b, draft=d, tau_deg=tau_deg, V=V, v_h=v_h, cv=cv, L_K=L_K,
                                   L_C=L_C, lam=lam, cl0=c_tot, clbeta=c_beta, lift_dyn=lift_dyn, load_hs=load_hs,
                                   drag_p=drag_p, area=area, cf=cf, D_F=D_F, V_m=V_m, e_f=e_f, r_cp=r_cp, r_f=r_f,
                                   B33=B33)

    def _surface_wrench(self, fc: FlightCondition, s: "PlaningSurfaceState") -> Wrench:
        n = fc.R_b_from_ltp[:, 2]
        e_v = s.v_h / s.V
        F_p = -self.planing_scale * (s.lift_dyn * n + s.drag_p * e_v)
        w_cp = dot3(self._rel_velocity(fc, s.r_cp), n)
        F_p = F_p - self.planing_scale * s.B33 * w_cp * n
        F_f = -self.friction_scale * s.D_F * s.e_f
        return Wrench.from_force_at(F_p, s.r_cp) + Wrench.from_force_at(F_f, s.r_f)

    # ------------------------------------------------------------------ displacement regime
    def _displacement_wrench(self, fc: FlightCondition, imm: Immersion, b_ref) -> Wrench:
        rho = fc.environment.water.density
        nu = fc.environment.water.kinematic_viscosity
        n = imm.n_b
        r_B = imm.centre_of_buoyancy
        v = self._rel_velocity(fc, r_B)
        v_h = v - dot3(v, n) * n
        V = safe_norm(v_h, _V_EPS)
        g = fc.environment.gravity.g
        x = V * V / (g * b_ref * self.hump_cv * self.hump_cv)     # (C_V / C_Vh)^2
        load = rho * g * imm.volume
        # R_r e_v = load r_h x exp(1 - x) v_h / V, with x / V = V / (g b C_Vh^2): smooth at V = 0
        F_r = -load * self.hump_resistance_ratio * jnp.exp(1.0 - x) * (V / (g * b_ref * self.hump_cv ** 2)) * v_h
        L = jnp.maximum(imm.waterline_length, 1e-3)
        cf = ittc57_cf_floored(V * L / nu) + self.roughness_cf
        F_f = -self.friction_scale * 0.5 * rho * cf * imm.wetted_area * V * v_h
        F = F_r + F_f
        # moment r_B x F, with r_B V_sub = first moment: finite at zero immersion
        return Wrench(F, cross3(r_B, F))

    # ------------------------------------------------------------------ strips: damping, impact
    def _strip_wrench(self, fc: FlightCondition, imm: Immersion) -> Wrench:
        """Damping and impact, strip by strip (all strips at once: arrays over the sections),
        integrated over x in one product with the quadrature weights. Each strip's force lies
        along the LTP down axis n (heave damping at the waterline chord's midpoint, impact at the
        keel) or the waterline direction u (cross-flow drag at the section's centroid), so the
        strips' moments sum as r_i x (f_i n) summed = (sum f_i r_i) x n."""
        rho = fc.environment.water.density
        n, u = imm.n_b, imm.u_b
        chord = imm.chord
        v_mid, v_cen, v_keel = self._rel_velocity(fc, jnp.stack([imm.chord_mid, imm.centroid, imm.keel_b]))
        # heave/pitch damping pressure -c w_n over the waterline chord, per unit length (along -n)
        T_mean = jnp.minimum(safe_div(imm.area, chord, 1e-9), jnp.maximum(imm.sec_depth, 0.0))
        c_d = 2.0 * self.heave_damping_ratio * rho * safe_sqrt(fc.environment.gravity.g * T_mean)          # N s / m^3
        f_heave = c_d * chord * dot3(v_mid, n)
        # sway/yaw cross-flow drag 0.5 rho C_Dc T |v| v per unit length (along -u)
        T_lat = jnp.maximum(imm.sec_depth, 0.0)
        v_u = dot3(v_cen, u)
        f_cross = 0.5 * rho * self.cross_flow_cd * T_lat * jnp.abs(v_u) * v_u
        # impact: von Karman / Wagner wedge momentum z_dot^2 dm_a/dz on strips entering the water
        # (along -n), divided below by 1 + m_a,total / m
        sec = imm.sec
        z = jnp.maximum(imm.sec_depth, 0.0)
        tan_b = jnp.maximum(safe_div(sec.keel_z - sec.chine_z, sec.half_beam, 1e-9), jnp.tan(self.impact_min_deadrise))
        cot_b = 1.0 / tan_b
        c_raw = self.impact_gamma * z * cot_b
        c, dc = wedge.capped_half_width(c_raw, sec.half_beam)
        m_a = wedge.added_mass(c, rho)
        dma_dz = jnp.pi * rho * c * dc * self.impact_gamma * cot_b
        zdot = relu_smooth(dot3(v_keel, n), 1e-3)
        f_imp = dma_dz * zdot * zdot

        integrals = integrate(sec.weight, jnp.concatenate([
            jnp.stack([m_a, c_d * chord ** 3 / 12.0, f_heave, f_cross, f_imp], axis=-1),
            f_heave[:, None] * imm.chord_mid, f_cross[:, None] * imm.centroid, f_imp[:, None] * imm.keel_b], axis=-1))
        m_a_total, roll_damping, heave, cross_flow, impact = (integrals[i] for i in range(5))
        r_heave, r_cross, r_impact = integrals[5:8], integrals[8:11], integrals[11:14]
        k_imp = self.impact_scale / (1.0 + m_a_total / fc.mass)
        roll_rate = dot3(cross3(fc.omega_b, u), n)                                   # d(w_n)/ds
        m_roll = -roll_damping * roll_rate * cross3(u, n)
        F = -((heave + k_imp * impact) * n + cross_flow * u)
        M = m_roll - cross3(r_heave + k_imp * r_impact, n) - cross3(r_cross, u)
        return Wrench(F, M)

    # ------------------------------------------------------------------ the Force interface
    def evaluate_parts(self, fc: FlightCondition):
        """(total wrench, immersion, main-surface state, blend weight) at this instant."""
        imm = immerse(self.hull, fc)
        states = self.surface_states(fc)
        main = jax.tree_util.tree_map(lambda a: a[0], states)
        w = smootherstep(main.cv, self.blend_cv_low, self.blend_cv_high)
        each = jax.vmap(lambda s: self._surface_wrench(fc, s))(states)
        planing = Wrench(jnp.sum(each.force_b, axis=0), jnp.sum(each.moment_b, axis=0))
        disp = self._displacement_wrench(fc, imm, main.b)
        strips = self._strip_wrench(fc, imm)
        total = Wrench(w * planing.force_b + (1.0 - w) * disp.force_b + strips.force_b,
                       w * planing.moment_b + (1.0 - w) * disp.moment_b + strips.moment_b)
        return total, imm, main, w

    def wrench(self, fc: FlightCondition) -> Wrench:
        return self.evaluate_parts(fc)[0]

    def outputs(self, fc: FlightCondition, x) -> dict:
        total, imm, main, w = self.evaluate_parts(fc)
        out = contact_outputs(self.hull, imm, fc, self.surfaces[0])
        f, m = total.force_b, total.moment_b
        out.update({"hydro_fx_n": f[0], "hydro_fy_n": f[1], "hydro_fz_n": f[2],
                    "hydro_mx_nm": m[0], "hydro_my_nm": m[1], "hydro_mz_nm": m[2]})
        return out

    # ------------------------------------------------------------------ parameters
    @classmethod
    def from_params(cls, d: dict) -> "PlaningHydrodynamics":
        """From a plain dict (TOML table). Required: ``hull`` (table or HullGeometry). Optional
        (defaults in brackets): ``planing_surfaces`` (segment names [first segment]),
        ``planing_scale`` [1], ``friction_scale`` [1], ``roughness_cf`` [0.0004],
        ``hump_cv`` [2.5], ``hump_resistance_ratio`` [0.15], ``blend_cv_low`` [1.5],
        ``blend_cv_high`` [3], ``heave_damping_ratio`` [0.1], ``cross_flow_cd`` [1],
        ``impact_scale`` [1], ``impact_gamma`` [1 = von Karman; pi/2 = Wagner],
        ``impact_min_deadrise_deg`` [5], ``tau_floor_deg`` [1]."""
        where = "planing"
        opt = ("planing_surfaces", "planing_scale", "friction_scale", "roughness_cf", "hump_cv",
               "hump_resistance_ratio", "blend_cv_low", "blend_cv_high", "heave_damping_ratio", "cross_flow_cd",
               "impact_scale", "impact_gamma", "impact_min_deadrise_deg", "tau_floor_deg", "type")
        gravity_moved(d, where)
        check_keys(d, where, required=("hull",), optional=opt)
        hull = HullGeometry.from_params(d["hull"])
        names = d.get("planing_surfaces")
        if names is None:
            surfaces = (0,)
        else:
            if not isinstance(names, (list, tuple)) or not names or not all(isinstance(s, str) for s in names):
                raise ValueError(f"{where}: 'planing_surfaces' must be a non-empty list of hull segment names")
            surfaces = tuple(hull.segment_index(s) for s in names)
        for k in surfaces:
            seg = hull.segments[k]
            if float(np.asarray(seg.half_beam_m)[0]) <= 0.0:
                raise ValueError(f"{where}: planing surface '{seg.name}' needs a positive half-beam at its aft-most station")
        lo = number(d, "blend_cv_low", where, lo=0.5, hi=5.0, default=1.5)
        hi = number(d, "blend_cv_high", where, lo=1.0, hi=8.0, default=3.0)
        if hi <= lo + 0.1:
            raise ValueError(f"{where}: 'blend_cv_high' must exceed 'blend_cv_low' by at least 0.1, got {lo}, {hi}")
        return cls(
            hull=hull, surfaces=surfaces,
            planing_scale=number(d, "planing_scale", where, lo=0.0, hi=2.0, default=1.0),
            friction_scale=number(d, "friction_scale", where, lo=0.0, hi=3.0, default=1.0),
            roughness_cf=number(d, "roughness_cf", where, lo=0.0, hi=0.005, default=0.0004),
            hump_cv=number(d, "hump_cv", where, lo=1.0, hi=6.0, default=2.5),
            hump_resistance_ratio=number(d, "hump_resistance_ratio", where, lo=0.0, hi=0.5, default=0.15),
            blend_cv_low=lo, blend_cv_high=hi,
            heave_damping_ratio=number(d, "heave_damping_ratio", where, lo=0.0, hi=2.0, default=0.1),
            cross_flow_cd=number(d, "cross_flow_cd", where, lo=0.0, hi=3.0, default=1.0),
            impact_scale=number(d, "impact_scale", where, lo=0.0, hi=2.0, default=1.0),
            impact_gamma=number(d, "impact_gamma", where, lo=1.0, hi=math.pi / 2 + 1e-9, default=1.0),
            impact_min_deadrise=number(d, "impact_min_deadrise_deg", where, lo=1.0, hi=30.0, default=5.0) * _DEG,
            tau_floor_deg=number(d, "tau_floor_deg", where, lo=0.1, hi=5.0, default=1.0),
        )
