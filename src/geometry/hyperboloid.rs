//! Analytic hyperboloid (pbrt-v3's `hyperboloid`, issue 19): the surface
//! swept by the segment p1 → p2 turning about the object z axis by up to
//! φ_max; also the [`cone`](super::cone) (the segment (r, 0, 0) → (0, 0, h)).
//! Exact intersection as the roots of a quadratic, exact area, uniform area
//! sampling by the exact marginal.
//!
//! | Parameter      | Type      | Default   | Meaning                                     |
//! |----------------|-----------|-----------|---------------------------------------------|
//! | `p1`           | point     | (0, 0, 0) | one end of the swept segment (object space) |
//! | `p2`           | point     | (1, 1, 1) | the other end (p1.z ≠ p2.z)                 |
//! | `phimax`       | float     | 360       | sweep angle in degrees, clamped to [0, 360] |
//! | `flip_normals` | boolean   | false     | normals reversed                            |
//! | `to_world`     | transform | identity  | object → world; a similarity                |
//!
//! **Surface.** With l(v) = p1 + v Δ, Δ = p2 − p1, v ∈ [0, 1], the surface is
//! p(u, v) = R_z(φ) l(v), φ = u φ_max. Its points satisfy the quadric
//! f = x² + y² − ρ²(v) = 0, ρ²(v) = α v² + β v + γ, α = |Δ_xy|², β = 2 p1_xy·Δ_xy,
//! γ = |p1_xy|², v = (z − p1.z)/Δz: a hyperboloid of one sheet (a cone when
//! the segment's line meets the axis, a cylinder when it is parallel to it).
//! pbrt-v3 fits x² + y² = (1 + c_h z²)/a_h through p1 and p2 instead, which
//! is this surface when the line is closest to the axis at z = 0 (its φ, uv
//! and dp/du, dp/dv are already the swept segment's); elsewhere pbrt-v3's
//! surface and parametrization disagree, and this file follows the swept
//! segment, on which both of them agree.
//!
//! **Normal** (pbrt's, dp/du × dp/dv normalized): sign(Δz)·∇f/|∇f| with
//! ∇f ∝ (x, y, −(l·Δ_xy)/Δz); −n with `flip_normals`.
//!
//! **Intersection** (f64, local frame). The ray is moved to its point nearest
//! the segment's midpoint first; then |o_xy + t d_xy|² = ρ²(v0 + t v_d) is
//! a t² + 2b t + c = 0, solved without cancellation
//! ([`crate::math::stable_quadratic_roots`]; a linear equation when a = 0); the roots are tried in increasing order for
//! v ∈ [0, 1] and φ ≤ φ_max.
//!
//! **uv** (pbrt's): u = φ/φ_max with φ the angle from l(v) to the point,
//! in [0, 2π); v as above. dp/du = φ_max(−y, x, 0), dp/dv = R_z(φ)Δ.
//!
//! **Sampling.** The area element is φ_max √Q(v) du dv with
//! Q(v) = ρ²(v)Δz² + (l(v)·Δ_xy)² = A (v − v*)² + m, A = α(α + Δz²),
//! v* = −β/(2α), m = Δz² |p1_xy × Δ_xy|²/α ≥ 0 (the line's squared distance
//! from the axis times Δz²: no cancellation). Its integral
//! G(s) = ½[s√(A s² + m) + (m/√A) asinh(s√(A/m))] (s = v − v*; ½√A s|s| when
//! m = 0, √m·s when A = 0) gives the area φ_max (G(1 − v*) − G(−v*)) and the
//! exact CDF of v, inverted by safeguarded Newton to 2 ulps; φ = φ_max u₂.
//! The pdf is exactly 1/area.

use glam::{DMat4, DVec3, Vec2};

use crate::diagnostic::Result;
use crate::math::quartic::{bracketed_root, Evaluation};
use crate::properties::Props;

use super::revolved::{quadratic_roots, ray_near, similarity, Profile, RevolvedProfile, SurfaceOfRevolution};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// The swept segment in its local frame (world units).
#[derive(Clone, Copy, Debug)]
pub struct Hyperboloid {
    /// p1.
    p1: DVec3,
    /// Δ = p2 − p1 (Δz ≠ 0).
    delta: DVec3,
    /// φ_max in radians.
    phi_max: f64,
    /// (A, v*, m) of the area element √(A (v − v*)² + m).
    element: (f64, f64, f64),
}

