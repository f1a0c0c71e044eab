//! Analytic open cylinder (Mitsuba's `cylinder`): exact intersection as the
//! roots of a quadratic, exact area, uniform area sampling.
//!
//! | Parameter      | Type      | Default   | Meaning                                            |
//! |----------------|-----------|-----------|----------------------------------------------------|
//! | `p0`           | point     | (0, 0, 0) | object-space start of the centerline               |
//! | `p1`           | point     | (0, 0, 1) | object-space end of the centerline (≠ `p0`)        |
//! | `radius`       | float     | 1         | object-space radius (≠ 0; negative as in Mitsuba)  |
//! | `flip_normals` | boolean   | false     | normals point inward                               |
//! | `to_world`     | transform | identity  | object → world; no shear, equal scale across the axis |
//!
//! There are no end caps; the normals point outward (a one-sided BSDF shows
//! the inside black, as in Mitsuba).
//!
//! **Frame.** As Mitsuba's constructor, the whole object-to-world map is
//! M = to_world · translate(p0) · F · scale(r, r, ℓ), where ℓ = |p1 − p0| and
//! F has columns (s, t, d̂): d̂ = (p1 − p0)/ℓ and (s, t) its Duff et al.
//! basis ([`orthonormal_basis`], Mitsuba's `coordinate_system`). M maps the
//! unit cylinder x² + y² = 1, 0 ≤ z ≤ 1 to the shape. It is stored as the
//! world origin c = M·0, the orthonormal axes e_x, e_y, e_z (M's columns,
//! normalized), the world radius R = |M e_x| and length L = |M e_z|. A
//! world point p has local coordinates (ξ, η, ζ) = (e_x·q, e_y·q, e_z·q),
//! q = p − c, and the surface is f(ξ, η, ζ) = ξ² + η² − R² = 0, 0 ≤ ζ ≤ L.
//! A negative `radius` is Mitsuba's too: the same surface with the frame
//! turned by π about the axis (u shifted by ½).
//!
//! **Intersection** (in f64, the ray moved to the frame first). With o, d the
//! ray's local origin and direction, o + t·d meets the infinite cylinder
//! where a t² − 2 b t + c = 0, a = d_x² + d_y², b = −(o_x d_x + o_y d_y),
//! c = o_x² + o_y² − R². The discriminant is taken from the perpendicular
//! distance, b² − a c = a (R² − |o⊥ + d⊥ b/a|²) (Haines et al., Ray Tracing
//! Gems ch. 7: no cancellation for distant or tiny cylinders), and the roots
//! from q = b + sign(b)·√(b² − a c) as c/q and q/a (no cancellation between
//! b and the root: [`stable_quadratic_roots`], shared with the sphere). Both roots are tried in increasing order, since the ends
//! are open: the hit is the first one in (tmin, tmax) whose ζ = o_z + t d_z
//! lies in [0, L]. A ray parallel to the axis (a = 0) meets nothing (its
//! tangent case has measure zero).
//!
//! **Normal** (the lecture's formula): ∇f/|∇f| = (ξ, η, 0)/R in the local
//! frame, so n = (ξ e_x + η e_y)/R in the world: outward (also under a
//! mirroring `to_world`, where Mitsuba flips its flag to keep it outward), −n
//! with `flip_normals`.
//!
//! **Hit point and its error.** The root is solved again in f64 and the point
//! re-projected onto the surface ((ξ, η) scaled to radius R, ζ clamped to
//! [0, L]), so in f64 it lies on the surface up to ~10 ulp(f64) of
//! |c| + |q|; the f32 point then differs by its rounding, ≤ γ₁|p|. The bound
//! given, γ₂(|c| + |q|) + γ₂|p| per axis, covers both with a margin, which
//! the ray offset ([`crate::math::offset_ray_origin`]) needs to start on the
//! right side of the surface.
//!
//! **uv** (Mitsuba's): u = φ/(2π) with φ = atan2(η, ξ) in [0, 2π), v = ζ/L.
//!
//! **Sampling** (Mitsuba's `sample_position`): φ = 2π u₂, ζ = L u₁, uniform by
//! area, pdf_A = 1/(2π R L); as a density per steradian at a reference point
//! pdf_A · dist²/|cos θ| ([`area_to_solid_angle`]).

