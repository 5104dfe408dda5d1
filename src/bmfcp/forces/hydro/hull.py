"""Hull geometry (stations of V-bottom sections) and its immersion in the water surface.

A hull is a set of **segments** (forebody, afterbody, a wing-tip float, ...). A segment is a
list of **stations** along body x (measured from the CM, increasing forward), each with

- ``keel_z``: keel height as a body-z coordinate (z down, so a keel 1.1 m below the CM is +1.1),
- ``half_beam``: chine half-beam,
- ``deadrise``: bottom deadrise angle at the chine (rad),
- ``deck_z``: body z of the top of the (vertical) sides,

and a lateral offset ``y`` of its centreline (0 for the main hull, +-y for floats). A section is
the convex pentagon keel -> port chine -> port deck -> starboard deck -> starboard chine.
Between stations the keel, chine and deck lines are straight (linear in x): that polyhedral-ish
surface *is* the described geometry, and the immersion below is exact for it up to the
longitudinal quadrature (composite Simpson on ``n_sub`` sub-intervals per station interval,
exact wherever the section area is a cubic in x, e.g. everywhere on a prismatic hull).

Immersion of a section is computed exactly for any heel and trim: the water surface, flat
across the section (the local elevation is sampled at the section's keel point, so waves enter
as a locally flat surface per strip), clips the pentagon edge by edge. With the origin of the
section coordinates moved onto the waterline, the closing chord contributes nothing to the
shoelace sums, so area, first moments, wetted girth and waterline chord are sums over the five
clipped edges: smooth in the pose (C1 in draft), free of branches and finite at zero immersion.
"""
from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from bmfcp.forces.base import FlightCondition
from bmfcp.forces.hydro._smooth import safe_div

_DEG = np.pi / 180.0


def _arr(v):
    return jnp.asarray(v, dtype=float)


class HullError(ValueError):
    """A bad hull description. ``field`` is the dotted path inside the hull table
    (``segments[1].x_m``), so that a loader can name the hull file and the field;
    ``str(error)`` reads ``"<where>: <text>"`` as before."""

    def __init__(self, where: str, text: str, *, field=None, value=None, allowed=None):
        self.where, self.text, self.field, self.value, self.allowed = where, text, field, value, allowed
        super().__init__(f"{where}: {text}")

    def within(self, prefix: str) -> "HullError":
        """The same error with ``prefix`` (``segments[1]``) before its field."""
        field = f"{prefix}.{self.field}" if self.field else prefix
        return HullError(self.where, self.text, field=field, value=self.value, allowed=self.allowed)


def _finite_list(v) -> bool:
    return all(np.isfinite(float(e)) for e in v)


