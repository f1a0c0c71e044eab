//! Analytic paraboloid (pbrt-v3's `paraboloid`, issue 19): z = k(x² + y²),
//! k = z_max/r², for z_min ≤ z ≤ z_max and φ ≤ φ_max. Exact intersection as
//! the roots of a quadratic, exact area, uniform area sampling by the exact
//! marginal.
//!
//! | Parameter      | Type      | Default  | Meaning                                       |
//! |----------------|-----------|----------|-----------------------------------------------|
//! | `radius`       | float     | 1        | radius r at z = z_max (> 0)                   |
//! | `zmin`         | float     | 0        | lower cut (pbrt swaps zmin and zmax if needed) |
//! | `zmax`         | float     | 1        | upper cut (max(zmin, zmax) > 0)               |
//! | `phimax`       | float     | 360      | sweep angle in degrees, clamped to [0, 360]   |
//! | `flip_normals` | boolean   | false    | normals reversed                              |
//! | `to_world`     | transform | identity | object → world; a similarity                  |
//!
//! **Normal** (pbrt's dp/du × dp/dv normalized): ∇f/|∇f| of
//! f = k(x² + y²) − z, i.e. (2kx, 2ky, −1)/|·|: away from the axis, on the
//! convex side; −n with `flip_normals`.
//!
//! **Intersection** (f64, local frame): the ray moved to its point nearest
//! (0, 0, (z_min + z_max)/2), then k|o_xy + s d_xy|² − (o_z + s d_z) = 0 is
//! a s² + 2b s + c = 0 with a = k|d_xy|², b = k o_xy·d_xy − d_z/2,
//! c = k|o_xy|² − o_z, solved without cancellation
//! ([`crate::math::stable_quadratic_roots`]; linear when a = 0); the roots
//! are tried in increasing order for z_min ≤ z ≤ z_max and φ ≤ φ_max. The
//! point is re-projected onto the surface (z = kρ² where the surface is
//! shallow, 2kρ < 1, else ρ = √(z/k)).
//!
//! **uv** (pbrt's): u = φ/φ_max with φ = atan2(y, x) in [0, 2π),
//! v = (z − z_min)/(z_max − z_min); dp/du = φ_max(−y, x, 0),
//! dp/dv = (z_max − z_min)(x/(2z), y/(2z), 1).
//!
//! **Sampling.** With c = 1/(4k) the area element is √((z + c)/k) dz dφ, so
//! the area is φ_max (2/(3√k)) [(z_max + c)^{3/2} − (z_min + c)^{3/2}] and the
//! marginal CDF of z is inverted exactly: (z + c)^{3/2} is uniform between its
//! values at z_min and z_max; φ = φ_max u₂. The pdf is exactly 1/area.

use glam::{DMat4, DVec3, Vec2};

use crate::diagnostic::Result;
use crate::properties::Props;

use super::revolved::{quadratic_roots, ray_near, similarity, Profile, RevolvedProfile, SurfaceOfRevolution};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// The paraboloid in its local frame (world units).
#[derive(Clone, Copy, Debug)]
pub struct Paraboloid {
    /// k = z_max/r².
    k: f64,
    /// z_min ≥ 0.
    z_min: f64,
    /// z_max > z_min.
    z_max: f64,
    /// φ_max in radians.
    phi_max: f64,
}

impl Paraboloid {
    /// The `paraboloid` shape: reads `radius`, `zmin`, `zmax` and `phimax`
    /// and places them by `to_world` (render space, read by the loader with
    /// `flip_normals`).
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<SurfaceOfRevolution> {
        let radius = props.float("radius", 1.0)?;
        let (z0, z1) = (props.float("zmin", 0.0)?, props.float("zmax", 1.0)?);
        let phimax = props.float("phimax", 360.0)?;
        let (z_min, z_max) = (z0.min(z1).max(0.0), z0.max(z1));
        if !(radius > 0.0) {
            return Err(props.error(format!("'radius' must be positive, got {radius}")));
        }
        if !(z_max > z_min) {
            return Err(props.error(format!("'zmin' {z0} and 'zmax' {z1} leave no surface (z ≥ 0 on a paraboloid)")));
        }
        if !(phimax > 0.0) {
            return Err(props.error("'phimax' must be positive"));
        }
        let (origin, axes, s) = similarity(to_world, "paraboloid").map_err(|m| props.error(m))?;
        let surface = Self {
            k: z_max / (radius * radius * s),
            z_min: z_min * s,
            z_max: z_max * s,
            phi_max: phimax.min(360.0).to_radians(),
        };
        let area = surface.area();
        if !((area as f32) > 0.0 && (area as f32).is_finite()) {
            return Err(props.error(format!("the paraboloid's area {area} is not representable in single precision")));
        }
        Ok(SurfaceOfRevolution::new(origin, axes, Profile::Paraboloid(surface), flip_normals))
    }

