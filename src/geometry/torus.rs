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
    /// The point at texture coordinates uv (tests).
    #[cfg(test)]
    pub(super) fn at_uv(&self, uv: glam::DVec2) -> DVec3 {
        let (phi, theta) = (uv.x * TWO_PI, uv.y * TWO_PI);
        self.point(phi.cos(), phi.sin(), theta.cos(), theta.sin()).0
    }

    /// The point at angles φ (around z) and θ (around the tube), and its
    /// outward normal.
    #[inline]
    fn point(&self, cos_phi: f64, sin_phi: f64, cos_theta: f64, sin_theta: f64) -> (DVec3, DVec3) {
        let rho = self.major + self.minor * cos_theta;
        let n = DVec3::new(cos_theta * cos_phi, cos_theta * sin_phi, sin_theta);
        (DVec3::new(rho * cos_phi, rho * sin_phi, self.minor * sin_theta), n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::EmitterPoint;
    use crate::math::Ray;
    use crate::properties::with_props;
    use crate::sampling::Pcg32;
    use crate::stats::chi2::chi2_test_directions;
    use glam::{DQuat, Vec3};

    fn read(xml: &str, to_world: DMat4) -> Result<SurfaceOfRevolution> {
        with_props(&format!(r#"<shape type="torus">{xml}</shape>"#), |p| Torus::from_props(p, to_world, false))
    }

    fn torus_of(s: &SurfaceOfRevolution) -> Torus {
        match s.profile() {
            Profile::Torus(t) => *t,
            _ => unreachable!("a torus"),
        }
    }

    /// Signed distance to the tube, √((ρ − R)² + z²) − r (1-Lipschitz).
    fn distance(big: f64, small: f64, p: DVec3) -> f64 {
        ((p.x * p.x + p.y * p.y).sqrt() - big).hypot(p.z) - small
    }

    /// The first hit by sphere tracing on the signed distance (never steps
    /// over the surface: each step is at most the distance to it), converged
    /// to 1e−13·R; also the least |distance| met away from the hit (steps
    /// farther than 1e−6·r from the surface; ∞ when the tracer gives up
    /// after 50000 steps): a ray passing closer than the solvers' resolution
    /// is ambiguous.
    /// The third value is the least |distance| of all steps before the last.
    fn sphere_trace(big: f64, small: f64, o: DVec3, d: DVec3) -> (Option<f64>, f64, f64) {
        let (mut t, mut closest, mut any) = (0.0, f64::INFINITY, f64::INFINITY);
        let start = distance(big, small, o).signum();
        for _ in 0..50_000 {
            let dist = distance(big, small, o + d * t);
            if dist.signum() != start || dist.abs() < 1e-13 * big {
                return (Some(t), closest, any);
            }
            any = any.min(dist.abs());
            if dist.abs() > 1e-6 * small {
                closest = closest.min(dist.abs());
            }
            t += dist.abs();
            if t > 100.0 * (big + o.length()) {
                return (None, closest, any);
            }
        }
        (None, 0.0, 0.0)
    }

    /// First hits against sphere tracing for r/R = 0.25 … 1e−4: rays from
    /// anywhere around the torus aimed at points within ±2r of the tube
    /// (hits, grazing rays, misses, rays through the hole), and from points
    /// inside the tube. Every hit lies on the tube to 1e−12·R, agrees with
    /// the tracer to 1e−9·R, and a hit is missed (or invented) only where the
    /// ray passes within 1e−9·R of the surface.
    #[test]
    fn first_hits_match_sphere_tracing() {
        let mut rng = Pcg32::new(7, 1);
        let mut u = || rng.next_f32() as f64;
        for ratio in [0.25, 1e-2, 1e-3, 1e-4] {
            let (big, small) = (1.0, ratio);
            let torus = Torus::new(big, small).unwrap();
            let (mut hits, mut ambiguous) = (0, 0);
            for k in 0..3000 {
                let phi = TWO_PI * u();
                let target = DVec3::new(phi.cos(), phi.sin(), 0.0) * big
                    + DVec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * (4.0 * small);
                let o = if k % 3 == 0 {
                    let (a, b) = (TWO_PI * u(), TWO_PI * u());
                    DVec3::new(a.cos(), a.sin(), 0.0) * (big + 0.9 * small * b.cos())
                        + DVec3::Z * (0.9 * small * b.sin())
                } else {
                    DVec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 6.0
                };
                let d = (target - o).normalize();
                let found = torus.hit(o, d, 0.0, f64::INFINITY);
                let (reference, _, closest) = sphere_trace(big, small, o, d);
                match (found, reference) {
                    (Some(t), Some(e)) => {
                        hits += 1;
                        let residual = distance(big, small, o + d * t);
                        assert!(residual.abs() <= 1e-12, "r/R {ratio}: residual {residual} at t {t}");
                        if (t - e).abs() > 1e-9 {
                            // The tracer converged on a near miss before the true hit.
                            assert!(closest < 1e-9 || t < e, "r/R {ratio}: t {t} vs traced {e} (closest {closest})");
                            ambiguous += 1;
                        }
                    }
                    (None, None) => {}
                    _ => {
                        assert!(closest < 1e-9, "r/R {ratio}: {found:?} vs traced {reference:?}, closest {closest}");
                        ambiguous += 1;
                    }
                }
            }
            assert!(hits > 1000 && ambiguous < 10, "r/R {ratio}: {hits} hits, {ambiguous} ambiguous");
        }
    }

    /// Rays along the axis pass through the hole; rays in the equatorial
    /// plane through the centre hit the inner equator at R − r; rays tangent
    /// to the top circle z = r (double roots) and rays skimming it by ±1e−6r.
    #[test]
    fn hole_equator_and_tangent_rays() {
        for ratio in [0.5, 1e-4] {
            let torus = Torus::new(1.0, ratio).unwrap();
            assert!(torus.hit(DVec3::new(0.0, 0.0, 5.0), -DVec3::Z, 0.0, f64::INFINITY).is_none());
            let t = torus.hit(DVec3::new(-3.0, 0.0, 0.0), DVec3::X, 0.0, f64::INFINITY).unwrap();
            assert!((t - (2.0 - ratio)).abs() < 1e-14, "{t}");
            let t = torus.hit(DVec3::ZERO, DVec3::new(0.6, 0.8, 0.0), 0.0, f64::INFINITY).unwrap();
            assert!((t - (1.0 - ratio)).abs() < 1e-14, "through the hole: {t}");
            // Tangent to the top of the tube along x at y = 1: a double root at x = 0.
            for (dz, expect_hit) in [(-1e-6, true), (1e-6, false)] {
                let o = DVec3::new(-2.0, 1.0, ratio * (1.0 + dz));
                let hit = torus.hit(o, DVec3::X, 0.0, f64::INFINITY);
                assert_eq!(hit.is_some(), expect_hit, "r/R {ratio} dz {dz}: {hit:?}");
                if let Some(t) = hit {
                    // ρ − R = r·√(1 − (1 + dz)²) where the ray enters, ρ² = x² + 1.
                    let e = ratio * (1.0 - (1.0 + dz) * (1.0 + dz)).sqrt();
                    let expected = 2.0 - ((1.0 + e) * (1.0 + e) - 1.0).sqrt();
                    assert!((t - expected).abs() < 1e-10, "{t} vs {expected}");
                }
            }
        }
    }

    /// From inside the tube at scales 1e−4 … 1e4 and 1e4 from the origin
    /// (r/R = 0.3 and 1e−3): every ray hits, the hit point lies within its
    /// error bound of the tube, the normal faces the ray, and the ray spawned
    /// onward does not hit the same point again, while the ray spawned back
    /// into the tube finds the wall again.
    #[test]
    fn rays_from_inside_at_every_scale_and_offset() {
        for (scale, offset, ratio) in
            [(1.0, 0.0, 0.3), (1e-4, 0.0, 0.3), (1e4, 0.0, 0.3), (1.0, 1e4, 0.3), (1.0, 0.0, 1e-3), (1e3, 0.0, 1e-3)]
        {
            let to_world = DMat4::from_scale_rotation_translation(
                DVec3::splat(scale),
                DQuat::from_axis_angle(DVec3::new(0.3, -1.0, 0.2).normalize(), 0.7),
                DVec3::new(offset, -offset, 0.5 * offset),
            );
            let xml = format!(r#"<float name="minor_radius" value="{ratio}"/>"#);
            let surface = read(&xml, to_world).unwrap();
            let torus = torus_of(&surface);
            let (big, small) = torus.radii();
            let mut rng = Pcg32::new(3, 9);
            for _ in 0..400 {
                let (a, b, c) = (rng.next_f32() as f64, rng.next_f32() as f64, rng.next_f32() as f64);
                let local = DVec3::new(
                    (1.0 + 0.5 * ratio * (TWO_PI * b).cos()) * (TWO_PI * a).cos(),
                    (1.0 + 0.5 * ratio * (TWO_PI * b).cos()) * (TWO_PI * a).sin(),
                    0.5 * ratio * (TWO_PI * b).sin() * c,
                );
                let o = to_world.transform_point3(local).as_vec3();
                let d = crate::sampling::warp::sample_uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
                let ray = Ray::new(o, d);
                let t = surface.intersect(&ray).expect("a ray from inside the tube hits it");
                let (p, p_error, n) = surface.surface_point(&ray, t);
                let q = surface.local_point(p);
                let off = distance(big, small, q);
                let bound = p_error.as_dvec3().length();
                assert!(off.abs() <= bound, "scale {scale} offset {offset}: off by {off}, bound {bound}");
                assert!(n.dot(d) > 0.0, "outward normal seen from inside");
                let spawn = |dir: Vec3| Ray::new(crate::math::offset_ray_origin(p, p_error, n, dir), dir);
                if let Some(t2) = surface.intersect(&spawn(d)) {
                    assert!(t2 as f64 > 1e-3 * small, "scale {scale} offset {offset} r/R {ratio}: re-hit at {t2}");
                }
                let back = spawn(-d);
                let t_back = surface.intersect(&back).expect("back into the tube: hits the wall");
                assert!(t_back as f64 > 1e-3 * small, "scale {scale}: self-hit {t_back}");
            }
        }
    }

    #[test]
    fn normal_is_the_normalized_gradient_and_uv_derivatives_match() {
        let to_world = DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0))
            * DMat4::from_axis_angle(DVec3::new(1.0, 1.0, 0.0).normalize(), 0.5)
            * DMat4::from_scale(DVec3::splat(1.5));
        let xml = r#"<float name="major_radius" value="2"/><float name="minor_radius" value="0.5"/>"#;
        let surface = read(xml, to_world).unwrap();
        let mirror = to_world * DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0));
        let mirrored = read(xml, mirror).unwrap();
        let flipped =
            with_props(&format!(r#"<shape type="torus">{xml}</shape>"#), |p| Torus::from_props(p, to_world, true))
                .unwrap();
        // ∇F of the object torus F = (|p|² + R² − r²)² − 4R²ρ², mapped by M⁻ᵀ.
        let gradient_normal = |m: DMat4, p: Vec3| {
            let inverse = m.inverse();
            let l = inverse.transform_point3(p.as_dvec3());
            let k = l.length_squared() + 4.0 - 0.25;
            let g = DVec3::new(4.0 * k * l.x - 32.0 * l.x, 4.0 * k * l.y - 32.0 * l.y, 4.0 * k * l.z);
            inverse.transpose().transform_vector3(g).normalize().as_vec3()
        };
        for k in 0..32 {
            let u = Vec2::new((k as f32 + 0.5) / 32.0, ((k * 7) % 32) as f32 / 32.0 + 0.01);
            let ps = surface.sample_direction(Vec3::splat(9.0), u).unwrap();
            let expected = gradient_normal(to_world, ps.p);
            assert!((ps.n - expected).length() < 1e-5, "{} vs {expected}", ps.n);
            assert!((flipped.sample_direction(Vec3::splat(9.0), u).unwrap().n + expected).length() < 1e-5);
            let m = mirrored.sample_direction(Vec3::splat(9.0), u).unwrap();
            assert!((m.n - gradient_normal(mirror, m.p)).length() < 1e-5, "a mirror keeps normals outward");
            // dp/du × dp/dv is outward; finite differences of uv along dp/du, dp/dv.
            let (du, dv) = surface.dp_duv(ps.p);
            assert!(du.cross(dv).normalize().dot(expected) > 0.999, "dp/du × dp/dv outward");
            let uv = surface.uv(ps.p);
            let h = 1e-4f32;
            let step = |v: Vec3| {
                let ray = Ray::new(ps.p + v * h + expected * 0.1, -expected);
                let t = surface.intersect(&ray).unwrap();
                surface.uv(surface.surface_point(&ray, t).0)
            };
            let (a, b) = (step(du) - uv, step(dv) - uv);
            let wrap = |x: f32| x - x.round();
            assert!((wrap(a.x) - h).abs() < 2e-5 && wrap(a.y).abs() < 2e-5, "du: {a}");
            assert!(wrap(b.x).abs() < 2e-5 && (wrap(b.y) - h).abs() < 2e-5, "dv: {b}");
        }
    }

    /// Area sampling as seen from a point inside the tube: the solid-angle
    /// density summed over every hit along each direction, α = 1e−3 (the
    /// samples' uv histogram is `revolved::tests::area_sampling_is_uniform_chi_square`).
    #[test]
    fn area_sampling_from_inside_chi_square() {
        let xml = r#"<float name="major_radius" value="1"/><float name="minor_radius" value="0.6"/>"#;
        let to_world = DMat4::from_axis_angle(DVec3::X, 0.4);
        let surface = read(xml, to_world).unwrap();
        let torus = torus_of(&surface);
        let alpha = 1e-3;
        let pdf_a = 1.0 / torus.area();
        let reference = to_world.transform_point3(DVec3::new(0.9, 0.3, 0.1));
        let result = chi2_test_directions(
            |u| {
                surface
                    .sample_direction(reference.as_vec3(), u)
                    .map(|ps| (ps.p.as_dvec3() - reference).normalize().as_vec3())
            },
            |w| {
                let (o, d) = surface.local_ray(&Ray::new(reference.as_vec3(), w));
                let (mut total, mut tmin) = (0.0, 0.0);
                while let Some(t) = torus.hit(o, d, tmin, f64::INFINITY) {
                    let (_, n) = torus.project(o + d * t);
                    total += pdf_a * t * t / n.dot(d).abs();
                    tmin = t * (1.0 + 1e-9);
                }
                total
            },
            200_000,
            (41, 80),
            16,
            17,
        );
        assert!(result.p_value > alpha, "{result:?}");
        assert!((result.pdf_integral - 1.0).abs() < 0.01, "{result:?}");
    }

    #[test]
    fn area_bounds_and_pdf() {
        let to_world = DMat4::from_translation(DVec3::new(0.0, 1.0, 0.0)) * DMat4::from_scale(DVec3::splat(2.0));
        let surface = read(r#"<float name="minor_radius" value="0.5"/>"#, to_world).unwrap();
        assert!((surface.area() as f64 - 4.0 * std::f64::consts::PI.powi(2) * 2.0 * 1.0).abs() < 1e-4);
        let (lo, hi) = surface.bounds();
        assert!((lo - Vec3::new(-3.0, -2.0, -1.0)).length() < 1e-5 && (hi - Vec3::new(3.0, 4.0, 1.0)).length() < 1e-5);
        let reference = Vec3::new(4.0, -1.0, 2.0);
        let mut rng = Pcg32::new(1, 1);
        for _ in 0..1000 {
            let ps = surface.sample_direction(reference, Vec2::new(rng.next_f32(), rng.next_f32())).unwrap();
            assert!(ps.p.cmpge(lo - 1e-5).all() && ps.p.cmple(hi + 1e-5).all());
            let pdf = surface.pdf_direction(&EmitterPoint::between(reference, ps.p, ps.n));
            assert!((pdf - ps.pdf_solid_angle).abs() <= 1e-5 * pdf);
        }
    }

    /// The textbook solver the issue compares against: the quartic in the
    /// ray parameter t expanded from the world-space ray, solved by Ferrari's
    /// closed form (resolvent cubic by Cardano, two quadratics by the naive
    /// formula), all in f64. The first root > 0, if any.
    fn ferrari_first_hit(big: f64, small: f64, o: DVec3, d: DVec3) -> Option<f64> {
        let (dd, od, oo) = (d.dot(d), o.dot(d), o.dot(o));
        let k = oo + big * big - small * small;
        let four_r2 = 4.0 * big * big;
        // (dd t² + 2 od t + k)² − 4R²((ox + t dx)² + (oy + t dy)²).
        let c4 = dd * dd;
        let c3 = 4.0 * dd * od;
        let c2 = 4.0 * od * od + 2.0 * dd * k - four_r2 * (d.x * d.x + d.y * d.y);
        let c1 = 4.0 * od * k - 2.0 * four_r2 * (o.x * d.x + o.y * d.y);
        let c0 = k * k - four_r2 * (o.x * o.x + o.y * o.y);
        let (a, b, c, e) = (c3 / c4, c2 / c4, c1 / c4, c0 / c4);
        let p = b - 3.0 * a * a / 8.0;
        let q = c - a * b / 2.0 + a * a * a / 8.0;
        let r = e - a * c / 4.0 + a * a * b / 16.0 - 3.0 * a.powi(4) / 256.0;
        // Resolvent m³ + p m² + (p²/4 − r) m − q²/8 = 0: its largest real root by Cardano.
        let (b2, b1, b0) = (p, p * p / 4.0 - r, -q * q / 8.0);
        let (pp, qq) = (b1 - b2 * b2 / 3.0, 2.0 * b2.powi(3) / 27.0 - b2 * b1 / 3.0 + b0);
        let disc = qq * qq / 4.0 + pp.powi(3) / 27.0;
        let m = if disc >= 0.0 {
            (-qq / 2.0 + disc.sqrt()).cbrt() + (-qq / 2.0 - disc.sqrt()).cbrt() - b2 / 3.0
        } else {
            let rr = (-pp.powi(3) / 27.0).sqrt();
            2.0 * rr.cbrt() * ((-qq / (2.0 * rr)).clamp(-1.0, 1.0).acos() / 3.0).cos() - b2 / 3.0
        };
        if !(m > 0.0) {
            return None;
        }
        let s = (2.0 * m).sqrt();
        let mut first: Option<f64> = None;
        for sign in [1.0, -1.0] {
            // y² ± s y + (p/2 + m ∓ q/(2s)) = 0.
            let (bq, cq) = (sign * s, p / 2.0 + m - sign * q / (2.0 * s));
            let disc = bq * bq - 4.0 * cq;
            if disc < 0.0 {
                continue;
            }
            for y in [(-bq - disc.sqrt()) / 2.0, (-bq + disc.sqrt()) / 2.0] {
                let t = y - a / 4.0;
                if t > 0.0 && first.is_none_or(|f| t < f) {
                    first = Some(t);
                }
            }
        }
        first
    }

    /// The stiff-case rows of the README (issue 19): the isolating solver
    /// against the naive Ferrari solver on 1000 rays per case, each judged
    /// against sphere tracing (rays passing within 1e−6·r of the surface
    /// before their hit are left out as ambiguous): the count of wrong or missed hits (hit/miss
    /// differs, or |t − t_ref| > r/10) and the largest |t − t_ref|/R of the
    /// others. Asserts penumbra's: no wrong hit and errors below 1e−9·R.
    #[test]
    fn stiff_cases_against_a_naive_ferrari_solver() {
        // (name, r/R, distance of the ray origins, target spread in units of r)
        let cases = [
            ("r/R = 1e-3", 1e-3, 3.0, 2.0),
            ("grazing (±1e-3 r of the silhouette), r/R = 0.25", 0.25, 3.0, 0.0),
            ("origin 1e4 R away, r/R = 0.25", 0.25, 1e4, 2.0),
            ("origin 1e4 R away, r/R = 1e-3", 1e-3, 1e4, 2.0),
        ];
        let mut rng = Pcg32::new(5, 3);
        for (name, ratio, far, spread) in cases {
            let (big, small) = (1.0, ratio);
            let torus = Torus::new(big, small).unwrap();
            let (mut considered, mut wrong, mut worst) = ([0usize; 2], [0usize; 2], [0.0f64; 2]);
            for _ in 0..1000 {
                let mut u = || rng.next_f32() as f64;
                let (phi, theta) = (TWO_PI * u(), TWO_PI * u());
                let dir = {
                    let z = 2.0 * u() - 1.0;
                    let a = TWO_PI * u();
                    DVec3::new((1.0 - z * z).sqrt() * a.cos(), (1.0 - z * z).sqrt() * a.sin(), z)
                };
                let o = dir * far;
                let on_circle = DVec3::new(phi.cos(), phi.sin(), 0.0) * big;
                let target = if spread > 0.0 {
                    on_circle + DVec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * (spread * small)
                } else {
                    // A point on the tube's silhouette as seen from o, moved ±1e−3 r.
                    let n = DVec3::new(theta.cos() * phi.cos(), theta.cos() * phi.sin(), theta.sin());
                    let p = on_circle + n * small;
                    let view = (p - o).normalize();
                    let side = (n - view * n.dot(view)).normalize();
                    let p = on_circle + side * small;
                    p + side * (small * 1e-3 * (2.0 * u() - 1.0))
                };
                let d = (target - o).normalize();
                let (reference, closest, _) = sphere_trace(big, small, o, d);
                if closest < 1e-6 * small {
                    continue;
                }
                let results = [torus.hit(o, d, 0.0, f64::INFINITY), ferrari_first_hit(big, small, o, d)];
                for (k, found) in results.into_iter().enumerate() {
                    considered[k] += 1;
                    match (found, reference) {
                        (Some(t), Some(e)) if (t - e).abs() <= 0.1 * small => {
                            worst[k] = worst[k].max((t - e).abs() / big)
                        }
                        (None, None) => {}
                        _ => wrong[k] += 1,
                    }
                }
            }
            eprintln!(
                "| torus, {name} | {} rays | penumbra: {} wrong or missed, max |Δt|/R {:.1e} | Ferrari: {} wrong or missed, max |Δt|/R {:.1e} |",
                considered[0], wrong[0], worst[0], wrong[1], worst[1]
            );
            assert_eq!(wrong[0], 0, "{name}");
            assert!(worst[0] < 1e-9 * far.max(1.0), "{name}: {}", worst[0]);
        }
    }

    #[test]
    fn parameters_and_their_errors() {
        let unit = torus_of(&read("", DMat4::IDENTITY).unwrap());
        assert_eq!(unit.radii(), (1.0, 0.25));
        let scaled = torus_of(&read("", DMat4::from_scale(DVec3::splat(3.0))).unwrap());
        assert_eq!(scaled.radii(), (3.0, 0.75));
        let e = read(r#"<float name="major_radius" value="0"/>"#, DMat4::IDENTITY).unwrap_err();
        assert!(e.to_string().contains("'major_radius' must be positive, got 0"), "{e}");
        let e = read(r#"<float name="minor_radius" value="1"/>"#, DMat4::IDENTITY).unwrap_err();
        assert!(e.to_string().contains("'minor_radius' must be positive and less than 'major_radius'"), "{e}");
        let e = read("", DMat4::from_scale(DVec3::new(1.0, 2.0, 1.0))).unwrap_err();
        assert!(e.to_string().contains("a torus's 'to_world' must not shear it or scale it unequally"), "{e}");
        let e = read(
            r#"<float name="major_radius" value="1e-50"/><float name="minor_radius" value="1e-51"/>"#,
            DMat4::IDENTITY,
        )
        .unwrap_err();
        assert!(e.to_string().contains("not representable in single precision"), "{e}");
    }
}
