//! Lambertian reflection (Mitsuba's `diffuse`).
//!
//! f(wi, wo) = ρ/π for wi, wo both above the surface, else 0 (one-sided).
//! Sampling is cosine-weighted: pdf(wo) = cos θo/π, so eval/pdf = ρ exactly.
//!
//! | Parameter     | Type        | Default | Meaning            |
//! |---------------|-------------|---------|--------------------|
//! | `reflectance` | rgb / float | 0.5     | albedo ρ ∈ [0, 1]  |

use glam::{Vec2, Vec3};

use crate::math::{Rgb, INV_PI};
use crate::sampling::warp;

use super::{BsdfModel, BsdfSample};

/// Lambertian BSDF with reflectance ρ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diffuse {
    /// ρ per channel.
    pub reflectance: Rgb,
}

impl BsdfModel for Diffuse {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z > 0.0 && wo.z > 0.0 {
            self.reflectance * (INV_PI * wo.z)
        } else {
            Rgb::ZERO
        }
    }

    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z > 0.0 {
            warp::cosine_hemisphere_pdf(wo)
        } else {
            0.0
        }
    }

    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        (self.eval(wi, wo), self.pdf(wi, wo))
    }

    #[inline]
    fn sample(&self, wi: Vec3, _u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let wo = warp::sample_cosine_hemisphere(u);
        let pdf = warp::cosine_hemisphere_pdf(wo);
        // wo.z = 0 happens on the disk's rim: a direction with zero density.
        (pdf > 0.0).then_some(BsdfSample { wo, pdf, weight: self.reflectance })
    }

    #[inline]
    fn albedo(&self, wi: Vec3) -> Rgb {
        if wi.z > 0.0 {
            self.reflectance
        } else {
            Rgb::ZERO
        }
    }
}
