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
//! Directions are in the local shading frame (z the normal); `eval` includes
//! cos θo and `pdf` is per steradian, as for every BSDF (see [`super`]).
//!
//! | Parameter              | Type                  | Default | Meaning       |
//! |------------------------|-----------------------|---------|---------------|
//! | `diffuse_reflectance`  | rgb / float / texture | 0.5     | kd ∈ [0, 1]   |
//! | `specular_reflectance` | rgb / float / texture | 0.2     | ks ∈ [0, 1]   |
//! | `exponent`             | float                 | 30      | n ≥ 0, finite |
//!
//! Energy conservation needs kd + ks ≤ 1 ([`energy_conserving`]): where the
//! sum exceeds 1 in a channel, both are scaled by 1/(kd + ks) there, with a
//! warning at load; for textured kd or ks at every hit where they do (the
//! warning at load then gives the bound from the textures' maxima).

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::{luminance, safe_sqrt, Frame, Rgb, INV_PI, INV_TWO_PI, PI};
use crate::params::PluginParams;
use crate::sampling::warp;
use crate::spectrum::Color;

use super::{BsdfModel, BsdfSample, MaterialTextures, Reflectance};

/// Modified Phong: diffuse kd plus a normalized cos^n lobe around the mirror
/// direction; kd and ks of colour type `C` (`Rgb`, or
/// [`crate::spectrum::Spectral4`] in spectral mode, where p_s stays the one
/// of the RGB colours: [`Phong::with_colors`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phong<C = Rgb> {
    /// kd.
    pub diffuse: C,
    /// ks.
    pub specular: C,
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

/// The kd + ks ≤ 1 rule: where kd + ks > 1 in some channel, kd and ks
/// scaled per channel by 1/max(1, kd + ks); None when kd + ks ≤ 1 already.
#[inline]
pub fn energy_conserving(kd: Rgb, ks: Rgb) -> Option<(Rgb, Rgb)> {
    let sum = kd + ks;
    if sum.max_element() > 1.0 {
        let scale = Rgb::ONE / sum.max(Rgb::ONE);
        Some((kd * scale, ks * scale))
    } else {
        None
    }
}

impl Default for Phong {
    /// The defaults of the parameter table.
    fn default() -> Self {
        Self::new(Rgb::splat(0.5), Rgb::splat(0.2), 30.0)
    }
}

impl Phong {
    /// Reads the parameters of the table above and applies the kd + ks ≤ 1
    /// rule; textured kd and ks are recorded in `textures` (their means
    /// stand in for them here).
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let defaults = Self::default();
        let kd_param = Reflectance::from_props(params, "diffuse_reflectance", defaults.diffuse)?;
        let ks_param = Reflectance::from_props(params, "specular_reflectance", defaults.specular)?;
        textures.diffuse = kd_param.texture();
        textures.specular = ks_param.texture();
        let (mut kd, mut ks) = (kd_param.value(), ks_param.value());
        let exponent = params.float("exponent", defaults.exponent as f64)?;
        if !(exponent >= 0.0) || exponent as f32 == f32::INFINITY {
            return Err(params.error(&format!("'exponent' must be finite and ≥ 0, got {exponent}")));
        }
        if textures.diffuse.is_some() || textures.specular.is_some() {
            let bound = kd_param.max() + ks_param.max();
            if bound.max_element() > 1.0 {
                params.warn(&format!(
                    "diffuse + specular reflectance can exceed 1 (up to {bound}): both are scaled per hit where they do"
                ));
            }
        } else if let Some((kd_scaled, ks_scaled)) = energy_conserving(kd, ks) {
            params.warn(&format!(
                "diffuse + specular reflectance exceeds 1 ({}): both scaled to kd = {kd_scaled}, ks = {ks_scaled}",
                kd + ks
            ));
            (kd, ks) = (kd_scaled, ks_scaled);
        }
        Ok(Self::new(kd, ks, exponent as f32))
    }

    /// kd and ks looked up in their textures, if they have any, with the
    /// kd + ks ≤ 1 rule applied to the values found.
    #[inline]
    pub fn resolve_textures(&mut self, textures: &MaterialTextures, lookup: impl Fn(u32) -> Rgb) {
        if textures.diffuse.is_some() || textures.specular.is_some() {
            let kd = textures.diffuse.map_or(self.diffuse, &lookup);
            let ks = textures.specular.map_or(self.specular, &lookup);
            let (kd, ks) = energy_conserving(kd, ks).unwrap_or((kd, ks));
            *self = Phong::new(kd, ks, self.exponent);
        }
    }

    /// A Phong BSDF; kd and ks must already satisfy kd + ks ≤ 1.
    pub fn new(diffuse: Rgb, specular: Rgb, exponent: f32) -> Self {
        let (ld, ls) = (luminance(diffuse), luminance(specular));
        let specular_probability = if ld + ls > 0.0 { ls / (ld + ls) } else { 0.0 };
        Self { diffuse, specular, exponent, specular_probability }
    }

    /// This lobe with kd and ks of another colour type (their values at a
    /// path's wavelengths), keeping the exponent and the lobe probability
    /// p_s of the RGB colours (any p_s gives an unbiased estimate).
    #[inline]
    pub fn with_colors<D>(&self, diffuse: D, specular: D) -> Phong<D> {
        Phong { diffuse, specular, exponent: self.exponent, specular_probability: self.specular_probability }
    }
}

