//! Mitsuba's `roughdielectric`: a rough interface between two dielectrics
//! (Walter et al. 2007, "Microfacet models for refraction through rough
//! surfaces"), with the microfacet distributions of [`super::microfacet`].
//!
//! In the local shading frame (z the normal, pointing to the exterior),
//! η = η_int/η_ext; for wi with cos θi < 0 (inside) the relative index is
//! η′ = 1/η, else η′ = η. With D the normal distribution, G Smith's
//! shadowing-masking, F = F(wi·m, η) ([`fresnel_dielectric`]), R and T the
//! tints:
//!
//! * reflection (cos θi·cos θo > 0), m = normalize(wi + wo)·sign:
//!   eval = R·F·D·G / (4|cos θi|);
//! * refraction, m = normalize(wi + η′wo)·sign:
//!   eval = T·(1/η′)²·|(1 − F)·D·G·η′²·(wi·m)(wo·m) / (cos θi·(wi·m + η′ wo·m)²)|,
//!   the factor (1/η′)² being Mitsuba's `TransportMode::Radiance` radiance
//!   compression (see [`super::dielectric`]);
//!
//! with m turned to the upper hemisphere ("sign"), and 0 where the
//! microfacet and the macro-surface disagree on a side. `eval` includes
//! cos θo (per steradian of wo), as for every BSDF.
//!
//! Sampling (exactly Mitsuba's): m from the distribution for wi turned to
//! the upper side (visible normals, or all normals with Walter's widening
//! α·(1.2 − 0.2√|cos θi|) when `sample_visible` is false), F = F(wi·m, η);
//! reflection about m when u_lobe ≤ F, else refraction through m.
//! pdf = p(m)·(F or 1 − F)·|∂ωm/∂ωo| with the Jacobians 1/(4 wo·m)
//! (reflection) and η′²(wo·m)/(wi·m + η′ wo·m)² (refraction). The weight is
//! R or T·(1/η′)², times G₁(wo, m) (visible normals) or
//! G·(wi·m)/(cos θi·cos θm); [`BsdfSample::eta`] is η′ on refraction.
//!
//! | Parameter                | Type                  | Default    | Meaning                                  |
//! |--------------------------|-----------------------|------------|------------------------------------------|
//! | `int_ior`                | float / string        | "bk7"      | interior index (or a named material, [`super::ior`]) |
//! | `ext_ior`                | float / string        | "air"      | exterior index (must differ from `int_ior`) |
//! | `specular_reflectance`   | rgb / float / texture | 1.0        | R, factor on reflection (not physical)   |
//! | `specular_transmittance` | rgb / float / texture | 1.0        | T, factor on refraction (not physical)   |
//! | `distribution`           | string                | "beckmann" | `beckmann` or `ggx`                      |
//! | `alpha`                  | float / texture       | 0.1        | roughness α_u = α_v (Beckmann: RMS slope) |
//! | `alpha_u`, `alpha_v`     | float / texture       | —          | anisotropic roughness (both, not with `alpha`) |
//! | `sample_visible`         | boolean               | true       | sample only the visible normals          |
//!
//! Anisotropy follows the tangent of penumbra's shading frame, which for
//! meshes is arbitrary (Mitsuba's is ∂p/∂u): α_u ≠ α_v agrees with Mitsuba
//! only on shapes whose frames agree. Roughness textures are float textures
//! ([`crate::texture::Texture::eval_1`]), α clamped to at least 10⁻⁴ per
//! lookup, as Mitsuba does.

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::PluginParams;

use super::dielectric::{relative_ior, DielectricTints};
use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use super::microfacet::{roughness_from_props, MicrofacetDistribution, MicrofacetType};
use super::{BsdfModel, BsdfSample, MaterialTextures};

/// A rough dielectric interface of relative index η.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughDielectric {
    /// η = η_int / η_ext.
    pub eta: f32,
    /// 1/η (Mitsuba keeps both).
    inv_eta: f32,
    /// The normal distribution (type, roughness, sampler).
    pub distribution: MicrofacetDistribution,
    /// R and T.
    pub tints: DielectricTints,
}

