//! Analytic sphere (Mitsuba's `sphere`): exact intersection, exact area, and
//! solid-angle sampling of the visible cap from outside.
//!
//! | Parameter      | Type      | Default  | Meaning                                       |
//! |----------------|-----------|----------|-----------------------------------------------|
//! | `center`       | point     | (0,0,0)  | center in object space                        |
//! | `radius`       | float     | 1        | radius in object space (> 0)                  |
//! | `flip_normals` | boolean   | false    | normals point inward                          |
//! | `to_world`     | transform | identity | object → world; must scale uniformly          |

use glam::{DMat3, DMat4, DVec3, Mat3, Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::{gamma, stable_quadratic_roots, Frame, Ray, INV_TWO_PI, PI};
use crate::properties::Props;
use crate::sampling::warp;

use super::{area_to_solid_angle, EmitterPoint};

/// A sphere. The geometric normal points outward, or inward with
/// `flip_normals`.
#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    /// Center (world).
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: f32,
    /// Normals point inward.
    pub flip_normals: bool,
    /// Rotation from world axes to the sphere's object axes (the inverse of
    /// `to_world`'s rotation), for Mitsuba's uv.
    pub to_object: Mat3,
}

/// A point on a shape with its normal and density.
#[derive(Clone, Copy, Debug)]
pub struct PositionSample {
    /// The point.
    pub p: Vec3,
    /// Absolute error bound of `p`.
    pub p_error: Vec3,
    /// Geometric normal at `p` (oriented like the shape's normals).
    pub n: Vec3,
    /// Density with respect to solid angle at the reference point.
    pub pdf_solid_angle: f32,
    /// The mesh triangle sampled by area (0 for other shapes, and for a
    /// rectangle's solid-angle sample, which may lie on either of its
    /// triangles): where [`super::Shape::uv_of_sample`] starts looking.
    pub triangle: u32,
}

impl Default for Sphere {
    /// The unit sphere at the origin, normals outward.
    fn default() -> Self {
        Self { center: Vec3::ZERO, radius: 1.0, flip_normals: false, to_object: Mat3::IDENTITY }
    }
}

impl Sphere {
    /// The `sphere` shape: reads `center` and `radius` and places them by
    /// `to_world` (render space, read by the loader with `flip_normals`).
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<Self> {
        let defaults = Self::default();
        let center = props.point_opt("center")?.unwrap_or(defaults.center.as_dvec3());
        let radius = props.float("radius", defaults.radius as f64)?;
        if !(radius > 0.0) {
            return Err(props.error(format!("'radius' must be positive, got {radius}")));
        }
        let scales = [DVec3::X, DVec3::Y, DVec3::Z].map(|a| to_world.transform_vector3(a).length());
        let scale = scales[0];
        if scales.iter().any(|s| (s - scale).abs() > 1e-5 * scale) || !(scale > 0.0) {
            return Err(props.error("a sphere's 'to_world' must scale uniformly (use 'radius')"));
        }
        let c = to_world.transform_point3(center);
        let r = (radius * scale) as f32;
        if !(r > 0.0 && r.is_finite()) {
            return Err(props.error(format!("radius {} is not representable in single precision", radius * scale)));
        }
        let to_object = (DMat3::from_mat4(to_world) / scale).inverse().as_mat3();
        Ok(Self { center: c.as_vec3(), radius: r, flip_normals, to_object })
    }