impl<C> Phong<C> {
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

impl<C: Color> BsdfModel<C> for Phong<C> {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> C {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return C::ZERO;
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
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (C, f32) {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return (C::ZERO, 0.0);
        }
        let power = self.lobe_power(wo, reflect(wi));
        let f = (self.diffuse * INV_PI + self.specular * ((self.exponent + 2.0) * INV_TWO_PI * power)) * wo.z;
        (f, self.mixture_pdf(wo, power))
    }

    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample<C>> {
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
        BsdfSample::smooth(wo, self.eval_pdf(wi, wo))
    }

    fn albedo(&self, wi: Vec3) -> C {
        if wi.z <= 0.0 {
            return C::ZERO;
        }
        self.diffuse + self.specular * self.specular_albedo_factor(wi.z) as f32
    }
    #[inline]
    fn has_smooth_lobe(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    //! Sampling matches the pdf for exponents from 1 to 1e5 (chi-square on a
    //! lobe-centred grid), the pdf integrates to one, the sample weight is
    //! eval/pdf, reciprocity, exact albedo at normal incidence, finite values
    //! up to n = 1e9, and the kd + ks ≤ 1 rule.

    use super::super::local_direction as local;
    use super::*;
    use crate::params::TestParams;
    use crate::sampling::Pcg32;
    use crate::stats::chi2::{chi2_test_mapped, sidak, LobeMap};

    const EXPONENTS: [f32; 4] = [1.0, 30.0, 1000.0, 1e5];
    const ANGLES: [f32; 3] = [0.0, 45.0, 80.0];

    /// 12 chi-square tests (4 exponents × 3 incidence angles) at an overall
    /// false-failure rate of 1e-3 (Šidák), fixed seeds.
    #[test]
    fn sampling_matches_pdf_for_sharp_and_broad_lobes() {
        let per_test = sidak(1e-3, EXPONENTS.len() * ANGLES.len());
        for (a, &n) in EXPONENTS.iter().enumerate() {
            for (b, &theta) in ANGLES.iter().enumerate() {
                let bsdf = Phong::new(Rgb::new(0.3, 0.2, 0.1), Rgb::new(0.4, 0.5, 0.6), n);
                let wi = local(theta, 20.0);
                let map = LobeMap::new(reflect(wi), n as f64);
                // The lobe choice gets its own random number, as the integrators give it.
                let mut lobe_rng = Pcg32::new(a as u64, b as u64);
                let r = chi2_test_mapped(
                    |u| bsdf.sample(wi, lobe_rng.next_f32(), u).map(|s| s.wo),
                    |w| bsdf.pdf(wi, w) as f64,
                    &map,
                    400_000,
                    (48, 24),
                    16,
                    (a * 10 + b) as u64,
                );
                assert!(r.p_value > per_test, "n = {n}, θi = {theta}°: {r:?}");
                assert_eq!(r.invalid_fraction, 0.0);
                // The pdf integrates to the probability that a sample is returned
                // (1 minus the lobe mass below the horizon): at most 1.
                assert!(r.pdf_integral < 1.0 + 2e-3, "n = {n}, θi = {theta}°: ∫pdf = {}", r.pdf_integral);
                if theta == 0.0 {
                    assert!((r.pdf_integral - 1.0).abs() < 2e-3, "n = {n}: ∫pdf = {}", r.pdf_integral);
                }
            }
        }
    }

    #[test]
    fn sample_weight_is_eval_over_pdf_and_pdf_is_the_mixture() {
        let mut rng = Pcg32::new(5, 1);
        for n in [0.0f32, 1.0, 30.0, 1e3, 1e6, 1e9] {
            let bsdf = Phong::new(Rgb::new(0.2, 0.3, 0.1), Rgb::new(0.5, 0.4, 0.3), n);
            let lobe_only = Phong::new(Rgb::ZERO, Rgb::new(0.5, 0.4, 0.3), n);
            let ps = 0.212671 * 0.5 + 0.715160 * 0.4 + 0.072169 * 0.3;
            let pd = 0.212671 * 0.2 + 0.715160 * 0.3 + 0.072169 * 0.1;
            let specular_probability = ps / (ps + pd);
            for theta in [0.0f32, 30.0, 60.0, 89.9] {
                let wi = local(theta, 10.0);
                for _ in 0..200 {
                    let u = Vec2::new(rng.next_f32(), rng.next_f32());
                    let Some(s) = bsdf.sample(wi, rng.next_f32(), u) else { continue };
                    assert!(s.wo.z > 0.0 && s.weight.is_finite() && s.pdf.is_finite() && s.pdf > 0.0);
                    let (f, pdf) = bsdf.eval_pdf(wi, s.wo);
                    assert_eq!(pdf, s.pdf);
                    assert_eq!(f, bsdf.eval(wi, s.wo));
                    assert_eq!(pdf, bsdf.pdf(wi, s.wo));
                    assert!(((s.weight - f / pdf).abs() / (f / pdf).max(Rgb::splat(1e-30))).max_element() < 1e-5);
                    let mixture = specular_probability * lobe_only.pdf(wi, s.wo)
                        + (1.0 - specular_probability) * s.wo.z / std::f32::consts::PI;
                    assert!((pdf - mixture).abs() <= 1e-4 * mixture, "n {n}: {pdf} vs {mixture}");
                }
            }
        }
    }

    #[test]
    fn reciprocal() {
        let bsdf = Phong::new(Rgb::splat(0.3), Rgb::splat(0.6), 50.0);
        for (a, b) in [((10.0, 0.0), (20.0, 170.0)), ((45.0, 30.0), (50.0, 200.0)), ((80.0, 0.0), (5.0, 90.0))] {
            let (wi, wo) = (local(a.0, a.1), local(b.0, b.1));
            let f1 = bsdf.eval(wi, wo) / wo.z;
            let f2 = bsdf.eval(wo, wi) / wi.z;
            assert!((f1 - f2).abs().max_element() <= 1e-5 * f1.max_element());
        }
    }

    /// At normal incidence the albedo is kd + ks exactly; elsewhere the lobe is
    /// clipped by the horizon and it is at most kd + ks. The albedo function is
    /// checked against a Monte Carlo estimate of ∫ eval (the mean sample weight),
    /// within 5 standard errors (false-failure rate 6e-7 per case).
    #[test]
    fn albedo_is_exact_at_normal_incidence_and_bounded() {
        let (kd, ks) = (Rgb::new(0.2, 0.1, 0.3), Rgb::new(0.5, 0.6, 0.4));
        for n in [0.0f32, 1.0, 30.0, 1e3, 1e6] {
            let bsdf = Phong::new(kd, ks, n);
            assert_eq!(bsdf.albedo(Vec3::Z), kd + ks, "n = {n}");
            let mut rng = Pcg32::new(n as u64 + 3, 7);
            for theta in [20.0f32, 45.0, 70.0, 85.0] {
                let wi = local(theta, 0.0);
                let albedo = bsdf.albedo(wi);
                assert!(albedo.cmple(kd + ks + Rgb::splat(1e-6)).all(), "n {n} θ {theta}: {albedo}");
                let count = 200_000;
                let (mut sum, mut sum2) = (0.0f64, 0.0f64);
                for _ in 0..count {
                    let w = bsdf
                        .sample(wi, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()))
                        .map(|s| s.weight.y as f64)
                        .unwrap_or(0.0);
                    sum += w;
                    sum2 += w * w;
                }
                let mean = sum / count as f64;
                let se = ((sum2 / count as f64 - mean * mean) / count as f64).sqrt();
                assert!(
                    (mean - albedo.y as f64).abs() < 5.0 * se + 1e-6,
                    "n {n} θ {theta}: MC {mean} ± {se}, albedo {}",
                    albedo.y
                );
            }
        }
    }