/// The stage of `from_props` shared with the cone: (p1, p2, φ_max°) in
/// object space to the placed surface.
pub(super) fn place(
    props: &Props,
    (p1, p2, phimax): (DVec3, DVec3, f64),
    to_world: DMat4,
    flip_normals: bool,
    shape: &str,
) -> Result<SurfaceOfRevolution> {
    let (origin, axes, scale) = similarity(to_world, shape).map_err(|m| props.error(m))?;
    let surface =
        Hyperboloid::new(p1 * scale, p2 * scale, phimax.clamp(0.0, 360.0).to_radians()).map_err(|m| props.error(m))?;
    Ok(SurfaceOfRevolution::new(origin, axes, Profile::Hyperboloid(surface), flip_normals))
}

impl Hyperboloid {
    /// The `hyperboloid` shape: reads `p1`, `p2` and `phimax` and places them
    /// by `to_world` (render space, read by the loader with `flip_normals`).
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<SurfaceOfRevolution> {
        let p1 = props.point_opt("p1")?.unwrap_or(DVec3::ZERO);
        let p2 = props.point_opt("p2")?.unwrap_or(DVec3::ONE);
        let phimax = props.float("phimax", 360.0)?;
        place(props, (p1, p2, phimax), to_world, flip_normals, "hyperboloid")
    }

    /// The segment p1 → p2 swept by φ_max (radians) about z.
    pub fn new(p1: DVec3, p2: DVec3, phi_max: f64) -> std::result::Result<Self, String> {
        let delta = p2 - p1;
        if !(delta.z.abs() > 0.0) {
            return Err(format!("the swept segment's ends must differ in z (p1.z = p2.z = {})", p1.z));
        }
        if !(phi_max > 0.0) {
            return Err("'phimax' must be positive".into());
        }
        let alpha = delta.x * delta.x + delta.y * delta.y;
        let cross = p1.x * delta.y - p1.y * delta.x;
        let dz2 = delta.z * delta.z;
        let element = if alpha > 0.0 {
            let beta = 2.0 * (p1.x * delta.x + p1.y * delta.y);
            (alpha * (alpha + dz2), -beta / (2.0 * alpha), dz2 * cross * cross / alpha)
        } else {
            (0.0, 0.0, dz2 * (p1.x * p1.x + p1.y * p1.y))
        };
        let surface = Self { p1, delta, phi_max, element };
        let area = surface.area();
        if !((area as f32) > 0.0 && (area as f32).is_finite()) {
            return Err(format!("the swept segment's area {area} is not representable in single precision"));
        }
        Ok(surface)
    }

    /// The point on the segment at v.
    #[inline]
    fn line(&self, v: f64) -> DVec3 {
        self.p1 + self.delta * v
    }

    /// ∫₀^{v} √Q up to the constant G(−v*): G(v − v*).
    fn integral(&self, v: f64) -> f64 {
        let (a, vs, m) = self.element;
        let s = v - vs;
        if a == 0.0 {
            m.sqrt() * s
        } else if m == 0.0 {
            0.5 * a.sqrt() * s * s.abs()
        } else {
            0.5 * (s * (a * s * s + m).sqrt() + m / a.sqrt() * (s * (a / m).sqrt()).asinh())
        }
    }

    /// pbrt's φ of the local point q: the angle from l(v) to q about z, in [0, 2π).
    #[inline]
    fn phi(&self, q: DVec3, v: f64) -> f64 {
        let pr = self.line(v);
        (pr.x * q.y - q.x * pr.y).atan2(q.x * pr.x + q.y * pr.y).rem_euclid(TWO_PI)
    }

    #[inline]
    fn v_of(&self, z: f64) -> f64 {
        (z - self.p1.z) / self.delta.z
    }

    /// The point at angle φ and parameter v, and its normal.
    fn point(&self, phi: f64, v: f64) -> (DVec3, DVec3) {
        let (s, c) = phi.sin_cos();
        let l = self.line(v);
        let q = DVec3::new(c * l.x - s * l.y, s * l.x + c * l.y, l.z);
        (q, self.normal(q, v))
    }