    #[inline]
    fn phi(q: DVec3) -> f64 {
        q.y.atan2(q.x).rem_euclid(TWO_PI)
    }

    fn normal(&self, q: DVec3) -> DVec3 {
        DVec3::new(2.0 * self.k * q.x, 2.0 * self.k * q.y, -1.0).normalize()
    }
}

impl Paraboloid {
    /// The point at texture coordinates uv (tests).
    #[cfg(test)]
    pub(super) fn at_uv(&self, uv: glam::DVec2) -> DVec3 {
        let (phi, z) = (uv.x * self.phi_max, self.z_min + uv.y * (self.z_max - self.z_min));
        let rho = (z / self.k).sqrt();
        DVec3::new(rho * phi.cos(), rho * phi.sin(), z)
    }
}

impl RevolvedProfile for Paraboloid {
    #[inline]
    fn hit(&self, o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Option<f64> {
        let (dh, length, tc, oc) = ray_near(o, d, DVec3::new(0.0, 0.0, 0.5 * (self.z_min + self.z_max)));
        let k = self.k;
        let a = k * (dh.x * dh.x + dh.y * dh.y);
        let b = k * (oc.x * dh.x + oc.y * dh.y) - 0.5 * dh.z;
        let c = k * (oc.x * oc.x + oc.y * oc.y) - oc.z;
        let (s0, s1) = quadratic_roots(a, b, c, k * (dh.x * dh.x + dh.y * dh.y) + dh.z.abs())?;
        [s0, s1].into_iter().map(|s| (tc + s) / length).find(|&t| {
            let q = o + d * t;
            t > tmin && t < tmax && (self.z_min..=self.z_max).contains(&q.z) && Self::phi(q) <= self.phi_max
        })
    }

    fn project(&self, q: DVec3) -> (DVec3, DVec3) {
        let rho = (q.x * q.x + q.y * q.y).sqrt();
        let (c, s) = if rho > 0.0 { (q.x / rho, q.y / rho) } else { (1.0, 0.0) };
        let (rho, z) = if 2.0 * self.k * rho < 1.0 {
            (rho, self.k * rho * rho)
        } else {
            let z = q.z.clamp(self.z_min, self.z_max);
            ((z / self.k).sqrt(), z)
        };
        let p = DVec3::new(rho * c, rho * s, z);
        (p, self.normal(p))
    }

    fn uv(&self, q: DVec3) -> Vec2 {
        let v = (q.z - self.z_min) / (self.z_max - self.z_min);
        Vec2::new((Self::phi(q) / self.phi_max) as f32, v.clamp(0.0, 1.0) as f32)
    }

    fn dp_duv(&self, q: DVec3) -> (DVec3, DVec3) {
        // x/(2z) = cos φ/(2kρ).
        let rho = (q.x * q.x + q.y * q.y).sqrt().max(1e-12 / self.k);
        let phi = Self::phi(q);
        let dv = DVec3::new(phi.cos() / (2.0 * self.k * rho), phi.sin() / (2.0 * self.k * rho), 1.0);
        (DVec3::new(-q.y, q.x, 0.0) * self.phi_max, dv * (self.z_max - self.z_min))
    }

    fn area(&self) -> f64 {
        let c = 0.25 / self.k;
        self.phi_max * 2.0 / (3.0 * self.k.sqrt()) * ((self.z_max + c).powf(1.5) - (self.z_min + c).powf(1.5))
    }

    fn sample(&self, u: Vec2) -> (DVec3, DVec3) {
        let c = 0.25 / self.k;
        let (w0, w1) = ((self.z_min + c).powf(1.5), (self.z_max + c).powf(1.5));
        let z = ((w0 + (w1 - w0) * u.x as f64).powf(2.0 / 3.0) - c).clamp(self.z_min, self.z_max);
        let phi = self.phi_max * u.y as f64;
        let rho = (z / self.k).sqrt();
        let p = DVec3::new(rho * phi.cos(), rho * phi.sin(), z);
        (p, self.normal(p))
    }

    fn extent(&self) -> (f64, f64, f64) {
        ((self.z_max / self.k).sqrt(), self.z_min, self.z_max)
    }
}
