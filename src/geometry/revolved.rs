//! Analytic surfaces of revolution about their object z axis, placed by a
//! similarity: the torus, and pbrt-v3's cone, paraboloid and hyperboloid
//! (issue 19). Each profile (its own file) solves its polynomial in the
//! shape's *local frame*: the object frame rotated and scaled to world units,
//! so the profile's lengths are world lengths and only a rotation and a
//! translation separate local from world coordinates. This file holds what
//! they share: that frame (and its check that `to_world` is a similarity,
//! without which a torus or a quadric would not stay one), the conversions of
//! rays, points, normals and bounds, and the dispatch to the profile.
//!
//! **Frame.** `to_world` = T·Q·s with Q orthogonal (a mirror allowed) and a
//! uniform scale s > 0 (checked to 1e−5). A world point p has local
//! coordinates q = Qᵀ(p − c), c = `to_world`·0; the profile's parameters
//! are multiplied by s. A normal is an outward gradient, which Q maps to the
//! outward gradient of the image (Q⁻ᵀ = Q): a mirroring `to_world` keeps
//! normals outward, as Mitsuba's flag flip does; `flip_normals` negates them.
//!
//! **Hit point and its error.** The profile finds the root in f64 and
//! re-projects the point onto its surface ([`Profile::project`]); in f64 it is
//! then on the surface to ~10 ulp(f64) of the frame's size, far below the f32
//! rounding of the returned point. The bound given per axis,
//! γ₂(|c| + |Q q|) + γ₂|p| + 1e−12·(|c| + extent), covers the f64 error and the
//! rounding to f32 with a margin (the last term covers axes along which the
//! point's coordinate is nearly 0).

use glam::{DMat3, DMat4, DVec3, Vec2, Vec3};

use crate::math::{gamma, Ray};

use super::hyperboloid::Hyperboloid;
use super::paraboloid::Paraboloid;
use super::sphere::PositionSample;
use super::torus::Torus;
use super::{area_to_solid_angle, EmitterPoint};