    /// Mitsuba's uv of the surface point `p`: in object coordinates
    /// (x, y, z) on the unit sphere, u = φ/(2π) with φ = atan2(y, x) in
    /// [0, 2π), v = θ/π with θ = acos z.
    #[inline]
    pub fn uv(&self, p: Vec3) -> Vec2 {
        let local = self.to_object * ((p - self.center) / self.radius);
        let mut phi = local.y.atan2(local.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let theta = crate::math::safe_acos(local.z);
        Vec2::new(phi * INV_TWO_PI, theta * crate::math::INV_PI)
    }

    /// Mitsuba's surface derivatives (dp/du, dp/dv) of its uv at the
    /// surface point `p` (`sphere.cpp`): with (x, y, z) the object-space
    /// point on the unit sphere, r_d = √(x² + y²) and M the object-to-world
    /// map (rotation times radius), dp/du = 2π·M(−y, x, 0) and
    /// dp/dv = π·M(z cos φ, z sin φ, −r_d) (π·M(1, 0, 0) at the poles).
    pub fn dp_duv(&self, p: Vec3) -> (Vec3, Vec3) {
        let local = self.to_object * ((p - self.center) / self.radius);
        let rd = (local.x * local.x + local.y * local.y).sqrt();
        let dp_dv = if rd == 0.0 {
            Vec3::X
        } else {
            let inv_rd = 1.0 / rd;
            Vec3::new(local.z * local.x * inv_rd, local.z * local.y * inv_rd, -rd)
        };
        let to_world = self.to_object.transpose() * self.radius;
        (to_world * (Vec3::new(-local.y, local.x, 0.0) * (2.0 * PI)), to_world * (dp_dv * PI))
    }

    /// Surface area 4πr².
    pub fn area(&self) -> f32 {
        4.0 * PI * self.radius * self.radius
    }

    /// The two roots t0 ≤ t1 of |o + t·d − c| = r in f64, with the
    /// discriminant from the perpendicular distance (Haines et al., Ray
    /// Tracing Gems ch. 7), so tiny and distant spheres keep their precision.
    #[inline]
    fn roots(&self, ray: &Ray) -> Option<(f64, f64)> {
        let o = ray.o.as_dvec3();
        let d = ray.d.as_dvec3();
        let f = o - self.center.as_dvec3();
        let r = self.radius as f64;
        let a = d.length_squared();
        let b = -f.dot(d);
        let perp = f + d * (b / a);
        let disc = r * r - perp.length_squared();
        if disc < 0.0 {
            return None;
        }
        Some(stable_quadratic_roots(a, b, f.length_squared() - r * r, disc))
    }

    /// Nearest t in (tmin, tmax) where the ray meets the sphere.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        let (t0, t1) = self.roots(ray)?;
        let (tmin, tmax) = (ray.tmin as f64, ray.tmax as f64);
        // Accept t only beyond its own rounding error (relative to |o − c|/|d|).
        let eps = (ray.o - self.center).length() as f64 / ray.d.length() as f64 * 1e-9;
        for t in [t0, t1] {
            if t > tmin.max(eps) && t < tmax {
                return Some(t as f32);
            }
        }
        None
    }

    /// The surface point of a hit at ray parameter t: the root is solved
    /// again in f64 (t itself is only f32) and the point re-projected onto the
    /// sphere: (p, error bound, geometric normal).
    #[inline]
    pub fn surface_point(&self, ray: &Ray, t: f32) -> (Vec3, Vec3, Vec3) {
        let t = match self.roots(ray) {
            Some((t0, t1)) => {
                if (t0 - t as f64).abs() <= (t1 - t as f64).abs() {
                    t0
                } else {
                    t1
                }
            }
            None => t as f64,
        };
        let local = ray.o.as_dvec3() - self.center.as_dvec3() + ray.d.as_dvec3() * t;
        self.point_from_direction(normalize_or_z(local))
    }

    /// Point at unit direction `dir` from the center, with error bound and
    /// oriented normal.
    #[inline]
    fn point_from_direction(&self, dir: DVec3) -> (Vec3, Vec3, Vec3) {
        let local = dir * self.radius as f64;
        let p = (self.center.as_dvec3() + local).as_vec3();
        let p_error = local.abs().as_vec3() * gamma(5) + p.abs() * gamma(2);
        let n = dir.as_vec3();
        (p, p_error, if self.flip_normals { -n } else { n })
    }

