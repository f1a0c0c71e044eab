//! Microfacet normal distributions, Mitsuba 3's `MicrofacetDistribution`
//! (include/mitsuba/render/microfacet.h): Beckmann and GGX (Trowbridge–Reitz),
//! anisotropic, with Smith shadowing-masking and the sampling of all or only
//! the visible normals. The rough BSDFs (`roughconductor`, `roughdielectric`,
//! `roughplastic`) build one per query from their (possibly textured)
//! roughness.
//!
//! # Frame and measure
//! Everything is in the local shading frame: z is the macro-surface normal,
//! x the tangent (roughness α_u), y the bitangent (α_v). Densities are per
//! steradian of the microfacet normal m.
//!
//! # Distributions D(m)
//! With cos θm = m_z and the stretched tangent t² = ((m_x/α_u)² + (m_y/α_v)²)/m_z²,
//!
//! - Beckmann: D(m) = exp(−t²) / (π α_u α_v cos⁴θm),
//! - GGX:      D(m) = 1 / (π α_u α_v ((m_x/α_u)² + (m_y/α_v)² + m_z²)²),
//!
//! normalised so that ∫ D(m) cos θm dω_m = 1 over the hemisphere; D is 0
//! where D·cos θm ≤ 10⁻²⁰ (Mitsuba's guard, which also gives 0 below the
//! horizon). α is clamped to at least 10⁻⁴.
//!
//! # Smith shadowing-masking
//! For a direction v, with a² = 1 / (((α_u v_x)² + (α_v v_y)²) / v_z²) (the
//! inverse squared projected roughness times tan²θv),
//!
//! - Beckmann: G₁(v, m) = 1 for a ≥ 1.6, else (3.535a + 2.181a²) / (1 + 2.276a + 2.577a²)
//!   (Mitsuba's rational fit, relative error < 0.35%),
//! - GGX:      G₁(v, m) = 2 / (1 + √(1 + 1/a²)),
//!
//! G₁ = 1 at normal incidence and 0 when (v·m)·v_z ≤ 0 (the back of a facet
//! is never seen); G(wi, wo, m) = G₁(wi, m)·G₁(wo, m) (separable form).
//!
//! # Sampling
//! - All normals (`sample_visible` false): m with density D(m) cos θm,
//!   by inverting the CDF of θ (Beckmann: tan²θ = −α² ln(1 − u₁); GGX:
//!   tan²θ = α² u₁ / (1 − u₁)) and of φ (anisotropic: tan φ = (α_v/α_u) tan 2πu₂,
//!   in the quadrant of 2πu₂, with α² the roughness projected on φ).
//! - Visible normals (Heitz and d'Eon 2014): m with density
//!   D_wi(m) = G₁(wi, m)·D(m)·|wi·m| / cos θi, which integrates to 1 over
//!   the normals facing wi. Stretch wi to the α = 1 configuration, sample the
//!   slope distribution P²²_wi there (Beckmann: Jakob's Newton inversion in
//!   the erf domain; GGX: Heitz's 2018 exact method on a half disk),
//!   rotate by φi and unstretch.

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::special::{erf, erfinv};
use crate::math::{safe_sqrt, PI};
use crate::params::{PluginParams, TextureSlot};
use crate::sampling::warp::sample_concentric_disk;

use super::MaterialTextures;

/// 1/√π.
const INV_SQRT_PI: f32 = 0.564_189_6;

/// The smallest roughness: Mitsuba clamps α_u and α_v to at least this.
pub const MIN_ALPHA: f32 = 1e-4;

/// The shape of the microfacet normal distribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MicrofacetType {
    /// Beckmann: Gaussian random surfaces (Mitsuba's default).
    Beckmann,
    /// GGX / Trowbridge–Reitz: long tails.
    Ggx,
}

impl MicrofacetType {
    /// The `distribution` parameter (`beckmann` or `ggx`, case-insensitive,
    /// default `beckmann`), as all of Mitsuba's rough BSDFs read it.
    pub fn from_props(params: &dyn PluginParams) -> Result<Self> {
        Ok(match params.choice("distribution", "beckmann", &["beckmann", "ggx"])?.as_str() {
            "ggx" => MicrofacetType::Ggx,
            _ => MicrofacetType::Beckmann,
        })
    }