/// What each profile provides, in its local frame (world units, axis z).
pub(super) trait RevolvedProfile {
    /// The first ray parameter t in (tmin, tmax) where o + t·d meets the
    /// surface (d need not be unit length).
    fn hit(&self, o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Option<f64>;
    /// The surface point nearest `q` (at the same parameters) and the unit
    /// outward normal there.
    fn project(&self, q: DVec3) -> (DVec3, DVec3);
    /// Texture coordinates of the surface point `q`.
    fn uv(&self, q: DVec3) -> Vec2;
    /// (dp/du, dp/dv) at the surface point `q`.
    fn dp_duv(&self, q: DVec3) -> (DVec3, DVec3);
    /// Surface area.
    fn area(&self) -> f64;
    /// A point uniform by area and its unit outward normal, from `u` in [0, 1)².
    fn sample(&self, u: Vec2) -> (DVec3, DVec3);
    /// (ρ_max, z_min, z_max): the surface lies within distance ρ_max of the
    /// axis, between heights z_min and z_max.
    fn extent(&self) -> (f64, f64, f64);
}

/// The profiles.
#[derive(Clone, Copy, Debug)]
pub enum Profile {
    /// A ring torus.
    Torus(Torus),
    /// A swept segment: pbrt-v3's hyperboloid and cone.
    Hyperboloid(Hyperboloid),
    /// pbrt-v3's paraboloid.
    Paraboloid(Paraboloid),
}

macro_rules! dispatch {
    ($self:expr, $p:ident => $e:expr) => {
        match $self {
            Profile::Torus($p) => $e,
            Profile::Hyperboloid($p) => $e,
            Profile::Paraboloid($p) => $e,
        }
    };
}

impl Profile {
    #[inline]
    fn hit(&self, o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Option<f64> {
        dispatch!(self, p => p.hit(o, d, tmin, tmax))
    }
    #[inline]
    fn project(&self, q: DVec3) -> (DVec3, DVec3) {
        dispatch!(self, p => p.project(q))
    }
    fn uv(&self, q: DVec3) -> Vec2 {
        dispatch!(self, p => p.uv(q))
    }
    fn dp_duv(&self, q: DVec3) -> (DVec3, DVec3) {
        dispatch!(self, p => p.dp_duv(q))
    }
    fn area(&self) -> f64 {
        dispatch!(self, p => p.area())
    }
    fn sample(&self, u: Vec2) -> (DVec3, DVec3) {
        dispatch!(self, p => p.sample(u))
    }
    fn extent(&self) -> (f64, f64, f64) {
        dispatch!(self, p => p.extent())
    }
}

/// The unit ray d̂ = d/|d| moved to its point nearest `centre`:
/// (d̂, |d|, t_c, o + t_c d̂), so that p(s) = o' + s d̂ is at ray parameter
/// t = (t_c + s)/|d| (the quadrics' roots lose no digits to a distant origin).
#[inline]
pub(super) fn ray_near(o: DVec3, d: DVec3, centre: DVec3) -> (DVec3, f64, f64, DVec3) {
    let length = d.length();
    let dh = d / length;
    let tc = (centre - o).dot(dh);
    (dh, length, tc, o + dh * tc)
}

/// The roots s0 ≤ s1 of a s² + 2b s + c = 0 for either sign of a (the
/// linear root twice when a is negligible against `scale`, the size of the
/// terms that make a), by [`stable_quadratic_roots`](crate::math::stable_quadratic_roots).
#[inline]
pub(super) fn quadratic_roots(a: f64, b: f64, c: f64, scale: f64) -> Option<(f64, f64)> {
    if a.abs() <= 1e-15 * scale {
        if b == 0.0 {
            return None;
        }
        let s = -c / (2.0 * b);
        return Some((s, s));
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    // a s² + 2b s + c = 0 is |a| s² − 2(−b·sign a) s + c·sign a = 0.
    Some(crate::math::stable_quadratic_roots(a.abs(), -b * a.signum(), c * a.signum(), disc / a.abs()))
}

/// The similarity `to_world` = T·Q·s split into (c, Q, s), or the error
/// message when it shears or scales unequally.
pub(super) fn similarity(m: DMat4, shape: &str) -> std::result::Result<(DVec3, DMat3, f64), String> {
    let [ex, ey, ez] = [m.x_axis, m.y_axis, m.z_axis].map(|c| c.truncate());
    let s = ex.length();
    let tol = 1e-5 * s;
    let similar = (ey.length() - s).abs() <= tol
        && (ez.length() - s).abs() <= tol
        && ex.dot(ey).abs() <= tol * s
        && ex.dot(ez).abs() <= tol * s
        && ey.dot(ez).abs() <= tol * s;
    if !(similar && s > 0.0 && s.is_finite()) {
        return Err(format!("a {shape}'s 'to_world' must not shear it or scale it unequally"));
    }
    Ok((m.w_axis.truncate(), DMat3::from_cols(ex / s, ey / s, ez / s), s))
}

/// A profile placed in the world: origin c, rotation Q, orientation.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceOfRevolution {
    /// c (world).
    origin: DVec3,
    /// Q: orthonormal columns, local → world.
    axes: DMat3,
    /// The profile in local coordinates (world units).
    profile: Profile,
    /// Normals point inward.
    flip_normals: bool,
}

impl SurfaceOfRevolution {
    /// `profile` (already in world units) at origin c with rotation Q.
    pub(super) fn new(origin: DVec3, axes: DMat3, profile: Profile, flip_normals: bool) -> Self {
        Self { origin, axes, profile, flip_normals }
    }

    /// The profile.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// The world origin c of the local frame (the axis's point at z = 0).
    pub fn origin(&self) -> Vec3 {
        self.origin.as_vec3()
    }

    /// Surface area.
    pub fn area(&self) -> f32 {
        self.profile.area() as f32
    }

    #[inline]
    pub(super) fn local_ray(&self, ray: &Ray) -> (DVec3, DVec3) {
        let to_local = self.axes.transpose();
        (to_local * (ray.o.as_dvec3() - self.origin), to_local * ray.d.as_dvec3())
    }

    #[inline]
    pub(super) fn local_point(&self, p: Vec3) -> DVec3 {
        self.axes.transpose() * (p.as_dvec3() - self.origin)
    }

    /// The first root in (tmin, tmax), in f64.
    #[inline]
    fn hit(&self, ray: &Ray) -> Option<f64> {
        let (o, d) = self.local_ray(ray);
        self.profile.hit(o, d, ray.tmin as f64, ray.tmax as f64)
    }

    /// The first ray parameter in (tmin, tmax) on the surface, as f32.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        Some(self.hit(ray)? as f32)
    }

    /// (p, its error bound, geometric normal) of the hit at ray parameter
    /// t, from the root found again in f64 (t is only f32), re-projected.
    #[inline]
    pub fn surface_point(&self, ray: &Ray, t: f32) -> (Vec3, Vec3, Vec3) {
        let (o, d) = self.local_ray(ray);
        let t = match self.profile.hit(o, d, ray.tmin as f64, ray.tmax as f64) {
            Some(t64) if (t64 as f32 - t).abs() <= 1e-4 * t.abs() => t64,
            _ => t as f64,
        };
        let (q, n) = self.profile.project(o + d * t);
        self.world_point(q, n)
    }