    /// Samples a point as seen from `reference`: uniformly inside the cone of
    /// the visible cap when outside (pbrt-v4 `Sphere::Sample`), uniformly by
    /// area when inside. The density is per steradian at `reference`.
    pub fn sample_direction(&self, reference: Vec3, u: Vec2) -> Option<PositionSample> {
        let to_center = self.center.as_dvec3() - reference.as_dvec3();
        let dist2 = to_center.length_squared();
        let r = self.radius as f64;
        if dist2 <= r * r * (1.0 + 1e-6) {
            return self.sample_area_as_solid_angle(reference, u);
        }
        let dist = dist2.sqrt();
        let sin_max = r / dist;
        let sin2_max = sin_max * sin_max;
        // Uniform in the cone: 1 − cos θ = u·(1 − cos θmax).
        let one_minus_cos_max = one_minus_cos_max(sin2_max);
        let (sin2_theta, cos_theta) = if sin2_max < SMALL_CONE_SIN2 {
            let one_minus_cos_theta = one_minus_cos_max * u.x as f64;
            (one_minus_cos_theta * (2.0 - one_minus_cos_theta), 1.0 - one_minus_cos_theta)
        } else {
            let cos_theta = 1.0 - one_minus_cos_max * u.x as f64;
            (1.0 - cos_theta * cos_theta, cos_theta)
        };
        // Angle α from the center to the sampled point, seen from the center.
        let cos_alpha = sin2_theta / sin_max + cos_theta * (1.0 - sin2_theta / sin2_max).max(0.0).sqrt();
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
        let phi = u.y as f64 * 2.0 * std::f64::consts::PI;
        let w = DVec3::new(sin_alpha * phi.cos(), sin_alpha * phi.sin(), cos_alpha);
        let frame = Frame::from_normal((to_center / dist).as_vec3());
        let n = -(frame.s.as_dvec3() * w.x + frame.t.as_dvec3() * w.y + frame.n.as_dvec3() * w.z);
        let (p, p_error, n) = self.point_from_direction(normalize_or_z(n));
        Some(PositionSample {
            p,
            p_error,
            n,
            pdf_solid_angle: (INV_TWO_PI as f64 / one_minus_cos_max) as f32,
            triangle: 0,
        })
    }

    /// Density per steradian at `reference` of [`Self::sample_direction`]
    /// choosing `point`.
    pub fn pdf_direction(&self, reference: Vec3, point: &EmitterPoint) -> f32 {
        let to_center = self.center.as_dvec3() - reference.as_dvec3();
        let dist2 = to_center.length_squared();
        let r = self.radius as f64;
        if dist2 <= r * r * (1.0 + 1e-6) {
            return area_to_solid_angle(1.0 / self.area(), point);
        }
        (INV_TWO_PI as f64 / one_minus_cos_max(r * r / dist2)) as f32
    }

    fn sample_area_as_solid_angle(&self, reference: Vec3, u: Vec2) -> Option<PositionSample> {
        let dir = warp::sample_uniform_sphere(u).as_dvec3();
        let (p, p_error, n) = self.point_from_direction(dir);
        let pdf = area_to_solid_angle(1.0 / self.area(), &EmitterPoint::between(reference, p, n));
        (pdf > 0.0 && pdf.is_finite()).then_some(PositionSample { p, p_error, n, pdf_solid_angle: pdf, triangle: 0 })
    }
}

/// sin²(1.5°): below it the cone's 1 − cos θ is computed without
/// cancellation ([`small_cone_one_minus_cos`]). Above it, 1 − √(1 − sin²θmax)
/// in f64 loses at most a relative 1e-16/sin²θmax < 2e-13, so those cones
/// keep the plain formula (and their images their bits).
const SMALL_CONE_SIN2: f64 = 0.00068523;

/// 1 − cos θmax of the cone of a sphere seen at sin θmax = r/d, from
/// sin²θmax: the solid angle is 2π(1 − cos θmax).
fn one_minus_cos_max(sin2_max: f64) -> f64 {
    let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
    if sin2_max < SMALL_CONE_SIN2 {
        small_cone_one_minus_cos(sin2_max, cos_max)
    } else {
        1.0 - cos_max
    }
}