    /// The parameter value naming this type.
    pub fn name(self) -> &'static str {
        match self {
            MicrofacetType::Beckmann => "beckmann",
            MicrofacetType::Ggx => "ggx",
        }
    }
}

/// A roughness parameter as given: a `<float>` or a float texture (its
/// `eval_1` values, see [`crate::texture::Texture::eval_1`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Roughness {
    /// A constant α.
    Constant(f32),
    /// A texture of α.
    Texture(TextureSlot),
}

impl Roughness {
    /// The texture's index, if textured.
    pub fn texture(&self) -> Option<u32> {
        match self {
            Roughness::Constant(_) => None,
            Roughness::Texture(t) => Some(t.index),
        }
    }

    /// The constant, or the mean of the texture's mean color as its stand-in.
    pub fn value(&self) -> f32 {
        match self {
            Roughness::Constant(a) => *a,
            Roughness::Texture(t) => t.mean.element_sum() / 3.0,
        }
    }
}

/// The roughness (α_u, α_v) of a rough BSDF as Mitsuba reads it: `alpha`
/// (default `default_alpha`) for both, or `alpha_u` and `alpha_v` (both
/// required, and not together with `alpha`); each a `<float>` ≥ 0 or a
/// texture. α = 0 is clamped to [`MIN_ALPHA`] with Mitsuba's warning.
pub fn roughness_from_props(params: &mut dyn PluginParams, default_alpha: f32) -> Result<(Roughness, Roughness)> {
    let alpha = roughness_param(params, "alpha")?;
    let alpha_u = roughness_param(params, "alpha_u")?;
    let alpha_v = roughness_param(params, "alpha_v")?;
    let (u, v) = match (alpha, alpha_u, alpha_v) {
        (None, None, None) => (Roughness::Constant(default_alpha), Roughness::Constant(default_alpha)),
        (Some(a), None, None) => (a.clone(), a),
        (None, Some(u), Some(v)) => (u, v),
        (None, _, _) => return Err(params.error("both 'alpha_u' and 'alpha_v' must be specified")),
        (Some(_), _, _) => return Err(params.error("specify either 'alpha' or 'alpha_u'/'alpha_v', not both")),
    };
    if u.value() == 0.0 || v.value() == 0.0 {
        params.warn(
            "cannot create a microfacet distribution with alpha_u/alpha_v = 0 (clamped to 1e-4); use the \
             corresponding smooth model for zero roughness",
        );
    }
    Ok((u, v))
}

/// One roughness parameter, if given: a texture, or a finite `<float>` ≥ 0.
fn roughness_param(params: &mut dyn PluginParams, name: &'static str) -> Result<Option<Roughness>> {
    if let Some(slot) = params.float_texture(name)? {
        return Ok(Some(Roughness::Texture(slot)));
    }
    if !params.has(name) {
        return Ok(None);
    }
    let alpha = params.float(name, 0.0)?;
    if !(alpha >= 0.0) || alpha as f32 == f32::INFINITY {
        return Err(params.error(&format!("'{name}' must be finite and ≥ 0, got {alpha}")));
    }
    Ok(Some(Roughness::Constant(alpha as f32)))
}

/// A microfacet distribution of roughness α_u along x and α_v along y
/// (module docs for the formulas).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MicrofacetDistribution {
    /// Beckmann or GGX.
    pub kind: MicrofacetType,
    /// Roughness along the tangent x (≥ [`MIN_ALPHA`]).
    pub alpha_u: f32,
    /// Roughness along the bitangent y (≥ [`MIN_ALPHA`]).
    pub alpha_v: f32,
    /// [`Self::sample`] draws visible normals only.
    pub sample_visible: bool,
}

impl MicrofacetDistribution {
    /// A distribution with roughness clamped to at least [`MIN_ALPHA`], as
    /// Mitsuba's constructor does.
    #[inline]
    pub fn new(kind: MicrofacetType, alpha_u: f32, alpha_v: f32, sample_visible: bool) -> Self {
        Self { kind, alpha_u: alpha_u.max(MIN_ALPHA), alpha_v: alpha_v.max(MIN_ALPHA), sample_visible }
    }

