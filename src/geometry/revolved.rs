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
}

macro_rules! dispatch {
    ($self:expr, $p:ident => $e:expr) => {
        match $self {
            Profile::Torus($p) => $e,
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

    /// Nearest t in (tmin, tmax) where the ray meets the surface.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        self.hit(ray).map(|t| t as f32)
    }

    /// The surface point of a hit at ray parameter t: the root solved again
    /// in f64 (t itself is only f32) and re-projected onto the surface:
    /// (p, error bound, geometric normal).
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
        let (p, p_error, n) = self.world_point(q, n);
        let pdf = area_to_solid_angle(1.0 / self.area(), &EmitterPoint::between(reference, p, n));
        (pdf > 0.0 && pdf.is_finite()).then_some(PositionSample { p, p_error, n, pdf_solid_angle: pdf, triangle: 0 })
    }

    /// Density per steradian of [`Self::sample_direction`] choosing `point`.
    pub fn pdf_direction(&self, point: &EmitterPoint) -> f32 {
        area_to_solid_angle(1.0 / self.area(), point)
    }
}