    /// The world point, its error bound and oriented normal of the local
    /// surface point `q` with outward normal `n`.
    #[inline]
    fn world_point(&self, q: DVec3, n: DVec3) -> (Vec3, Vec3, Vec3) {
        let rotated = self.axes * q;
        let p = (self.origin + rotated).as_vec3();
        let (rho, z0, z1) = self.profile.extent();
        let size = self.origin.abs().max_element() + rho + z0.abs().max(z1.abs());
        let p_error = (self.origin.abs() + rotated.abs()).as_vec3() * gamma(2)
            + p.abs() * gamma(2)
            + Vec3::splat((size * 1e-12) as f32);
        let n = (self.axes * n).as_vec3();
        (p, p_error, if self.flip_normals { -n } else { n })
    }

    /// The profile's uv of the surface point `p`.
    #[inline]
    pub fn uv(&self, p: Vec3) -> Vec2 {
        self.profile.uv(self.local_point(p))
    }

    /// The profile's (dp/du, dp/dv) at `p`, rotated to world.
    pub fn dp_duv(&self, p: Vec3) -> (Vec3, Vec3) {
        let (du, dv) = self.profile.dp_duv(self.local_point(p));
        ((self.axes * du).as_vec3(), (self.axes * dv).as_vec3())
    }

    /// World bounds: per axis, the heights' ends ± ρ_max·√(Q_x,i² + Q_y,i²).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let (rho, z0, z1) = self.profile.extent();
        let (ex, ey) = (self.axes.x_axis, self.axes.y_axis);
        let spread = (ex * ex + ey * ey).map(f64::sqrt) * rho;
        let (a, b) = (self.origin + self.axes.z_axis * z0, self.origin + self.axes.z_axis * z1);
        ((a.min(b) - spread).as_vec3(), (a.max(b) + spread).as_vec3())
    }