class HullSegment(eqx.Module):
    """One run of stations (forebody, afterbody, a float). Arrays of equal length N >= 2, SI/rad."""

    x_m: jnp.ndarray = eqx.field(converter=_arr)
    keel_z_m: jnp.ndarray = eqx.field(converter=_arr)
    half_beam_m: jnp.ndarray = eqx.field(converter=_arr)
    deadrise_rad: jnp.ndarray = eqx.field(converter=_arr)
    deck_z_m: jnp.ndarray = eqx.field(converter=_arr)
    y_m: jnp.ndarray = eqx.field(converter=_arr, default=0.0)
    name: str = eqx.field(static=True, default="segment")

    @property
    def chine_z_m(self):
        return self.keel_z_m - self.half_beam_m * jnp.tan(self.deadrise_rad)

    def validate(self):
        """Check the numbers (concrete arrays only); raise :class:`HullError` naming the field."""
        x = np.asarray(self.x_m, dtype=float)
        n = x.shape[0] if x.ndim == 1 else 0
        where = f"hull segment '{self.name}'"
        for key, v in (("keel_z_m", self.keel_z_m), ("half_beam_m", self.half_beam_m),
                       ("deadrise_deg", self.deadrise_rad), ("deck_z_m", self.deck_z_m)):
            if np.asarray(v).shape != (n,):
                raise HullError(where, f"'{key}' must have one value per station ({n}), got shape {np.asarray(v).shape}",
                                field=key, allowed=f"{n} numbers (one per station of x_m)")
        if n < 2:
            raise HullError(where, f"'x_m' needs at least 2 stations, got {n}", field="x_m",
                            allowed="at least 2 stations")
        for key, v in (("x_m", x), ("keel_z_m", self.keel_z_m), ("half_beam_m", self.half_beam_m),
                       ("deadrise_deg", self.deadrise_rad), ("deck_z_m", self.deck_z_m), ("y_m", self.y_m)):
            a = np.asarray(v, dtype=float)
            if not np.all(np.isfinite(a)):
                raise HullError(where, f"'{key}' must be finite", field=key, value=a.tolist(),
                                allowed="finite numbers")
        if np.any(np.diff(x) <= 0.0):
            raise HullError(where, "'x_m' must be finite and strictly increasing (aft to forward)", field="x_m",
                            value=x.tolist(), allowed="strictly increasing (aft to forward)")
        hb = np.asarray(self.half_beam_m)
        if np.any(hb < 0.0) or np.any(hb > 50.0):
            raise HullError(where, "'half_beam_m' must be in [0, 50] m", field="half_beam_m", value=hb.tolist(),
                            allowed="0..50 m")
        dr = np.asarray(self.deadrise_rad) / _DEG
        if np.any(dr < 0.0) or np.any(dr > 60.0):
            raise HullError(where, "'deadrise_deg' must be in [0, 60] deg", field="deadrise_deg", value=dr.tolist(),
                            allowed="0..60 deg")
        chine = np.asarray(self.chine_z_m)
        if np.any(np.asarray(self.deck_z_m) > chine + 1e-12):
            raise HullError(where, "'deck_z_m' must be above the chine (deck_z <= keel_z - half_beam tan(deadrise), "
                            "z down)", field="deck_z_m", value=np.asarray(self.deck_z_m).tolist(),
                            allowed=f"<= the chine z {chine.tolist()}")
        return self

    @classmethod
    def from_params(cls, d: dict, where: str = "hull.segments") -> "HullSegment":
        """From a TOML table: x_m, keel_z_m, half_beam_m, deadrise_deg, deck_z_m (lists), y_m, name."""
        if not isinstance(d, dict):
            raise HullError(where, f"expected a table, got {type(d).__name__}", allowed="a [[segments]] table")
        required = ("x_m", "keel_z_m", "half_beam_m", "deadrise_deg", "deck_z_m")
        for key in required:
            if key not in d:
                raise HullError(where, f"missing required key '{key}' (a list of numbers, one per station)", field=key,
                                allowed="a list of numbers, one per station")
            v = d[key]
            if not isinstance(v, (list, tuple)) or any(isinstance(e, bool) or not isinstance(e, (int, float)) for e in v):
                raise HullError(where, f"'{key}' must be a list of numbers", field=key, value=v,
                                allowed="a list of numbers, one per station")
            if not _finite_list(v):
                raise HullError(where, f"'{key}' must be finite", field=key, value=v, allowed="finite numbers")
        unknown = set(d) - set(required) - {"y_m", "name"}
        if unknown:
            raise HullError(where, f"unknown key(s) {sorted(unknown)}; allowed {list(required) + ['y_m', 'name']}",
                            field=sorted(unknown)[0], allowed=", ".join(list(required) + ["y_m", "name"]))
        y = d.get("y_m", 0.0)
        if isinstance(y, bool) or not isinstance(y, (int, float)) or not np.isfinite(y) or abs(y) > 100.0:
            raise HullError(where, "'y_m' must be a number in [-100, 100] m", field="y_m", value=y,
                            allowed="-100..100 m")
        name = d.get("name", "segment")
        if not isinstance(name, str) or not name:
            raise HullError(where, "'name' must be a non-empty string", field="name", value=name,
                            allowed="a segment name such as \"forebody\"")
        seg = cls(x_m=d["x_m"], keel_z_m=d["keel_z_m"], half_beam_m=d["half_beam_m"],
                  deadrise_rad=np.asarray(d["deadrise_deg"], dtype=float) * _DEG, deck_z_m=d["deck_z_m"],
                  y_m=float(y), name=name)
        return seg.validate()


def _simpson_fractions(n_sub: int):
    s = np.linspace(0.0, 1.0, n_sub + 1)
    w = np.ones(n_sub + 1)
    w[1:-1:2] = 4.0
    w[2:-1:2] = 2.0
    return s, w / (3.0 * n_sub)


class Sections(NamedTuple):
    """Fine quadrature sections of all segments, concatenated (S sections)."""

    x: jnp.ndarray          # (S,)  station x [m]
    y_c: jnp.ndarray        # (S,)  centreline y [m]
    keel_z: jnp.ndarray     # (S,)
    chine_z: jnp.ndarray    # (S,)
    deck_z: jnp.ndarray     # (S,)
    half_beam: jnp.ndarray  # (S,)
    weight: jnp.ndarray     # (S,)  quadrature weight [m]: integral over x = sum(weight * f)
    segment: np.ndarray     # (S,)  segment index (static)


