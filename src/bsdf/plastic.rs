//! Smooth plastic (Mitsuba's `plastic`, src/bsdfs/plastic.cpp): a diffuse
//! base of reflectance ρ under a smooth dielectric coating of relative index
//! η = `int_ior` / `ext_ior`, with the light trapped between them summed in
//! closed form.
//!
//! In the local shading frame (z the normal), for cos θi, cos θo > 0, with
//! F(cos) = [`fresnel_dielectric`](super::fresnel::fresnel_dielectric)`(cos, η)`,
//! F_i = F(cos θi), F_o = F(cos θo) and F_dr,int = Mitsuba's fit
//! [`fresnel_diffuse_reflectance`](super::fresnel::fresnel_diffuse_reflectance)`(1/η)`
//! of the coating's internal diffuse reflectance:
//!
//! * a Dirac mirror lobe of weight F_i·ks in the direction (−x, −y, z) of wi;
//! * a diffuse lobe f(wi, wo)·cos θo = ρ′ · (1 − F_i)(1 − F_o)/η² · cos θo/π,
//!   with ρ′ = ρ/(1 − F_dr,int) by default, and ρ′ = ρ/(1 − F_dr,int·ρ) with
//!   `nonlinear` (the geometric series of internal bounces, which darkens and
//!   saturates colors; the default keeps a texture's colors as given).
//!
//! Everything is 0 for cos θi ≤ 0 or cos θo ≤ 0 (one-sided, as in Mitsuba;
//! wrap it in `twosided` for two). `eval` and `pdf` hold the diffuse lobe
//! only; the mirror is found by sampling alone ([`BsdfSample::delta`]).
//!
//! Sampling (Mitsuba's): with w = s̄/(d̄ + s̄) from the scalar means d̄ of
//! `diffuse_reflectance` and s̄ of `specular_reflectance` (1 when not given;
//! [`Reflectance::mitsuba_mean`]), the mirror is chosen with probability
//! p_s = F_i·w / (F_i·w + (1 − F_i)(1 − w)), giving weight F_i·ks/p_s and
//! discrete pdf p_s; otherwise wo is drawn from the cosine-weighted
//! hemisphere: pdf(wo) = (1 − p_s)·cos θo/π, weight = eval/pdf.
//!
//! | Parameter              | Type                  | Default         | Meaning                                   |
//! |------------------------|-----------------------|-----------------|-------------------------------------------|
//! | `diffuse_reflectance`  | rgb / float / texture | 0.5             | ρ of the base                             |
//! | `specular_reflectance` | rgb / float / texture | 1               | ks, a factor on the mirror lobe           |
//! | `int_ior`              | float / string        | "polypropylene" | interior index (1.49, or a named one)     |
//! | `ext_ior`              | float / string        | "air"           | exterior index (1.000277, or a named one) |
//! | `nonlinear`            | boolean               | false           | ρ′ = ρ/(1 − F_dr,int·ρ) instead of ρ/(1 − F_dr,int) |
//!
//! Mitsuba's model is not exactly energy conserving: with ρ = ks = 1 the
//! albedo is F_i + (1 − F_i)·T_ext/(η²(1 − F_dr,int)) with T_ext = 1 − F_dr(η)
//! the true diffuse transmittance, which equals 1 for the exact internal
//! reflectance 1 − T_ext/η²; Mitsuba's fit of F_dr,int is 5·10⁻⁴ high at
//! η = 1.49, so the albedo is up to 1.0011 (kept, to render as Mitsuba does).
//!
//! [`PlasticCoating`] holds what `plastic` and `roughplastic` share: the
//! reading of the parameters above, η, the internal-scattering form ρ′/η²
//! and the lobe choice with its weight w.

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::PluginParams;
use crate::sampling::warp;

use super::fresnel::{fresnel_dielectric, fresnel_diffuse_reflectance, reflect};
use super::ior::ior_from_props;
use super::{BsdfModel, BsdfSample, MaterialTextures, Reflectance};

