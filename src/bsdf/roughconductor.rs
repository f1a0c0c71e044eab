//! Mitsuba 3's rough conductor (`roughconductor`,
//! src/bsdfs/roughconductor.cpp): microfacet reflection (Walter et al.
//! 2007) off a metal of complex index η + iκ per channel, with the
//! Beckmann or GGX distribution of [`super::microfacet`].
//!
//! In the local shading frame (z the normal, x the tangent of α_u), for
//! cos θi, cos θo > 0, with the half vector h = (wi + wo)/|wi + wo|,
//!
//! f(wi, wo)·cos θo = specular_reflectance · F_cond(wi·h; η, κ) · D(h) · G(wi, wo, h) / (4 cos θi),
//!
//! 0 otherwise (one-sided; `twosided` mirrors the back). Sampling draws a
//! microfacet normal m ([`MicrofacetDistribution::sample`]: the visible
//! normals, density D_wi(m) = G₁(wi, m) D(m) (wi·m) / cos θi, or all normals,
//! D(m) cos θm) and reflects wi about it; the Jacobian of the reflection
//! makes the density per steradian of wo
//!
//! pdf(wo) = D_wi(h) / (4 wo·h) = D(h) G₁(wi, h) / (4 cos θi)   (visible),
//! pdf(wo) = D(h) cos θh / (4 wo·h)                          (all normals),
//!
//! and the weight eval/pdf = F·G₁(wo, m) (visible) or
//! F·G·(wi·m) / (cos θi cos θm). A sampled wo below the horizon is no
//! sample (`None`): the pdf then integrates to less than 1 (the visible
//! normals whose mirror direction points down), as in Mitsuba, whose `pdf`
//! has the same value and convention.
//!
//! | Parameter              | Type                  | Default    | Meaning                                        |
//! |------------------------|-----------------------|------------|------------------------------------------------|
//! | `material`             | string                | `none`     | a named metal ([`super::conductor`])           |
//! | `eta`, `k`             | rgb / float           | 0, 1       | η and κ (instead of `material`)                |
//! | `specular_reflectance` | rgb / float / texture | 1          | factor on the reflection (not physical)        |
//! | `distribution`         | string                | `beckmann` | `beckmann` or `ggx`                            |
//! | `alpha`                | float / texture       | 0.1        | roughness α_u = α_v (Beckmann: RMS slope)      |
//! | `alpha_u`, `alpha_v`   | float / texture       | —          | anisotropic roughness (both, not with `alpha`) |
//! | `sample_visible`       | boolean               | true       | sample only the visible normals                |
//!
//! Roughness textures are float textures ([`crate::texture::Texture::eval_1`]);
//! α is clamped to at least 10⁻⁴ per lookup, as Mitsuba does. Anisotropy is
//! relative to the shading frame's tangent; Mitsuba's is dp/du.

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::PluginParams;

use super::conductor::complex_ior_from_props;
use super::fresnel::{fresnel_conductor, reflect_about};
use super::microfacet::{roughness_from_props, MicrofacetDistribution, MicrofacetType};
use super::{BsdfModel, BsdfSample, MaterialTextures, Reflectance};

/// Microfacet reflection off a conductor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughConductor {
    /// The normal distribution (type, roughness, sampler).
    pub distribution: MicrofacetDistribution,
    /// η, per channel.
    pub eta: Rgb,
    /// κ, per channel.
    pub k: Rgb,
    /// `specular_reflectance`.
    pub specular: Rgb,
}

impl Default for RoughConductor {
    /// Mitsuba's defaults: a perfect mirror (η = 0, κ = 1) roughened by a
    /// Beckmann distribution of α = 0.1, visible-normal sampling.
    fn default() -> Self {
        Self {
            distribution: MicrofacetDistribution::new(MicrofacetType::Beckmann, 0.1, 0.1, true),
            eta: Rgb::ZERO,
            k: Rgb::ONE,
            specular: Rgb::ONE,
        }
    }
}

