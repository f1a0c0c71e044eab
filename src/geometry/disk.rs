//! Analytic disk (Mitsuba's `disk`): the unit disk in the local z = 0 plane,
//! normal +z, mapped to the world by an affine `to_world` (so it may be an
//! ellipse). Intersected exactly in local coordinates.
//!
//! | Parameter      | Type      | Default  | Meaning                                 |
//! |----------------|-----------|----------|-----------------------------------------|
//! | `flip_normals` | boolean   | false    | normal −z                               |
//! | `to_world`     | transform | identity | object → world; must not collapse the disk |

use glam::{DAffine3, DMat4, DVec3, Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::{gamma, Ray};
use crate::properties::Props;
use crate::sampling::warp;

use super::sphere::PositionSample;
use super::{area_to_solid_angle, EmitterPoint};

/// A disk: local unit disk under an affine map.
#[derive(Clone, Copy, Debug)]
pub struct Disk {
    to_world: DAffine3,
    to_local: DAffine3,
    /// World geometric normal (unit, flipped with `flip_normals`).
    pub normal: Vec3,
    /// World area π·|M e_x × M e_y|.
    pub area: f32,
}

impl Disk {
    /// The `disk` shape under `to_world` (render space, read by the loader
    /// with `flip_normals`); it has no parameters of its own.
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<Self> {
        Self::new(DAffine3::from_mat4(to_world), flip_normals)
            .ok_or_else(|| props.error("'to_world' collapses the disk to zero area"))
    }

    /// A disk under `to_world`; None if the map is singular in the disk's plane.
    pub fn new(to_world: DAffine3, flip_normals: bool) -> Option<Self> {
        let ex = to_world.transform_vector3(DVec3::X);
        let ey = to_world.transform_vector3(DVec3::Y);
        let cross = ex.cross(ey);
        let len = cross.length();
        if !(len > 0.0 && len.is_finite()) || to_world.matrix3.determinant() == 0.0 {
            return None;
        }
        let n = (cross / len).as_vec3();
        Some(Self {
            to_world,
            to_local: to_world.inverse(),
            normal: if flip_normals { -n } else { n },
            area: (std::f64::consts::PI * len) as f32,
        })
    }

    /// Nearest t in (tmin, tmax) where the ray meets the disk.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        let o = self.to_local.transform_point3(ray.o.as_dvec3());
        let d = self.to_local.transform_vector3(ray.d.as_dvec3());
        if d.z == 0.0 {
            return None;
        }
        let t = -o.z / d.z;
        let (x, y) = (o.x + t * d.x, o.y + t * d.y);
        if x * x + y * y > 1.0 || !(t > ray.tmin as f64 && t < ray.tmax as f64) {
            return None;
        }
        // The ray's own origin may sit on the disk (it was offset off it).
        (t > 0.0).then_some(t as f32)
    }

    /// The surface point of a hit: (p, error bound, geometric normal).
    #[inline]
    pub fn surface_point(&self, ray: &Ray, t: f32) -> (Vec3, Vec3, Vec3) {
        let o = self.to_local.transform_point3(ray.o.as_dvec3());
        let d = self.to_local.transform_vector3(ray.d.as_dvec3());
        let local = o + d * t as f64;
        self.world_point(Vec2::new(local.x as f32, local.y as f32))
    }

    fn world_point(&self, local: Vec2) -> (Vec3, Vec3, Vec3) {
        let l = DVec3::new(local.x as f64, local.y as f64, 0.0);
        let p = self.to_world.transform_point3(l);
        let m = self.to_world.matrix3;
        let spread = m.x_axis.abs() * l.x.abs() + m.y_axis.abs() * l.y.abs() + self.to_world.translation.abs();
        let p_error = spread.as_vec3() * gamma(4) + p.abs().as_vec3() * gamma(1);
        (p.as_vec3(), p_error, self.normal)
    }

    /// The world point at local (x, y) (the unit disk is |(x, y)| ≤ 1).
    pub fn point(&self, local: Vec2) -> Vec3 {
        self.world_point(local).0
    }

    /// Mitsuba's uv of the surface point `p`: with (x, y) in the local unit
    /// disk, u = r = |(x, y)|, v = φ/(2π), φ = atan2(y, x) in [0, 2π).
    #[inline]
    pub fn uv(&self, p: Vec3) -> Vec2 {
        let l = self.local_xy(p);
        let mut phi = l.y.atan2(l.x);
        if phi < 0.0 {
            phi += 2.0 * crate::math::PI;
        }
        Vec2::new(l.length(), phi * crate::math::INV_TWO_PI)
    }

    /// Mitsuba's surface derivatives (dp/du, dp/dv) of its uv at the
    /// surface point `p` (`disk.cpp`): with local (x, y) = r (cos φ, sin φ)
    /// and M the linear part of `to_world`, dp/du = M(cos φ, sin φ, 0) and
    /// dp/dv = 2πr·M(−sin φ, cos φ, 0); both are 0 at the centre.
    pub fn dp_duv(&self, p: Vec3) -> (Vec3, Vec3) {
        let l = self.local_xy(p);
        let r2 = l.length_squared();
        let inv_r = if r2 != 0.0 { 1.0 / r2.sqrt() } else { 0.0 };
        let (cos_phi, sin_phi) = (l.x * inv_r, l.y * inv_r);
        let m = self.to_world.matrix3.as_mat3();
        let r = r2 * inv_r;
        (m * Vec3::new(cos_phi, sin_phi, 0.0), m * Vec3::new(-sin_phi, cos_phi, 0.0) * (2.0 * crate::math::PI * r))
    }

    /// Local (x, y) in the unit disk of a world point on the disk.
    pub fn local_xy(&self, p: Vec3) -> Vec2 {
        let l = self.to_local.transform_point3(p.as_dvec3());
        Vec2::new(l.x as f32, l.y as f32)
    }

    /// Uniform point by area (concentric map; affine maps keep uniformity),
    /// with its density converted to solid angle at `reference`.
    pub fn sample_direction(&self, reference: Vec3, u: Vec2) -> Option<PositionSample> {
        let (p, p_error, n) = self.world_point(warp::sample_concentric_disk(u));
        let pdf = area_to_solid_angle(1.0 / self.area, &EmitterPoint::between(reference, p, n));
        (pdf > 0.0 && pdf.is_finite()).then_some(PositionSample { p, p_error, n, pdf_solid_angle: pdf, triangle: 0 })
    }

    /// Density per steradian of choosing `point`.
    pub fn pdf_direction(&self, point: &EmitterPoint) -> f32 {
        area_to_solid_angle(1.0 / self.area, point)
    }

    /// World bounds of the disk (bounds of its affine image of the unit square).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
            let p = self.to_world.transform_point3(DVec3::new(x, y, 0.0)).as_vec3();
            lo = lo.min(p);
            hi = hi.max(p);
        }
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::PI;

    #[test]
    fn scaled_disk_has_the_right_area_and_hits() {
        let m = DAffine3::from_scale_rotation_translation(
            DVec3::new(2.0, 3.0, 1.0),
            glam::DQuat::IDENTITY,
            DVec3::new(0.0, 0.0, -2.0),
        );
        let d = Disk::new(m, false).unwrap();
        assert!((d.area - 6.0 * PI).abs() < 1e-4);
        let t = d.intersect(&Ray::new(Vec3::new(1.9, 0.0, 0.0), -Vec3::Z)).unwrap();
        assert!((t - 2.0).abs() < 1e-6);
        assert!(d.intersect(&Ray::new(Vec3::new(2.1, 0.0, 0.0), -Vec3::Z)).is_none());
        assert!(Disk::new(DAffine3::from_scale(DVec3::new(1.0, 0.0, 1.0)), false).is_none());
    }

    #[test]
    fn from_props_refuses_a_collapsed_disk() {
        use crate::properties::with_props;
        let read = |to_world: DMat4| with_props(r#"<shape type="disk"/>"#, |p| Disk::from_props(p, to_world, true));
        let disk = read(DMat4::IDENTITY).unwrap();
        assert_eq!(disk.normal, -Vec3::Z, "flip_normals");
        assert!((disk.area - std::f32::consts::PI).abs() < 1e-6);
        let e = read(DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0))).unwrap_err();
        assert!(e.to_string().contains("'to_world' collapses the disk to zero area"), "{e}");
    }
}