impl Default for RoughDielectric {
    /// The defaults of the parameter table (bk7 in air, Beckmann α = 0.1,
    /// visible normals).
    fn default() -> Self {
        Self::new(
            1.5046 / 1.000277,
            MicrofacetDistribution::new(MicrofacetType::Beckmann, 0.1, 0.1, true),
            DielectricTints::default(),
        )
    }
}

/// Walter's widening of the sampled roughness, α·(1.2 − 0.2√|cos θi|), for
/// the all-normals sampler (none for visible normals).
#[inline]
fn sampling_distribution(d: &MicrofacetDistribution, cos_theta_i: f32) -> MicrofacetDistribution {
    if d.sample_visible {
        return *d;
    }
    let scale = 1.2 - 0.2 * cos_theta_i.abs().sqrt();
    MicrofacetDistribution { alpha_u: d.alpha_u * scale, alpha_v: d.alpha_v * scale, ..*d }
}

/// `v` turned to the upper hemisphere if `sign` is negative (Dr.Jit's mulsign).
#[inline]
fn mulsign(v: Vec3, sign: f32) -> Vec3 {
    if sign.is_sign_negative() {
        -v
    } else {
        v
    }
}

impl RoughDielectric {
    /// A rough dielectric of relative index `eta` (≠ 1).
    pub fn new(eta: f32, distribution: MicrofacetDistribution, tints: DielectricTints) -> Self {
        Self { eta, inv_eta: 1.0 / eta, distribution, tints }
    }

    /// Reads the parameters of the table above.
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let defaults = Self::default();
        let tints = DielectricTints::from_props(params, textures)?;
        let eta = relative_ior(params)?;
        if eta == 1.0 {
            return Err(params.error("the interior and exterior indices of refraction must differ"));
        }
        let kind = MicrofacetType::from_props(params)?;
        let sample_visible = params.boolean("sample_visible", defaults.distribution.sample_visible)?;
        let (alpha_u, alpha_v) = roughness_from_props(params, defaults.distribution.alpha_u)?;
        textures.alpha_u = alpha_u.texture();
        textures.alpha_v = alpha_v.texture();
        let distribution = MicrofacetDistribution::new(kind, alpha_u.value(), alpha_v.value(), sample_visible);
        Ok(Self::new(eta, distribution, tints))
    }

    /// The half vector m (upper hemisphere) of (wi, wo), whether the pair
    /// reflects, and the relative index η′ seen from wi.
    #[inline]
    fn half_vector(&self, wi: Vec3, wo: Vec3) -> (Vec3, bool, f32, f32) {
        let reflect = wi.z * wo.z > 0.0;
        let (eta, inv_eta) = if wi.z > 0.0 { (self.eta, self.inv_eta) } else { (self.inv_eta, self.eta) };
        let m = (wi + wo * if reflect { 1.0 } else { eta }).normalize();
        (mulsign(m, m.z), reflect, eta, inv_eta)
    }
}