impl RoughConductor {
    /// Reads the parameters (table above); textures of
    /// `specular_reflectance`, `alpha_u`/`alpha_v` (or `alpha`) go to
    /// `textures.specular`, `textures.alpha_u`, `textures.alpha_v`.
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let defaults = Self::default();
        let specular = Reflectance::from_props(params, "specular_reflectance", defaults.specular)?;
        textures.specular = specular.texture();
        let (eta, k) = complex_ior_from_props(params)?;
        let kind = MicrofacetType::from_props(params)?;
        let sample_visible = params.boolean("sample_visible", defaults.distribution.sample_visible)?;
        let (alpha_u, alpha_v) = roughness_from_props(params, defaults.distribution.alpha_u)?;
        textures.alpha_u = alpha_u.texture();
        textures.alpha_v = alpha_v.texture();
        let distribution = MicrofacetDistribution::new(kind, alpha_u.value(), alpha_v.value(), sample_visible);
        Ok(Self { distribution, eta, k, specular: specular.value() })
    }

    /// The textured parameters looked up: `lookup` gives a texture's color,
    /// `lookup_1` its float value (for the roughness).
    #[inline]
    pub fn resolve_textures(
        &mut self,
        textures: &MaterialTextures,
        lookup: impl Fn(u32) -> Rgb,
        lookup_1: impl Fn(u32) -> f32,
    ) {
        if let Some(t) = textures.specular {
            self.specular = lookup(t);
        }
        self.distribution.resolve_textures(textures, lookup_1);
    }

    /// An OpenGL stand-in for the lobe: the normal-incidence reflectance
    /// and the Phong exponent of the same width, 2/α² − 2 (α the geometric
    /// mean of α_u and α_v).
    pub fn phong_equivalent(&self) -> (Rgb, f32) {
        let alpha_2 = self.distribution.alpha_u * self.distribution.alpha_v;
        (self.specular * fresnel_conductor(1.0, self.eta, self.k), (2.0 / alpha_2 - 2.0).max(0.0))
    }

    /// The sampled direction of [`BsdfModel::sample`] (for wi.z > 0), its
    /// density, its weight without the Fresnel term and specular factor,
    /// and the Fresnel term's cosine wi·m (spectral mode applies those per
    /// wavelength).
    #[inline]
    pub fn sample_parts(&self, wi: Vec3, u: Vec2) -> Option<(Vec3, f32, f32, f32)> {
        let d = &self.distribution;
        let (m, pdf_m) = d.sample(wi, u);
        let wo = reflect_about(wi, m);
        let wo_dot_m = wo.dot(m);
        if !(pdf_m > 0.0) || wo.z <= 0.0 || !(wo_dot_m > 0.0) {
            return None;
        }
        let weight = if d.sample_visible { d.smith_g1(wo, m) } else { d.g(wi, wo, m) * wi.dot(m) / (wi.z * m.z) };
        Some((wo, pdf_m / (4.0 * wo_dot_m), weight, wi.dot(m)))
    }

    /// f·cos θo without the Fresnel and specular factors, the pdf, and the
    /// half vector h, for cos θi, cos θo > 0 (0 where the half vector sees
    /// no facet).
    #[inline]
    pub fn eval_pdf_parts(&self, wi: Vec3, wo: Vec3) -> (f32, f32, Vec3) {
        let h = (wi + wo).normalize();
        let d = &self.distribution;
        let dh = d.eval(h);
        if dh == 0.0 || wi.dot(h) <= 0.0 || wo.dot(h) <= 0.0 {
            return (0.0, 0.0, h);
        }
        let g1_wi = d.smith_g1(wi, h);
        let value = dh * g1_wi * d.smith_g1(wo, h) / (4.0 * wi.z);
        let pdf = if d.sample_visible { dh * g1_wi / (4.0 * wi.z) } else { d.pdf(wi, h) / (4.0 * wo.dot(h)) };
        (value, pdf, h)
    }
}