    /// The roughness textures `textures.alpha_u` / `alpha_v` looked up by
    /// `lookup_1` (their float values, Mitsuba's `eval_1`) and clamped as
    /// [`Self::new`] does; unchanged without roughness textures.
    #[inline]
    pub fn resolve_textures(&mut self, textures: &MaterialTextures, lookup_1: impl Fn(u32) -> f32) {
        if textures.alpha_u.is_some() || textures.alpha_v.is_some() {
            let alpha_u = textures.alpha_u.map_or(self.alpha_u, &lookup_1);
            let alpha_v = textures.alpha_v.map_or(self.alpha_v, &lookup_1);
            *self = Self::new(self.kind, alpha_u, alpha_v, self.sample_visible);
        }
    }

    /// α_u = α_v.
    #[inline]
    pub fn is_isotropic(&self) -> bool {
        self.alpha_u == self.alpha_v
    }

    /// D(m), per steradian of m with the cos θm weight (∫ D cos θm dω = 1).
    #[inline]
    pub fn eval(&self, m: Vec3) -> f32 {
        let alpha_uv = self.alpha_u * self.alpha_v;
        let cos_theta = m.z;
        let cos_theta_2 = cos_theta * cos_theta;
        let (x, y) = (m.x / self.alpha_u, m.y / self.alpha_v);
        let result = match self.kind {
            MicrofacetType::Beckmann => {
                (-(x * x + y * y) / cos_theta_2).exp() / (PI * alpha_uv * (cos_theta_2 * cos_theta_2))
            }
            MicrofacetType::Ggx => {
                let s = x * x + y * y + cos_theta * cos_theta;
                1.0 / (PI * alpha_uv * (s * s))
            }
        };
        // Mitsuba's guard against numerical trouble downstream (NaN fails it too).
        if result * cos_theta > 1e-20 {
            result
        } else {
            0.0
        }
    }

    /// The density per steradian with which [`Self::sample`] returns `m`:
    /// D(m)·G₁(wi, m)·|wi·m| / cos θi for visible normals, D(m)·cos θm
    /// otherwise (`wi` with cos θi > 0).
    #[inline]
    pub fn pdf(&self, wi: Vec3, m: Vec3) -> f32 {
        let d = self.eval(m);
        if self.sample_visible {
            d * self.smith_g1(wi, m) * wi.dot(m).abs() / wi.z
        } else {
            d * m.z
        }
    }

    /// A microfacet normal m for `wi` (cos θi > 0; only the visible
    /// sampler uses it) from `u` ∈ [0, 1)², with its density
    /// [`Self::pdf`] (computed on the way, as Mitsuba does).
    #[inline]
    pub fn sample(&self, wi: Vec3, u: Vec2) -> (Vec3, f32) {
        if self.sample_visible {
            self.sample_visible_normal(wi, u)
        } else {
            self.sample_all_normals(u)
        }
    }

    /// D(m)·cos θm sampling (module docs).
    fn sample_all_normals(&self, u: Vec2) -> (Vec3, f32) {
        let (sin_phi, cos_phi, alpha_2) = if self.is_isotropic() {
            let (s, c) = (2.0 * PI * u.y).sin_cos();
            (s, c, self.alpha_u * self.alpha_u)
        } else {
            let ratio = self.alpha_v / self.alpha_u;
            let tmp = ratio * (2.0 * PI * u.y).tan();
            let cos_phi = 1.0 / tmp.mul_add(tmp, 1.0).sqrt();
            // The quadrant of 2πu₂: cos φ < 0 for u₂ ∈ (¼, ¾).
            let cos_phi = if ((u.y - 0.5).abs() - 0.25).is_sign_negative() { -cos_phi } else { cos_phi };
            let sin_phi = cos_phi * tmp;
            let (a, b) = (cos_phi / self.alpha_u, sin_phi / self.alpha_v);
            (sin_phi, cos_phi, 1.0 / (a * a + b * b))
        };
        let alpha_uv = self.alpha_u * self.alpha_v;
        let (cos_theta, pdf) = match self.kind {
            MicrofacetType::Beckmann => {
                let cos_theta = 1.0 / (-alpha_2).mul_add((1.0 - u.x).ln(), 1.0).sqrt();
                let cos_theta_3 = (cos_theta * cos_theta * cos_theta).max(1e-20);
                (cos_theta, (1.0 - u.x) / (PI * alpha_uv * cos_theta_3))
            }
            MicrofacetType::Ggx => {
                let tan_theta_m_2 = alpha_2 * u.x / (1.0 - u.x);
                let cos_theta = 1.0 / (1.0 + tan_theta_m_2).sqrt();
                let temp = 1.0 + tan_theta_m_2 / alpha_2;
                let cos_theta_3 = (cos_theta * cos_theta * cos_theta).max(1e-20);
                (cos_theta, 1.0 / (PI * alpha_uv * cos_theta_3 * (temp * temp)))
            }
        };
        let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
        (Vec3::new(cos_phi * sin_theta, sin_phi * sin_theta, cos_theta), pdf)
    }