    #[test]
    fn huge_exponents_stay_finite_and_underflow_to_exact_zero() {
        for n in [1e6f32, 1e9, 1e12] {
            let bsdf = Phong::new(Rgb::splat(0.1), Rgb::splat(0.8), n);
            let wi = local(40.0, 0.0);
            let r = reflect(wi);
            // At the peak: finite, (n+2)/(2π)-sized.
            let (f, pdf) = bsdf.eval_pdf(wi, r);
            assert!(f.is_finite() && pdf.is_finite() && pdf > 0.0, "n {n}: {f} {pdf}");
            // One degree off the peak the lobe underflows to exactly 0.
            let off = local(41.0, 180.0);
            let f_off = bsdf.eval(wi, off);
            assert_eq!(f_off, Rgb::splat(0.1) / std::f32::consts::PI * off.z, "n {n}");
            let mut rng = Pcg32::new(9, 9);
            for _ in 0..10_000 {
                if let Some(s) = bsdf.sample(wi, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32())) {
                    assert!(s.weight.is_finite() && s.pdf.is_finite() && s.wo.is_finite());
                }
            }
        }
    }

    /// The chi-square harness has teeth: a pdf with a 10% wrong exponent fails.
    #[test]
    fn chi_square_detects_a_wrong_exponent() {
        let bsdf = Phong::new(Rgb::splat(0.1), Rgb::splat(0.8), 1000.0);
        let wrong = Phong::new(Rgb::splat(0.1), Rgb::splat(0.8), 1100.0);
        let wi = local(45.0, 0.0);
        let mut lobe_rng = Pcg32::new(1, 2);
        let r = chi2_test_mapped(
            |u| bsdf.sample(wi, lobe_rng.next_f32(), u).map(|s| s.wo),
            |w| wrong.pdf(wi, w) as f64,
            &LobeMap::new(reflect(wi), 1000.0),
            400_000,
            (48, 24),
            8,
            77,
        );
        assert!(r.p_value < 1e-9, "{r:?}");
    }

