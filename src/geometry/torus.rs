//! Analytic ring torus (`torus`, issue 19; Mitsuba has none): the tube of
//! radius r around the circle of radius R in the object's xy plane, axis z.
//! Intersection by a quartic solver that isolates the real roots and polishes
//! them on a cancellation-free factor of the implicit equation, exact area,
//! uniform area sampling.
//!
//! | Parameter      | Type      | Default  | Meaning                                          |
//! |----------------|-----------|----------|--------------------------------------------------|
//! | `major_radius` | float     | 1        | R: radius of the tube's centre circle (> 0)      |
//! | `minor_radius` | float     | 0.25     | r: radius of the tube (0 < r < R: a ring torus)  |
//! | `flip_normals` | boolean   | false    | normals point inward                             |
//! | `to_world`     | transform | identity | object → world; a similarity (no shear, uniform scale) |
//!
//! **Surface.** With ρ = √(x² + y²) the distance from the axis,
//! F(p) = (|p|² + R² − r²)² − 4R²ρ² = g₋·g₊, g∓ = (ρ ∓ R)² + z² − r², and
//! the torus is F = 0. For a ring torus g₊ ≥ R² − r² > 0, so F and g₋ have
//! the same zeros and signs (g₋ < 0 inside the tube). g₋ = (e − r)(e + r) + z²
//! with e = ρ − R has no cancellation beyond that of the distance itself,
//! while the expanded quartic cancels R⁴-sized terms (8 of 16 digits lost at
//! r/R = 1e−4). Normal ∇g₋/|∇g₋| = (cos θ cos φ, cos θ sin φ, sin θ),
//! outward (the shared frame: [`super::revolved`]).
//!
//! **Intersection** (f64, local frame, the choice and its error bound).
//! 1. The ray is moved to its point closest to the torus's centre:
//!    o' = o + t_c d̂, t_c = −o·d̂, |d̂| = 1. A ray farther than R + r from the
//!    centre misses; otherwise the chord of the bounding sphere is
//!    |s| ≤ √((R + r)² − |o'|²) along p(s) = o' + s d̂. Moving the origin
//!    keeps the quartic's coefficients O(1) for rays from far away (a ray
//!    from 10⁴R would otherwise give coefficients up to 10¹⁶R⁴).
//! 2. In the scaled variable x = s/R the quartic F(p(s))/R⁴ is
//!    x⁴ + 4w x³ + (4w² + 2κ − 4a) x² + (4wκ − 8b) x + g₋g₊/R⁴, with
//!    w = o'·d̂/R (≈ 0), κ = (|o'|² + R² − r²)/R², a = d̂x² + d̂y², b = (o'x d̂x +
//!    o'y d̂y)/R, and the constant term from the factored g₋g₊ at o'.
//! 3. Its real roots are isolated by the roots of its derivative, a cubic
//!    solved in closed form ([`crate::math::quartic`]): between consecutive
//!    ones F is monotone and holds at most one root, found where g₋ changes
//!    sign (no Sturm sequence needed, no Ferrari formula, whose resolvent
//!    cubic loses all digits at double roots).
//! 4. Each bracket is polished by safeguarded Newton on g₋(p(s)) itself, to
//!    2 ulps. The root's error is then that of evaluating g₋: with e, z and r
//!    of size ≤ r + ulp-level errors ε(R + |o'|) in ρ, |δs| ≤ ~4ε(R + |o'|)
//!    /|cos ∠(d̂, n)| + 2 ulp(s): a few ulps of the torus's size, independent
//!    of r/R (down to 1e−4 and below) and of the distance of the ray's
//!    origin. Only for a ray within ~ε(R + |o'|) of tangency can the two
//!    roots of a grazing chord be missed or merged (the breakpoint between
//!    them is only that accurate), which no f64 solver can resolve.
//!
//! **uv** (pbrt's torus convention): u = φ/(2π), φ = atan2(y, x) in [0, 2π);
//! v = θ/(2π), θ = atan2(z, ρ − R) in [0, 2π) around the tube, 0 on the outer
//! equator. dp/du = 2π(−y, x, 0), dp/dv = 2πr(−sin θ cos φ, −sin θ sin φ,
//! cos θ); dp/du × dp/dv points outward.
//!
//! **Sampling.** The area element is r(R + r cos θ) dθ dφ, area 4π²Rr. φ is
//! uniform (2πu₂), θ has the exact marginal (R + r cos θ)/(2πR), whose CDF
//! (Rθ + r sin θ)/(2πR) = u₁ is inverted by safeguarded Newton to 2 ulps
//! (monotone: its slope is ≥ R − r > 0): the pdf is exactly 1/area, per
//! steradian pdf_A·dist²/|cos| ([`area_to_solid_angle`](super::area_to_solid_angle)).