    /// Visible normal sampling (module docs): stretch, sample the α = 1
    /// slopes, rotate, unstretch.
    fn sample_visible_normal(&self, wi: Vec3, u: Vec2) -> (Vec3, f32) {
        let wi_p = Vec3::new(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z).normalize();
        let (sin_phi, cos_phi) = sincos_phi(wi_p);
        let slope = self.sample_visible_11(wi_p.z, u);
        let slope = Vec2::new(
            cos_phi.mul_add(slope.x, -(sin_phi * slope.y)) * self.alpha_u,
            sin_phi.mul_add(slope.x, cos_phi * slope.y) * self.alpha_v,
        );
        let m = Vec3::new(-slope.x, -slope.y, 1.0).normalize();
        let pdf = self.eval(m) * self.smith_g1(wi, m) * wi.dot(m).abs() / wi.z;
        (m, pdf)
    }

    /// G(wi, wo, m) = G₁(wi, m)·G₁(wo, m).
    #[inline]
    pub fn g(&self, wi: Vec3, wo: Vec3, m: Vec3) -> f32 {
        self.smith_g1(wi, m) * self.smith_g1(wo, m)
    }

    /// Smith's G₁(v, m) (module docs).
    #[inline]
    pub fn smith_g1(&self, v: Vec3, m: Vec3) -> f32 {
        let (a, b) = (self.alpha_u * v.x, self.alpha_v * v.y);
        let xy_alpha_2 = a * a + b * b;
        if v.dot(m) * v.z <= 0.0 {
            return 0.0;
        }
        if xy_alpha_2 == 0.0 {
            return 1.0;
        }
        let tan_theta_alpha_2 = xy_alpha_2 / (v.z * v.z);
        match self.kind {
            MicrofacetType::Beckmann => {
                let a = 1.0 / tan_theta_alpha_2.sqrt();
                let a_sqr = a * a;
                if a >= 1.6 {
                    1.0
                } else {
                    (3.535 * a + 2.181 * a_sqr) / (1.0 + 2.276 * a + 2.577 * a_sqr)
                }
            }
            MicrofacetType::Ggx => 2.0 / (1.0 + (1.0 + tan_theta_alpha_2).sqrt()),
        }
    }

    /// A slope (x̃, ỹ) of the α = 1 distribution of normals visible from a
    /// direction of elevation cosine `cos_theta_i` in the xz plane.
    fn sample_visible_11(&self, cos_theta_i: f32, u: Vec2) -> Vec2 {
        match self.kind {
            MicrofacetType::Beckmann => {
                // Jakob's numerical inversion of the slope CDF in the erf
                // domain (continuous in u, unlike the original routine).
                let tan_theta_i = safe_sqrt((-cos_theta_i).mul_add(cos_theta_i, 1.0)) / cos_theta_i;
                let cot_theta_i = 1.0 / tan_theta_i;
                let maxval = erf(cot_theta_i);
                let u = u.clamp(Vec2::splat(1e-6), Vec2::splat(1.0 - 1e-6));
                // Initial guess: the analytic solution for θi = π/2.
                let mut x = maxval - (maxval + 1.0) * erf((-u.x.ln()).sqrt());
                // The CDF's normalisation.
                let target = u.x * (1.0 + maxval + INV_SQRT_PI * tan_theta_i * (-(cot_theta_i * cot_theta_i)).exp());
                for _ in 0..3 {
                    let slope = erfinv(x);
                    let value = 1.0 + x + INV_SQRT_PI * tan_theta_i * (-(slope * slope)).exp() - target;
                    let derivative = 1.0 - slope * tan_theta_i;
                    x -= value / derivative;
                }
                Vec2::new(erfinv(x), erfinv(2.0f32.mul_add(u.y, -1.0)))
            }
            MicrofacetType::Ggx => {
                // Heitz 2018: a point on the disk, squeezed onto the part of
                // the projected hemisphere the direction sees.
                let mut p = sample_concentric_disk(u);
                let s = 0.5 * (1.0 + cos_theta_i);
                let h = safe_sqrt(1.0 - p.x * p.x);
                p.y = h + (p.y - h) * s;
                let (x, y) = (p.x, p.y);
                let z = safe_sqrt(1.0 - p.length_squared());
                let sin_theta_i = safe_sqrt(1.0 - cos_theta_i * cos_theta_i);
                let norm = 1.0 / sin_theta_i.mul_add(y, cos_theta_i * z);
                Vec2::new(cos_theta_i.mul_add(y, -(sin_theta_i * z)) * norm, x * norm)
            }
        }
    }
}