class HullGeometry(eqx.Module):
    """The hull (and floats) as a tuple of :class:`HullSegment`; ``n_sub`` even, static."""

    segments: tuple
    n_sub: int = eqx.field(static=True, default=8)

    def __init__(self, segments, n_sub: int = 8):
        self.segments = tuple(segments)
        if n_sub < 2 or n_sub % 2:
            raise ValueError(f"hull: 'n_sub' must be an even integer >= 2, got {n_sub}")
        self.n_sub = int(n_sub)

    def segment_index(self, name: str) -> int:
        for i, s in enumerate(self.segments):
            if s.name == name:
                return i
        raise ValueError(f"hull: no segment named '{name}'; have {[s.name for s in self.segments]}")

    def sections(self) -> Sections:
        """The quadrature sections of all segments, stacked (one row per section, S in all).

        Each station interval is cut at the ``n_sub`` Simpson fractions and every field is
        interpolated linearly between its two stations, as the geometry is described. The
        stations of all segments are laid side by side and the fields stacked, so this is one
        gather of the intervals' end stations and one interpolation for every field of every
        segment (``_intervals`` lists the intervals: no interval spans two segments)."""
        s, w = _simpson_fractions(self.n_sub)
        aft, seg_of = self._intervals()
        segs = self.segments

        def cat(field):
            return jnp.concatenate([jnp.broadcast_to(field(g), g.x_m.shape) for g in segs])

        keel, half_beam = cat(lambda g: g.keel_z_m), cat(lambda g: g.half_beam_m)
        chine = keel - half_beam * jnp.tan(cat(lambda g: g.deadrise_rad))      # HullSegment.chine_z_m
        st = jnp.stack([cat(lambda g: g.x_m), cat(lambda g: g.y_m), keel, chine, cat(lambda g: g.deck_z_m), half_beam])
        a, b = st[:, aft], st[:, aft + 1]                                        # (6, intervals)
        fine = (a[:, :, None] + (b - a)[:, :, None] * s[None, None, :]).reshape(6, -1)
        weight = ((b[0] - a[0])[:, None] * w[None, :]).reshape(-1)
        return Sections(x=fine[0], y_c=fine[1], keel_z=fine[2], chine_z=fine[3], deck_z=fine[4], half_beam=fine[5],
                        weight=weight, segment=np.repeat(seg_of, self.n_sub + 1))

    def _intervals(self):
        """(index of each station interval's aft station among all segments' stations laid side
        by side, the interval's segment index): static, from the segments' station counts."""
        aft, seg_of, first = [], [], 0
        for k, g in enumerate(self.segments):
            n = int(np.shape(g.x_m)[0])
            aft.append(first + np.arange(n - 1))
            seg_of.append(np.full(n - 1, k))
            first += n
        return np.concatenate(aft), np.concatenate(seg_of)

    @classmethod
    def from_params(cls, d: dict) -> "HullGeometry":
        """From a TOML table ``{segments = [ {...}, ... ], n_sub = 8}`` (see :class:`HullSegment`).
        Errors are :class:`HullError` with the field inside the table (``segments[1].x_m``)."""
        if isinstance(d, HullGeometry):
            return d
        if not isinstance(d, dict):
            raise HullError("hull", f"expected a table, got {type(d).__name__}", allowed="a hull table")
        if "segments" not in d:
            raise HullError("hull", "missing required key 'segments' (a list of segment tables, at least 1)",
                            field="segments", allowed="[[segments]] tables, at least 1")
        segs = d["segments"]
        if not isinstance(segs, (list, tuple)) or len(segs) < 1:
            raise HullError("hull", "'segments' must be a list of at least 1 segment table", field="segments",
                            allowed="[[segments]] tables, at least 1")
        unknown = set(d) - {"segments", "n_sub"}
        if unknown:
            raise HullError("hull", f"unknown key(s) {sorted(unknown)}; allowed ['segments', 'n_sub']",
                            field=sorted(unknown)[0], allowed="segments, n_sub")
        n_sub = d.get("n_sub", 8)
        if isinstance(n_sub, bool) or not isinstance(n_sub, int) or n_sub < 2 or n_sub % 2 or n_sub > 200:
            raise HullError("hull", f"'n_sub' must be an even integer in [2, 200], got {n_sub!r}", field="n_sub",
                            value=n_sub, allowed="an even integer in [2, 200]")
        built = []
        for i, sd in enumerate(segs):
            try:
                built.append(HullSegment.from_params(sd, where=f"hull.segments[{i}]"))
            except HullError as e:
                raise e.within(f"segments[{i}]") from None
        names = [b.name for b in built]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise HullError("hull", f"segment names must be unique, got {names}",
                            field=f"segments[{len(names) - 1 - names[::-1].index(dup)}].name", value=dup,
                            allowed="a different name for each segment")
        return cls(built, n_sub=n_sub)