    #[test]
    fn from_props_defaults_energy_rule_and_bad_exponent() {
        let mut textures = MaterialTextures::default();
        let mut params = TestParams::default();
        assert_eq!(Phong::from_props(&mut params, &mut textures).unwrap(), Phong::default());
        assert!(params.warnings.is_empty() && textures == MaterialTextures::default());

        let (kd, ks) = (Rgb::new(0.8, 0.2, 0.1), Rgb::new(0.6, 0.3, 0.1));
        let mut params = TestParams {
            colors: vec![("diffuse_reflectance", kd), ("specular_reflectance", ks)],
            floats: vec![("exponent", 7.0)],
            ..Default::default()
        };
        let phong = Phong::from_props(&mut params, &mut textures).unwrap();
        assert!((phong.diffuse + phong.specular).max_element() <= 1.0 + 1e-6);
        let scale = Rgb::new(1.0 / (kd.x + ks.x), 1.0, 1.0);
        assert_eq!(phong, Phong::new(kd * scale, ks * scale, 7.0));
        assert_eq!(params.warnings.len(), 1);
        assert!(params.warnings[0].contains("exceeds 1"), "{:?}", params.warnings);
        assert_eq!(energy_conserving(phong.diffuse * 0.5, phong.specular), None);

        for bad in [-1.0, 1e39] {
            let mut params = TestParams { floats: vec![("exponent", bad)], ..Default::default() };
            let e = Phong::from_props(&mut params, &mut textures).unwrap_err().to_string();
            assert!(e.contains("'exponent' must be finite and ≥ 0"), "{e}");
        }
    }
}