/// 1 − cos θmax = sin²θmax / (1 + cos θmax), exact and free of
/// cancellation (1 + cos θmax ≈ 2 is well conditioned), for tiny cones.
///
/// The small-angle approximation sin²θmax/2 (pbrt-v4's Taylor branch, used
/// here before) is short by the factor 1 − sin²θmax/4 + O(sin⁴θmax), and
/// sampling sin²θ = u·sin²θmax with it has density cos θ/(π sin²θmax) per
/// steradian instead of the stated 1/(π sin²θmax): irradiance came out low
/// by sin²θmax/4 (2.5e-5 at r/d = 0.01, 1.7e-4 at the 1.5° switch, measured).
/// Sampling 1 − cos θ = u·(1 − cos θmax), sin²θ = (1 − cos θ)(1 + cos θ),
/// is uniform in the cone with the exact density 1/(2π(1 − cos θmax)).
/// Mitsuba 3.9.1 computes cos θmax = √(1 − sin²θmax) in f32, whose rounding
/// (absolute ~3e-8) dominates 1 − cos θmax ≈ sin²θmax/2 for small cones: its
/// irradiance from a sphere reads +1.4e-4 at r/d = 0.01, +0.67 % at 3e-3,
/// +7.3 % at 1e-3, and 0 (pdf ∞) from r/d = 1e-4 on.
fn small_cone_one_minus_cos(sin2_max: f64, cos_max: f64) -> f64 {
    sin2_max / (1.0 + cos_max)
}