/// The dielectric coating over a diffuse base that `plastic` and
/// `roughplastic` share: its relative index, the internal-scattering form
/// and Mitsuba's choice between the two lobes. (The reflectances, which may
/// be textured, live beside it in each BSDF.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlasticCoating {
    /// η = int_ior / ext_ior.
    pub eta: f32,
    /// ρ′ = ρ/(1 − F·ρ) (true) or ρ/(1 − F) (false).
    pub nonlinear: bool,
    /// w = s̄/(d̄ + s̄), fixed at load from the reflectances' means.
    specular_sampling_weight: f32,
}

impl PlasticCoating {
    /// A coating; `diffuse_mean` and `specular_mean` are Mitsuba's scalar
    /// means of the two reflectances (which steer the lobe choice).
    pub fn new(eta: f32, nonlinear: bool, diffuse_mean: f32, specular_mean: f32) -> Self {
        let total = diffuse_mean + specular_mean;
        // Both means 0: a black material, either lobe gives weight 0.
        let specular_sampling_weight = if total != 0.0 { specular_mean / total } else { 0.5 };
        Self { eta, nonlinear, specular_sampling_weight }
    }

    /// Reads the parameters of the tables of `plastic` and `roughplastic`
    /// but the microfacet ones: (ρ, ks, the coating). Textured reflectances
    /// are recorded in `textures` (their means stand in for them here).
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<(Rgb, Rgb, Self)> {
        let int_ior = ior_from_props(params, "int_ior", "polypropylene")?;
        let ext_ior = ior_from_props(params, "ext_ior", "air")?;
        let diffuse = Reflectance::from_props(params, "diffuse_reflectance", Rgb::splat(0.5))?;
        let specular = Reflectance::from_props(params, "specular_reflectance", Rgb::ONE)?;
        let nonlinear = params.boolean("nonlinear", false)?;
        textures.diffuse = diffuse.texture();
        textures.specular = specular.texture();
        let coating = Self::new(int_ior / ext_ior, nonlinear, diffuse.mitsuba_mean(), specular.mitsuba_mean());
        Ok((diffuse.value(), specular.value(), coating))
    }

    /// ρ and ks looked up in their textures, if they have any (the lobe
    /// choice keeps the weight of the textures' means, as in Mitsuba).
    #[inline]
    pub fn resolve_reflectances(
        textures: &MaterialTextures,
        lookup: impl Fn(u32) -> Rgb,
        diffuse: &mut Rgb,
        specular: &mut Rgb,
    ) {
        if let Some(t) = textures.diffuse {
            *diffuse = lookup(t);
        }
        if let Some(t) = textures.specular {
            *specular = lookup(t);
        }
    }

    /// ρ′/η²: ρ/(1 − F·ρ) or ρ/(1 − F) for the internal reflectance F, over η².
    #[inline]
    pub fn diffuse_factor(&self, diffuse: Rgb, internal_reflectance: f32) -> Rgb {
        let denominator = if self.nonlinear {
            Rgb::ONE - diffuse * internal_reflectance
        } else {
            Rgb::splat(1.0 - internal_reflectance)
        };
        diffuse / denominator * (1.0 / (self.eta * self.eta))
    }

    /// The probability of choosing the coating's reflection, given the
    /// fractions of light it reflects and transmits toward the base:
    /// r·w / (r·w + t·(1 − w)).
    #[inline]
    pub fn specular_probability(&self, reflected: f32, transmitted: f32) -> f32 {
        let specular = reflected * self.specular_sampling_weight;
        let diffuse = transmitted * (1.0 - self.specular_sampling_weight);
        let total = specular + diffuse;
        if total > 0.0 {
            specular / total
        } else {
            0.0
        }
    }
}

/// Mitsuba's `plastic`: a mirror coating over a diffuse base. (Kept as
/// small as `phong`: 1/η² and F_dr,int are recomputed from η per query.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plastic {
    /// ρ of the diffuse base.
    pub diffuse: Rgb,
    /// ks, the factor on the mirror lobe.
    pub specular: Rgb,
    /// The coating.
    pub coating: PlasticCoating,
}