use glam::{DMat4, DVec3, Vec2};

use crate::diagnostic::Result;
use crate::math::quartic::{bracketed_root, for_each_root, Evaluation};
use crate::properties::Props;

use super::revolved::{similarity, Profile, RevolvedProfile, SurfaceOfRevolution};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// A ring torus in its local frame (world units): centre circle radius R
/// in the xy plane, tube radius r < R.
#[derive(Clone, Copy, Debug)]
pub struct Torus {
    /// R.
    major: f64,
    /// r.
    minor: f64,
}

impl Torus {
    /// The `torus` shape: reads `major_radius` and `minor_radius` and places
    /// them by `to_world` (render space, read by the loader with
    /// `flip_normals`).
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<SurfaceOfRevolution> {
        let major = props.float("major_radius", 1.0)?;
        let minor = props.float("minor_radius", 0.25)?;
        if !(major > 0.0) {
            return Err(props.error(format!("'major_radius' must be positive, got {major}")));
        }
        if !(minor > 0.0 && minor < major) {
            return Err(props.error(format!(
                "'minor_radius' must be positive and less than 'major_radius' {major} (a ring torus), got {minor}"
            )));
        }
        let (origin, axes, scale) = similarity(to_world, "torus").map_err(|m| props.error(m))?;
        let torus = Self::new(major * scale, minor * scale).map_err(|m| props.error(m))?;
        Ok(SurfaceOfRevolution::new(origin, axes, Profile::Torus(torus), flip_normals))
    }

    /// The torus of world radii R > r > 0.
    pub fn new(major: f64, minor: f64) -> std::result::Result<Self, String> {
        let representable = |x: f64| (x as f32) > 0.0 && (x as f32).is_finite();
        if !(representable(major) && representable(minor) && representable(major * minor)) {
            return Err(format!(
                "major radius {major} and minor radius {minor} are not representable in single precision"
            ));
        }
        Ok(Self { major, minor })
    }

    /// (R, r).
    pub fn radii(&self) -> (f64, f64) {
        (self.major, self.minor)
    }

    /// g₋ = (ρ − R)² + z² − r² at p, and its derivative along the unit d.
    #[inline]
    fn tube(&self, p: DVec3, d: DVec3) -> (f64, f64) {
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let e = rho - self.major;
        let value = (e - self.minor) * (e + self.minor) + p.z * p.z;
        let radial = if rho > 0.0 { (p.x * d.x + p.y * d.y) / rho } else { 0.0 };
        (value, 2.0 * (e * radial + p.z * d.z))
    }

    /// All roots s, ascending, of the ray p(s) = o' + s d̂ (|d̂| = 1, o' its
    /// point nearest the centre) in (lo, hi), until `visit` returns false.
    fn roots_along(&self, oc: DVec3, dh: DVec3, lo: f64, hi: f64, visit: impl FnMut(f64) -> bool) {
        let (big, small) = (self.major, self.minor);
        let m2 = oc.length_squared();
        let kappa = (m2 + (big - small) * (big + small)) / (big * big);
        let w = oc.dot(dh) / big;
        let a = dh.x * dh.x + dh.y * dh.y;
        let b = (oc.x * dh.x + oc.y * dh.y) / big;
        let rho = (oc.x * oc.x + oc.y * oc.y).sqrt();
        let (minus, _) = self.tube(oc, dh);
        let plus = (rho + big) * (rho + big) + oc.z * oc.z - small * small;
        let c0 = minus / (big * big) * (plus / (big * big));
        let quartic = [c0, 4.0 * w * kappa - 8.0 * b, 4.0 * w * w + 2.0 * kappa - 4.0 * a, 4.0 * w, 1.0];
        let f = |x: f64| {
            let (value, slope) = self.tube(oc + dh * (big * x), dh);
            Evaluation { value, slope: slope * big, error: 0.0 }
        };
        let mut visit = visit;
        for_each_root(&quartic, lo / big, hi / big, f, |x| visit(x * big));
    }
}

