//! Rough plastic (Mitsuba's `roughplastic`, src/bsdfs/roughplastic.cpp): a
//! diffuse base of reflectance ρ under a rough dielectric coating of
//! relative index η = `int_ior` / `ext_ior` (a microfacet surface, see
//! [`super::microfacet`]), with the light trapped between them summed in
//! closed form.
//!
//! In the local shading frame (z the normal), for cos θi, cos θo > 0, with
//! h = (wi + wo)/|wi + wo|, D and G the microfacet distribution and its
//! Smith shadowing-masking, F(cos) = Fresnel of the coating at η:
//!
//! f(wi, wo)·cos θo = ks·F(wi·h)·D(h)·G(wi, wo, h) / (4 cos θi)
//!                  + ρ′/η² · T(cos θi)·T(cos θo) · cos θo/π,
//!
//! ρ′ = ρ/(1 − R_int) by default and ρ/(1 − R_int·ρ) with `nonlinear`. It is
//! 0 for cos θi ≤ 0 or cos θo ≤ 0 (one-sided). Mitsuba precomputes, at load:
//!
//! * T(μ), the rough coating's transmittance from outside at cos θ = μ:
//!   E over visible normals m of (1 − F(wi·m))·G₁(wt, m), wt the refracted
//!   direction (0 unless it crosses the surface); a table of 64 values at
//!   μₖ = max(10⁻⁶, k/63), read by linear interpolation;
//! * R_int, the internal diffuse reflectance: 2·mean over the 64 μₖ of
//!   μₖ·R(μₖ), R(μ) = E over visible normals of F(wi·m, 1/η)·G₁(wr, m), wr
//!   the reflected direction (0 below the horizon).
//!
//! Both expectations use Mitsuba's quadrature (`eval_transmittance`,
//! `eval_reflectance` in include/mitsuba/render/microfacet.h), reproduced
//! here node for node: the visible-normal sampler applied to an n×n
//! Gauss–Legendre grid on [0, 1]² (n = 32 for an index above 1, else 128).
//! Note that R_int is a 64-point Riemann sum of 2∫μR(μ)dμ that includes
//! both end points: about 1.5% below the integral (Beckmann, α = 0.1,
//! η = 1.49/1.000277: 0.57466 against 0.58320; module tests), which makes
//! ρ′ 2% lower than an exact integral would (linear: 1/(1 − R_int) = 2.351
//! against 2.399). It is kept, to render as Mitsuba does.
//!
//! Sampling (Mitsuba's): with w = s̄/(d̄ + s̄) from the scalar means of
//! `specular_reflectance` (1 when not given) and `diffuse_reflectance`, the
//! coating's lobe is chosen with probability
//! p_s = (1 − T(cos θi))·w / ((1 − T(cos θi))·w + T(cos θi)·(1 − w)):
//! wo is the reflection of wi about a microfacet normal drawn from D
//! (visible normals with `sample_visible`); otherwise from the
//! cosine-weighted hemisphere. pdf(wo) = p_s·D(h)·G₁(wi, h)/(4 cos θi)
//! (visible normals; D(h)·cos θh/(4 wo·h) for all normals) + (1 − p_s)·cos θo/π,
//! and weight = eval/pdf.
//!
//! | Parameter              | Type                  | Default         | Meaning                                      |
//! |------------------------|-----------------------|-----------------|----------------------------------------------|
//! | `diffuse_reflectance`  | rgb / float / texture | 0.5             | ρ of the base                                |
//! | `specular_reflectance` | rgb / float / texture | 1               | ks, a factor on the coating's lobe           |
//! | `int_ior`              | float / string        | "polypropylene" | interior index (1.49, or a named one)        |
//! | `ext_ior`              | float / string        | "air"           | exterior index (1.000277); must differ       |
//! | `nonlinear`            | boolean               | false           | ρ′ = ρ/(1 − R_int·ρ) instead of ρ/(1 − R_int) |
//! | `distribution`         | string                | "beckmann"      | `beckmann` or `ggx`                           |
//! | `alpha`                | float                 | 0.1             | roughness α ≥ 0 (clamped to ≥ 10⁻⁴)           |
//! | `alpha_u`, `alpha_v`   | float                 | —               | accepted instead of `alpha` when equal (isotropic only, as in Mitsuba) |
//! | `sample_visible`       | boolean               | true            | sample visible normals only                  |
//!
//! The constants (coating, distribution, tables) are computed once per
//! distinct parameter set and shared ([`RoughCoating::interned`]), so a
//! [`RoughPlastic`] is as small as a `phong`.