class Immersion(NamedTuple):
    """The submerged part of the hull at one pose (body axes, about the CM)."""

    volume: jnp.ndarray            # [m^3]
    moment: jnp.ndarray            # (3,) first moment of the submerged volume, integral of r dV [m^4]
    wetted_area: jnp.ndarray       # [m^2] (bottom and sides; end faces not counted)
    waterplane_area: jnp.ndarray   # [m^2]
    waterline_length: jnp.ndarray  # [m] length of hull with a waterline chord (smoothed indicator)
    max_depth: jnp.ndarray         # [m] deepest immersion of any section point (<= 0 when dry)
    n_b: jnp.ndarray               # (3,) LTP down axis in body axes
    u_b: jnp.ndarray               # (3,) unit waterline direction across the sections (body)
    sec: Sections
    area: jnp.ndarray              # (S,) submerged section area [m^2]
    centroid: jnp.ndarray          # (S, 3) centroid of the submerged section (body) [m]
    chord: jnp.ndarray             # (S,) waterline chord [m]
    chord_mid: jnp.ndarray         # (S, 3) midpoint of the waterline chord (body) [m]
    sec_depth: jnp.ndarray         # (S,) deepest immersion of each section [m] (<= 0 when dry)
    keel_b: jnp.ndarray            # (S, 3) keel point of each section (body) [m]

    @property
    def centre_of_buoyancy(self):
        """Centroid of the submerged volume (zero vector when dry)."""
        return safe_div(self.moment, self.volume)


# The water forces' vector algebra on arrays of 3-vectors (..., 3), written out: XLA makes a
# matrix product a library call of its own, and one such call in the run's step keeps XLA from
# compiling the whole step loop as one kernel (``bmfcp.boundary.config``: the small-while-loop
# option): the seaplane's RK4 step then ran as some 900 kernels, launched one by one.
def dot3(a, b):
    """a . b over the last axis of 3-vectors (broadcast)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def rows_times(v, M):
    """``v @ M`` for 3-vectors ``v`` (..., 3) and a 3x3 ``M``: the rows of M weighted by v's components."""
    return v[..., 0:1] * M[0] + v[..., 1:2] * M[1] + v[..., 2:3] * M[2]


def integrate(weight, f):
    """The integrals over x of the strip quantities ``f`` (S, ...): sum of weight * f over the strips."""
    return jnp.sum(weight.reshape(weight.shape + (1,) * (f.ndim - 1)) * f, axis=0)


def point_depth(fc: FlightCondition, r_b):
    """Depth below the local water surface of body points ``r_b`` (..., 3) [m]; negative above."""
    p = fc.position_ltp + rows_times(r_b, fc.R_b_from_ltp)          # LTP position: p_cm + R^T r
    eta = fc.environment.water.elevation(p[..., 0], p[..., 1], fc.t)
    return p[..., 2] + eta