    /// A point uniform by area, with its density converted to solid angle
    /// at `reference`.
    pub fn sample_direction(&self, reference: Vec3, u: Vec2) -> Option<PositionSample> {
        let (q, n) = self.profile.sample(u);
        PositionSample::uniform_by_area(reference, self.world_point(q, n), self.area())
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
    use crate::stats::chi2::{chi2_survival, pooled_statistic};
    use glam::DVec2;

    /// The quadrics (and the torus) of the tests, under a rotation, uniform
    /// scale and translation.
    fn shapes() -> Vec<(&'static str, SurfaceOfRevolution)> {
        let to_world = DMat4::from_translation(DVec3::new(0.5, -1.0, 2.0))
            * DMat4::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.8)
            * DMat4::from_scale(DVec3::splat(1.5));
        let read = |name: &str, xml: &str| {
            let shape = format!(r#"<shape type="{name}">{xml}</shape>"#);
            with_props(&shape, |p| match name {
                "cone" => super::super::Cone::from_props(p, to_world, false),
                "paraboloid" => Paraboloid::from_props(p, to_world, false),
                "hyperboloid" => Hyperboloid::from_props(p, to_world, false),
                _ => Torus::from_props(p, to_world, false),
            })
            .unwrap()
        };
        vec![
            (
                "cone",
                read(
                    "cone",
                    r#"<float name="radius" value="0.8"/><float name="height" value="1.3"/><float name="phimax" value="300"/>"#,
                ),
            ),
            (
                "paraboloid",
                read(
                    "paraboloid",
                    r#"<float name="radius" value="0.9"/><float name="zmin" value="0.2"/><float name="zmax" value="1.1"/><float name="phimax" value="270"/>"#,
                ),
            ),
            (
                "hyperboloid",
                read(
                    "hyperboloid",
                    r#"<point name="p1" x="1" y="0" z="-0.5"/><point name="p2" x="0.3" y="0.9" z="0.7"/><float name="phimax" value="330"/>"#,
                ),
            ),
            (
                "hyperboloid, p2 below p1",
                read(
                    "hyperboloid",
                    r#"<point name="p1" x="0.4" y="0.2" z="0.6"/><point name="p2" x="-0.9" y="0.5" z="-0.3"/>"#,
                ),
            ),
            (
                "torus",
                read("torus", r#"<float name="major_radius" value="1"/><float name="minor_radius" value="0.3"/>"#),
            ),
        ]
    }

    fn at_uv(s: &SurfaceOfRevolution, uv: DVec2) -> DVec3 {
        match s.profile() {
            Profile::Torus(t) => t.at_uv(uv),
            Profile::Hyperboloid(h) => h.at_uv(uv),
            Profile::Paraboloid(p) => p.at_uv(uv),
        }
    }

    /// Exactness against the parametrization p(u, v) itself: at 400 points
    /// of each shape, a ray from just outside (along the normal) hits the
    /// point to 1e−9 of the shape's size, the uv found are (u, v), the
    /// normal is dp/du × dp/dv normalized (pbrt's orientation), and dp/du,
    /// dp/dv match finite differences of p; the same through the world
    /// frame (hit within its error bound).
    #[test]
    fn hits_uv_normals_and_derivatives_match_the_parametrization() {
        for (name, s) in shapes() {
            let mut rng = Pcg32::new(2, 4);
            for _ in 0..400 {
                let uv = DVec2::new(0.02 + 0.96 * rng.next_f32() as f64, 0.02 + 0.96 * rng.next_f32() as f64);
                let q = at_uv(&s, uv);
                let (du, dv) = s.profile.dp_duv(q);
                let (_, n) = s.profile.project(q);
                assert!(du.cross(dv).normalize().dot(n) > 1.0 - 1e-9, "{name}: normal vs dp/du × dp/dv at {uv}");
                let h = 1e-5;
                let fd_u = (at_uv(&s, uv + DVec2::new(h, 0.0)) - at_uv(&s, uv - DVec2::new(h, 0.0))) / (2.0 * h);
                let fd_v = (at_uv(&s, uv + DVec2::new(0.0, h)) - at_uv(&s, uv - DVec2::new(0.0, h))) / (2.0 * h);
                assert!((fd_u - du).length() < 1e-6 * du.length().max(1.0), "{name}: dp/du {du} vs {fd_u}");
                assert!((fd_v - dv).length() < 1e-6 * dv.length().max(1.0), "{name}: dp/dv {dv} vs {fd_v}");
                let uv_found = s.profile.uv(q);
                assert!((uv_found.as_dvec2() - uv).abs().max_element() < 1e-6, "{name}: uv {uv_found} vs {uv}");
                for side in [1.0, -1.0] {
                    let o = q + n * (side * 1e-3);
                    let t = s.profile.hit(o, -n * side, 0.0, f64::INFINITY).expect("hits");
                    assert!((o - n * side * t - q).length() < 1e-9, "{name}: hit {t} vs 1e-3");
                }
                // World: the same point through the frame.
                let p = (s.origin + s.axes * q).as_vec3();
                let nw = (s.axes * n).as_vec3();
                let ray = Ray::new(p + nw * 1e-2, -nw);
                let t = s.intersect(&ray).expect("hits in world");
                let (hit, error, normal) = s.surface_point(&ray, t);
                assert!((hit - p).abs().cmple(error * 4.0 + 1e-6).all(), "{name}: {hit} vs {p}");
                assert!((normal - nw).length() < 1e-5);
                assert!((s.uv(hit).as_dvec2() - uv).abs().max_element() < 1e-4);
            }
        }
    }

    /// Area sampling: the samples' uv on a 16 × 16 grid against each cell's
    /// share of the area, the integral of |dp/du × dp/dv| by a 16 × 16
    /// midpoint rule per cell (relative error < 1e−4, far below the test's
    /// resolution at 100k samples); area() against the same integral. α =
    /// 1e−3 per shape (5 shapes: false-failure rate 0.5%).
    #[test]
    fn area_sampling_is_uniform_chi_square() {
        for (name, s) in shapes() {
            let (nu, nv, sub) = (16, 16, 16);
            let mut expected = vec![0.0; nu * nv];
            for (k, cell) in expected.iter_mut().enumerate() {
                let (i, j) = (k / nv, k % nv);
                for a in 0..sub {
                    for b in 0..sub {
                        let uv = DVec2::new(
                            (i as f64 + (a as f64 + 0.5) / sub as f64) / nu as f64,
                            (j as f64 + (b as f64 + 0.5) / sub as f64) / nv as f64,
                        );
                        let (du, dv) = s.profile.dp_duv(at_uv(&s, uv));
                        *cell += du.cross(dv).length() / (nu * nv * sub * sub) as f64;
                    }
                }
            }
            let area: f64 = expected.iter().sum();
            assert!((area / s.profile.area() - 1.0).abs() < 1e-4, "{name}: area {} vs {area}", s.profile.area());
            let n = 100_000;
            let mut observed = vec![0.0; nu * nv];
            let mut rng = Pcg32::new(11, 5);
            for _ in 0..n {
                let ps = s.sample_direction(Vec3::splat(9.0), Vec2::new(rng.next_f32(), rng.next_f32())).unwrap();
                let uv = s.uv(ps.p);
                let i = ((uv.x * nu as f32) as usize).min(nu - 1);
                let j = ((uv.y * nv as f32) as usize).min(nv - 1);
                observed[i * nv + j] += 1.0;
            }
            let expected: Vec<f64> = expected.iter().map(|e| e / area * n as f64).collect();
            let (statistic, dof) = pooled_statistic(&observed, &expected);
            let p = chi2_survival(statistic, dof as f64);
            assert!(p > 1e-3, "{name}: statistic {statistic}, dof {dof}, p {p}");
        }
    }
}