use std::sync::{Mutex, OnceLock};

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::quadrature::gauss_legendre;
use crate::math::{Rgb, INV_PI};
use crate::params::PluginParams;
use crate::sampling::warp;

use super::fresnel::{fresnel_dielectric, reflect_about, refract_about};
use super::microfacet::{MicrofacetDistribution, MicrofacetType};
use super::{BsdfModel, BsdfSample, MaterialTextures, PlasticCoating};

/// Entries of the transmittance table (Mitsuba's MI_ROUGH_TRANSMITTANCE_RES).
pub const TRANSMITTANCE_RESOLUTION: usize = 64;

/// The load-time constants of a `roughplastic`: coating, distribution and
/// Mitsuba's precomputed transmittance table and internal reflectance.
#[derive(Debug, PartialEq)]
pub struct RoughCoating {
    /// η, the internal-scattering form and the lobe choice.
    pub coating: PlasticCoating,
    /// The coating's microfacets (isotropic).
    pub distribution: MicrofacetDistribution,
    /// T(μₖ), μₖ = max(10⁻⁶, k/63).
    external_transmittance: [f32; TRANSMITTANCE_RESOLUTION],
    /// R_int.
    internal_reflectance: f32,
}

/// E over the normals visible from `wi` of `integrand(m)`: the visible-normal
/// sampler of `distribution` applied to the n×n Gauss–Legendre grid `rule`
/// on [0, 1]², summed in f32 in Mitsuba's order (x fastest).
fn visible_normal_quadrature(
    distribution: &MicrofacetDistribution,
    wi: Vec3,
    rule: &(Vec<f32>, Vec<f32>),
    integrand: impl Fn(Vec3) -> f32,
) -> f32 {
    let (nodes, weights) = rule;
    let mut sum = 0.0f32;
    for (&y, &wy) in nodes.iter().zip(weights) {
        for (&x, &wx) in nodes.iter().zip(weights) {
            let u = Vec2::new(x.mul_add(0.5, 0.5), y.mul_add(0.5, 0.5));
            let (m, _) = distribution.sample(wi, u);
            sum += integrand(m) * (wx * wy) * 0.25;
        }
    }
    sum
}

/// Mitsuba's quadrature resolution: 32 for an index above 1, else 128.
fn quadrature_rule(eta: f32) -> (Vec<f32>, Vec<f32>) {
    gauss_legendre(if eta > 1.0 { 32 } else { 128 })
}

/// Mitsuba's `eval_reflectance`: E over visible normals m of
/// F(wi·m, η)·G₁(wr, m), wr = wi reflected about m (0 when wr.z ≤ 0).
fn rough_reflectance(distribution: &MicrofacetDistribution, wi: Vec3, eta: f32, rule: &(Vec<f32>, Vec<f32>)) -> f32 {
    visible_normal_quadrature(distribution, wi, rule, |m| {
        let wo = reflect_about(wi, m);
        let f = fresnel_dielectric(wi.dot(m), eta).reflectance;
        if wo.z <= 0.0 || wi.z <= 0.0 {
            0.0
        } else {
            distribution.smith_g1(wo, m) * f
        }
    })
}

/// Mitsuba's `eval_transmittance`: E over visible normals m of
/// (1 − F(wi·m, η))·G₁(wt, m), wt = wi refracted through m (0 unless wt
/// crosses the surface).
fn rough_transmittance(distribution: &MicrofacetDistribution, wi: Vec3, eta: f32, rule: &(Vec<f32>, Vec<f32>)) -> f32 {
    visible_normal_quadrature(distribution, wi, rule, |m| {
        let f = fresnel_dielectric(wi.dot(m), eta);
        let wo = refract_about(wi, m, f.cos_theta_t, f.eta_ti);
        if wo.z * wi.z >= 0.0 {
            0.0
        } else {
            distribution.smith_g1(wo, m) * (1.0 - f.reflectance)
        }
    })
}

/// The directions (√(1 − μₖ²), 0, μₖ) of the table, μₖ = max(10⁻⁶, k/63)
/// (Dr.Jit's `linspace`).
fn table_directions() -> impl Iterator<Item = Vec3> {
    let step = 1.0 / (TRANSMITTANCE_RESOLUTION - 1) as f32;
    (0..TRANSMITTANCE_RESOLUTION).map(move |k| {
        let mu = (k as f32 * step).max(1e-6);
        Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu)
    })
}