impl Default for Plastic {
    /// The defaults of the parameter table.
    fn default() -> Self {
        Self {
            diffuse: Rgb::splat(0.5),
            specular: Rgb::ONE,
            coating: PlasticCoating::new(1.49 / 1.000277, false, 0.5, 1.0),
        }
    }
}

impl Plastic {
    /// Reads the parameters of the table above.
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let (diffuse, specular, coating) = PlasticCoating::from_props(params, textures)?;
        Ok(Self { diffuse, specular, coating })
    }

    /// ρ and ks looked up in their textures, if they have any.
    #[inline]
    pub fn resolve_textures(&mut self, textures: &MaterialTextures, lookup: impl Fn(u32) -> Rgb) {
        PlasticCoating::resolve_reflectances(textures, lookup, &mut self.diffuse, &mut self.specular);
    }

    /// F_dr,int = Mitsuba's F_dr(1/η).
    #[inline]
    fn internal_reflectance(&self) -> f32 {
        fresnel_diffuse_reflectance(1.0 / self.coating.eta)
    }

    /// ρ′/η².
    #[inline]
    fn diffuse_factor(&self) -> Rgb {
        self.coating.diffuse_factor(self.diffuse, self.internal_reflectance())
    }

    /// F_i and the probability of the mirror lobe for cos θi > 0.
    #[inline]
    fn lobe_choice(&self, cos_theta_i: f32) -> (f32, f32) {
        let f_i = fresnel_dielectric(cos_theta_i, self.coating.eta).reflectance;
        (f_i, self.coating.specular_probability(f_i, 1.0 - f_i))
    }

    /// The diffuse lobe's eval given F_i (cos θi, cos θo > 0).
    #[inline]
    fn diffuse_eval(&self, f_i: f32, wo: Vec3) -> Rgb {
        let f_o = fresnel_dielectric(wo.z, self.coating.eta).reflectance;
        self.diffuse_factor() * (warp::cosine_hemisphere_pdf(wo) * (1.0 - f_i) * (1.0 - f_o))
    }

    /// T = ∫ (1 − F(cos θo)) cos θo/π dωo = 2∫₀¹ (1 − F(μ)) μ dμ, the
    /// coating's diffuse transmittance from outside (midpoint rule, 4096
    /// nodes: error below 10⁻⁶), for [`BsdfModel::albedo`].
    fn external_diffuse_transmittance(&self) -> f64 {
        const NODES: usize = 4096;
        let sum: f64 = (0..NODES)
            .map(|k| {
                let mu = (k as f64 + 0.5) / NODES as f64;
                (1.0 - fresnel_dielectric(mu as f32, self.coating.eta).reflectance as f64) * mu
            })
            .sum();
        2.0 * sum / NODES as f64
    }
}