impl RevolvedProfile for Torus {
    #[inline]
    fn hit(&self, o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Option<f64> {
        let length = d.length();
        let dh = d / length;
        let tc = -o.dot(dh);
        let oc = o + dh * tc;
        let outer = self.major + self.minor;
        let reach = outer * outer * (1.0 + 1e-9) - oc.length_squared();
        if !(reach > 0.0) {
            return None;
        }
        let half = reach.sqrt();
        // The slab |z| ≤ r: the chord's z range must reach it.
        let (z0, z1) = (oc.z - half * dh.z.abs(), oc.z + half * dh.z.abs());
        let slab = self.minor * (1.0 + 1e-9);
        if z0 > slab || z1 < -slab {
            return None;
        }
        let (lo, hi) = ((tmin * length - tc).max(-half), (tmax * length - tc).min(half));
        let mut first = None;
        self.roots_along(oc, dh, lo, hi, |s| {
            let t = (tc + s) / length;
            if t > tmin && t < tmax {
                first = Some(t);
                return false;
            }
            true
        });
        first
    }

    fn project(&self, q: DVec3) -> (DVec3, DVec3) {
        let rho = (q.x * q.x + q.y * q.y).sqrt();
        let (cos_phi, sin_phi) = if rho > 0.0 { (q.x / rho, q.y / rho) } else { (1.0, 0.0) };
        let (e, z) = (rho - self.major, q.z);
        let len = e.hypot(z);
        let (cos_theta, sin_theta) = if len > 0.0 { (e / len, z / len) } else { (1.0, 0.0) };
        self.point(cos_phi, sin_phi, cos_theta, sin_theta)
    }

    fn uv(&self, q: DVec3) -> Vec2 {
        let rho = (q.x * q.x + q.y * q.y).sqrt();
        let phi = q.y.atan2(q.x).rem_euclid(TWO_PI);
        let theta = q.z.atan2(rho - self.major).rem_euclid(TWO_PI);
        Vec2::new((phi / TWO_PI) as f32 % 1.0, (theta / TWO_PI) as f32 % 1.0)
    }

    fn dp_duv(&self, q: DVec3) -> (DVec3, DVec3) {
        let (p, n) = self.project(q);
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let (cos_phi, sin_phi) = if rho > 0.0 { (p.x / rho, p.y / rho) } else { (1.0, 0.0) };
        let (sin_theta, cos_theta) = (n.z, n.x * cos_phi + n.y * sin_phi);
        let dv = DVec3::new(-sin_theta * cos_phi, -sin_theta * sin_phi, cos_theta) * (TWO_PI * self.minor);
        (DVec3::new(-p.y, p.x, 0.0) * TWO_PI, dv)
    }

    fn area(&self) -> f64 {
        TWO_PI * TWO_PI * self.major * self.minor
    }

    fn sample(&self, u: Vec2) -> (DVec3, DVec3) {
        let phi = TWO_PI * u.y as f64;
        let ratio = self.minor / self.major;
        let target = TWO_PI * u.x as f64;
        // CDF·2π = θ + (r/R) sin θ, increasing from 0 to 2π.
        let cdf = |theta: f64| Evaluation {
            value: theta + ratio * theta.sin() - target,
            slope: 1.0 + ratio * theta.cos(),
            error: 0.0,
        };
        let theta = if target <= 0.0 { 0.0 } else { bracketed_root(&cdf, 0.0, TWO_PI, true) };
        self.point(phi.cos(), phi.sin(), theta.cos(), theta.sin())
    }

    fn extent(&self) -> (f64, f64, f64) {
        (self.major + self.minor, -self.minor, self.minor)
    }
}

impl Torus {
    /// The point at angles φ (around z) and θ (around the tube), and its
    /// outward normal.
    #[inline]
    fn point(&self, cos_phi: f64, sin_phi: f64, cos_theta: f64, sin_theta: f64) -> (DVec3, DVec3) {
        let rho = self.major + self.minor * cos_theta;
        let n = DVec3::new(cos_theta * cos_phi, cos_theta * sin_phi, sin_theta);
        (DVec3::new(rho * cos_phi, rho * sin_phi, self.minor * sin_theta), n)
    }
}