/// (sin φ, cos φ) of a unit direction; (0, 1) along z (Mitsuba's
/// `Frame3f::sincos_phi`).
#[inline]
fn sincos_phi(v: Vec3) -> (f32, f32) {
    let sin_theta_2 = v.x.mul_add(v.x, v.y * v.y);
    if sin_theta_2.abs() <= 2.0 * f32::EPSILON
    /* 4ε, Dr.Jit's ε = 2⁻²⁴ */
    {
        return (0.0, 1.0);
    }
    let inv_sin_theta = 1.0 / sin_theta_2.sqrt();
    ((v.y * inv_sin_theta).clamp(-1.0, 1.0), (v.x * inv_sin_theta).clamp(-1.0, 1.0))
}

#[cfg(test)]
mod tests {
    //! D is normalised (∫D cos θm = 1) and the visible-normal density
    //! integrates to 1, both samplers match their densities (chi-square),
    //! and D, G₁, G, the samples and their densities equal Mitsuba 3.9.1's.

    use super::super::local_direction as local;
    use super::*;
    use crate::params::TestParams;
    use crate::sampling::Pcg32;
    use crate::stats::chi2::{chi2_test_mapped, sidak, LobeMap};

    const KINDS: [MicrofacetType; 2] = [MicrofacetType::Beckmann, MicrofacetType::Ggx];
    /// (α_u, α_v): smooth, rough, very rough, anisotropic both ways.
    const ALPHAS: [(f32, f32); 5] = [(0.05, 0.05), (0.3, 0.3), (0.9, 0.9), (0.3, 0.1), (0.08, 0.5)];
    const ANGLES: [f32; 3] = [0.0, 50.0, 85.0];

    /// A grid centred on z with the width of an α lobe (cos^n with n ≈ 2/α²).
    fn map_for(d: &MicrofacetDistribution) -> LobeMap {
        let alpha = d.alpha_u.min(d.alpha_v) as f64;
        LobeMap::new(Vec3::Z, (2.0 / (alpha * alpha) - 2.0).max(1.0))
    }

    /// 60 chi-square tests (2 types × 5 roughnesses × 3 incidence angles × 2
    /// samplers) at an overall false-failure rate of 1e-3 (Šidák), fixed
    /// seeds. Each also checks the integral of its density over the sphere
    /// (midpoint rule on the grid): ∫D cos θm dω = 1 and ∫D_wi dω = 1.
    #[test]
    fn samplers_match_their_densities_which_integrate_to_one() {
        let tests = KINDS.len() * ALPHAS.len() * ANGLES.len() * 2;
        let per_test = sidak(1e-3, tests);
        let mut seed = 0;
        for kind in KINDS {
            for (alpha_u, alpha_v) in ALPHAS {
                for theta in ANGLES {
                    for visible in [false, true] {
                        seed += 1;
                        let d = MicrofacetDistribution::new(kind, alpha_u, alpha_v, visible);
                        let wi = local(theta, 35.0);
                        let r = chi2_test_mapped(
                            |u| Some(d.sample(wi, u).0),
                            |m| d.pdf(wi, m) as f64,
                            &map_for(&d),
                            300_000,
                            (48, 24),
                            12,
                            seed,
                        );
                        let case = format!("{kind:?} α = ({alpha_u}, {alpha_v}) θi = {theta}° visible {visible}");
                        assert!(r.p_value > per_test, "{case}: {r:?}");
                        assert_eq!(r.invalid_fraction, 0.0, "{case}");
                        assert!((r.pdf_integral - 1.0).abs() < 3e-3, "{case}: ∫pdf = {}", r.pdf_integral);
                    }
                }
            }
        }
    }