impl BsdfModel for RoughConductor {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        self.eval_pdf(wi, wo).0
    }

    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        self.eval_pdf_parts(wi, wo).1
    }

    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let (value, pdf, h) = self.eval_pdf_parts(wi, wo);
        if value == 0.0 && pdf == 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let f = fresnel_conductor(wi.dot(h), self.eta, self.k) * self.specular;
        (f * value, pdf)
    }

    #[inline]
    fn sample(&self, wi: Vec3, _u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let (wo, pdf, weight, cos_m) = self.sample_parts(wi, u)?;
        let f = fresnel_conductor(cos_m, self.eta, self.k) * self.specular;
        Some(BsdfSample { wo, pdf, weight: f * weight, delta: false, eta: 1.0 })
    }

    /// ∫ f cos θo dωo by a 128×128 midpoint rule over the visible-normal
    /// sampler's square (the mean sample weight; Mitsuba's
    /// `eval_reflectance` integrates the same way).
    fn albedo(&self, wi: Vec3) -> Rgb {
        if wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        const N: usize = 128;
        let visible =
            Self { distribution: MicrofacetDistribution { sample_visible: true, ..self.distribution }, ..*self };
        let mut sum = Rgb::ZERO;
        for i in 0..N {
            for j in 0..N {
                let u = Vec2::new((i as f32 + 0.5) / N as f32, (j as f32 + 0.5) / N as f32);
                if let Some(s) = visible.sample(wi, 0.5, u) {
                    sum += s.weight;
                }
            }
        }
        sum / (N * N) as f32
    }

    #[inline]
    fn has_smooth_lobe(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    //! Sampling matches the pdf (chi-square) for both distributions, both
    //! samplers, several roughnesses and incidence angles; the pdf's
    //! integral is the probability of a sample; weight = eval/pdf;
    //! reciprocity; the white furnace; and eval/pdf equal Mitsuba's.

    use super::super::local_direction as local;
    use super::*;
    use crate::bsdf::fresnel::reflect;
    use crate::params::TestParams;
    use crate::sampling::Pcg32;
    use crate::stats::chi2::{chi2_test_mapped, sidak, LobeMap};

    const KINDS: [MicrofacetType; 2] = [MicrofacetType::Beckmann, MicrofacetType::Ggx];

    fn rough(kind: MicrofacetType, alpha_u: f32, alpha_v: f32, visible: bool) -> RoughConductor {
        RoughConductor {
            distribution: MicrofacetDistribution::new(kind, alpha_u, alpha_v, visible),
            eta: Rgb::new(0.2, 0.9, 1.1),
            k: Rgb::new(3.9, 2.4, 2.1),
            specular: Rgb::ONE,
        }
    }

    /// The fraction of samples `sample` returns (the others point below
    /// the horizon), from `count` draws.
    fn returned_fraction(b: &RoughConductor, wi: Vec3, count: usize, seed: u64) -> f64 {
        let mut rng = Pcg32::new(seed, 11);
        let hits =
            (0..count).filter(|_| b.sample(wi, 0.5, Vec2::new(rng.next_f32(), rng.next_f32())).is_some()).count();
        hits as f64 / count as f64
    }

    /// 48 chi-square tests (2 distributions × 4 roughnesses × 3 angles × 2
    /// samplers) at an overall false-failure rate of 1e-3 (Šidák), fixed
    /// seeds. ∫pdf over the sphere (midpoint rule) equals the fraction of
    /// draws that return a sample (binomial, within 5σ + the rule's 3e-3).
    #[test]
    fn sampling_matches_pdf_which_integrates_to_the_sampled_fraction() {
        let alphas = [(0.05f32, 0.05f32), (0.3, 0.3), (0.8, 0.8), (0.1, 0.4)];
        let angles = [0.0f32, 45.0, 80.0];
        let per_test = sidak(1e-3, KINDS.len() * alphas.len() * angles.len() * 2);
        let mut seed = 100;
        for kind in KINDS {
            for (au, av) in alphas {
                for theta in angles {
                    for visible in [true, false] {
                        seed += 1;
                        let b = rough(kind, au, av, visible);
                        let wi = local(theta, 20.0);
                        let alpha = au.min(av) as f64;
                        let map = LobeMap::new(reflect(wi), (0.5 / (alpha * alpha)).max(1.0));
                        let r = chi2_test_mapped(
                            |u| b.sample(wi, 0.5, u).map(|s| s.wo),
                            |w| b.pdf(wi, w) as f64,
                            &map,
                            300_000,
                            (48, 24),
                            12,
                            seed,
                        );
                        let case = format!("{kind:?} α ({au}, {av}) θi {theta}° visible {visible}");
                        assert!(r.p_value > per_test, "{case}: {r:?}");
                        assert_eq!(r.invalid_fraction, 0.0, "{case}");
                        let n = 200_000;
                        let fraction = returned_fraction(&b, wi, n, seed);
                        let sigma = (fraction * (1.0 - fraction) / n as f64).sqrt();
                        assert!(
                            (r.pdf_integral - fraction).abs() < 5.0 * sigma + 3e-3,
                            "{case}: ∫pdf {} vs sampled fraction {fraction}",
                            r.pdf_integral
                        );
                        // Beckmann's visible normals at normal incidence and α ≤ 0.3 reflect below
                        // the horizon with probability < e^(−1/α²) ≈ 2e-5; GGX's long tails lose more.
                        if theta == 0.0 && au <= 0.3 && av <= 0.3 && kind == MicrofacetType::Beckmann {
                            assert!(r.pdf_integral > 0.99, "{case}: ∫pdf {}", r.pdf_integral);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn weight_is_eval_over_pdf_and_eval_is_reciprocal() {
        let mut rng = Pcg32::new(8, 3);
        for kind in KINDS {
            for (au, av) in [(0.02, 0.02), (0.2, 0.2), (0.7, 0.7), (0.1, 0.5)] {
                for visible in [true, false] {
                    let b = rough(kind, au, av, visible);
                    for theta in [0.0, 40.0, 75.0, 89.0] {
                        let wi = local(theta, 60.0);
                        for _ in 0..100 {
                            let Some(s) = b.sample(wi, 0.5, Vec2::new(rng.next_f32(), rng.next_f32())) else {
                                continue;
                            };
                            let (f, pdf) = b.eval_pdf(wi, s.wo);
                            assert!(s.wo.z > 0.0 && pdf > 0.0 && !s.delta);
                            assert_eq!((f, pdf), (b.eval(wi, s.wo), b.pdf(wi, s.wo)));
                            let tol = 2e-3 * (f / pdf).max_element().max(1e-6);
                            assert!(
                                (s.weight - f / pdf).abs().max_element() < tol,
                                "{kind:?}: {} vs {}",
                                s.weight,
                                f / pdf
                            );
                            assert!((s.pdf - pdf).abs() < 2e-3 * pdf, "{kind:?}: {} vs {pdf}", s.pdf);
                            // Reciprocity of f = eval / cos θo.
                            let f_back = b.eval(s.wo, wi) / wi.z;
                            let f_fwd = f / s.wo.z;
                            assert!((f_fwd - f_back).abs().max_element() <= 1e-3 * f_fwd.max_element() + 1e-6);
                        }
                    }
                }
            }
        }
    }

    /// White furnace: a perfect mirror material (η = 0, κ = 1, F = 1) with
    /// specular_reflectance 1 reflects at most what it receives, and all of
    /// it as α → 0 (single scattering loses the rest at larger α and
    /// grazing angles: no lower bound there, only the albedo's agreement). Mean sample weights of 100 000 draws (the weight is
    /// at most 1, so the standard error is below 0.0016; the bounds hold
    /// with > 5σ margin).
    #[test]
    fn white_furnace() {
        for kind in KINDS {
            for visible in [true, false] {
                for (alpha, theta, at_least) in
                    [(0.001, 0.0, 0.999), (0.001, 60.0, 0.995), (0.01, 30.0, 0.99), (0.3, 30.0, 0.0), (1.0, 70.0, 0.0)]
                {
                    let b = RoughConductor {
                        distribution: MicrofacetDistribution::new(kind, alpha, alpha, visible),
                        ..RoughConductor::default()
                    };
                    let wi = local(theta, 0.0);
                    let mut rng = Pcg32::new(alpha.to_bits() as u64, theta as u64);
                    let n = 100_000;
                    let sum: f64 = (0..n)
                        .filter_map(|_| b.sample(wi, 0.5, Vec2::new(rng.next_f32(), rng.next_f32())))
                        .map(|s| s.weight.x as f64)
                        .sum();
                    let mean = sum / n as f64;
                    let case = format!("{kind:?} α {alpha} θ {theta} visible {visible}");
                    assert!(mean <= 1.0 + 0.01, "{case}: {mean}");
                    assert!(mean >= at_least, "{case}: {mean}");
                    let albedo = b.albedo(wi).x as f64;
                    assert!(albedo <= 1.0 + 1e-5 && (albedo - mean).abs() < 0.01, "{case}: albedo {albedo} vs {mean}");
                }
            }
        }
    }

    /// Mitsuba 3.9.1, scalar_rgb (compare/roughconductor_values.py): eval
    /// and pdf (both samplers) at wi = (θ 50°, φ 30°), wo = (θ 35°, φ 200°) and
    /// wo = (θ 70°, φ 215°).
    #[test]
    fn eval_and_pdf_equal_mitsubas() {
        let (wi, wos) = (local(50.0, 30.0), [local(35.0, 200.0), local(70.0, 215.0)]);
        for (params, visible, want) in mitsuba_cases() {
            let mut p = params;
            let mut b = RoughConductor::from_props(&mut p, &mut MaterialTextures::default()).unwrap();
            // (TestParams gives booleans their defaults.)
            b.distribution.sample_visible = visible;
            for (wo, (f_ref, pdf_ref)) in wos.iter().zip(want) {
                let (f, pdf) = b.eval_pdf(wi, *wo);
                let f_ref = Rgb::from_array(f_ref);
                assert!(
                    (f - f_ref).abs().max_element() <= 2e-5 * f_ref.max_element().max(1e-3),
                    "{b:?}: {f} vs {f_ref}"
                );
                assert!((pdf - pdf_ref).abs() <= 2e-5 * pdf_ref.max(1e-3), "{b:?}: {pdf} vs {pdf_ref}");
            }
        }
    }

    type Expected = [([f32; 3], f32); 2];

    fn mitsuba_cases() -> Vec<(TestParams, bool, Expected)> {
        MITSUBA_VALUES
            .iter()
            .map(|&(material, distribution, alpha_u, alpha_v, visible, want)| {
                let mut p = TestParams {
                    strings: vec![("material", material), ("distribution", distribution)],
                    ..Default::default()
                };
                if alpha_u == alpha_v {
                    p.floats.push(("alpha", alpha_u as f64));
                } else {
                    p.floats.extend([("alpha_u", alpha_u as f64), ("alpha_v", alpha_v as f64)]);
                }
                (p, visible, want)
            })
            .collect()
    }

    /// (material, distribution, α_u, α_v, sample_visible, [(eval, pdf) at the two wo]).
    #[rustfmt::skip]
    const MITSUBA_VALUES: &[(&str, &str, f32, f32, bool, Expected)] = &[
    ("Au", "beckmann", 0.3, 0.3, true, [([1.0708842, 0.8883241, 0.36941022], 1.1090289), ([0.938891, 0.78479034, 0.36180994], 0.9829494)]),
    ("Cu", "ggx", 0.1, 0.1, true, [([1.0882632, 0.7091578, 0.58794796], 1.1463006), ([0.5637031, 0.37293473, 0.31680092], 0.60694724)]),
    ("none", "ggx", 0.3, 0.2, true, [([0.94017386, 0.94017386, 0.94017386], 0.9497733), ([0.62302774, 0.62302774, 0.62302774], 0.69999623)]),
    ("Al", "beckmann", 0.05, 0.3, true, [([0.36803916, 0.3639064, 0.36445662], 0.39777166), ([0.057859942, 0.05721435, 0.05742543], 0.06331979)]),
    ("Ag", "ggx", 0.6, 0.6, true, [([0.26601794, 0.26126537, 0.2474721], 0.2847149), ([0.18101399, 0.17792615, 0.16958596], 0.27302644)]),
    ("Cr", "beckmann", 0.2, 0.2, true, [([1.2243105, 1.1564547, 1.2263488], 1.7984592), ([0.86940736, 0.82570493, 0.8849429], 1.3277086)]),
    ("Au", "beckmann", 0.3, 0.3, false, [([1.0708842, 0.8883241, 0.36941022], 0.95277345), ([0.938891, 0.78479034, 0.36180994], 1.2376771)]),
    ("none", "ggx", 0.3, 0.2, false, [([0.94017386, 0.94017386, 0.94017386], 0.8378233), ([0.62302774, 0.62302774, 0.62302774], 0.90501887)]),
    ];

    #[test]
    fn parameters_defaults_and_errors() {
        let mut textures = MaterialTextures::default();
        let b = RoughConductor::from_props(&mut TestParams::default(), &mut textures).unwrap();
        assert_eq!(b, RoughConductor::default());
        let mut both = TestParams { floats: vec![("alpha", 0.1), ("alpha_u", 0.2)], ..Default::default() };
        let e = RoughConductor::from_props(&mut both, &mut textures).unwrap_err().to_string();
        assert!(e.contains("either 'alpha' or 'alpha_u'/'alpha_v'"), "{e}");
        let mut half = TestParams { floats: vec![("alpha_u", 0.2)], ..Default::default() };
        let e = RoughConductor::from_props(&mut half, &mut textures).unwrap_err().to_string();
        assert!(e.contains("both 'alpha_u' and 'alpha_v'"), "{e}");
        let mut negative = TestParams { floats: vec![("alpha", -0.1)], ..Default::default() };
        let e = RoughConductor::from_props(&mut negative, &mut textures).unwrap_err().to_string();
        assert!(e.contains("'alpha' must be finite and ≥ 0"), "{e}");
        let mut zero = TestParams { floats: vec![("alpha", 0.0)], ..Default::default() };
        let b = RoughConductor::from_props(&mut zero, &mut textures).unwrap();
        assert_eq!(b.distribution.alpha_u, 1e-4);
        assert!(zero.warnings.iter().any(|w| w.contains("clamped to 1e-4")));
        let mut aniso = TestParams {
            floats: vec![("alpha_u", 0.05), ("alpha_v", 0.3)],
            strings: vec![("distribution", "ggx"), ("material", "Al")],
            ..Default::default()
        };
        let b = RoughConductor::from_props(&mut aniso, &mut textures).unwrap();
        assert_eq!(
            (b.distribution.alpha_u, b.distribution.alpha_v, b.distribution.kind),
            (0.05, 0.3, MicrofacetType::Ggx)
        );
        let mut bad = TestParams { strings: vec![("material", "Gold")], ..Default::default() };
        assert!(RoughConductor::from_props(&mut bad, &mut textures).is_err());
    }
}