fn normalize_or_z(v: DVec3) -> DVec3 {
    let l = v.length();
    if l > 0.0 && l.is_finite() {
        v / l
    } else {
        DVec3::Z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intersects_from_outside_and_inside() {
        let s =
            Sphere { center: Vec3::new(0.0, 0.0, -5.0), radius: 1.0, flip_normals: false, to_object: Mat3::IDENTITY };
        let t = s.intersect(&Ray::new(Vec3::ZERO, -Vec3::Z)).unwrap();
        assert!((t - 4.0).abs() < 1e-6);
        let inside = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::X);
        assert!((s.intersect(&inside).unwrap() - 1.0).abs() < 1e-6);
        assert!(s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z)).is_none());
        let (p, _, n) = s.surface_point(&Ray::new(Vec3::ZERO, -Vec3::Z), t);
        assert!((p - Vec3::new(0.0, 0.0, -4.0)).length() < 1e-6 && (n - Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn tiny_distant_sphere_is_hit_precisely() {
        let s = Sphere {
            center: Vec3::new(0.0, 0.0, -1000.0),
            radius: 1e-4,
            flip_normals: false,
            to_object: Mat3::IDENTITY,
        };
        let ray = Ray::new(Vec3::new(3e-5, 0.0, 0.0), -Vec3::Z);
        let t = s.intersect(&ray).unwrap();
        let exact = 1000.0 - (1e-8f64 - 9e-10).sqrt();
        assert!((t as f64 - exact).abs() <= 1000.0 * f32::EPSILON as f64, "t within an ulp");
        let (p, p_error, n) = s.surface_point(&ray, t);
        let exact_p = glam::DVec3::new(3e-5, 0.0, -exact);
        assert!(((p.as_dvec3() - exact_p).abs().cmple(p_error.as_dvec3())).all(), "within its error bound");
        assert!((n - Vec3::new(0.3, 0.0, 0.91f32.sqrt())).length() < 1e-4, "{n:?}");
    }

    #[test]
    fn cone_samples_land_on_the_visible_cap_with_consistent_pdf() {
        let s =
            Sphere { center: Vec3::new(0.0, 0.0, 3.0), radius: 0.5, flip_normals: false, to_object: Mat3::IDENTITY };
        for i in 0..64 {
            let u = Vec2::new((i % 8) as f32 / 8.0 + 0.05, (i / 8) as f32 / 8.0 + 0.05);
            let ps = s.sample_direction(Vec3::ZERO, u).unwrap();
            assert!(((ps.p - s.center).length() - 0.5).abs() < 1e-5);
            assert!(ps.n.dot(-ps.p) >= -1e-4, "sampled point faces the reference");
            let pdf = s.pdf_direction(Vec3::ZERO, &EmitterPoint::between(Vec3::ZERO, ps.p, ps.n));
            assert!((pdf - ps.pdf_solid_angle).abs() <= 1e-4 * pdf);
        }
    }

    /// The cone sampler's density is the pdf it states, for cones from
    /// sin θmax = 0.3 down to 1e-4 (both sides of the small-cone switch at
    /// 1.5°): with u stratified (midpoints) over N = 4096, the mean of
    /// cos θ/pdf is ∫cone cos θ dΩ = π sin²θmax (θ from the cone's axis),
    /// and the midpoint rule is exact for it (cos θ is linear in u). A
    /// sampler whose density differs from its pdf by a factor (1 + ε(θ)) is
    /// off by the mean of ε: the small-angle approximation this replaced
    /// read 2.5e-5 low at 1e-2. Deterministic; the bound is f32 rounding of
    /// the pdf and the sampled point.
    #[test]
    fn cone_sampling_density_is_its_pdf_for_tiny_cones() {
        let reference = Vec3::new(0.1, -0.2, 0.05);
        let center = Vec3::new(0.4, 0.1, 1.2);
        let dist = (center - reference).as_dvec3().length();
        let axis = (center - reference).as_dvec3() / dist;
        for sin_max in [0.3, 0.1, 3e-2, 1e-2, 3e-3, 1e-3, 1e-4] {
            let s = Sphere { center, radius: (sin_max * dist) as f32, flip_normals: false, to_object: Mat3::IDENTITY };
            let sin_max = s.radius as f64 / dist;
            let n = 4096;
            let mut sum = 0.0f64;
            for i in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, 0.3);
                let ps = s.sample_direction(reference, u).unwrap();
                let to_p = (ps.p - reference).as_dvec3();
                sum += to_p.dot(axis) / to_p.length() / ps.pdf_solid_angle as f64;
                let pdf = s.pdf_direction(reference, &EmitterPoint::between(reference, ps.p, ps.n));
                assert_eq!(pdf, ps.pdf_solid_angle, "the pdf MIS uses for a hit is the sampler's");
            }
            let expected = std::f64::consts::PI * sin_max * sin_max;
            let error = (sum / n as f64 / expected - 1.0).abs();
            assert!(error < 1e-6, "sin θmax {sin_max:e}: mean cos θ/pdf off by {error:e}");
            // Normalization: the pdf times the cone's solid angle 4π sin²(θmax/2).
            let half = sin_max.asin() / 2.0;
            let solid_angle = 4.0 * std::f64::consts::PI * half.sin() * half.sin();
            let pdf = s.pdf_direction(reference, &EmitterPoint::between(reference, center, -axis.as_vec3()));
            assert!(
                (pdf as f64 * solid_angle - 1.0).abs() < 2e-7,
                "sin θmax {sin_max:e}: ∫pdf = {}",
                pdf as f64 * solid_angle
            );
        }
    }

    #[test]
    fn parameters_and_their_errors() {
        use crate::properties::with_props;
        let read = |xml: &str, to_world: DMat4| {
            with_props(&format!(r#"<shape type="sphere">{xml}</shape>"#), |p| Sphere::from_props(p, to_world, false))
        };
        let unit = read("", DMat4::IDENTITY).unwrap();
        assert_eq!((unit.center, unit.radius), (Vec3::ZERO, 1.0));
        let placed = read(
            r#"<point name="center" x="1" y="0" z="0"/><float name="radius" value="0.5"/>"#,
            DMat4::from_scale_rotation_translation(DVec3::splat(2.0), glam::DQuat::IDENTITY, DVec3::Z),
        )
        .unwrap();
        assert_eq!((placed.center, placed.radius), (Vec3::new(2.0, 0.0, 1.0), 1.0));
        let e = read(r#"<float name="radius" value="0"/>"#, DMat4::IDENTITY).unwrap_err();
        assert!(e.to_string().contains("'radius' must be positive, got 0"), "{e}");
        let e = read("", DMat4::from_scale(DVec3::new(1.0, 2.0, 1.0))).unwrap_err();
        assert!(e.to_string().contains("must scale uniformly"), "{e}");
    }
}