    /// The density returned with a sample is `pdf` of it.
    #[test]
    fn sampled_density_is_the_pdf() {
        let mut rng = Pcg32::new(3, 4);
        for kind in KINDS {
            for (alpha_u, alpha_v) in ALPHAS {
                for visible in [false, true] {
                    let d = MicrofacetDistribution::new(kind, alpha_u, alpha_v, visible);
                    for theta in [0.0, 30.0, 70.0, 89.0] {
                        let wi = local(theta, 100.0);
                        for _ in 0..200 {
                            let (m, pdf) = d.sample(wi, Vec2::new(rng.next_f32(), rng.next_f32()));
                            assert!((m.length() - 1.0).abs() < 1e-5 && m.z > 0.0, "{m}");
                            // Recomputed from the rounded m: D of α = 0.05 changes by
                            // ~1e-4 relative per ulp of m near its tails.
                            let again = d.pdf(wi, m);
                            assert!((pdf - again).abs() <= 1e-3 * again.max(1e-6), "{kind:?}: {pdf} vs {again}");
                            if visible {
                                assert!(wi.dot(m) > 0.0);
                            }
                        }
                    }
                }
            }
        }
    }

    /// The chi-square test has teeth: the visible sampler against the
    /// all-normals density fails.
    #[test]
    fn chi_square_tells_the_two_samplers_apart() {
        let visible = MicrofacetDistribution::new(MicrofacetType::Ggx, 0.3, 0.3, true);
        let all = MicrofacetDistribution { sample_visible: false, ..visible };
        let wi = local(60.0, 0.0);
        let r = chi2_test_mapped(
            |u| Some(visible.sample(wi, u).0),
            |m| all.pdf(wi, m) as f64,
            &map_for(&visible),
            300_000,
            (48, 24),
            12,
            99,
        );
        assert!(r.p_value < 1e-9, "{r:?}");
    }

    /// Mitsuba 3.9.1, scalar_rgb: `mi.MicrofacetDistribution(type, 0.3, 0.2,
    /// sample_visible)` at wi = (θ 50°, φ 30°), wo = (θ 35°, φ 200°), m the
    /// half vector; `eval(m)`, `smith_g1`, `G`, `pdf(wi, m)`, and
    /// `sample(wi, u)` for three u (compare/microfacet_values.py prints these).
    #[test]
    fn values_equal_mitsubas() {
        struct Case {
            kind: MicrofacetType,
            visible: bool,
            d: f32,
            g1_wi: f32,
            g1_wo: f32,
            pdf: f32,
            samples: [([f32; 3], f32); 3],
        }
        let cases = [
            Case {
                kind: MicrofacetType::Ggx,
                visible: true,
                d: 2.507_454_9,
                g1_wi: 0.973_899_8,
                g1_wo: 0.989_892_9,
                pdf: 2.809_571,
                samples: [
                    ([-0.031_104_056, 0.055_086_866, 0.997_997], 4.402_622_7),
                    ([0.508_736_3, -0.108_913_11, 0.854_005_4], 0.446_050_97),
                    ([-0.170_528_55, 0.357_519_2, 0.918_204_8], 0.259_425_55),
                ],
            },
            Case {
                kind: MicrofacetType::Ggx,
                visible: false,
                d: 2.507_454_9,
                g1_wi: 0.973_899_8,
                g1_wo: 0.989_892_9,
                pdf: 2.478_406,
                samples: [
                    ([-0.060_115_97, -0.123_345_22, 0.990_541_3], 2.674_713),
                    ([0.566_060_6, 0.274_178_1, 0.777_432_8], 0.112_904_29),
                    ([-0.065_310_34, -0.014_147_086, 0.997_764_7], 4.820_162),
                ],
            },
            Case {
                kind: MicrofacetType::Beckmann,
                visible: true,
                d: 3.409_037_3,
                g1_wi: 1.0,
                g1_wo: 1.0,
                pdf: 3.922_151_8,
                samples: [
                    ([0.183_648_06, -0.030_950_83, 0.982_504_7], 4.345_572_5),
                    ([-0.283_489_56, 0.112_210_62, 0.952_387_8], 1.237_396_2),
                    ([0.349_432_94, 0.071_875_356, 0.934_200_5], 1.697_801_5),
                ],
            },
            Case {
                kind: MicrofacetType::Beckmann,
                visible: false,
                d: 3.409_037_3,
                g1_wi: 1.0,
                g1_wo: 1.0,
                pdf: 3.369_543_8,
                samples: [
                    ([-0.054_928_843, -0.112_702_34, 0.992_109_4], 3.802_929),
                    ([0.340_852_5, 0.165_095_91, 0.925_506_8], 0.669_206_3),
                    ([-0.064_478_636, -0.013_966_928, 0.997_821_3], 5.072_990_4),
                ],
            },
        ];
        let close = |a: f32, b: f32| (a - b).abs() <= 2e-5 * b.abs().max(1e-3);
        let (wi, wo) = (local(50.0, 30.0), local(35.0, 200.0));
        let m = (wi + wo).normalize();
        let us = [Vec2::new(0.3, 0.7), Vec2::new(0.9, 0.1), Vec2::new(0.05, 0.55)];
        for c in cases {
            let d = MicrofacetDistribution::new(c.kind, 0.3, 0.2, c.visible);
            let name = format!("{:?} visible {}", c.kind, c.visible);
            assert!(close(d.eval(m), c.d), "{name}: D {} vs {}", d.eval(m), c.d);
            assert!(close(d.smith_g1(wi, m), c.g1_wi), "{name}: G1(wi) {}", d.smith_g1(wi, m));
            assert!(close(d.smith_g1(wo, m), c.g1_wo), "{name}: G1(wo) {}", d.smith_g1(wo, m));
            assert!(close(d.g(wi, wo, m), c.g1_wi * c.g1_wo), "{name}: G");
            assert!(close(d.pdf(wi, m), c.pdf), "{name}: pdf {} vs {}", d.pdf(wi, m), c.pdf);
            for (u, (m_ref, pdf_ref)) in us.iter().zip(c.samples) {
                let (m, pdf) = d.sample(wi, *u);
                let m_ref = Vec3::from_array(m_ref);
                assert!((m - m_ref).length() < 2e-5, "{name} u {u}: m {m} vs {m_ref}");
                assert!(close(pdf, pdf_ref), "{name} u {u}: pdf {pdf} vs {pdf_ref}");
            }
        }
    }