use glam::{DMat3, DMat4, DVec3, Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::{gamma, orthonormal_basis, stable_quadratic_roots, Ray, INV_TWO_PI, PI};
use crate::properties::Props;

use super::sphere::PositionSample;
use super::{area_to_solid_angle, EmitterPoint};

/// An open cylinder of radius R and length L along the unit axis e_z from
/// its origin c (render space).
#[derive(Clone, Copy, Debug)]
pub struct Cylinder {
    /// Start of the centerline c (world).
    origin: DVec3,
    /// Orthonormal columns e_x, e_y, e_z: local → world rotation (e_z the
    /// axis; e_x, e_y Mitsuba's frame for u).
    axes: DMat3,
    /// World radius R (> 0).
    radius: f64,
    /// World length L (> 0).
    length: f64,
    /// Normals point inward.
    flip_normals: bool,
}

impl Cylinder {
    /// The `cylinder` shape: reads `p0`, `p1` and `radius` and places them by
    /// `to_world` (render space, read by the loader with `flip_normals`).
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<Self> {
        let p0 = props.point_opt("p0")?.unwrap_or(DVec3::ZERO);
        let p1 = props.point_opt("p1")?.unwrap_or(DVec3::Z);
        let radius = props.float("radius", 1.0)?;
        if !(radius.abs() > 0.0) {
            return Err(props.error(format!("'radius' must be nonzero, got {radius}")));
        }
        let length = (p1 - p0).length();
        if !(length > 0.0) {
            return Err(props.error("'p0' and 'p1' must differ (the cylinder has zero length)"));
        }
        let axis = (p1 - p0) / length;
        let (s, t) = orthonormal_basis(axis.to_array(), if axis.z >= 0.0 { 1.0 } else { -1.0 });
        let object = DMat4::from_cols(
            (DVec3::from_array(s) * radius).extend(0.0),
            (DVec3::from_array(t) * radius).extend(0.0),
            (axis * length).extend(0.0),
            p0.extend(1.0),
        );
        Self::new(to_world * object, flip_normals).map_err(|m| props.error(m))
    }

    /// The cylinder M·{x² + y² = 1, 0 ≤ z ≤ 1}; M must not shear the
    /// cylinder nor scale it unequally across its axis.
    pub fn new(m: DMat4, flip_normals: bool) -> std::result::Result<Self, String> {
        let [ex, ey, ez] = [m.x_axis, m.y_axis, m.z_axis].map(|c| c.truncate());
        let (radius, length) = (ex.length(), ez.length());
        let tol = 1e-5;
        let round = (ey.length() - radius).abs() <= tol * radius
            && ex.dot(ey).abs() <= tol * radius * radius
            && ex.dot(ez).abs() <= tol * radius * length
            && ey.dot(ez).abs() <= tol * radius * length;
        if !round {
            return Err("a cylinder's 'to_world' must not shear it or scale it unequally across its axis".into());
        }
        let representable = |x: f64| (x as f32) > 0.0 && (x as f32).is_finite();
        if !(representable(radius) && representable(length) && representable(radius * length)) {
            return Err(format!("radius {radius} and length {length} are not representable in single precision"));
        }
        let axes = DMat3::from_cols(ex / radius, ey / radius, ez / length);
        Ok(Self { origin: m.w_axis.truncate(), axes, radius, length, flip_normals })
    }

    /// World radius R.
    pub fn radius(&self) -> f32 {
        self.radius as f32
    }

    /// World length L.
    pub fn length(&self) -> f32 {
        self.length as f32
    }

    /// The centerline's world end points c and c + L e_z.
    pub fn end_points(&self) -> (Vec3, Vec3) {
        (self.origin.as_vec3(), (self.origin + self.axes.z_axis * self.length).as_vec3())
    }

    /// Surface area 2πRL.
    pub fn area(&self) -> f32 {
        (2.0 * std::f64::consts::PI * self.radius * self.length) as f32
    }

    /// The ray's origin and direction in the local frame.
    #[inline]
    fn local_ray(&self, ray: &Ray) -> (DVec3, DVec3) {
        let to_local = self.axes.transpose();
        (to_local * (ray.o.as_dvec3() - self.origin), to_local * ray.d.as_dvec3())
    }

    /// The two roots t0 ≤ t1 of the infinite cylinder's quadratic for the
    /// local ray (o, d), or None when the ray misses it or runs parallel.
    #[inline]
    fn roots(&self, o: DVec3, d: DVec3) -> Option<(f64, f64)> {
        let r = self.radius;
        let a = d.x * d.x + d.y * d.y;
        if a == 0.0 {
            return None;
        }
        let b = -(o.x * d.x + o.y * d.y);
        let (px, py) = (o.x + d.x * (b / a), o.y + d.y * (b / a));
        let disc = r * r - (px * px + py * py);
        if disc < 0.0 {
            return None;
        }
        Some(stable_quadratic_roots(a, b, o.x * o.x + o.y * o.y - r * r, disc))
    }

    /// The first root in (tmin, tmax) on the finite surface, in f64.
    #[inline]
    fn hit(&self, ray: &Ray) -> Option<f64> {
        let (o, d) = self.local_ray(ray);
        let (t0, t1) = self.roots(o, d)?;
        let (tmin, tmax) = (ray.tmin as f64, ray.tmax as f64);
        // Accept t only beyond its own rounding error (relative to the
        // origin's distance from the axis).
        let eps = ((o.x * o.x + o.y * o.y).sqrt() + self.radius) / d.length() * 1e-9;
        [t0, t1].into_iter().find(|&t| {
            let z = o.z + t * d.z;
            t > tmin.max(eps) && t < tmax && (0.0..=self.length).contains(&z)
        })
    }

    /// Nearest t in (tmin, tmax) where the ray meets the cylinder.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        self.hit(ray).map(|t| t as f32)
    }

    /// The surface point of a hit at ray parameter t: the root is solved
    /// again in f64 (t itself is only f32) and the point re-projected onto the
    /// surface: (p, error bound, geometric normal).
    #[inline]
    pub fn surface_point(&self, ray: &Ray, t: f32) -> (Vec3, Vec3, Vec3) {
        let (o, d) = self.local_ray(ray);
        let t = match self.roots(o, d) {
            Some((t0, t1)) if (t0 - t as f64).abs() <= (t1 - t as f64).abs() => t0,
            Some((_, t1)) => t1,
            None => t as f64,
        };
        let local = o + d * t;
        let xy = (local.x * local.x + local.y * local.y).sqrt();
        let (x, y) = if xy > 0.0 && xy.is_finite() { (local.x / xy, local.y / xy) } else { (1.0, 0.0) };
        self.point(x, y, local.z.clamp(0.0, self.length))
    }

    /// The point at angle (cos φ, sin φ) = (x, y) and height ζ along the
    /// axis, with its error bound and oriented normal.
    #[inline]
    fn point(&self, x: f64, y: f64, z: f64) -> (Vec3, Vec3, Vec3) {
        let n = self.axes.x_axis * x + self.axes.y_axis * y;
        let q = n * self.radius + self.axes.z_axis * z;
        let p = (self.origin + q).as_vec3();
        let p_error = (self.origin.abs() + q.abs()).as_vec3() * gamma(2) + p.abs() * gamma(2);
        let n = n.as_vec3();
        (p, p_error, if self.flip_normals { -n } else { n })
    }

    /// Mitsuba's uv of the surface point `p`: u = φ/(2π), φ = atan2(η, ξ) in
    /// [0, 2π), v = ζ/L.
    #[inline]
    pub fn uv(&self, p: Vec3) -> Vec2 {
        let local = self.axes.transpose() * (p.as_dvec3() - self.origin);
        let mut phi = local.y.atan2(local.x) as f32;
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        Vec2::new(phi * INV_TWO_PI, (local.z / self.length) as f32)
    }

    /// Mitsuba's surface derivatives at `p` (world space): with (x, y, z)
    /// the point in the cylinder's frame, dp/du = 2π·(−y, x, 0) and
    /// dp/dv = (0, 0, L), rotated to world (Mitsuba's `to_world` applied to
    /// its unit cylinder's 2π·(−y, x, 0) and (0, 0, 1)).
    pub fn dp_duv(&self, p: Vec3) -> (Vec3, Vec3) {
        let local = self.axes.transpose() * (p.as_dvec3() - self.origin);
        let dp_du = self.axes * (DVec3::new(-local.y, local.x, 0.0) * (2.0 * std::f64::consts::PI));
        (dp_du.as_vec3(), (self.axes.z_axis * self.length).as_vec3())
    }

    /// World bounds (Mitsuba's: the box of the two end circles, per axis
    /// c ± R·√(e_x,i² + e_y,i²)).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let (ex, ey) = (self.axes.x_axis, self.axes.y_axis);
        let spread = (ex * ex + ey * ey).map(f64::sqrt) * self.radius;
        let end = self.origin + self.axes.z_axis * self.length;
        ((self.origin.min(end) - spread).as_vec3(), (self.origin.max(end) + spread).as_vec3())
    }

    /// Uniform point by area, with its density converted to solid angle at
    /// `reference`.
    pub fn sample_direction(&self, reference: Vec3, u: Vec2) -> Option<PositionSample> {
        let phi = 2.0 * std::f64::consts::PI * u.y as f64;
        PositionSample::uniform_by_area(
            reference,
            self.point(phi.cos(), phi.sin(), self.length * u.x as f64),
            self.area(),
        )
    }

    /// Density per steradian of [`Self::sample_direction`] choosing `point`.
    pub fn pdf_direction(&self, point: &EmitterPoint) -> f32 {
        area_to_solid_angle(1.0 / self.area(), point)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::properties::with_props;
    use crate::sampling::Pcg32;
    use crate::stats::chi2::{chi2_survival, chi2_test_directions, pooled_statistic, sidak};
    use glam::DQuat;

    fn read(xml: &str, to_world: DMat4) -> Result<Cylinder> {
        with_props(&format!(r#"<shape type="cylinder">{xml}</shape>"#), |p| Cylinder::from_props(p, to_world, false))
    }

    fn unit_ray(o: Vec3, d: Vec3) -> Ray {
        Ray::new(o, d.normalize())
    }

    /// The world cylinder of the tests' reference: end points, radius.
    struct Reference {
        a: DVec3,
        b: DVec3,
        r: f64,
    }

    impl Reference {
        /// All t ≥ 0 on the finite surface, by the textbook formula in world
        /// coordinates: |w⊥ + t d⊥|² = r² with ⊥ the part across the axis.
        fn roots(&self, o: DVec3, d: DVec3) -> Vec<f64> {
            let l = (self.b - self.a).length();
            let u = (self.b - self.a) / l;
            let w = o - self.a;
            let (wp, dp) = (w - u * w.dot(u), d - u * d.dot(u));
            let (a, b, c) = (dp.dot(dp), wp.dot(dp), wp.dot(wp) - self.r * self.r);
            let disc = b * b - a * c;
            if disc < 0.0 || a == 0.0 {
                return vec![];
            }
            [(-b - disc.sqrt()) / a, (-b + disc.sqrt()) / a]
                .into_iter()
                .filter(|&t| t > 0.0 && (0.0..=l).contains(&(w + d * t).dot(u)))
                .collect()
        }
    }

    /// A tilted cylinder from p0 = (0.2, −0.1, 0.3) to p1 = (1, 0.5, −0.4),
    /// radius 0.7, under translate(1, 2, 3)·rotate((1, 1, 0), 30°)·scale(1.5)
    /// (the scene of [`uv_and_normal_match_mitsuba`]).
    fn tilted() -> (Cylinder, Reference, DMat4) {
        let to_world = DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0))
            * DMat4::from_axis_angle(DVec3::new(1.0, 1.0, 0.0).normalize(), 30f64.to_radians())
            * DMat4::from_scale(DVec3::splat(1.5));
        let c = read(
            r#"<point name="p0" x="0.2" y="-0.1" z="0.3"/><point name="p1" x="1" y="0.5" z="-0.4"/>
               <float name="radius" value="0.7"/>"#,
            to_world,
        )
        .unwrap();
        let (a, b) = (DVec3::new(0.2, -0.1, 0.3), DVec3::new(1.0, 0.5, -0.4));
        let reference = Reference { a: to_world.transform_point3(a), b: to_world.transform_point3(b), r: 0.7 * 1.5 };
        (c, reference, to_world)
    }

    #[test]
    fn matches_a_brute_force_f64_reference() {
        let (cyl, reference, _) = tilted();
        let mut rng = Pcg32::new(7, 1);
        let mut next = || rng.next_f32() * 2.0 - 1.0;
        let (mut hits, mut checked) = (0, 0);
        for _ in 0..20000 {
            let o = Vec3::new(1.0, 2.0, 3.0) + Vec3::new(next(), next(), next()) * 3.0;
            let target = Vec3::new(1.0, 2.0, 3.0) + Vec3::new(next(), next(), next()) * 1.5;
            let ray = unit_ray(o, target - o);
            let expected = reference.roots(ray.o.as_dvec3(), ray.d.as_dvec3());
            // Skip rays within 1e-6 of a rim or a tangent, where f32 inputs
            // decide the answer.
            let got = cyl.hit(&ray);
            match (expected.first(), got) {
                (Some(&t), Some(g)) => {
                    assert!((g - t).abs() <= 1e-9 * t.max(1.0), "t {g} vs reference {t} for {ray:?}");
                    hits += 1;
                }
                (None, None) => {}
                (e, g) => {
                    // A disagreement only where the ray meets a rim or grazes.
                    let t = e.copied().or(g).unwrap();
                    let (o, d) = cyl.local_ray(&ray);
                    let p = o + d * t;
                    let rim = p.z.abs().min((p.z - cyl.length).abs());
                    assert!(rim < 1e-6, "{e:?} vs {g:?} for {ray:?}");
                }
            }
            checked += 1;
        }
        assert!(hits > checked / 4, "the rays test the surface: {hits} of {checked}");
    }

    #[test]
    fn rays_parallel_to_the_axis() {
        let cyl = read("", DMat4::IDENTITY).unwrap();
        // Exactly parallel: outside, inside and on the surface, no hit.
        for o in [Vec3::new(2.0, 0.0, -1.0), Vec3::new(0.5, 0.0, -1.0), Vec3::new(1.0, 0.0, -1.0)] {
            assert!(cyl.intersect(&Ray::new(o, Vec3::Z)).is_none(), "{o}");
        }
        // Nearly parallel from inside: the wall is reached at t = 1/sin α.
        for tilt in [1e-3f64, 1e-5] {
            let d = DVec3::new(tilt, 0.0, 1.0).normalize();
            let ray = Ray::new(Vec3::new(0.0, 0.0, -1e3), d.as_vec3());
            let expected = Reference { a: DVec3::new(0.0, 0.0, -2e5), b: DVec3::new(0.0, 0.0, 2e5), r: 1.0 }
                .roots(ray.o.as_dvec3(), ray.d.as_dvec3());
            let cyl = read(
                r#"<point name="p0" x="0" y="0" z="-2e5"/><point name="p1" x="0" y="0" z="2e5"/>"#,
                DMat4::IDENTITY,
            )
            .unwrap();
            let t = cyl.hit(&ray).unwrap();
            assert!((t - expected[0]).abs() <= 1e-9 * t, "{t} vs {expected:?}");
            let (p, _, n) = cyl.surface_point(&ray, t as f32);
            assert!(((p.x * p.x + p.y * p.y).sqrt() - 1.0).abs() < 1e-6 && n.z == 0.0, "{p} {n}");
        }
    }

    #[test]
    fn grazing_and_tangent_rays() {
        let cyl = read("", DMat4::IDENTITY).unwrap();
        for h in [1.0 - 1e-6f32, 1.0 - 1e-4, 0.999] {
            let ray = Ray::new(Vec3::new(-5.0, h, 0.5), Vec3::X);
            let half = (1.0 - (h as f64).powi(2)).sqrt();
            let near = cyl.hit(&ray).unwrap();
            assert!((near - (5.0 - half)).abs() <= 1e-12, "near root {near} at h = {h}");
            let far = cyl.hit(&Ray { tmin: 5.0, ..ray }).unwrap();
            assert!((far - (5.0 + half)).abs() <= 1e-12, "far root {far} at h = {h}");
        }
        assert!(cyl.intersect(&Ray::new(Vec3::new(-5.0, 1.0 + 1e-6, 0.5), Vec3::X)).is_none());
        // Exactly tangent: a double root, one hit at the tangent point.
        let t = cyl.hit(&Ray::new(Vec3::new(-5.0, 1.0, 0.5), Vec3::X)).unwrap();
        assert_eq!(t, 5.0);
        // Through the open ends: in at one rim, out through the other end.
        let ray = unit_ray(Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.3, 0.0, 1.0));
        assert!(cyl.intersect(&ray).is_none(), "enters and leaves through the open ends");
        let ray = unit_ray(Vec3::new(-3.0, 0.0, 0.5), Vec3::new(1.0, 0.0, 0.1));
        let t = cyl.hit(&ray).unwrap();
        assert!((t - 2.0 * 1.01f64.sqrt()).abs() < 1e-6, "front wall first: {t}");
        let ray = unit_ray(Vec3::new(-3.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 0.4));
        let t = cyl.hit(&ray).unwrap();
        assert!((t - 4.0 * 1.16f64.sqrt()).abs() < 1e-6, "front root below the cylinder, back wall: {t}");
    }

    /// From inside, under scales 1e−4 … 1e4 and 1e4 from the origin: the hit
    /// lies within its error bound of the surface, and rays spawned from it
    /// do not hit it again where they leave it.
    #[test]
    fn rays_from_inside_at_every_scale_and_offset() {
        for (scale, offset) in [(1e-4f64, 0.0), (1e-4, 1.0), (1.0, 0.0), (1e4, 0.0), (1.0, 1e4), (1e4, 1e4)] {
            {
                let to_world = DMat4::from_scale_rotation_translation(
                    DVec3::splat(scale),
                    DQuat::from_axis_angle(DVec3::new(0.3, -1.0, 0.2).normalize(), 0.7),
                    DVec3::new(offset, -offset, 0.5 * offset),
                );
                let cyl = read(r#"<float name="radius" value="0.5"/>"#, to_world).unwrap();
                let reference = Reference {
                    a: to_world.transform_point3(DVec3::ZERO),
                    b: to_world.transform_point3(DVec3::Z),
                    r: 0.5 * scale,
                };
                let mut rng = Pcg32::new(3, 9);
                for _ in 0..500 {
                    let local = DVec3::new(0.2, -0.1, 0.3 + 0.4 * rng.next_f32() as f64);
                    let o = to_world.transform_point3(local).as_vec3();
                    let d = crate::sampling::warp::sample_uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
                    let ray = Ray::new(o, d);
                    let Some(t) = cyl.intersect(&ray) else { continue };
                    let (p, p_error, n) = cyl.surface_point(&ray, t);
                    let to_local = cyl.axes.transpose();
                    let q = to_local * (p.as_dvec3() - cyl.origin);
                    let radial = (q.x * q.x + q.y * q.y).sqrt() - cyl.radius;
                    let bound = p_error.as_dvec3().length();
                    assert!(radial.abs() <= bound, "scale {scale} offset {offset}: off by {radial}, bound {bound}");
                    assert!(n.dot(d) > 0.0, "outward normal seen from inside");
                    let si_ray = |dir: Vec3| Ray::new(crate::math::offset_ray_origin(p, p_error, n, dir), dir);
                    let exit = si_ray(d);
                    assert!(cyl.intersect(&exit).is_none(), "scale {scale} offset {offset}: leaving ray hits again");
                    let back = si_ray(-d);
                    let exact = reference.roots(back.o.as_dvec3(), back.d.as_dvec3());
                    let again = cyl.intersect(&back).map(|t| t as f64);
                    assert_eq!(again.is_some(), !exact.is_empty(), "scale {scale} offset {offset}");
                    if let (Some(g), Some(&e)) = (again, exact.first()) {
                        assert!((g - e).abs() <= 1e-5 * e, "scale {scale} offset {offset}: {g} vs {e}");
                    }
                }
            }
        }
    }

    #[test]
    fn normal_is_the_normalized_gradient() {
        let (cyl, _, to_world) = tilted();
        // The object frame of the unit cylinder (p0, p1, radius as in tilted()).
        let (a, b) = (DVec3::new(0.2, -0.1, 0.3), DVec3::new(1.0, 0.5, -0.4));
        let (s, t) = orthonormal_basis((b - a).normalize().to_array(), -1.0);
        let object = DMat4::from_cols(
            (DVec3::from_array(s) * 0.7).extend(0.0),
            (DVec3::from_array(t) * 0.7).extend(0.0),
            (b - a).extend(0.0),
            a.extend(1.0),
        );
        let m = to_world * object;
        // ∇(x² + y² − 1) = (2x, 2y, 0) in the object frame of M, to the world by M⁻ᵀ.
        let gradient_normal = |m: DMat4, p: Vec3| {
            let inverse = m.inverse();
            let local = inverse.transform_point3(p.as_dvec3());
            assert!((local.x.hypot(local.y) - 1.0).abs() < 1e-6, "on the surface");
            inverse.transpose().transform_vector3(DVec3::new(2.0 * local.x, 2.0 * local.y, 0.0)).normalize().as_vec3()
        };
        let mirror = m * DMat4::from_scale(DVec3::new(-1.0, 1.0, 1.0));
        let mirrored = Cylinder::new(mirror, false).unwrap();
        let flipped = Cylinder::new(m, true).unwrap();
        for k in 0..16 {
            let u = Vec2::new(0.3 + 0.02 * k as f32, k as f32 / 16.0 + 0.01);
            let ps = cyl.sample_direction(Vec3::new(9.0, 9.0, 9.0), u).unwrap();
            let expected = gradient_normal(m, ps.p);
            assert!((ps.n - expected).length() < 1e-6, "{} vs {expected}", ps.n);
            let ray = unit_ray(ps.p + expected * 0.5 + Vec3::new(0.01, -0.02, 0.03), -expected);
            let (p, _, n) = cyl.surface_point(&ray, cyl.intersect(&ray).unwrap());
            assert!((n - gradient_normal(m, p)).length() < 1e-6, "at a hit: {n}");
            let flipped = flipped.sample_direction(Vec3::new(9.0, 9.0, 9.0), u).unwrap();
            assert!((flipped.n + expected).length() < 1e-6, "flip_normals");
            let mirrored = mirrored.sample_direction(Vec3::new(9.0, 9.0, 9.0), u).unwrap();
            let expected = gradient_normal(mirror, mirrored.p);
            assert!((mirrored.n - expected).length() < 1e-6, "a mirroring to_world keeps normals outward");
        }
    }

    /// Mitsuba 3.9.1 (scalar_rgb) on [`tilted`]: `mi.load_dict` +
    /// `ray_intersect` with the unit ray (o, d): hit point, uv, normal.
    #[test]
    fn uv_and_normal_match_mitsuba() {
        #[rustfmt::skip]
        // (origin, direction, hit point, uv, normal).
        type MitsubaHit = ([f64; 3], [f64; 3], [f64; 3], [f64; 2], [f64; 3]);
        let mitsuba: [MitsubaHit; 6] = [
            (
                [5.0, 5.0, 5.0],
                [-1.0, -1.0, -0.7],
                [2.6499250, 2.6499248, 3.3549478],
                [0.8824855, 0.6146467],
                [0.6894492, 0.1287327, 0.7128028],
            ),
            (
                [-3.0, 2.0, 3.0],
                [1.0, 0.1, 0.05],
                [0.5896005, 2.3589604, 3.1794801],
                [0.5477451, 0.0587364],
                [-0.8446219, 0.5353019, 0.0081026],
            ),
            (
                [1.0, -3.0, 3.0],
                [0.1, 1.0, 0.0],
                [1.6519122, 3.5191205, 2.9999998],
                [0.6662063, 0.8162163],
                [-0.4162809, 0.7086406, 0.5696830],
            ),
            (
                [2.0, 2.0, 0.0],
                [0.0, 0.05, 1.0],
                [2.0000000, 2.0806925, 1.6138492],
                [0.2511713, 0.7659539],
                [-0.0460583, -0.5994762, -0.7990663],
            ),
            (
                [1.9, 2.4, 2.9],
                [0.3, -0.8, 0.2],
                [2.3468368, 1.2084358, 3.1978912],
                [0.0458915, 0.0338685],
                [0.8480885, -0.5298522, 0.0015889],
            ),
            (
                [0.0, 6.0, 3.0],
                [0.3, -1.0, 0.0],
                [0.9372744, 2.8757520, 3.0000000],
                [0.5776391, 0.3960202],
                [-0.7732680, 0.6126807, 0.1633364],
            ),
        ];
        let (cyl, _, _) = tilted();
        for (o, d, p_mi, uv_mi, n_mi) in mitsuba {
            let (p_mi, uv_mi, n_mi) =
                (DVec3::from(p_mi).as_vec3(), glam::DVec2::from(uv_mi).as_vec2(), DVec3::from(n_mi).as_vec3());
            let ray = unit_ray(DVec3::from(o).as_vec3(), DVec3::from(d).as_vec3());
            let t = cyl.intersect(&ray).unwrap();
            let (p, _, n) = cyl.surface_point(&ray, t);
            let uv = cyl.uv(p);
            assert!((p - p_mi).length() < 2e-6, "p {p} vs {p_mi}");
            assert!((uv - uv_mi).abs().max_element() < 2e-6, "uv {uv} vs {uv_mi}");
            assert!((n - n_mi).length() < 2e-6, "n {n} vs {n_mi}");
        }
    }

    /// Area sampling against uniform density by area: the samples' uv on a
    /// 16 × 31 grid (each cell 1/496 of the area), and the solid-angle
    /// density from a point inside on the (cos θ, φ) grid, pdf_A·t²/|cos| of
    /// the wall point on each ray. (From outside, the density diverges at the
    /// silhouette and the grid's midpoint rule cannot integrate its cells;
    /// `sampled_pdf_matches_pdf_direction_and_the_area` checks it there.) Two
    /// tests at α = 1e-3 overall (Šidák): a correct sampler fails with
    /// probability 0.1%.
    #[test]
    fn area_sampling_is_uniform_chi_square() {
        let (cyl, reference, _) = tilted();
        let alpha = sidak(1e-3, 2);
        let (nu, nv) = (31, 16);
        let n = 200_000;
        let mut observed = vec![0.0; nu * nv];
        let mut rng = Pcg32::new(11, 5);
        for _ in 0..n {
            let ps = cyl.sample_direction(Vec3::new(9.0, 9.0, 9.0), Vec2::new(rng.next_f32(), rng.next_f32()));
            let uv = cyl.uv(ps.unwrap().p);
            let i = ((uv.x * nu as f32) as usize).min(nu - 1);
            let j = ((uv.y * nv as f32) as usize).min(nv - 1);
            observed[i * nv + j] += 1.0;
        }
        let expected = vec![n as f64 / (nu * nv) as f64; nu * nv];
        let (statistic, dof) = pooled_statistic(&observed, &expected);
        let p = chi2_survival(statistic, dof as f64);
        assert!(p > alpha, "uv histogram: statistic {statistic}, dof {dof}, p {p}");

        let pdf_a = 1.0 / cyl.area() as f64;
        {
            let reference_point = (cyl.origin + cyl.axes.z_axis * 0.5 + cyl.axes.x_axis * 0.3).as_vec3();
            let result = chi2_test_directions(
                |u| cyl.sample_direction(reference_point, u).map(|ps| (ps.p - reference_point).normalize()),
                |w| {
                    let (o, d) = (reference_point.as_dvec3(), w.as_dvec3());
                    reference
                        .roots(o, d)
                        .into_iter()
                        .map(|t| {
                            let (_, _, n) = cyl.surface_point(&Ray::new(reference_point, w), t as f32);
                            pdf_a * t * t / n.as_dvec3().dot(d).abs()
                        })
                        .sum()
                },
                200_000,
                (41, 80),
                16,
                17,
            );
            assert!(result.p_value > alpha, "from {reference_point}: {result:?}");
            assert!((result.pdf_integral - 1.0).abs() < 0.01, "from {reference_point}: {result:?}");
        }
    }

    #[test]
    fn sampled_pdf_matches_pdf_direction_and_the_area() {
        let (cyl, _, _) = tilted();
        assert!(
            (cyl.area() as f64 - 2.0 * std::f64::consts::PI * 1.05 * 1.5 * (0.64f64 + 0.36 + 0.49).sqrt()).abs() < 1e-5
        );
        let reference = Vec3::new(4.0, -1.0, 2.0);
        for i in 0..64 {
            let u = Vec2::new((i % 8) as f32 / 8.0 + 0.05, (i / 8) as f32 / 8.0 + 0.05);
            let ps = cyl.sample_direction(reference, u).unwrap();
            let uv = cyl.uv(ps.p);
            assert!((uv - Vec2::new(u.y, u.x)).abs().max_element() < 1e-5, "Mitsuba's uv = (u₂, u₁): {uv} {u}");
            let pdf = cyl.pdf_direction(&EmitterPoint::between(reference, ps.p, ps.n));
            assert!((pdf - ps.pdf_solid_angle).abs() <= 1e-5 * pdf);
        }
        let (lo, hi) = cyl.bounds();
        let mut rng = Pcg32::new(1, 1);
        for _ in 0..1000 {
            let ps = cyl.sample_direction(reference, Vec2::new(rng.next_f32(), rng.next_f32())).unwrap();
            assert!(ps.p.cmpge(lo - 1e-5).all() && ps.p.cmple(hi + 1e-5).all(), "{} in {lo}..{hi}", ps.p);
        }
    }

    #[test]
    fn parameters_and_their_errors() {
        let unit = read("", DMat4::IDENTITY).unwrap();
        assert_eq!((unit.origin, unit.axes, unit.radius, unit.length), (DVec3::ZERO, DMat3::IDENTITY, 1.0, 1.0));
        // Mitsuba's negative radius: the same surface, u turned by ½.
        let negative = read(r#"<float name="radius" value="-1"/>"#, DMat4::IDENTITY).unwrap();
        assert_eq!(negative.radius, 1.0);
        let ray = Ray::new(Vec3::new(3.0, 0.0, 0.5), -Vec3::X);
        let (p, _, n) = negative.surface_point(&ray, negative.intersect(&ray).unwrap());
        assert!((negative.uv(p) - Vec2::new(0.5, 0.5)).abs().max_element() < 1e-6 && (n - Vec3::X).length() < 1e-6);
        let scaled = read("", DMat4::from_scale(DVec3::new(1.5, 1.5, 2.0))).unwrap();
        assert_eq!((scaled.radius, scaled.length), (1.5, 2.0));
        let e = read(r#"<float name="radius" value="0"/>"#, DMat4::IDENTITY).unwrap_err();
        assert!(e.to_string().contains("'radius' must be nonzero, got 0"), "{e}");
        let e = read(r#"<point name="p0" x="0" y="0" z="1"/>"#, DMat4::IDENTITY).unwrap_err();
        assert!(e.to_string().contains("'p0' and 'p1' must differ"), "{e}");
        let e = read("", DMat4::from_scale(DVec3::new(1.0, 2.0, 1.0))).unwrap_err();
        assert!(e.to_string().contains("must not shear it or scale it unequally"), "{e}");
        let e = read(r#"<float name="radius" value="1e-50"/>"#, DMat4::IDENTITY).unwrap_err();
        assert!(e.to_string().contains("not representable in single precision"), "{e}");
    }
}