impl BsdfModel for Plastic {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return Rgb::ZERO;
        }
        self.diffuse_eval(fresnel_dielectric(wi.z, self.coating.eta).reflectance, wo)
    }

    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let (_, p_specular) = self.lobe_choice(wi.z);
        warp::cosine_hemisphere_pdf(wo) * (1.0 - p_specular)
    }

    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return (Rgb::ZERO, 0.0);
        }
        let (f_i, p_specular) = self.lobe_choice(wi.z);
        (self.diffuse_eval(f_i, wo), warp::cosine_hemisphere_pdf(wo) * (1.0 - p_specular))
    }

    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        let (f_i, p_specular) = self.lobe_choice(wi.z);
        if u_lobe < p_specular {
            let weight = self.specular * (f_i / p_specular);
            return Some(BsdfSample { wo: reflect(wi), pdf: p_specular, weight, delta: true, eta: 1.0 });
        }
        let p_diffuse = 1.0 - p_specular;
        let wo = warp::sample_cosine_hemisphere(u);
        let pdf = warp::cosine_hemisphere_pdf(wo) * p_diffuse;
        if !(pdf > 0.0) {
            return None;
        }
        let f_o = fresnel_dielectric(wo.z, self.coating.eta).reflectance;
        let weight = self.diffuse_factor() * ((1.0 - f_i) * (1.0 - f_o) / p_diffuse);
        Some(BsdfSample { wo, pdf, weight, delta: false, eta: 1.0 })
    }

    /// F_i·ks + ρ′/η²·(1 − F_i)·T with T the exact diffuse transmittance
    /// of the coating (see `external_diffuse_transmittance`).
    fn albedo(&self, wi: Vec3) -> Rgb {
        if wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        let f_i = fresnel_dielectric(wi.z, self.coating.eta).reflectance;
        let transmittance = self.external_diffuse_transmittance() as f32;
        self.specular * f_i + self.diffuse_factor() * ((1.0 - f_i) * transmittance)
    }

    #[inline]
    fn has_smooth_lobe(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    //! Sampling of the diffuse part matches its pdf (chi-square), which
    //! integrates to 1 − p_s; sampled weights equal eval/pdf and the mirror's
    //! weight F_i·ks/p_s; reciprocity; the furnace; Mitsuba 3.9.1's own
    //! numbers at chosen directions.

    use super::super::local_direction as local;
    use super::*;
    use crate::params::TestParams;
    use crate::sampling::Pcg32;
    use crate::stats::chi2::{chi2_test_directions, sidak};

    fn plastic(diffuse: Rgb, nonlinear: bool) -> Plastic {
        let mean = (diffuse.x + diffuse.y + diffuse.z) / 3.0;
        Plastic { diffuse, specular: Rgb::ONE, coating: PlasticCoating::new(1.49 / 1.000277, nonlinear, mean, 1.0) }
    }

    const ANGLES: [f32; 4] = [0.0, 40.0, 70.0, 88.0];

    /// 8 chi-square tests (4 angles × nonlinear off/on) at an overall
    /// false-failure rate of 1e-3 (Šidák), fixed seeds. The mirror samples
    /// count as mass lost, so ∫pdf = 1 − p_s(θi), checked to 2e-3.
    #[test]
    fn diffuse_sampling_matches_pdf_and_integrates_to_the_diffuse_probability() {
        let per_test = sidak(1e-3, 2 * ANGLES.len());
        for (a, nonlinear) in [false, true].into_iter().enumerate() {
            let bsdf = plastic(Rgb::new(0.2, 0.5, 0.9), nonlinear);
            for (b, &theta) in ANGLES.iter().enumerate() {
                let wi = local(theta, 30.0);
                let mut lobe_rng = Pcg32::new(a as u64, b as u64);
                let r = chi2_test_directions(
                    |u| bsdf.sample(wi, lobe_rng.next_f32(), u).filter(|s| !s.delta).map(|s| s.wo),
                    |w| bsdf.pdf(wi, w) as f64,
                    400_000,
                    (24, 48),
                    4,
                    (40 + 10 * a + b) as u64,
                );
                assert!(r.p_value > per_test, "θi = {theta}: {r:?}");
                let (_, p_specular) = bsdf.lobe_choice(wi.z);
                assert!((r.pdf_integral - (1.0 - p_specular as f64)).abs() < 2e-3, "θi = {theta}: {r:?}");
                assert!(p_specular > 0.0 && p_specular < 1.0);
            }
        }
    }

    #[test]
    fn sample_weight_is_eval_over_pdf_and_mirror_weight_is_fresnel_over_probability() {
        let mut rng = Pcg32::new(3, 4);
        for nonlinear in [false, true] {
            let bsdf = Plastic {
                diffuse: Rgb::new(0.3, 0.6, 0.1),
                specular: Rgb::new(0.9, 0.8, 0.7),
                coating: PlasticCoating::new(1.7, nonlinear, 0.3, 0.8),
            };
            let (mut mirrors, mut diffuse) = (0, 0);
            for theta in [0.0f32, 30.0, 60.0, 85.0, 89.9] {
                let wi = local(theta, 50.0);
                for _ in 0..400 {
                    let Some(s) = bsdf.sample(wi, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32())) else {
                        continue;
                    };
                    let (f, pdf) = bsdf.eval_pdf(wi, s.wo);
                    if s.delta {
                        mirrors += 1;
                        let f_i = fresnel_dielectric(wi.z, 1.7).reflectance;
                        assert_eq!(s.wo, Vec3::new(-wi.x, -wi.y, wi.z));
                        assert_eq!(s.pdf, bsdf.lobe_choice(wi.z).1);
                        assert!((s.weight - bsdf.specular * f_i / s.pdf).abs().max_element() < 1e-6);
                        continue;
                    }
                    diffuse += 1;
                    assert!(s.wo.z > 0.0 && s.pdf > 0.0);
                    assert_eq!((f, pdf), (bsdf.eval(wi, s.wo), bsdf.pdf(wi, s.wo)));
                    assert!((s.pdf - pdf).abs() <= 1e-6 * pdf);
                    assert!(((s.weight - f / pdf).abs() / (f / pdf)).max_element() < 1e-5, "{s:?}");
                }
            }
            assert!(mirrors > 100 && diffuse > 100, "{mirrors} {diffuse}");
        }
    }

    /// f(wi, wo)/cos θo = f(wo, wi)/cos θi: (1 − F_i)(1 − F_o) is symmetric.
    #[test]
    fn reciprocal() {
        for nonlinear in [false, true] {
            let bsdf = plastic(Rgb::new(0.7, 0.2, 0.4), nonlinear);
            for (a, b) in [((10.0, 0.0), (20.0, 170.0)), ((45.0, 30.0), (80.0, 200.0)), ((85.0, 0.0), (5.0, 90.0))] {
                let (wi, wo) = (local(a.0, a.1), local(b.0, b.1));
                let f1 = bsdf.eval(wi, wo) / wo.z;
                let f2 = bsdf.eval(wo, wi) / wi.z;
                assert!((f1 - f2).abs().max_element() <= 1e-6 * f1.max_element(), "{f1} {f2}");
            }
        }
    }

    /// Furnace, ρ = ks = 1: the albedo is 1 up to Mitsuba's F_dr fit
    /// (1 < albedo < 1.0012 at every angle, module docs), and equals the
    /// mean sample weight (Monte Carlo, 200k samples, within 5 standard
    /// errors: false-failure rate 6e-7 per angle). Below: nothing.
    #[test]
    fn white_furnace_albedo_is_one_up_to_mitsubas_fit() {
        let bsdf = plastic(Rgb::ONE, false);
        let nonlinear = plastic(Rgb::ONE, true);
        for (k, theta) in [0.0f32, 30.0, 60.0, 80.0, 89.0].into_iter().enumerate() {
            let wi = local(theta, 0.0);
            let albedo = bsdf.albedo(wi);
            assert_eq!(albedo, nonlinear.albedo(wi), "ρ = 1: the two forms agree");
            assert!(albedo.x > 0.9999 && albedo.max_element() < 1.0012, "θi = {theta}: {albedo}");
            let mut rng = Pcg32::new(k as u64, 99);
            let n = 200_000;
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for _ in 0..n {
                let w = bsdf
                    .sample(wi, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()))
                    .map_or(0.0, |s| s.weight.x as f64);
                sum += w;
                sum2 += w * w;
            }
            let mean = sum / n as f64;
            let se = ((sum2 / n as f64 - mean * mean) / n as f64).sqrt();
            assert!((mean - albedo.x as f64).abs() < 5.0 * se + 1e-6, "θi {theta}: MC {mean} ± {se} vs {albedo}");
        }
        assert_eq!(bsdf.albedo(local(100.0, 0.0)), Rgb::ZERO);
        assert!(bsdf.sample(local(100.0, 0.0), 0.5, Vec2::splat(0.5)).is_none());
        assert_eq!(bsdf.eval(local(30.0, 0.0), local(100.0, 0.0)), Rgb::ZERO);
    }

    /// Mitsuba 3.9.1 (scalar_rgb), `mi.load_dict({'type': 'plastic',
    /// 'diffuse_reflectance': {'type': 'rgb', 'value': [0.2, 0.5, 0.9]},
    /// 'nonlinear': …})`, si.wi and wo at (θ, φ) in degrees, `bsdf.eval`,
    /// `bsdf.pdf`, and `bsdf.sample(ctx, si, u, [0.3, 0.6])` at wi = (30°, 0°).
    #[test]
    #[allow(clippy::excessive_precision, clippy::type_complexity)] // Mitsuba's values as printed (%.9g)
    fn equals_mitsuba_at_chosen_directions() {
        // (θi, φi, θo, φo), eval (linear), eval (nonlinear), pdf.
        let cases: [((f32, f32, f32, f32), [f32; 3], [f32; 3], f32); 3] = [
            (
                (30.0, 0.0, 45.0, 180.0),
                [0.0452300906, 0.113075219, 0.203535378],
                [0.021003047, 0.0657055601, 0.177886367],
                0.208700851,
            ),
            (
                (70.0, 20.0, 10.0, 100.0),
                [0.0551124401, 0.137781098, 0.248005971],
                [0.0255920161, 0.0800616145, 0.216752887],
                0.226905018,
            ),
            (
                (0.0, 0.0, 80.0, 0.0),
                [0.00718192477, 0.0179548115, 0.0323186591],
                [0.00333499885, 0.0104331523, 0.0282459445],
                0.0513971224,
            ),
        ];
        let close = |a: Rgb, b: [f32; 3]| (a - Rgb::from(b)).abs().max_element() <= 1e-6 * a.max_element();
        for nonlinear in [false, true] {
            let bsdf = plastic(Rgb::new(0.2, 0.5, 0.9), nonlinear);
            assert!((bsdf.coating.specular_sampling_weight - 0.652174).abs() < 1e-6);
            assert!((bsdf.internal_reflectance() - 0.590479).abs() < 1e-6);
            for ((ti, pi, to, po), linear, nonlin, pdf) in cases {
                let (wi, wo) = (local(ti, pi), local(to, po));
                let f = bsdf.eval(wi, wo);
                assert!(close(f, if nonlinear { nonlin } else { linear }), "{nonlinear} {ti}: {f}");
                assert!((bsdf.pdf(wi, wo) - pdf).abs() < 1e-6 * pdf);
            }
            let wi = local(30.0, 0.0);
            let mirror = bsdf.sample(wi, 0.01, Vec2::new(0.3, 0.6)).unwrap();
            assert!(mirror.delta && (mirror.pdf - 0.0727664679).abs() < 1e-7);
            assert!(close(mirror.weight, [0.552080691; 3]), "{mirror:?}");
            let s = bsdf.sample(wi, 0.9, Vec2::new(0.3, 0.6)).unwrap();
            assert!(!s.delta && (s.wo - Vec3::new(-0.369551748, 0.153073415, 0.916515172)).length() < 1e-6);
            assert!((s.pdf - 0.270507246).abs() < 1e-6 * s.pdf);
            let weight = if nonlinear {
                [0.101651587, 0.318005025, 0.860943317]
            } else {
                [0.218906835, 0.547267079, 0.985080659]
            };
            assert!(close(s.weight, weight), "{s:?}");
        }
    }

    #[test]
    fn from_props_defaults_and_named_iors() {
        let mut textures = MaterialTextures::default();
        let mut params = TestParams::default();
        let p = Plastic::from_props(&mut params, &mut textures).unwrap();
        assert_eq!(p, Plastic::default());
        assert_eq!(p.coating.specular_sampling_weight, 1.0 / 1.5);
        assert_eq!(textures, MaterialTextures::default());

        let mut params = TestParams {
            colors: vec![("diffuse_reflectance", Rgb::new(0.1, 0.2, 0.6)), ("specular_reflectance", Rgb::splat(0.5))],
            strings: vec![("int_ior", "diamond")],
            floats: vec![("ext_ior", 1.33)],
            ..Default::default()
        };
        let p = Plastic::from_props(&mut params, &mut textures).unwrap();
        assert_eq!(p.coating.eta, 2.419 / 1.33);
        assert_eq!((p.diffuse, p.specular), (Rgb::new(0.1, 0.2, 0.6), Rgb::splat(0.5)));
        assert!((p.coating.specular_sampling_weight - 0.5 / (0.3 + 0.5)).abs() < 1e-7);
        let mut params = TestParams { strings: vec![("int_ior", "cheese")], ..Default::default() };
        assert!(Plastic::from_props(&mut params, &mut textures).is_err());
    }
}
