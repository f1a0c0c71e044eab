//! The modified Phong BSDF (Lafortune & Willems 1994), with the model and
//! parameter names of Mitsuba 0.6's `phong` plugin.
//!
//! In the local shading frame, with R(wi) = (−wi.x, −wi.y, wi.z) the mirror
//! direction of wi and cos α = wo·R(wi):
//!
//! f(wi, wo) = kd/π + ks·(n+2)/(2π)·max(0, cos α)^n   for cos θi, cos θo > 0, else 0.
//!
//! Sampling picks the specular lobe with probability
//! p_s = lum(ks)/(lum(kd) + lum(ks)), else the cosine-weighted hemisphere; the
//! lobe samples cos α = u^(1/(n+1)), φ = 2πu′ around R, with density
//! (n+1)/(2π)·cos^n α. The pdf of a direction is the mixture of both.
//!
//! Numerics (exact and finite for n from 0 to 1e9 and beyond, in f32):
//! * cos^n α = exp(n·ln(1 − d)) with d = |wo − R|²/2 = 1 − cos α, computed
//!   without cancellation near the peak; underflow gives exactly 0.
//! * u^(1/(n+1)) = exp(ln u/(n+1)) and sin²α = −expm1(2 ln u/(n+1)), so the
//!   lobe keeps its width when cos α rounds to 1.
//!
//! | Parameter              | Type        | Default | Meaning                 |
//! |------------------------|-------------|---------|-------------------------|
//! | `diffuse_reflectance`  | rgb / float | 0.5     | kd                      |
//! | `specular_reflectance` | rgb / float | 0.2     | ks                      |
//! | `exponent`             | float       | 30      | n ≥ 0                   |
//!
//! If kd + ks > 1 in a channel, the loader warns and scales both so the sum is 1.

use glam::{Vec2, Vec3};

use crate::math::{luminance, safe_sqrt, Frame, Rgb, INV_PI, INV_TWO_PI, PI};
use crate::sampling::warp;

use super::{BsdfModel, BsdfSample};

/// Modified Phong: diffuse kd plus a normalized cos^n lobe around the mirror
/// direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phong {
    /// kd.
    pub diffuse: Rgb,
    /// ks.
    pub specular: Rgb,
    /// n.
    pub exponent: f32,
    /// p_s, the probability of sampling the lobe.
    specular_probability: f32,
}

/// Mirror direction about the local normal.
#[inline]
fn reflect(wi: Vec3) -> Vec3 {
    Vec3::new(-wi.x, -wi.y, wi.z)
}

impl Phong {
    /// A Phong BSDF; kd and ks must already satisfy kd + ks ≤ 1.
    pub fn new(diffuse: Rgb, specular: Rgb, exponent: f32) -> Self {
        let (ld, ls) = (luminance(diffuse), luminance(specular));
        let specular_probability = if ld + ls > 0.0 { ls / (ld + ls) } else { 0.0 };
        Self { diffuse, specular, exponent, specular_probability }
    }

    /// max(0, cos α)^n for the unit vectors wo and R, via d = |wo − R|²/2.
    #[inline]
    fn lobe_power(&self, wo: Vec3, r: Vec3) -> f32 {
        let d = 0.5 * (wo - r).length_squared();
        if d >= 1.0 {
            return 0.0;
        }
        if self.exponent == 0.0 {
            return 1.0;
        }
        (self.exponent * (-d).ln_1p()).exp()
    }

    /// (n+1)/(2π)·cos^n α·p_s + cos θo/π·(1 − p_s), given cos^n α.
    #[inline]
    fn mixture_pdf(&self, wo: Vec3, power: f32) -> f32 {
        let lobe = (self.exponent + 1.0) * INV_TWO_PI * power;
        self.specular_probability * lobe + (1.0 - self.specular_probability) * warp::cosine_hemisphere_pdf(wo)
    }

    /// Specular directional albedo ∫ ks·(n+2)/(2π)·cos^n α·cos θo⁺ dωo / ks,
    /// integrated in the lobe's CDF variable u = cos^(n+1) α (so the
    /// integrand is smooth for any n), with the φ-integral of the clipped
    /// cosine in closed form. Equals 1 at normal incidence and cos θi when
    /// the lobe does not reach the horizon.
    fn specular_albedo_factor(&self, cos_theta_i: f32) -> f64 {
        if cos_theta_i >= 1.0 {
            return 1.0;
        }
        let n = self.exponent as f64;
        let cos_r = cos_theta_i as f64;
        let sin_r = (1.0 - cos_r * cos_r).max(0.0).sqrt();
        const STEPS: usize = 512;
        let mut sum = 0.0;
        for k in 0..STEPS {
            let u = (k as f64 + 0.5) / STEPS as f64;
            let cos_a = (u.ln() / (n + 1.0)).exp();
            let sin_a = (-(2.0 * u.ln() / (n + 1.0)).exp_m1()).max(0.0).sqrt();
            let (c, s) = (cos_a * cos_r, sin_a * sin_r);
            // (1/2π)∫ max(0, c + s cos φ) dφ
            let phi_mean = if c >= s {
                c
            } else if c <= -s {
                0.0
            } else {
                let phi0 = (-c / s).clamp(-1.0, 1.0).acos();
                (c * phi0 + s * phi0.sin()) / std::f64::consts::PI
            };
            sum += phi_mean;
        }
        (n + 2.0) / (n + 1.0) * sum / STEPS as f64
    }
}

impl BsdfModel for Phong {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::ZERO;
        }
        let power = self.lobe_power(wo, reflect(wi));
        (self.diffuse * INV_PI + self.specular * ((self.exponent + 2.0) * INV_TWO_PI * power)) * wo.z
    }

    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        self.mixture_pdf(wo, self.lobe_power(wo, reflect(wi)))
    }

    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let power = self.lobe_power(wo, reflect(wi));
        let f = (self.diffuse * INV_PI + self.specular * ((self.exponent + 2.0) * INV_TWO_PI * power)) * wo.z;
        (f, self.mixture_pdf(wo, power))
    }

    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let wo = if u_lobe < self.specular_probability {
            let r = reflect(wi);
            let ln_u = (1.0 - u.x).ln(); // 1 − u ∈ (0, 1]: never ln 0
            let inv = 1.0 / (self.exponent + 1.0);
            let cos_a = (ln_u * inv).exp();
            let sin_a = safe_sqrt(-(2.0 * ln_u * inv).exp_m1());
            let (sp, cp) = (2.0 * PI * u.y).sin_cos();
            Frame::from_normal(r).to_world(Vec3::new(sin_a * cp, sin_a * sp, cos_a))
        } else {
            warp::sample_cosine_hemisphere(u)
        };
        if wo.z <= 0.0 {
            return None;
        }
        let (f, pdf) = self.eval_pdf(wi, wo);
        if !(pdf > 0.0) {
            return None;
        }
        Some(BsdfSample { wo, pdf, weight: f / pdf })
    }

    fn albedo(&self, wi: Vec3) -> Rgb {
        if wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        self.diffuse + self.specular * self.specular_albedo_factor(wi.z) as f32
    }
}