    fn normal(&self, q: DVec3, v: f64) -> DVec3 {
        let l = self.line(v);
        let slope = (l.x * self.delta.x + l.y * self.delta.y) / self.delta.z;
        let n = DVec3::new(q.x, q.y, -slope) * self.delta.z.signum();
        let len = n.length();
        if len > 0.0 {
            n / len
        } else {
            DVec3::Z * self.delta.z.signum()
        }
    }
}

impl Hyperboloid {
    /// The point at texture coordinates uv (tests).
    #[cfg(test)]
    pub(super) fn at_uv(&self, uv: glam::DVec2) -> DVec3 {
        self.point(uv.x * self.phi_max, uv.y).0
    }
}

impl RevolvedProfile for Hyperboloid {
    #[inline]
    fn hit(&self, o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Option<f64> {
        let centre = DVec3::new(0.0, 0.0, self.line(0.5).z);
        let (dh, length, tc, oc) = ray_near(o, d, centre);
        // ρ²(v) along the ray: v = v0 + s·vd.
        let (v0, vd) = (self.v_of(oc.z), dh.z / self.delta.z);
        let alpha = self.delta.x * self.delta.x + self.delta.y * self.delta.y;
        let beta = 2.0 * (self.p1.x * self.delta.x + self.p1.y * self.delta.y);
        let l0 = self.line(v0);
        let a = dh.x * dh.x + dh.y * dh.y - alpha * vd * vd;
        let b = oc.x * dh.x + oc.y * dh.y - (alpha * v0 + 0.5 * beta) * vd;
        let c = (oc.x - l0.x) * (oc.x + l0.x) + (oc.y - l0.y) * (oc.y + l0.y);
        let roots = quadratic_roots(a, b, c, dh.x * dh.x + dh.y * dh.y + alpha * vd * vd)?;
        [roots.0, roots.1].into_iter().map(|s| (tc + s) / length).find(|&t| {
            if !(t > tmin && t < tmax) {
                return false;
            }
            let q = o + d * t;
            let v = self.v_of(q.z);
            (0.0..=1.0).contains(&v) && self.phi(q, v) <= self.phi_max
        })
    }

    fn project(&self, q: DVec3) -> (DVec3, DVec3) {
        let v = self.v_of(q.z).clamp(0.0, 1.0);
        let phi = self.phi(q, v);
        self.point(if phi > self.phi_max { 0.0 } else { phi }, v)
    }

    fn uv(&self, q: DVec3) -> Vec2 {
        let v = self.v_of(q.z).clamp(0.0, 1.0);
        Vec2::new((self.phi(q, v) / self.phi_max) as f32, v as f32)
    }

    fn dp_duv(&self, q: DVec3) -> (DVec3, DVec3) {
        let v = self.v_of(q.z).clamp(0.0, 1.0);
        let (s, c) = self.phi(q, v).sin_cos();
        let d = self.delta;
        (DVec3::new(-q.y, q.x, 0.0) * self.phi_max, DVec3::new(c * d.x - s * d.y, s * d.x + c * d.y, d.z))
    }

    fn area(&self) -> f64 {
        self.phi_max * (self.integral(1.0) - self.integral(0.0))
    }

    fn sample(&self, u: Vec2) -> (DVec3, DVec3) {
        let (g0, g1) = (self.integral(0.0), self.integral(1.0));
        let target = g0 + (g1 - g0) * u.x as f64;
        let (a, vs, m) = self.element;
        let cdf = |v: f64| Evaluation {
            value: self.integral(v) - target,
            slope: (a * (v - vs) * (v - vs) + m).sqrt(),
            error: 0.0,
        };
        let v = if u.x <= 0.0 { 0.0 } else { bracketed_root(&cdf, 0.0, 1.0, true) };
        self.point(self.phi_max * u.y as f64, v)
    }

    fn extent(&self) -> (f64, f64, f64) {
        let (a, b) = (self.p1, self.p1 + self.delta);
        (a.truncate().length().max(b.truncate().length()), a.z.min(b.z), a.z.max(b.z))
    }
}