def immerse(hull: HullGeometry, fc: FlightCondition) -> Immersion:
    """Exact section-by-section immersion of ``hull`` at the pose in ``fc``."""
    sec = hull.sections()
    n = fc.R_b_from_ltp[:, 2]                            # LTP z (down) in body axes
    ny, nz = n[1], n[2]
    nn = jnp.maximum(ny * ny + nz * nz, 1e-12)           # zero only for a vertical hull
    inv = 1.0 / jnp.sqrt(nn)
    u2 = jnp.stack([nz, -ny]) * inv                      # waterline direction in the (y, z) plane
    u_b = jnp.stack([0.0 * ny, nz * inv, -ny * inv])

    keel_b = jnp.stack([sec.x, sec.y_c, sec.keel_z], axis=-1)            # (S, 3)
    c = point_depth(fc, keel_b) - (ny * sec.y_c + nz * sec.keel_z)      # depth at (y, z) = c + ny y + nz z

    # the pentagon's five edges, each from vertex a to vertex b: keel -> port chine -> port deck ->
    # starboard deck -> starboard chine -> keel (S, 5)
    yc, hb = sec.y_c, sec.half_beam
    port, stbd = yc - hb, yc + hb
    ay = jnp.stack([yc, port, port, stbd, stbd], axis=-1)
    by = jnp.stack([port, port, stbd, stbd, yc], axis=-1)
    az = jnp.stack([sec.keel_z, sec.chine_z, sec.deck_z, sec.deck_z, sec.chine_z], axis=-1)
    bz = jnp.stack([sec.chine_z, sec.deck_z, sec.deck_z, sec.chine_z, sec.keel_z], axis=-1)
    da = c[:, None] + ny * ay + nz * az                                                # vertex depths
    db = c[:, None] + ny * by + nz * bz

    # origin of the section coordinates on the waterline: P0 = -c (ny, nz) / (ny^2 + nz^2)
    p0y, p0z = -c * ny / nn, -c * nz / nn
    wa, wb = da > 0.0, db > 0.0
    t_star = jnp.clip(safe_div(da, da - db), 0.0, 1.0)
    t_lo = jnp.where(wa, 0.0, jnp.where(wb, t_star, 0.0))
    t_hi = jnp.where(wb, 1.0, jnp.where(wa, t_star, 0.0))
    ey, ez = by - ay, bz - az
    Ay, Az = ay + t_lo * ey - p0y[:, None], az + t_lo * ez - p0z[:, None]
    By, Bz = ay + t_hi * ey - p0y[:, None], az + t_hi * ez - p0z[:, None]
    cross = Ay * Bz - By * Az
    edge_len = jnp.sqrt(ey * ey + ez * ez + 1e-30)
    # waterline chord from the entry (dry -> wet) and exit (wet -> dry) crossings
    xy, xz = ay + t_star * ey - p0y[:, None], az + t_star * ez - p0z[:, None]
    s_cross = u2[0] * xy + u2[1] * xz
    entry = jnp.logical_and(~wa, wb)
    exit_ = jnp.logical_and(wa, ~wb)
    # each section's sums over its five clipped edges, summed at once: the shoelace area and first
    # moments, the wetted girth and the waterline positions of the entry and exit crossings
    per_edge = jnp.stack([cross, (Ay + By) * cross, (Az + Bz) * cross, (t_hi - t_lo) * edge_len,
                          jnp.where(entry, s_cross, 0.0), jnp.where(exit_, s_cross, 0.0)], axis=-1)    # (S, 5, 6)
    sums = jnp.sum(per_edge, axis=1)
    area = 0.5 * sums[:, 0]
    qy = sums[:, 1] / 6.0 + p0y * area      # integral of y dA
    qz = sums[:, 2] / 6.0 + p0z * area      # integral of z dA
    girth = sums[:, 3]
    s_in, s_out = sums[:, 4], sums[:, 5]
    chord = jnp.abs(s_out - s_in)
    s_mid = 0.5 * (s_in + s_out)
    mid_y, mid_z = p0y + u2[0] * s_mid, p0z + u2[1] * s_mid
    chord_mid = jnp.stack([sec.x, mid_y, mid_z], axis=-1)

    cen_y, cen_z = safe_div(qy, area), safe_div(qz, area)
    centroid = jnp.stack([sec.x, cen_y, cen_z], axis=-1)
    # the hull's integrals over x (composite Simpson: the sum of weight x integrand), in one product
    totals = integrate(sec.weight, jnp.stack([area, sec.x * area, qy, qz, girth, chord, chord / (chord + 1e-3)],
                                             axis=-1))
    volume, mx, my, mz, wetted, waterplane, wl_length = (totals[i] for i in range(7))
    moment = jnp.stack([mx, my, mz])
    sec_depth = jnp.max(da, axis=-1)
    return Immersion(
        volume=volume, moment=moment, wetted_area=wetted, waterplane_area=waterplane,
        waterline_length=wl_length, max_depth=jnp.max(sec_depth), n_b=n, u_b=u_b,
        sec=sec, area=area, centroid=centroid, chord=chord, chord_mid=chord_mid, sec_depth=sec_depth, keel_b=keel_b)


def hydrostatic_energy(imm: Immersion, fc: FlightCondition, density, g):
    """Potential of the buoyancy: rho g * integral of depth over the submerged volume [J].

    Exactly the potential of :class:`~bmfcp.forces.hydro.buoyancy.Buoyancy` for the discretised
    hull (each section's 2-D hydrostatics is exact), so force = -grad of this w.r.t. the pose.
    """
    sec = imm.sec
    c = point_depth(fc, imm.keel_b) - (imm.n_b[1] * sec.y_c + imm.n_b[2] * sec.keel_z)
    # integral over a section of (c + ny y + nz z) dA = c A + ny Qy + nz Qz
    qy = imm.centroid[:, 1] * imm.area
    qz = imm.centroid[:, 2] * imm.area
    per = c * imm.area + imm.n_b[1] * qy + imm.n_b[2] * qz
    return density * g * jnp.sum(sec.weight * per)