impl BsdfModel for RoughDielectric {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        self.eval_pdf(wi, wo).0
    }

    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        self.eval_pdf(wi, wo).1
    }

    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        let (cos_theta_i, cos_theta_o) = (wi.z, wo.z);
        if cos_theta_i == 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let (m, reflect, eta, inv_eta) = self.half_vector(wi, wo);
        let (dot_wi_m, dot_wo_m) = (wi.dot(m), wo.dot(m));
        // The microfacet and the macro-surface must agree on each side.
        if !(dot_wi_m * cos_theta_i > 0.0 && dot_wo_m * cos_theta_o > 0.0) {
            return (Rgb::ZERO, 0.0);
        }
        let d = &self.distribution;
        let density = d.eval(m);
        let f = fresnel_dielectric(dot_wi_m, self.eta).reflectance;
        let g = d.g(wi, wo, m);
        let sampling = sampling_distribution(d, cos_theta_i);
        let p_m = sampling.pdf(mulsign(wi, cos_theta_i), m);
        if reflect {
            let value = self.tints.reflectance * (f * density * g / (4.0 * cos_theta_i.abs()));
            let jacobian = 1.0 / (4.0 * dot_wo_m);
            (value, p_m * f * jacobian.abs())
        } else {
            let denominator = dot_wi_m + eta * dot_wo_m;
            let value = ((inv_eta * inv_eta) * (1.0 - f) * density * g * eta * eta * dot_wi_m * dot_wo_m
                / (cos_theta_i * (denominator * denominator)))
                .abs();
            let jacobian = eta * eta * dot_wo_m / (denominator * denominator);
            (self.tints.transmittance * value, p_m * (1.0 - f) * jacobian.abs())
        }
    }

    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        let cos_theta_i = wi.z;
        if cos_theta_i == 0.0 {
            return None;
        }
        let d = &self.distribution;
        let (m, p_m) = sampling_distribution(d, cos_theta_i).sample(mulsign(wi, cos_theta_i), u);
        if !(p_m > 0.0) {
            return None;
        }
        let fresnel = fresnel_dielectric(wi.dot(m), self.eta);
        let f = fresnel.reflectance;
        let (wo, lobe_probability, mut weight, eta, jacobian) = if u_lobe <= f {
            let wo = reflect_about(wi, m);
            (wo, f, self.tints.reflectance, 1.0, 1.0 / (4.0 * wo.dot(m)))
        } else {
            let wo = refract_about(wi, m, fresnel.cos_theta_t, fresnel.eta_ti);
            let eta = fresnel.eta_it;
            let denominator = wi.dot(m) + eta * wo.dot(m);
            let factor = fresnel.eta_ti * fresnel.eta_ti;
            (wo, 1.0 - f, self.tints.transmittance * factor, eta, eta * eta * wo.dot(m) / (denominator * denominator))
        };
        // Directions that pdf() gives 0 (the sides disagree): Mitsuba's
        // weight is 0 there (G₁ = 0), a path that ends.
        let reflected = wi.z * wo.z > 0.0;
        if reflected != (eta == 1.0) || !(wi.dot(m) * wi.z > 0.0 && wo.dot(m) * wo.z > 0.0) {
            return None;
        }
        weight *= if d.sample_visible { d.smith_g1(wo, m) } else { d.g(wi, wo, m) * wi.dot(m) / (cos_theta_i * m.z) };
        let pdf = p_m * lobe_probability * jacobian.abs();
        (pdf > 0.0 && weight.is_finite()).then_some(BsdfSample { wo, pdf, weight, delta: false, eta })
    }

    /// ∫ eval dωo, estimated by a stratified grid of 16 × 64 × 64 samples
    /// (this model has no closed form; it is below 1 by the energy that
    /// single scattering on microfacets loses).
    fn albedo(&self, wi: Vec3) -> Rgb {
        const N: usize = 64;
        const LOBE: usize = 16;
        let mut sum = Rgb::ZERO;
        for l in 0..LOBE {
            for i in 0..N {
                for j in 0..N {
                    let u_lobe = (l as f32 + 0.5) / LOBE as f32;
                    let u = Vec2::new((i as f32 + 0.5) / N as f32, (j as f32 + 0.5) / N as f32);
                    if let Some(s) = self.sample(wi, u_lobe, u) {
                        sum += s.weight;
                    }
                }
            }
        }
        sum / (LOBE * N * N) as f32
    }

    #[inline]
    fn has_smooth_lobe(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    //! Sampling against the pdf on the whole sphere (chi-square, both
    //! hemispheres of wi, both distributions and samplers, several α and η),
    //! ∫pdf = the probability of a sample, weight = eval/pdf, generalized
    //! reciprocity, and Mitsuba's own values at chosen directions.

    use super::super::local_direction as local;
    use super::*;
    use crate::params::TestParams;
    use crate::sampling::Pcg32;
    use crate::stats::chi2::{chi2_test_directions, sidak};

    fn rough(kind: MicrofacetType, alpha: f32, eta: f32, visible: bool) -> RoughDielectric {
        RoughDielectric::new(eta, MicrofacetDistribution::new(kind, alpha, alpha, visible), DielectricTints::default())
    }

    const KINDS: [MicrofacetType; 2] = [MicrofacetType::Beckmann, MicrofacetType::Ggx];
    /// (α, η).
    const SURFACES: [(f32, f32); 3] = [(0.1, 1.5), (0.3, 1.33), (0.7, 2.4)];
    /// Incidence angles: two outside, two inside (one past the critical angle of η = 1.5).
    const ANGLES: [f32; 4] = [25.0, 75.0, 160.0, 125.0];

    /// 2 distributions × 2 samplers × 3 (α, η) × 4 angles = 48 chi-square
    /// tests on the (cos θ, φ) grid of the whole sphere, overall
    /// false-failure rate 1e-3 (Šidák), fixed seeds. ∫pdf over the sphere
    /// equals the fraction of calls that return a sample (the rest is
    /// the mass Mitsuba gives weight 0) within 1% + 3e-3.
    #[test]
    fn sampling_matches_pdf_on_both_hemispheres() {
        let per_test = sidak(1e-3, KINDS.len() * 2 * SURFACES.len() * ANGLES.len());
        let mut seed = 0u64;
        for kind in KINDS {
            for visible in [true, false] {
                for (alpha, eta) in SURFACES {
                    for theta in ANGLES {
                        seed += 1;
                        let b = rough(kind, alpha, eta, visible);
                        let wi = local(theta, 30.0);
                        let mut lobe_rng = Pcg32::new(seed, 3);
                        let (mut calls, mut returned) = (0usize, 0usize);
                        let r = chi2_test_directions(
                            |u| {
                                calls += 1;
                                let s = b.sample(wi, lobe_rng.next_f32(), u)?;
                                returned += 1;
                                Some(s.wo)
                            },
                            |w| b.pdf(wi, w) as f64,
                            200_000,
                            (40, 40),
                            16,
                            seed,
                        );
                        let case = format!("{kind:?} visible {visible} α {alpha} η {eta} θ {theta}");
                        assert!(r.p_value > per_test, "{case}: {r:?}");
                        assert_eq!(r.invalid_fraction, 0.0, "{case}");
                        let fraction = returned as f64 / calls as f64;
                        assert!(
                            (r.pdf_integral - fraction).abs() < 0.01 * fraction + 3e-3,
                            "{case}: ∫pdf {} vs returned {fraction}",
                            r.pdf_integral
                        );
                        assert!(r.pdf_integral < 1.0 + 3e-3, "{case}: ∫pdf {}", r.pdf_integral);
                    }
                }
            }
        }
    }

    /// The chi-square test has teeth: a pdf without the Fresnel lobe
    /// probability (reflection and refraction both at full weight) fails.
    #[test]
    fn chi_square_detects_a_wrong_lobe_probability() {
        let b = rough(MicrofacetType::Ggx, 0.3, 1.5, true);
        let wi = local(40.0, 0.0);
        let mut lobe_rng = Pcg32::new(1, 1);
        let r = chi2_test_directions(
            |u| b.sample(wi, lobe_rng.next_f32(), u).map(|s| s.wo),
            |w| {
                let (m, reflect, _, _) = b.half_vector(wi, w);
                let f = fresnel_dielectric(wi.dot(m), 1.5).reflectance as f64;
                let p = b.pdf(wi, w) as f64;
                if reflect {
                    p / f * 0.5
                } else {
                    p / (1.0 - f) * 0.5
                }
            },
            200_000,
            (40, 40),
            8,
            5,
        );
        assert!(r.p_value < 1e-6, "{r:?}");
    }

    /// Sampled pdf = pdf(wo), eval_pdf = (eval, pdf), refraction carries η′
    /// and reflection 1, from both sides; weight = eval/pdf for visible
    /// normals. With `sample_visible` false, Mitsuba 3.9.1's weight
    /// G·(wi·m)/(cos θi cos θm) omits the ratio D(m)/D_s(m) of the true to the
    /// widened sampling distribution, and so does penumbra's, to render as
    /// Mitsuba does: weight = eval/pdf·D_s(m)/D(m) (checked against Mitsuba:
    /// at θi = 10°, Beckmann α = 0.1, its weight 0.44589 vs eval/pdf 0.44677).
    #[test]
    fn sample_weight_is_eval_over_pdf() {
        let mut rng = Pcg32::new(7, 7);
        for kind in KINDS {
            for visible in [true, false] {
                for (alpha, eta) in SURFACES {
                    let b = rough(kind, alpha, eta, visible);
                    for theta in [10.0f32, 50.0, 85.0, 95.0, 140.0, 175.0] {
                        let wi = local(theta, 200.0);
                        for _ in 0..300 {
                            let u = Vec2::new(rng.next_f32(), rng.next_f32());
                            let Some(s) = b.sample(wi, rng.next_f32(), u) else { continue };
                            let (f, pdf) = b.eval_pdf(wi, s.wo);
                            assert_eq!((f, pdf), (b.eval(wi, s.wo), b.pdf(wi, s.wo)));
                            assert!((s.pdf - pdf).abs() <= 2e-3 * pdf, "{kind:?} θ {theta}: {} vs {pdf}", s.pdf);
                            let (m, _, _, _) = b.half_vector(wi, s.wo);
                            let widened = sampling_distribution(&b.distribution, wi.z).eval(m);
                            let expected = f / pdf * (widened / b.distribution.eval(m));
                            let tolerance = 2e-3 * expected.max_element() + 1e-6;
                            assert!(
                                (s.weight - expected).abs().max_element() <= tolerance,
                                "{kind:?} {visible} {alpha} {eta} θ {theta} wo {}: {} vs {expected}",
                                s.wo,
                                s.weight
                            );
                            let refracted = s.wo.z * wi.z < 0.0;
                            let eta_it = if wi.z > 0.0 { eta } else { 1.0 / eta };
                            assert_eq!(s.eta, if refracted { eta_it } else { 1.0 });
                        }
                    }
                }
            }
        }
    }

    /// Reflection is reciprocal, f(wi, wo) = f(wo, wi) with f = eval/|cos θo|;
    /// refraction, whose f carries the radiance factor (η_i/η_o)² of
    /// `TransportMode::Radiance`, satisfies f(wi, wo)/η_i² = f(wo, wi)/η_o²
    /// (η_i the index on wi's side): the generalized reciprocity
    /// f*(wi, wo)/η_o² = f*(wo, wi)/η_i² of the unscaled BTDF f* (Veach 1997, 5.2).
    #[test]
    fn generalized_reciprocity() {
        let eta = 1.5f32;
        for kind in KINDS {
            let b = rough(kind, 0.4, eta, true);
            for (a, c) in [((30.0, 0.0), (60.0, 150.0)), ((20.0, 10.0), (150.0, 200.0)), ((70.0, 0.0), (140.0, 180.0))]
            {
                let (wi, wo) = (local(a.0, a.1), local(c.0, c.1));
                let f_io = b.eval(wi, wo).x / wo.z.abs();
                let f_oi = b.eval(wo, wi).x / wi.z.abs();
                assert!(f_io > 0.0 && f_oi > 0.0, "{kind:?} {a:?} {c:?}: {f_io} {f_oi}");
                let index = |w: Vec3| if w.z > 0.0 { 1.0 } else { eta };
                let (eta_i, eta_o) = (index(wi), index(wo));
                let (lhs, rhs) = (f_io / (eta_i * eta_i), f_oi / (eta_o * eta_o));
                assert!((lhs - rhs).abs() <= 1e-4 * lhs, "{kind:?} {a:?} {c:?}: {lhs} vs {rhs}");
            }
        }
    }

    /// Mitsuba 3.9.1 (scalar_rgb, `mi.load_dict({"type": "roughdielectric",
    /// "distribution": …, "alpha": …, "int_ior": 1.5, "ext_ior": 1.0,
    /// "sample_visible": …})`, `bsdf.eval` and `bsdf.pdf` with
    /// si.wi = wi): (ggx?, α, visible?, wi, wo, eval, pdf).
    #[test]
    fn eval_and_pdf_match_mitsuba() {
        for (ggx, alpha, visible, wi, wo, eval, pdf) in MITSUBA_EVAL {
            let kind = if ggx { MicrofacetType::Ggx } else { MicrofacetType::Beckmann };
            let b = rough(kind, alpha, 1.5, visible);
            let (f, p) = b.eval_pdf(Vec3::from(wi), Vec3::from(wo));
            let case = format!("{kind:?} α {alpha} visible {visible} {wi:?} → {wo:?}");
            assert!((f.x - eval).abs() <= 1e-5 * eval.abs() + 1e-7, "{case}: eval {} vs {eval}", f.x);
            assert!((p - pdf).abs() <= 1e-5 * pdf.abs() + 1e-7, "{case}: pdf {p} vs {pdf}");
        }
    }

    /// (ggx?, α, visible?, wi, wo, eval, pdf), see above.
    type MitsubaValue = (bool, f32, bool, [f32; 3], [f32; 3], f32, f32);
    const MITSUBA_EVAL: [MitsubaValue; 48] = [
        (false, 0.15, true, [0.5, 0.0, 0.8660254], [-0.64278764, 7.871878e-17, 0.76604444], 0.12706059, 0.12706059),
        (false, 0.15, true, [0.5, 0.0, 0.8660254], [-0.3368241, -0.059391174, -0.9396926], 13.265953, 29.848396),
        (
            false,
            0.15,
            true,
            [0.81379765, 0.29619813, 0.5],
            [-0.5566704, -0.32139382, -0.76604444],
            0.8359665,
            1.8809246,
        ),
        (false, 0.15, true, [0.35355338, 0.35355338, -0.8660254], [-0.26200262, -0.21984631, 0.9396926], 0.0, 0.0),
        (
            false,
            0.15,
            true,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.21984631, -0.26200262, -0.9396926],
            0.13133308,
            0.13133308,
        ),
        (false, 0.15, true, [0.8660254, 0.0, -0.5], [-0.9848077, 1.2060416e-16, -0.17364818], 1.8709246, 1.8884708),
        (false, 0.15, false, [0.5, 0.0, 0.8660254], [-0.64278764, 7.871878e-17, 0.76604444], 0.12706059, 0.13139115),
        (false, 0.15, false, [0.5, 0.0, 0.8660254], [-0.3368241, -0.059391174, -0.9396926], 13.265953, 29.83244),
        (
            false,
            0.15,
            false,
            [0.81379765, 0.29619813, 0.5],
            [-0.5566704, -0.32139382, -0.76604444],
            0.8359665,
            2.042433,
        ),
        (false, 0.15, false, [0.35355338, 0.35355338, -0.8660254], [-0.26200262, -0.21984631, 0.9396926], 0.0, 0.0),
        (
            false,
            0.15,
            false,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.21984631, -0.26200262, -0.9396926],
            0.13133308,
            0.12275966,
        ),
        (false, 0.15, false, [0.8660254, 0.0, -0.5], [-0.9848077, 1.2060416e-16, -0.17364818], 1.8709246, 2.8152304),
        (false, 0.5, true, [0.5, 0.0, 0.8660254], [-0.64278764, 7.871878e-17, 0.76604444], 0.015584724, 0.015584724),
        (false, 0.5, true, [0.5, 0.0, 0.8660254], [-0.3368241, -0.059391174, -0.9396926], 3.5523021, 7.99268),
        (false, 0.5, true, [0.81379765, 0.29619813, 0.5], [-0.5566704, -0.32139382, -0.76604444], 2.1446009, 4.8253517),
        (
            false,
            0.5,
            true,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.26200262, -0.21984631, 0.9396926],
            0.2535288,
            0.11267945,
        ),
        (
            false,
            0.5,
            true,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.21984631, -0.26200262, -0.9396926],
            0.016370932,
            0.016370932,
        ),
        (false, 0.5, true, [0.8660254, 0.0, -0.5], [-0.9848077, 1.2060416e-16, -0.17364818], 0.42279923, 0.59139216),
        (false, 0.5, false, [0.5, 0.0, 0.8660254], [-0.64278764, 7.871878e-17, 0.76604444], 0.015584724, 0.015980806),
        (false, 0.5, false, [0.5, 0.0, 0.8660254], [-0.3368241, -0.059391174, -0.9396926], 3.5523021, 7.7550497),
        (
            false,
            0.5,
            false,
            [0.81379765, 0.29619813, 0.5],
            [-0.5566704, -0.32139382, -0.76604444],
            2.1446009,
            3.6883593,
        ),
        (
            false,
            0.5,
            false,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.26200262, -0.21984631, 0.9396926],
            0.2535288,
            0.07620752,
        ),
        (
            false,
            0.5,
            false,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.21984631, -0.26200262, -0.9396926],
            0.016370932,
            0.015167313,
        ),
        (false, 0.5, false, [0.8660254, 0.0, -0.5], [-0.9848077, 1.2060416e-16, -0.17364818], 0.42279923, 0.7782142),
        (true, 0.15, true, [0.5, 0.0, 0.8660254], [-0.64278764, 7.871878e-17, 0.76604444], 0.09883232, 0.09922219),
        (true, 0.15, true, [0.5, 0.0, 0.8660254], [-0.3368241, -0.059391174, -0.9396926], 9.074851, 20.433619),
        (true, 0.15, true, [0.81379765, 0.29619813, 0.5], [-0.5566704, -0.32139382, -0.76604444], 1.4937483, 3.374192),
        (
            true,
            0.15,
            true,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.26200262, -0.21984631, 0.9396926],
            0.14893918,
            0.066244476,
        ),
        (
            true,
            0.15,
            true,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.21984631, -0.26200262, -0.9396926],
            0.10160877,
            0.101684414,
        ),
        (true, 0.15, true, [0.8660254, 0.0, -0.5], [-0.9848077, 1.2060416e-16, -0.17364818], 1.1275485, 1.3039474),
        (true, 0.15, false, [0.5, 0.0, 0.8660254], [-0.64278764, 7.871878e-17, 0.76604444], 0.09883232, 0.10327012),
        (true, 0.15, false, [0.5, 0.0, 0.8660254], [-0.3368241, -0.059391174, -0.9396926], 9.074851, 20.405436),
        (true, 0.15, false, [0.81379765, 0.29619813, 0.5], [-0.5566704, -0.32139382, -0.76604444], 1.4937483, 2.987847),
        (
            true,
            0.15,
            false,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.26200262, -0.21984631, 0.9396926],
            0.14893918,
            0.04111948,
        ),
        (
            true,
            0.15,
            false,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.21984631, -0.26200262, -0.9396926],
            0.10160877,
            0.09566849,
        ),
        (true, 0.15, false, [0.8660254, 0.0, -0.5], [-0.9848077, 1.2060416e-16, -0.17364818], 1.1275485, 1.937437),
        (true, 0.5, true, [0.5, 0.0, 0.8660254], [-0.64278764, 7.871878e-17, 0.76604444], 0.01422536, 0.014825992),
        (true, 0.5, true, [0.5, 0.0, 0.8660254], [-0.3368241, -0.059391174, -0.9396926], 3.1337335, 7.1088047),
        (true, 0.5, true, [0.81379765, 0.29619813, 0.5], [-0.5566704, -0.32139382, -0.76604444], 1.4062892, 3.29775),
        (
            true,
            0.5,
            true,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.26200262, -0.21984631, 0.9396926],
            1.1751579,
            0.5265816,
        ),
        (
            true,
            0.5,
            true,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.21984631, -0.26200262, -0.9396926],
            0.0154239265,
            0.015550591,
        ),
        (true, 0.5, true, [0.8660254, 0.0, -0.5], [-0.9848077, 1.2060416e-16, -0.17364818], 0.23008907, 0.46096078),
        (true, 0.5, false, [0.5, 0.0, 0.8660254], [-0.64278764, 7.871878e-17, 0.76604444], 0.01422536, 0.015525344),
        (true, 0.5, false, [0.5, 0.0, 0.8660254], [-0.3368241, -0.059391174, -0.9396926], 3.1337335, 7.0549645),
        (true, 0.5, false, [0.81379765, 0.29619813, 0.5], [-0.5566704, -0.32139382, -0.76604444], 1.4062892, 2.951428),
        (
            true,
            0.5,
            false,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.26200262, -0.21984631, 0.9396926],
            1.1751579,
            0.33025092,
        ),
        (
            true,
            0.5,
            false,
            [0.35355338, 0.35355338, -0.8660254],
            [-0.21984631, -0.26200262, -0.9396926],
            0.0154239265,
            0.014713518,
        ),
        (true, 0.5, false, [0.8660254, 0.0, -0.5], [-0.9848077, 1.2060416e-16, -0.17364818], 0.23008907, 0.7045049),
    ];

    #[test]
    fn parameters_defaults_and_errors() {
        let mut textures = MaterialTextures::default();
        let d = RoughDielectric::from_props(&mut TestParams::default(), &mut textures).unwrap();
        assert_eq!(d, RoughDielectric::default());
        let mut params = TestParams::default();
        params.floats.push(("int_ior", 1.2));
        params.floats.push(("ext_ior", 1.2));
        let e = RoughDielectric::from_props(&mut params, &mut textures).unwrap_err().to_string();
        assert!(e.contains("must differ"), "{e}");
        let mut params = TestParams::default();
        params.floats.push(("alpha_u", 0.2));
        let e = RoughDielectric::from_props(&mut params, &mut textures).unwrap_err().to_string();
        assert!(e.contains("both 'alpha_u' and 'alpha_v'"), "{e}");
        let mut params = TestParams::default();
        params.floats.extend([("alpha_u", 0.2), ("alpha_v", 0.3)]);
        let a = RoughDielectric::from_props(&mut params, &mut textures).unwrap();
        assert_eq!((a.distribution.alpha_u, a.distribution.alpha_v), (0.2, 0.3));
    }

    /// A roughness texture of constant value α (resolved per hit) gives
    /// exactly the BSDF of the constant `alpha` = α: the same eval, pdf and
    /// samples, bit for bit, for both distributions, anisotropic too, and
    /// the tints resolved beside it.
    #[test]
    fn a_constant_roughness_texture_equals_the_constant_alpha() {
        let textures = MaterialTextures { alpha_u: Some(0), alpha_v: Some(1), specular: Some(2), ..Default::default() };
        let mut rng = Pcg32::new(7, 1);
        for kind in KINDS {
            for (alpha_u, alpha_v) in [(0.3f32, 0.3f32), (0.05, 0.6), (0.0, 0.2)] {
                let constant = RoughDielectric::new(
                    1.5,
                    MicrofacetDistribution::new(kind, alpha_u, alpha_v, true),
                    DielectricTints { reflectance: Rgb::splat(0.7), ..Default::default() },
                );
                // The loader's stand-in α (the texture's mean) is replaced per hit.
                let mut textured = rough(kind, 0.5, 1.5, true);
                let alpha = [alpha_u, alpha_v];
                textured.tints.resolve_textures(&textures, |_| Rgb::splat(0.7));
                textured.distribution.resolve_textures(&textures, |t| alpha[t as usize]);
                assert_eq!(textured, constant, "{kind:?} α = ({alpha_u}, {alpha_v})");
                for _ in 0..200 {
                    let wi = local(rng.next_f32() * 180.0, rng.next_f32() * 360.0);
                    let wo = local(rng.next_f32() * 180.0, rng.next_f32() * 360.0);
                    assert_eq!(textured.eval_pdf(wi, wo), constant.eval_pdf(wi, wo));
                    let (u_lobe, u) = (rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()));
                    let (a, b) = (textured.sample(wi, u_lobe, u), constant.sample(wi, u_lobe, u));
                    assert_eq!(a.map(|s| (s.wo, s.weight, s.pdf)), b.map(|s| (s.wo, s.weight, s.pdf)));
                }
            }
        }
    }
}