impl RoughCoating {
    /// Computes the tables as Mitsuba's `parameters_changed` does (module
    /// docs); they always use visible normals, whatever `sample_visible` is.
    pub fn new(coating: PlasticCoating, distribution: MicrofacetDistribution) -> Self {
        let visible = MicrofacetDistribution { sample_visible: true, ..distribution };
        let eta = coating.eta;
        let outside = quadrature_rule(eta);
        let mut external_transmittance = [0.0f32; TRANSMITTANCE_RESOLUTION];
        for (t, wi) in external_transmittance.iter_mut().zip(table_directions()) {
            *t = rough_transmittance(&visible, wi, eta, &outside);
        }
        let inside = quadrature_rule(1.0 / eta);
        let sum: f32 = table_directions().map(|wi| rough_reflectance(&visible, wi, 1.0 / eta, &inside) * wi.z).sum();
        let internal_reflectance = sum / TRANSMITTANCE_RESOLUTION as f32 * 2.0;
        Self { coating, distribution, external_transmittance, internal_reflectance }
    }

    /// The shared constants for these parameters, computed on first use
    /// (the tables take some 10⁶ microfacet samples) and kept for the
    /// process's lifetime: one entry per distinct parameter set.
    pub fn interned(coating: PlasticCoating, distribution: MicrofacetDistribution) -> &'static Self {
        static CACHE: OnceLock<Mutex<Vec<&'static RoughCoating>>> = OnceLock::new();
        let mut cache = CACHE.get_or_init(Default::default).lock().unwrap_or_else(|e| e.into_inner());
        if let Some(found) = cache.iter().find(|c| c.coating == coating && c.distribution == distribution) {
            return found;
        }
        let entry: &'static Self = Box::leak(Box::new(Self::new(coating, distribution)));
        cache.push(entry);
        entry
    }

    /// T(cos θ) from the table by linear interpolation (Mitsuba's
    /// `lerp_gather`), for 0 ≤ cos θ ≤ 1.
    #[inline]
    fn transmittance(&self, cos_theta: f32) -> f32 {
        let x = cos_theta * (TRANSMITTANCE_RESOLUTION - 1) as f32;
        let index = (x as usize).min(TRANSMITTANCE_RESOLUTION - 2);
        let (v0, v1) = (self.external_transmittance[index], self.external_transmittance[index + 1]);
        let t = x - index as f32;
        v1.mul_add(t, v0.mul_add(-t, v0))
    }

    /// 2∫₀¹ T(μ)·μ dμ of the interpolated table (exact per linear piece),
    /// the diffuse transmittance for light leaving the base, for the albedo.
    fn mean_transmittance(&self) -> f64 {
        let h = 1.0 / (TRANSMITTANCE_RESOLUTION - 1) as f64;
        let integral: f64 = self
            .external_transmittance
            .windows(2)
            .enumerate()
            .map(|(k, v)| {
                let (mu0, mu1) = (k as f64 * h, (k + 1) as f64 * h);
                h * (v[0] as f64 * (2.0 * mu0 + mu1) + v[1] as f64 * (mu0 + 2.0 * mu1)) / 6.0
            })
            .sum();
        2.0 * integral
    }
}

/// Mitsuba's `roughplastic`: a rough dielectric coating over a diffuse base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughPlastic {
    /// ρ of the diffuse base.
    pub diffuse: Rgb,
    /// ks, the factor on the coating's lobe.
    pub specular: Rgb,
    /// The shared load-time constants.
    pub rough: &'static RoughCoating,
}

impl Default for RoughPlastic {
    /// The defaults of the parameter table.
    fn default() -> Self {
        let coating = PlasticCoating::new(1.49 / 1.000277, false, 0.5, 1.0);
        let distribution = MicrofacetDistribution::new(MicrofacetType::Beckmann, 0.1, 0.1, true);
        Self { diffuse: Rgb::splat(0.5), specular: Rgb::ONE, rough: RoughCoating::interned(coating, distribution) }
    }
}

/// The isotropic roughness: `alpha` (default 0.1), or equal `alpha_u` and
/// `alpha_v`, as Mitsuba's microfacet constructor and roughplastic accept.
fn alpha_from_props(params: &mut dyn PluginParams) -> Result<f32> {
    let anisotropic = params.has("alpha_u") || params.has("alpha_v");
    let alpha = if params.has("alpha") {
        if anisotropic {
            return Err(params.error("specify either 'alpha' or 'alpha_u'/'alpha_v', not both"));
        }
        params.float("alpha", 0.1)?
    } else if anisotropic {
        if !(params.has("alpha_u") && params.has("alpha_v")) {
            return Err(params.error("both 'alpha_u' and 'alpha_v' must be specified"));
        }
        let (u, v) = (params.float("alpha_u", 0.1)?, params.float("alpha_v", 0.1)?);
        if u != v {
            return Err(params.error(&format!(
                "anisotropic roughness (alpha_u = {u}, alpha_v = {v}) is not supported by roughplastic (as in Mitsuba)"
            )));
        }
        u
    } else {
        0.1
    };
    if !(alpha >= 0.0) {
        return Err(params.error(&format!("the roughness 'alpha' must be ≥ 0, got {alpha}")));
    }
    if alpha == 0.0 {
        params.warn("roughness 0 is clamped to 1e-4 (as Mitsuba does); use 'plastic' for a smooth coating");
    }
    Ok(alpha as f32)
}