    /// Smith G₁ away from the fit's flat part, against Mitsuba 3.9.1
    /// (`smith_g1(v, z)` with α = (0.3, 0.2), v at θ 80°, φ 30°), the
    /// orientation rule, and normal incidence.
    #[test]
    fn smith_g1_at_grazing_angles_equals_mitsubas() {
        let v = local(80.0, 30.0);
        let beckmann = MicrofacetDistribution::new(MicrofacetType::Beckmann, 0.3, 0.2, true);
        let ggx = MicrofacetDistribution { kind: MicrofacetType::Ggx, ..beckmann };
        let (gb, gg) = (beckmann.smith_g1(v, Vec3::Z), ggx.smith_g1(v, Vec3::Z));
        assert!((gb - BECKMANN_G1_80).abs() < 2e-6, "{gb}");
        assert!((gg - GGX_G1_80).abs() < 2e-6, "{gg}");
        assert_eq!(ggx.smith_g1(v, -Vec3::Z), 0.0);
        assert_eq!(ggx.smith_g1(Vec3::Z, Vec3::Z), 1.0);
        assert_eq!(beckmann.smith_g1(Vec3::Z, local(10.0, 0.0)), 1.0);
    }
    const BECKMANN_G1_80: f32 = 0.896_002_77;
    const GGX_G1_80: f32 = 0.697_139_1;

    #[test]
    fn distribution_parameter_and_alpha_clamp() {
        let mut params = TestParams::default();
        assert_eq!(MicrofacetType::from_props(&params).unwrap(), MicrofacetType::Beckmann);
        params.strings.push(("distribution", "GGX"));
        assert_eq!(MicrofacetType::from_props(&params).unwrap(), MicrofacetType::Ggx);
        let params = TestParams { strings: vec![("distribution", "phong")], ..Default::default() };
        let e = MicrofacetType::from_props(&params).unwrap_err().to_string();
        assert!(e.contains("'distribution' must be one of beckmann, ggx"), "{e}");
        let d = MicrofacetDistribution::new(MicrofacetType::Ggx, 0.0, 1e-6, true);
        assert_eq!((d.alpha_u, d.alpha_v), (MIN_ALPHA, MIN_ALPHA));
        assert!(d.is_isotropic());
    }
}