impl RoughPlastic {
    /// Reads the parameters of the table above.
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let (diffuse, specular, coating) = PlasticCoating::from_props(params, textures)?;
        if coating.eta == 1.0 {
            return Err(params.error("'int_ior' and 'ext_ior' must differ (a rough coating of index 1 is invisible)"));
        }
        let kind = MicrofacetType::from_props(params)?;
        let alpha = alpha_from_props(params)?;
        let sample_visible = params.boolean("sample_visible", true)?;
        let distribution = MicrofacetDistribution::new(kind, alpha, alpha, sample_visible);
        Ok(Self { diffuse, specular, rough: RoughCoating::interned(coating, distribution) })
    }

    /// ρ and ks looked up in their textures, if they have any.
    #[inline]
    pub fn resolve_textures(&mut self, textures: &MaterialTextures, lookup: impl Fn(u32) -> Rgb) {
        PlasticCoating::resolve_reflectances(textures, lookup, &mut self.diffuse, &mut self.specular);
    }

    /// The specular reflectance and Phong exponent 2/α² − 2 of the
    /// coating's lobe at normal incidence (ks·F(1)), for the `opengl` view.
    pub fn phong_lobe(&self) -> (Rgb, f32) {
        let alpha = self.rough.distribution.alpha_u;
        let f0 = fresnel_dielectric(1.0, self.rough.coating.eta).reflectance;
        (self.specular * f0, (2.0 / (alpha * alpha) - 2.0).max(0.0))
    }

    /// T(cos θi) and p_s, the probability of the coating's lobe (cos θi > 0).
    #[inline]
    fn lobe_choice(&self, cos_theta_i: f32) -> (f32, f32) {
        let t_i = self.rough.transmittance(cos_theta_i);
        (t_i, self.rough.coating.specular_probability(1.0 - t_i, t_i))
    }

    /// (eval, pdf) for cos θi, cos θo > 0, with Mitsuba's shared terms.
    #[inline]
    fn eval_pdf_above(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        let rough = self.rough;
        let distribution = &rough.distribution;
        let (t_i, p_specular) = self.lobe_choice(wi.z);
        let h = (wo + wi).normalize();
        let d = distribution.eval(h);
        let g1_wi = distribution.smith_g1(wi, h);
        let lobe_pdf = if distribution.sample_visible {
            d * g1_wi / (4.0 * wi.z)
        } else {
            distribution.pdf(wi, h) / (4.0 * wo.dot(h))
        };
        let pdf = lobe_pdf * p_specular + (1.0 - p_specular) * warp::cosine_hemisphere_pdf(wo);
        let f = fresnel_dielectric(wi.dot(h), rough.coating.eta).reflectance;
        let g = distribution.smith_g1(wo, h) * g1_wi;
        let specular = self.specular * (f * d * g / (4.0 * wi.z));
        let t_o = rough.transmittance(wo.z);
        let diffuse =
            rough.coating.diffuse_factor(self.diffuse, rough.internal_reflectance) * (INV_PI * wo.z * t_i * t_o);
        (specular + diffuse, pdf)
    }
}

impl BsdfModel for RoughPlastic {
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
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        self.eval_pdf_above(wi, wo)
    }

    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let (_, p_specular) = self.lobe_choice(wi.z);
        let wo = if u_lobe < p_specular {
            let (m, _) = self.rough.distribution.sample(wi, u);
            reflect_about(wi, m)
        } else {
            warp::sample_cosine_hemisphere(u)
        };
        BsdfSample::smooth(wo, self.eval_pdf(wi, wo))
    }

    /// ks·R(wi) + ρ′/η²·T(cos θi)·2∫T(μ)μ dμ: the coating's lobe by
    /// Mitsuba's visible-normal quadrature at 128×128 nodes (f·cos θo over
    /// the reflected visible-normal density is F·G₁(wo)), the diffuse part
    /// exactly for the interpolated table.
    fn albedo(&self, wi: Vec3) -> Rgb {
        if wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let rough = self.rough;
        let visible = MicrofacetDistribution { sample_visible: true, ..rough.distribution };
        let lobe = rough_reflectance(&visible, wi, rough.coating.eta, &gauss_legendre(128));
        let diffuse_transmittance = (rough.transmittance(wi.z) as f64 * rough.mean_transmittance()) as f32;
        self.specular * lobe
            + rough.coating.diffuse_factor(self.diffuse, rough.internal_reflectance) * diffuse_transmittance
    }

    #[inline]
    fn has_smooth_lobe(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    //! Sampling matches the pdf (chi-square) for both distributions and
    //! several roughnesses and angles, the pdf integrates to 1, sampled
    //! weights equal eval/pdf, reciprocity, the furnace, the tables against
    //! an accurate integration, and Mitsuba 3.9.1's own numbers.

    use super::super::local_direction as local;
    use super::*;
    use crate::params::TestParams;
    use crate::sampling::Pcg32;
    use crate::stats::chi2::{chi2_test_mapped, sidak, LobeMap};

    fn rough_plastic(kind: MicrofacetType, alpha: f32, diffuse: Rgb, nonlinear: bool, visible: bool) -> RoughPlastic {
        let mean = crate::texture::mitsuba_color_mean(diffuse);
        let coating = PlasticCoating::new(1.49 / 1.000277, nonlinear, mean, 1.0);
        let distribution = MicrofacetDistribution::new(kind, alpha, alpha, visible);
        RoughPlastic { diffuse, specular: Rgb::ONE, rough: RoughCoating::interned(coating, distribution) }
    }

    const KINDS: [MicrofacetType; 2] = [MicrofacetType::Beckmann, MicrofacetType::Ggx];
    const ALPHAS: [f32; 3] = [0.05, 0.2, 0.6];
    const ANGLES: [f32; 3] = [0.0, 50.0, 80.0];

    /// 36 chi-square tests (2 distributions × 3 roughnesses × 3 angles × both
    /// normal samplers) at an overall false-failure rate of 1e-3 (Šidák),
    /// fixed seeds, on a grid centred on the mirror direction (as wide as a
    /// cos^n lobe with n = 1/(2α²): narrower grids resolve the lobe's
    /// grazing-angle skew too coarsely for the midpoint rule). Each also
    /// checks ∫pdf (midpoint rule on the grid) against the fraction of
    /// samples returned, to 3e-3: 1 but where the coating's lobe reaches
    /// below the horizon (0.8% at θi = 0°, α = 0.6; more at grazing angles).
    #[test]
    fn sampling_matches_pdf_which_integrates_to_one() {
        let per_test = sidak(1e-3, KINDS.len() * ALPHAS.len() * ANGLES.len() * 2);
        for (a, &kind) in KINDS.iter().enumerate() {
            for (b, &alpha) in ALPHAS.iter().enumerate() {
                for (c, &theta) in ANGLES.iter().enumerate() {
                    for visible in [true, false] {
                        let bsdf = rough_plastic(kind, alpha, Rgb::new(0.3, 0.4, 0.2), false, visible);
                        let wi = local(theta, 25.0);
                        let map = LobeMap::new(Vec3::new(-wi.x, -wi.y, wi.z), (0.5 / (alpha as f64).powi(2)).max(1.0));
                        let seed = (a * 100 + b * 10 + c) as u64 * 2 + visible as u64;
                        let mut lobe_rng = Pcg32::new(seed, 3);
                        let mut returned = 0usize;
                        let r = chi2_test_mapped(
                            |u| {
                                let s = bsdf.sample(wi, lobe_rng.next_f32(), u).map(|s| s.wo);
                                returned += s.is_some() as usize;
                                s
                            },
                            |w| bsdf.pdf(wi, w) as f64,
                            &map,
                            300_000,
                            (48, 24),
                            8,
                            seed,
                        );
                        let what = format!("{kind:?} α {alpha} θi {theta} visible {visible}");
                        assert!(r.p_value > per_test, "{what}: {r:?}");
                        assert_eq!(r.invalid_fraction, 0.0, "{what}");
                        let returned = returned as f64 / 300_000.0;
                        assert!(
                            (r.pdf_integral - returned).abs() < 3e-3,
                            "{what}: ∫pdf = {}, {returned}",
                            r.pdf_integral
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn sample_weight_is_eval_over_pdf() {
        let mut rng = Pcg32::new(8, 1);
        for kind in KINDS {
            for nonlinear in [false, true] {
                let bsdf = rough_plastic(kind, 0.3, Rgb::new(0.6, 0.3, 0.9), nonlinear, true);
                for theta in [0.0f32, 30.0, 60.0, 85.0, 89.5] {
                    let wi = local(theta, 70.0);
                    for _ in 0..300 {
                        let u = Vec2::new(rng.next_f32(), rng.next_f32());
                        let Some(s) = bsdf.sample(wi, rng.next_f32(), u) else { continue };
                        assert!(!s.delta && s.wo.z > 0.0 && s.pdf > 0.0 && s.weight.is_finite());
                        let (f, pdf) = bsdf.eval_pdf(wi, s.wo);
                        assert_eq!((f, pdf), (bsdf.eval(wi, s.wo), bsdf.pdf(wi, s.wo)));
                        assert_eq!(s.pdf, pdf);
                        assert!(((s.weight - f / pdf).abs() / (f / pdf)).max_element() < 1e-5, "{s:?}");
                    }
                }
            }
        }
    }

    /// f(wi, wo)/cos θo = f(wo, wi)/cos θi: both lobes are symmetric.
    #[test]
    fn reciprocal() {
        for kind in KINDS {
            let bsdf = rough_plastic(kind, 0.25, Rgb::new(0.7, 0.2, 0.4), true, true);
            for (a, b) in [((10.0, 0.0), (20.0, 170.0)), ((45.0, 30.0), (70.0, 200.0)), ((85.0, 0.0), (5.0, 90.0))] {
                let (wi, wo) = (local(a.0, a.1), local(b.0, b.1));
                let f1 = bsdf.eval(wi, wo) / wo.z;
                let f2 = bsdf.eval(wo, wi) / wi.z;
                assert!((f1 - f2).abs().max_element() <= 1e-5 * f1.max_element(), "{kind:?}: {f1} {f2}");
            }
        }
    }

    /// Furnace, ρ = ks = 1: albedo ≤ 1 at every angle (a single-scattering
    /// microfacet coating loses energy, more at larger α), and the albedo
    /// equals the mean sample weight (Monte Carlo, 200k samples, within 5
    /// standard errors plus the quadrature's 2e-3: false-failure rate 6e-7
    /// per case).
    #[test]
    fn white_furnace_albedo_is_at_most_one() {
        for kind in KINDS {
            for alpha in ALPHAS {
                let bsdf = rough_plastic(kind, alpha, Rgb::ONE, false, true);
                for (k, theta) in [0.0f32, 40.0, 70.0, 85.0].into_iter().enumerate() {
                    let wi = local(theta, 0.0);
                    let albedo = bsdf.albedo(wi).x as f64;
                    let mut rng = Pcg32::new(k as u64, 17);
                    let n = 200_000;
                    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
                    for _ in 0..n {
                        let u = Vec2::new(rng.next_f32(), rng.next_f32());
                        let w = bsdf.sample(wi, rng.next_f32(), u).map_or(0.0, |s| s.weight.x as f64);
                        sum += w;
                        sum2 += w * w;
                    }
                    let mean = sum / n as f64;
                    let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
                    let what = format!("{kind:?} α {alpha} θi {theta}");
                    assert!((mean - albedo).abs() < 5.0 * se + 2e-3, "{what}: MC {mean} ± {se}, albedo {albedo}");
                    assert!(albedo <= 1.0 && mean < 1.0 + 5.0 * se, "{what}: albedo {albedo}, MC {mean}");
                }
            }
        }
    }

    /// Mitsuba's 64-point R_int against an accurate integral 2∫μR(μ)dμ
    /// (Gauss–Legendre in μ, 48 nodes): the Riemann sum's end points make it
    /// lower by (R̄ − R(1)/2)/64 ≈ 1.5%; T(μ) at the table's nodes equals
    /// the integral at 128×128 nodes to 1e-4 (the table itself is accurate).
    #[test]
    fn tables_against_accurate_integration() {
        let bsdf = rough_plastic(MicrofacetType::Beckmann, 0.1, Rgb::splat(0.5), false, true);
        let rough = bsdf.rough;
        let eta = rough.coating.eta;
        let (nodes, weights) = gauss_legendre(48);
        let fine = gauss_legendre(128);
        let exact: f64 = nodes
            .iter()
            .zip(&weights)
            .map(|(&x, &w)| {
                let mu = 0.5 * (x + 1.0);
                let wi = Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
                0.5 * w as f64 * 2.0 * mu as f64 * rough_reflectance(&rough.distribution, wi, 1.0 / eta, &fine) as f64
            })
            .sum();
        let mitsuba = rough.internal_reflectance as f64;
        eprintln!("R_int: Mitsuba's {mitsuba:.5}, integral {exact:.5}");
        assert!((0.980..0.990).contains(&(mitsuba / exact)), "{mitsuba} vs {exact}");
        for (k, wi) in table_directions().enumerate().step_by(9) {
            let accurate = rough_transmittance(&rough.distribution, wi, eta, &fine);
            assert!((rough.external_transmittance[k] - accurate).abs() < 1e-4, "μ {}: {accurate}", wi.z);
        }
    }

    /// Mitsuba 3.9.1 (scalar_rgb), `mi.load_dict({'type': 'roughplastic',
    /// 'distribution': …, 'alpha': …, 'diffuse_reflectance': {'type': 'rgb',
    /// 'value': [0.2, 0.5, 0.9]}, 'nonlinear': …})`, si.wi, wo at (θ, φ)
    /// in degrees, `bsdf.eval` and `bsdf.pdf`.
    /// Also R_int and T(μ) as Mitsuba's diffuse-only eval (`ctx.component
    /// = 1`, ρ = 0.5, wi = z, linear and nonlinear) reveals them, and
    /// `bsdf.sample(ctx, si, u, [0.3, 0.6])` at wi = (30°, 0°).
    #[test]
    #[allow(clippy::excessive_precision, clippy::type_complexity)] // Mitsuba's values as printed (%.9g)
    fn equals_mitsuba_at_chosen_directions() {
        type Case = ((f32, f32, f32, f32), [f32; 3], [f32; 3], f32);
        let beckmann: [Case; 4] = [
            (
                (30.0, 0.0, 45.0, 180.0),
                [0.115482368, 0.18073304, 0.267733932],
                [0.0928869769, 0.136887193, 0.244434372],
                0.331635088,
            ),
            (
                (30.0, 0.0, 35.0, 180.0),
                [0.361971229, 0.438158542, 0.539741635],
                [0.335588634, 0.386963725, 0.512536824],
                0.799741626,
            ),
            (
                (70.0, 20.0, 10.0, 100.0),
                [0.0530341938, 0.132585496, 0.238653883],
                [0.0254867058, 0.0791302025, 0.210247874],
                0.22671321,
            ),
            (
                (0.0, 0.0, 80.0, 0.0),
                [0.00724256132, 0.0181064047, 0.0325915255],
                [0.00348056643, 0.010806337, 0.0287122894],
                0.0513969064,
            ),
        ];
        let ggx: [Case; 4] = [
            (
                (30.0, 0.0, 45.0, 180.0),
                [0.0610946529, 0.106375627, 0.166750252],
                [0.0503442883, 0.0869892165, 0.157965913],
                0.274029732,
            ),
            (
                (30.0, 0.0, 35.0, 180.0),
                [0.0748618469, 0.128065363, 0.199003384],
                [0.0622305535, 0.105287023, 0.188682109],
                0.32903105,
            ),
            (
                (70.0, 20.0, 10.0, 100.0),
                [0.0425408371, 0.0997206718, 0.175960451],
                [0.0289655086, 0.075239934, 0.164867774],
                0.257942677,
            ),
            (
                (0.0, 0.0, 80.0, 0.0),
                [0.00708339876, 0.0162333455, 0.0284332726],
                [0.00491106836, 0.0123159243, 0.0266582184],
                0.053446576,
            ),
        ];
        // (R_int, T at μ = 0, 9/63, …, 63/63), inferred from Mitsuba's evals.
        let tables: [(f32, [f32; 8]); 2] = [
            (0.5746621, [0.370130, 0.595213, 0.782544, 0.882537, 0.930011, 0.951118, 0.959323, 0.961325]),
            (0.4087602, [0.636038, 0.741198, 0.812850, 0.866940, 0.905153, 0.930324, 0.945956, 0.954541]),
        ];
        // Sampled at u_lobe 0.01 (the coating's lobe) and 0.9 (the base):
        // (wo, pdf, weight linear, weight nonlinear).
        type Sample = ([f32; 3], f32, [f32; 3], [f32; 3]);
        let samples: [[Sample; 2]; 2] = [
            [
                (
                    [-0.429370075, -0.0316832811, 0.902572393],
                    0.823831916,
                    [0.435418367, 0.537580431, 0.673796475],
                    [0.400041133, 0.468931645, 0.637316644],
                ),
                (
                    [-0.369551748, 0.153073415, 0.916515172],
                    0.463563859,
                    [0.34782353, 0.532233, 0.778112233],
                    [0.283965141, 0.408317208, 0.712263703],
                ),
            ],
            [
                (
                    [-0.500102878, 0.203746125, 0.84165591],
                    0.316561252,
                    [0.21350193, 0.386568099, 0.617323041],
                    [0.172413468, 0.312472254, 0.583748817],
                ),
                (
                    [-0.369551748, 0.153073415, 0.916515172],
                    0.340078652,
                    [0.209938005, 0.386422664, 0.621735573],
                    [0.168037966, 0.310863256, 0.587498188],
                ),
            ],
        ];
        // pdf of (30°, 0°) → (35°, 180°) with `sample_visible` false.
        let all_normals_pdf = [0.81417346f32, 0.332152843];
        let close = |a: Rgb, b: [f32; 3], tol: f32| (a - Rgb::from(b)).abs().max_element() <= tol * a.max_element();
        for (k, (kind, alpha, cases)) in
            [(MicrofacetType::Beckmann, 0.1, beckmann), (MicrofacetType::Ggx, 0.3, ggx)].into_iter().enumerate()
        {
            let (r_int, t) = tables[k];
            let reference = rough_plastic(kind, alpha, Rgb::splat(0.5), false, true).rough;
            assert!(
                (reference.internal_reflectance - r_int).abs() < 2e-6,
                "{kind:?}: R_int {}",
                reference.internal_reflectance
            );
            for (j, &t_j) in t.iter().enumerate() {
                let ours = reference.external_transmittance[9 * j];
                assert!((ours - t_j).abs() < 2e-6, "{kind:?}: T[{}] = {ours}, Mitsuba {t_j}", 9 * j);
            }
            for nonlinear in [false, true] {
                let bsdf = rough_plastic(kind, alpha, Rgb::new(0.2, 0.5, 0.9), nonlinear, true);
                for ((ti, pi, to, po), linear, nonlin, pdf) in cases {
                    let (wi, wo) = (local(ti, pi), local(to, po));
                    let (f, p) = bsdf.eval_pdf(wi, wo);
                    assert!(
                        close(f, if nonlinear { nonlin } else { linear }, 2e-5),
                        "{kind:?} {nonlinear} {ti} {to}: {f}"
                    );
                    assert!((p - pdf).abs() < 2e-5 * pdf, "{kind:?} {ti} {to}: pdf {p} vs {pdf}");
                }
                let wi = local(30.0, 0.0);
                for (u_lobe, (wo, pdf, linear, nonlin)) in [0.01, 0.9].into_iter().zip(samples[k]) {
                    let s = bsdf.sample(wi, u_lobe, Vec2::new(0.3, 0.6)).unwrap();
                    assert!((s.wo - Vec3::from(wo)).length() < 2e-6, "{kind:?} u {u_lobe}: {:?}", s.wo);
                    assert!((s.pdf - pdf).abs() < 2e-5 * pdf, "{kind:?} u {u_lobe}: pdf {}", s.pdf);
                    assert!(close(s.weight, if nonlinear { nonlin } else { linear }, 2e-5), "{kind:?}: {s:?}");
                }
            }
            let all_normals = rough_plastic(kind, alpha, Rgb::new(0.2, 0.5, 0.9), false, false);
            let p = all_normals.pdf(local(30.0, 0.0), local(35.0, 180.0));
            assert!((p - all_normals_pdf[k]).abs() < 2e-5 * p, "{kind:?}: {p}");
        }
    }

    #[test]
    fn from_props_defaults_and_errors() {
        let mut textures = MaterialTextures::default();
        let mut params = TestParams::default();
        assert_eq!(RoughPlastic::from_props(&mut params, &mut textures).unwrap(), RoughPlastic::default());
        let mut params = TestParams {
            strings: vec![("distribution", "GGX")],
            floats: vec![("alpha_u", 0.3), ("alpha_v", 0.3), ("int_ior", 1.7)],
            ..Default::default()
        };
        let p = RoughPlastic::from_props(&mut params, &mut textures).unwrap();
        assert_eq!(p.rough.distribution, MicrofacetDistribution::new(MicrofacetType::Ggx, 0.3, 0.3, true));
        assert_eq!(p.rough.coating.eta, 1.7 / 1.000277);
        for (floats, message) in [
            (vec![("alpha_u", 0.3), ("alpha_v", 0.2)], "anisotropic roughness"),
            (vec![("alpha_u", 0.3)], "both 'alpha_u' and 'alpha_v'"),
            (vec![("alpha", 0.3), ("alpha_v", 0.2)], "either 'alpha' or"),
            (vec![("alpha", -0.1)], "must be ≥ 0"),
            (vec![("int_ior", 1.2), ("ext_ior", 1.2)], "must differ"),
        ] {
            let mut params = TestParams { floats, ..Default::default() };
            let e = RoughPlastic::from_props(&mut params, &mut textures).unwrap_err().to_string();
            assert!(e.contains(message), "{e}");
        }
        let mut params = TestParams { floats: vec![("alpha", 0.0)], ..Default::default() };
        let p = RoughPlastic::from_props(&mut params, &mut textures).unwrap();
        assert_eq!((p.rough.distribution.alpha_u, params.warnings.len()), (1e-4, 1));
    }
}
