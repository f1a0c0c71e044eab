//! Mitsuba's `dielectric`: a smooth interface between two dielectrics
//! (glass, water), a Dirac reflection lobe and a Dirac refraction lobe.
//!
//! In the local shading frame (z the normal, pointing to the exterior),
//! η = η_int/η_ext. For wi with signed cos θi (negative: wi inside), the
//! Fresnel reflectance F, cos θt and η_it (η outside, 1/η inside) are
//! [`fresnel_dielectric`]'s. Sampling picks
//!
//! * reflection, wo = (−x, −y, z) of wi, when u_lobe ≤ F (probability F),
//!   with weight R (`specular_reflectance`);
//! * refraction otherwise (probability 1 − F), wo = (−η_ti·x, −η_ti·y,
//!   cos θt) on the other side (Snell: η_i sin θi = η_t sin θt), with weight
//!   T·η_ti² (`specular_transmittance`; η_ti = 1/η_it), the factor of
//!   Mitsuba's `TransportMode::Radiance`: radiance is compressed into the
//!   smaller solid angle of the denser side, L_t = (η_t/η_i)²·T·L_i.
//!   [`BsdfSample::eta`] is η_it, so the path integrator's Russian roulette
//!   can undo the factor as Mitsuba's does.
//!
//! Under total internal reflection F = 1 and every sample reflects. Both
//! lobes are Dirac deltas: `eval` and `pdf` are 0 for every direction, a
//! sample's `pdf` is the discrete probability F or 1 − F ([`BsdfSample::delta`]).
//! The weights' expectation, F·R + (1 − F)·T·η_ti², is [`BsdfModel::albedo`].
//! The surface transmits, so both sides answer (never mirrored by `twosided`).
//!
//! | Parameter                | Type                  | Default | Meaning                              |
//! |--------------------------|-----------------------|---------|--------------------------------------|
//! | `int_ior`                | float / string / spectrum | "bk7" | interior index (or a named material, [`super::ior`]; a spectrum: dispersion, below) |
//! | `ext_ior`                | float / string / spectrum | "air" | exterior index (the same forms)       |
//! | `specular_reflectance`   | rgb / float / texture | 1.0     | R, factor on reflection (not physical) |
//! | `specular_transmittance` | rgb / float / texture | 1.0     | T, factor on refraction (not physical) |
//!
//! [`DielectricTints`] and [`relative_ior`] read the parameters shared with
//! [`super::thindielectric`] and [`super::roughdielectric`].
//!
//! # Dispersion (a penumbra extension)
//!
//! Mitsuba 3.9.1's `dielectric` takes `int_ior` and `ext_ior` only as a
//! `<float>` or a material name (`lookup_ior` in
//! include/mitsuba/render/ior.h: a constant η, also in its spectral
//! variants). penumbra also takes either as a `<spectrum>` of
//! wavelength:value pairs, n(λ) with λ in nm (`value="400:1.5308, …"` or
//! `filename="….spd"`, e.g. `scenes/spectra/ior/N-BK7.spd`), which must
//! cover 360–830 nm (the wavelengths spectral mode samples) with
//! positive values; a spectrum whose values are all equal is that
//! constant. The names stay Mitsuba's constants exactly ("bk7" is
//! 1.5046). Then η(λ) = n_int(λ)/n_ext(λ) ([`DielectricIor`]):
//!
//! * **RGB mode** renders the constant η(λ_d) = n_int(λ_d)/n_ext(λ_d) at
//!   the helium d line λ_d = 587.5618 nm ([`N_D_WAVELENGTH`]), the
//!   wavelength at which glass catalogues quote n_d and the Abbe number
//!   (so Schott's N-BK7 gives 1.5168, its catalogue n_d). RGB has no
//!   wavelength to refract at; n_d is the convention for "the" index of a
//!   glass, near the peak of the eye's sensitivity (555 nm) and within
//!   0.001 of n at 555 nm for ordinary glasses.
//! * **Spectral mode** ([`DispersiveDielectric`]) gives each of a path's
//!   four wavelengths its own η(λ_i): Fresnel F_i and, for refraction, its
//!   own direction. Lane 0 is the hero λ_0 (each lane has the same
//!   marginal density). Reflection is chosen with probability F_0 and goes
//!   the same way at every wavelength, so all four lanes continue, with
//!   weights R_i·F_i/F_0. Refraction (probability 1 − F_0) goes in λ_0's
//!   direction; the other three wavelengths would go elsewhere, so they
//!   are *terminated* (pbrt-v4's `SampledWavelengths::TerminateSecondary`):
//!   weight 4·T_0·η_ti,0² in lane 0 and 0 in lanes 1–3. The film weights
//!   each lane by 1/(4 p(λ_i)) (`spectrum::tristimulus::sample_xyz`), so
//!   from then on lane 0 alone carries the estimate L(λ_0)·c̄(λ_0)/p(λ_0)
//!   of a one-wavelength path (the 4 is exact in floating point), while
//!   the radiance gathered before the refraction keeps its four lanes.
//!   A path is terminated once: later refractions weight lane 0 by
//!   T_0·η_ti,0² alone (the path's `HeroWavelengths::secondary_terminated`,
//!   which `scene::RenderColor::sample` passes in). Where all four η_i are
//!   equal the directions agree and no lane is terminated.
//!
//! **Unbiased.** For one set of four wavelengths, the hero is each of them
//! with probability 1/4 (the rotation). Lane j's reflection: with hero h it
//! is taken with probability F_h and weighted F_j/F_h, expectation F_j,
//! whatever h (F_h > 0 unless η(λ_h) = 1 exactly). Lane j's refraction: it
//! is estimated only when j is the hero (probability 1/4), then with
//! probability 1 − F_j, weight 4·T_j·η_ti,j² and film weight 1/(4 p):
//! expectation (1 − F_j)·T_j·η_ti,j²/p(λ_j)·(the radiance refracted at
//! λ_j), what the lane's 1/(4p) share of the four-lane estimate needs, by
//! induction over the path's vertices. Radiance gathered before a
//! termination keeps the weight 1/4 it had, so no later event reweights
//! it. Tested: a dispersive glass sphere in a white furnace, and a
//! dispersive scene under a narrow-band light against the same scene of
//! constant η (tests/spectral.rs).

use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::diagnostic::{Diagnostic, Result};
use crate::math::Rgb;
use crate::params::PluginParams;
use crate::spectrum::cie::{CIE_MAX, CIE_MIN};
use crate::spectrum::{SampledSpectrum, Spectral4, SpectralFunction};

use super::fresnel::{fresnel_dielectric, reflect, refract};
use super::ior::ior_from_props;
use super::{BsdfModel, BsdfSample, MaterialTextures, Reflectance};

/// The relative index η = `int_ior` / `ext_ior` (defaults "bk7" and "air"),
/// in f32 as Mitsuba's scalar variants compute it.
pub fn relative_ior(params: &dyn PluginParams) -> Result<f32> {
    let int_ior = ior_from_props(params, "int_ior", INT_IOR_DEFAULT)?;
    let ext_ior = ior_from_props(params, "ext_ior", EXT_IOR_DEFAULT)?;
    Ok(int_ior / ext_ior)
}

/// The defaults of `int_ior` and `ext_ior` (Mitsuba's).
const INT_IOR_DEFAULT: &str = "bk7";
const EXT_IOR_DEFAULT: &str = "air";

/// The helium d line, 587.5618 nm: the wavelength of a glass's catalogue
/// index n_d, at which RGB mode evaluates a dispersive index (the
/// [module documentation](self)).
pub const N_D_WAVELENGTH: f64 = 587.5618;

/// One side's index of refraction: a constant, or n(λ) (dispersion).
#[derive(Clone, Debug, PartialEq)]
pub enum Ior {
    /// The same index at every wavelength.
    Constant(f32),
    /// n(λ), λ in nm, covering [360, 830] nm with positive values.
    Dispersive(Arc<SampledSpectrum>),
}

impl Ior {
    /// The index at `wavelength` (nm), in f32.
    #[inline]
    pub fn at(&self, wavelength: f64) -> f32 {
        match self {
            Ior::Constant(v) => *v,
            Ior::Dispersive(s) => s.eval(wavelength) as f32,
        }
    }

    /// Reads `name` (`int_ior` or `ext_ior`): a `<spectrum>` of pairs is
    /// checked and kept, anything else read by [`ior_from_props`].
    fn from_props(params: &dyn PluginParams, name: &'static str, default: &'static str) -> Result<Self> {
        let Some((spectrum, location)) = params.sampled_spectrum_opt(name) else {
            return Ok(Ior::Constant(ior_from_props(params, name, default)?));
        };
        let error =
            |message: String| Diagnostic::at(location.clone(), format!("{}: '{name}' {message}", params.describe()));
        let (wavelengths, values) = (spectrum.wavelengths(), spectrum.values());
        let (first, last) = (wavelengths[0], wavelengths[wavelengths.len() - 1]);
        if first > CIE_MIN || last < CIE_MAX {
            return Err(error(format!(
                "as a spectrum must cover {CIE_MIN}-{CIE_MAX} nm (the wavelengths spectral mode samples), \
                 got {first}-{last} nm"
            )));
        }
        if let Some((w, v)) = wavelengths.iter().zip(values).find(|(_, v)| !(**v > 0.0)) {
            return Err(error(format!("must be a positive index of refraction, got {v} at {w} nm")));
        }
        Ok(if values.iter().all(|v| *v == values[0]) {
            Ior::Constant(values[0] as f32)
        } else {
            Ior::Dispersive(Arc::new(spectrum))
        })
    }
}

/// The indices `int_ior` and `ext_ior` of a `dielectric`, each constant or
/// dispersive: η(λ) = n_int(λ)/n_ext(λ) (the [module documentation](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct DielectricIor {
    /// n_int.
    pub interior: Ior,
    /// n_ext.
    pub exterior: Ior,
}

impl DielectricIor {
    /// Reads `int_ior` and `ext_ior` (defaults "bk7" and "air"; the table above).
    pub fn from_props(params: &dyn PluginParams) -> Result<Self> {
        let interior = Ior::from_props(params, "int_ior", INT_IOR_DEFAULT)?;
        let exterior = Ior::from_props(params, "ext_ior", EXT_IOR_DEFAULT)?;
        Ok(Self { interior, exterior })
    }

    /// True when η depends on the wavelength.
    pub fn is_dispersive(&self) -> bool {
        matches!(self.interior, Ior::Dispersive(_)) || matches!(self.exterior, Ior::Dispersive(_))
    }

    /// η(λ) = n_int(λ)/n_ext(λ) in f32 (for constants: `int_ior / ext_ior`
    /// as Mitsuba computes it).
    #[inline]
    pub fn relative_at(&self, wavelength: f64) -> f32 {
        self.interior.at(wavelength) / self.exterior.at(wavelength)
    }

    /// The η RGB mode renders: η(λ_d) ([`N_D_WAVELENGTH`]).
    pub fn rgb_relative(&self) -> f32 {
        self.relative_at(N_D_WAVELENGTH)
    }

    /// η at each of `wavelengths` (a path's four, nm).
    #[inline]
    pub fn relative4(&self, wavelengths: &[f64; 4]) -> Spectral4 {
        Spectral4::from_array(wavelengths.map(|l| self.relative_at(l)))
    }
}

/// The (non-physical) factors `specular_reflectance` R and
/// `specular_transmittance` T of the dielectrics, default 1; textured ones
/// are recorded in [`MaterialTextures::specular`] and
/// [`MaterialTextures::transmittance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricTints {
    /// R.
    pub reflectance: Rgb,
    /// T.
    pub transmittance: Rgb,
}

impl Default for DielectricTints {
    /// Mitsuba's default: no tint (1).
    fn default() -> Self {
        Self { reflectance: Rgb::ONE, transmittance: Rgb::ONE }
    }
}

impl DielectricTints {
    /// Reads `specular_reflectance` and `specular_transmittance`.
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let defaults = Self::default();
        let reflectance = Reflectance::from_props(params, "specular_reflectance", defaults.reflectance)?;
        let transmittance = Reflectance::from_props(params, "specular_transmittance", defaults.transmittance)?;
        textures.specular = reflectance.texture();
        textures.transmittance = transmittance.texture();
        Ok(Self { reflectance: reflectance.value(), transmittance: transmittance.value() })
    }

    /// R and T looked up in their textures, if they have any.
    #[inline]
    pub fn resolve_textures(&mut self, textures: &MaterialTextures, lookup: impl Fn(u32) -> Rgb) {
        if let Some(t) = textures.specular {
            self.reflectance = lookup(t);
        }
        if let Some(t) = textures.transmittance {
            self.transmittance = lookup(t);
        }
    }
}

/// A smooth dielectric interface of relative index η.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dielectric {
    /// η = η_int / η_ext.
    pub eta: f32,
    /// R and T.
    pub tints: DielectricTints,
}

impl Default for Dielectric {
    /// The defaults of the parameter table (bk7 in air).
    fn default() -> Self {
        Self { eta: 1.5046 / 1.000277, tints: DielectricTints::default() }
    }
}

impl Dielectric {
    /// Reads the parameters of the table above.
    /// A dispersive index ([`DielectricIor`]) gives η(λ_d), the η RGB
    /// mode renders; spectral mode reads the spectra too
    /// ([`DispersiveDielectric`]).
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let eta = DielectricIor::from_props(params)?.rgb_relative();
        let tints = DielectricTints::from_props(params, textures)?;
        Ok(Self { eta, tints })
    }
}

/// A smooth dielectric of wavelength-dependent η at a path's four
/// wavelengths (spectral mode; lane 0 the hero): the sampling and weights
/// of the [module documentation](self)'s dispersion section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DispersiveDielectric {
    /// η(λ_i).
    pub eta: Spectral4,
    /// R at λ_i.
    pub reflectance: Spectral4,
    /// T at λ_i.
    pub transmittance: Spectral4,
}

impl DispersiveDielectric {
    /// Samples reflection with probability F_0 (all lanes, weights
    /// R_i·F_i/F_0) or refraction in λ_0's direction (probability 1 − F_0,
    /// weight 4·T_0·η_ti,0² in lane 0 and the others terminated, unless all
    /// η_i are equal: then T_i·η_ti² in every lane). `terminated` is the
    /// path's [`crate::spectrum::wavelengths::HeroWavelengths::secondary_terminated`]:
    /// a path already terminated takes the factor 4 no second time (weight
    /// T_0·η_ti,0²), one that is not gets it now and `terminated` is set.
    #[inline]
    pub fn sample(&self, wi: Vec3, u_lobe: f32, terminated: &mut bool) -> Option<BsdfSample<Spectral4>> {
        let f = self.eta.to_array().map(|eta| fresnel_dielectric(wi.z, eta));
        let hero = f[0];
        let sample = if u_lobe <= hero.reflectance {
            let reflectance = Spectral4::from_array(f.map(|f| f.reflectance));
            let weight = self.reflectance * reflectance / hero.reflectance;
            BsdfSample { wo: reflect(wi), pdf: hero.reflectance, weight, delta: true, eta: 1.0 }
        } else {
            let factor = hero.eta_ti * hero.eta_ti;
            let weight = if self.eta == Spectral4::splat(self.eta.x) {
                self.transmittance * factor
            } else if *terminated {
                Spectral4::new(self.transmittance.x * factor, 0.0, 0.0, 0.0)
            } else {
                *terminated = 1.0 - hero.reflectance > 0.0;
                Spectral4::new(4.0 * self.transmittance.x * factor, 0.0, 0.0, 0.0)
            };
            BsdfSample {
                wo: refract(wi, hero.cos_theta_t, hero.eta_ti),
                pdf: 1.0 - hero.reflectance,
                weight,
                delta: true,
                eta: hero.eta_it,
            }
        };
        (sample.pdf > 0.0).then_some(sample)
    }
}

impl BsdfModel for Dielectric {
    dirac_lobes_only!();

    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, _u: Vec2) -> Option<BsdfSample> {
        let f = fresnel_dielectric(wi.z, self.eta);
        let sample = if u_lobe <= f.reflectance {
            BsdfSample { wo: reflect(wi), pdf: f.reflectance, weight: self.tints.reflectance, delta: true, eta: 1.0 }
        } else {
            BsdfSample {
                wo: refract(wi, f.cos_theta_t, f.eta_ti),
                pdf: 1.0 - f.reflectance,
                weight: self.tints.transmittance * (f.eta_ti * f.eta_ti),
                delta: true,
                eta: f.eta_it,
            }
        };
        // Only u_lobe = 0 with F = 0 (index matched) picks a lobe of probability 0.
        (sample.pdf > 0.0).then_some(sample)
    }

    fn albedo(&self, wi: Vec3) -> Rgb {
        let f = fresnel_dielectric(wi.z, self.eta);
        self.tints.reflectance * f.reflectance
            + self.tints.transmittance * ((1.0 - f.reflectance) * f.eta_ti * f.eta_ti)
    }
}

#[cfg(test)]
mod tests {
    //! Lobe probabilities sum to 1 and follow F, Snell's law and total
    //! internal reflection, the η² radiance factor and its inverse on the way
    //! out, and Mitsuba's own samples at chosen directions.

    use super::super::local_direction as local;
    use super::*;
    use crate::params::TestParams;

    fn glass() -> Dielectric {
        Dielectric { eta: 1.5, tints: DielectricTints::default() }
    }

    /// P(reflect) + P(refract) = 1: u_lobe just below and above F picks the
    /// two lobes with pdfs F and 1 − F; the weights are R and T·η_ti².
    #[test]
    fn lobe_probabilities_sum_to_one_and_follow_fresnel() {
        let b = glass();
        for theta in [0.0f32, 30.0, 60.0, 85.0, 100.0, 130.0, 180.0] {
            let wi = local(theta, 40.0);
            let f = fresnel_dielectric(wi.z, 1.5);
            let r = b.sample(wi, f.reflectance * 0.999, Vec2::ZERO).unwrap();
            let t = b.sample(wi, f.reflectance + (1.0 - f.reflectance) * 0.001 + 1e-7, Vec2::ZERO);
            assert!(r.delta && r.eta == 1.0 && r.weight == Rgb::ONE);
            assert_eq!(r.wo, reflect(wi));
            match t {
                Some(t) => {
                    assert!((r.pdf + t.pdf - 1.0).abs() < 1e-6, "θ {theta}: {} + {}", r.pdf, t.pdf);
                    assert!(t.delta && t.wo.z * wi.z < 0.0);
                    let expected = if wi.z > 0.0 { 1.0 / (1.5 * 1.5) } else { 1.5 * 1.5 };
                    assert!((t.weight.x - expected).abs() < 1e-6 && (t.eta - f.eta_it).abs() == 0.0);
                }
                None => assert_eq!(r.pdf, 1.0, "θ {theta}: only total internal reflection refuses to refract"),
            }
        }
    }

    /// Snell's law from both sides, and total internal reflection past the
    /// critical angle arcsin(1/η) from inside: every u_lobe reflects.
    #[test]
    fn snell_and_total_internal_reflection() {
        let b = glass();
        for theta in [10.0f32, 40.0, 80.0, 160.0, 140.0] {
            let wi = local(theta, 70.0);
            let s = b.sample(wi, 0.9999, Vec2::ZERO).unwrap();
            assert!(s.wo.z * wi.z < 0.0, "θ {theta} refracts");
            let (sin_i, sin_t) = ((1.0 - wi.z * wi.z).sqrt(), (1.0 - s.wo.z * s.wo.z).sqrt());
            let (eta_i, eta_t) = if wi.z > 0.0 { (1.0, 1.5) } else { (1.5, 1.0) };
            assert!((eta_i * sin_i - eta_t * sin_t).abs() < 1e-5, "θ {theta}");
            // In the plane of incidence, on the far side of the normal.
            assert!(s.wo.truncate().dot(wi.truncate()) <= 0.0);
            assert!((s.wo.length() - 1.0).abs() < 1e-6);
        }
        let critical = (1.0f32 / 1.5).asin().to_degrees();
        for theta in [180.0 - critical - 0.5, 120.0, 95.0] {
            let wi = local(theta, 10.0);
            for u in [0.0f32, 0.5, 0.999_999] {
                let s = b.sample(wi, u, Vec2::ZERO).unwrap();
                assert_eq!((s.wo, s.pdf, s.eta), (reflect(wi), 1.0, 1.0), "θ {theta}");
            }
        }
        assert!(b.sample(local(180.0 - critical + 0.5, 10.0), 0.9999, Vec2::ZERO).unwrap().wo.z > 0.0);
    }

    /// Entering and leaving multiply to 1: the radiance factor 1/η² going in
    /// times η² going out, and the etas η·(1/η).
    #[test]
    fn radiance_factor_cancels_through_a_slab() {
        let b = glass();
        let wi = local(35.0, 0.0);
        let inside = b.sample(wi, 0.9999, Vec2::ZERO).unwrap();
        // The far face of a slab: its outward normal is −z, so a direction
        // (x, y, z) of the world is (x, y, −z) in its frame, and the way back
        // to the previous vertex, −wo, is (−x, −y, z): below its surface.
        let flip = |v: Vec3| Vec3::new(v.x, v.y, -v.z);
        let at_far_face = flip(-inside.wo);
        assert!(at_far_face.z < 0.0);
        let out = b.sample(at_far_face, 0.9999, Vec2::ZERO).unwrap();
        assert!((inside.weight.x * out.weight.x - 1.0).abs() < 1e-6);
        assert!((inside.eta * out.eta - 1.0).abs() < 1e-6);
        assert!((flip(out.wo) + wi).length() < 1e-5, "a slab passes the ray on parallel");
        assert_eq!(b.eval(wi, -wi), Rgb::ZERO);
        assert_eq!(b.pdf(wi, reflect(wi)), 0.0);
        assert!(!b.has_smooth_lobe());
    }

    /// Mitsuba 3.9.1 (scalar_rgb, `mi.load_dict({"type": "dielectric",
    /// "int_ior": 1.5, "ext_ior": 1.0, "specular_reflectance": 0.8,
    /// "specular_transmittance": 0.6})`, `bsdf.sample(ctx, si, 0.5, [0, 0])`):
    /// (wi θ, φ) → (wo, pdf, weight, eta).
    #[test]
    fn samples_match_mitsuba() {
        let b = Dielectric {
            eta: 1.5,
            tints: DielectricTints { reflectance: Rgb::splat(0.8), transmittance: Rgb::splat(0.6) },
        };
        for (wi, u, wo, pdf, weight, eta) in MITSUBA_SAMPLES {
            let s = b.sample(Vec3::from(wi), u, Vec2::ZERO).unwrap();
            assert!((s.wo - Vec3::from(wo)).length() < 1e-6, "{wi:?}: {} vs {wo:?}", s.wo);
            assert!((s.pdf - pdf).abs() < 1e-6, "{wi:?}: {} vs {pdf}", s.pdf);
            assert!((s.weight.x - weight).abs() < 1e-6, "{wi:?}: {} vs {weight}", s.weight.x);
            assert!((s.eta - eta).abs() < 1e-6, "{wi:?}: {} vs {eta}", s.eta);
        }
    }

    /// (wi, u_lobe, wo, pdf, weight, eta) from Mitsuba 3.9.1 (see above).
    type MitsubaSample = ([f32; 3], f32, [f32; 3], f32, f32, f32);
    const MITSUBA_SAMPLES: [MitsubaSample; 7] = [
        ([0.4698463, 0.17101008, 0.8660254], 0.5, [-0.31323087, -0.11400672, -0.94280905], 0.9584774, 0.2666667, 1.5),
        ([0.4698463, 0.17101008, 0.8660254], 0.01, [-0.4698463, -0.17101008, 0.8660254], 0.041522633, 0.8, 1.0),
        ([-0.88302225, -0.32139382, 0.34202015], 0.5, [0.5886815, 0.21426255, -0.77945215], 0.82895744, 0.2666667, 1.5),
        ([0.35355338, 0.35355338, -0.8660254], 0.5, [-0.53033006, -0.53033006, 0.6614378], 0.94480985, 1.35, 0.6666667),
        ([0.35355338, 0.35355338, -0.8660254], 0.02, [-0.35355338, -0.35355338, -0.8660254], 0.055190165, 0.8, 1.0),
        ([0.7544065, 0.13302222, -0.64278764], 0.5, [-0.7544065, -0.13302222, -0.64278764], 1.0, 0.8, 1.0),
        ([0.0, 0.0, 1.0], 0.9, [-0.0, -0.0, -1.0], 0.96, 0.2666667, 1.5),
    ];

    /// SF11's n(λ) as a spectrum (a few nodes of scenes/spectra/ior/SF11.spd).
    fn sf11() -> SampledSpectrum {
        SampledSpectrum::new(
            vec![350.0, 400.0, 450.0, 500.0, 550.0, 587.5618, 600.0, 650.0, 700.0, 850.0],
            vec![1.8793, 1.84542, 1.82225, 1.80645, 1.79547, 1.78472, 1.78185, 1.77578, 1.77175, 1.76383],
        )
        .unwrap()
    }

    fn dispersive(eta: [f32; 4]) -> DispersiveDielectric {
        DispersiveDielectric {
            eta: Spectral4::from_array(eta),
            reflectance: Spectral4::splat(0.9),
            transmittance: Spectral4::new(0.8, 0.7, 0.6, 0.5),
        }
    }

    /// Refraction with a dispersive η obeys Snell's law with the hero's
    /// η(λ_0), from both sides, for each wavelength as the hero; the other
    /// three lanes are terminated (0) and the hero's weight is 4·T·η_ti²,
    /// with probability 1 − F(η_0).
    #[test]
    fn dispersive_refraction_obeys_snell_per_wavelength() {
        let n = sf11();
        let etas: Vec<f32> = [400.0, 500.0, 600.0, 700.0].iter().map(|l| n.eval(*l) as f32).collect();
        for hero in 0..4 {
            let eta: [f32; 4] = std::array::from_fn(|i| etas[(hero + i) % 4]);
            let b = dispersive(eta);
            for theta in [10.0f32, 40.0, 75.0, 150.0, 170.0] {
                let wi = local(theta, 30.0);
                let f = fresnel_dielectric(wi.z, eta[0]);
                let mut terminated = false;
                let s = b.sample(wi, 0.9999, &mut terminated).unwrap();
                assert!(terminated, "the refraction terminates the secondary wavelengths");
                // A path terminated before takes the factor 4 no second time.
                let again = b.sample(wi, 0.9999, &mut terminated).unwrap();
                assert_eq!(again.weight, Spectral4::new(0.8 * (f.eta_ti * f.eta_ti), 0.0, 0.0, 0.0));
                assert!(s.delta && s.wo.z * wi.z < 0.0, "θ {theta} refracts");
                let (sin_i, sin_t) = ((1.0 - wi.z * wi.z).sqrt(), (1.0 - s.wo.z * s.wo.z).sqrt());
                let (eta_i, eta_t) = if wi.z > 0.0 { (1.0, eta[0]) } else { (eta[0], 1.0) };
                assert!((eta_i * sin_i - eta_t * sin_t).abs() < 1e-5, "hero {hero} θ {theta}");
                assert!((s.pdf - (1.0 - f.reflectance)).abs() < 1e-7);
                let expected = 4.0 * 0.8 * (f.eta_ti * f.eta_ti);
                assert_eq!(s.weight, Spectral4::new(expected, 0.0, 0.0, 0.0), "hero {hero} θ {theta}");
                assert_eq!(s.eta, f.eta_it);
                // Another η refracts elsewhere: the termination is needed.
                let other =
                    refract(wi, fresnel_dielectric(wi.z, eta[1]).cos_theta_t, fresnel_dielectric(wi.z, eta[1]).eta_ti);
                assert!((other - s.wo).length() > 1e-4, "θ {theta}");
            }
        }
    }

    /// Reflection goes the same way at every wavelength: all four lanes
    /// continue, with weights R·F_i/F_0 and probability F_0; where all η
    /// are equal, refraction keeps the four lanes too (T_i·η_ti²).
    #[test]
    fn reflection_and_equal_indices_keep_every_wavelength() {
        let eta = [1.85f32, 1.80, 1.78, 1.77];
        let b = dispersive(eta);
        for theta in [20.0f32, 60.0, 89.0, 160.0] {
            let wi = local(theta, 10.0);
            let f = eta.map(|e| fresnel_dielectric(wi.z, e).reflectance);
            let mut terminated = false;
            let s = b.sample(wi, f[0] * 0.5, &mut terminated).unwrap();
            assert!(!terminated);
            assert_eq!((s.wo, s.pdf, s.eta), (reflect(wi), f[0], 1.0));
            for i in 0..4 {
                assert!((s.weight[i] - 0.9 * f[i] / f[0]).abs() < 1e-6, "θ {theta} lane {i}");
            }
        }
        let flat = dispersive([1.5; 4]);
        let wi = local(30.0, 0.0);
        let s = flat.sample(wi, 0.9999, &mut false).unwrap();
        let eta_ti = 1.0f32 / 1.5;
        assert_eq!(s.weight, flat.transmittance * (eta_ti * eta_ti));
        // Past the hero's critical angle every sample reflects.
        let inside = local(180.0 - 40.0, 0.0);
        assert!(fresnel_dielectric(inside.z, eta[0]).reflectance == 1.0);
        assert_eq!(b.sample(inside, 0.999_999, &mut false).unwrap().wo, reflect(inside));
    }

    /// A spectral `int_ior`: RGB mode's η is n(587.5618 nm) (SF11's n_d,
    /// 1.78472); a spectrum of equal values is that constant; names keep
    /// Mitsuba's constants; η ≤ 0 and a spectrum not covering 360–830 nm
    /// are errors.
    #[test]
    fn spectral_indices_are_read_and_checked() {
        let mut params = TestParams::default();
        params.spectra.push(("int_ior", sf11()));
        params.strings.push(("ext_ior", "vacuum"));
        let ior = DielectricIor::from_props(&params).unwrap();
        assert!(ior.is_dispersive());
        assert_eq!(ior.rgb_relative(), 1.78472);
        let d = Dielectric::from_props(&mut params, &mut MaterialTextures::default()).unwrap();
        assert_eq!(d.eta, 1.78472);
        assert_eq!(ior.relative4(&[400.0, 550.0, 700.0, 850.0]), Spectral4::new(1.84542, 1.79547, 1.77175, 1.76383));

        let mut flat = TestParams::default();
        flat.spectra.push(("int_ior", SampledSpectrum::new(vec![300.0, 900.0], vec![1.4, 1.4]).unwrap()));
        let ior = DielectricIor::from_props(&flat).unwrap();
        assert_eq!(ior, DielectricIor { interior: Ior::Constant(1.4), exterior: Ior::Constant(1.000277) });

        let named = DielectricIor::from_props(&TestParams::default()).unwrap();
        assert_eq!(named.interior, Ior::Constant(1.5046), "bk7 stays Mitsuba's constant");
        assert_eq!(named.rgb_relative(), 1.5046f32 / 1.000277);

        for (spectrum, needle) in [
            (SampledSpectrum::new(vec![360.0, 600.0, 830.0], vec![1.5, -0.1, 1.5]).unwrap(), "positive"),
            (SampledSpectrum::new(vec![400.0, 830.0], vec![1.5, 1.4]).unwrap(), "must cover 360-830 nm"),
        ] {
            let mut bad = TestParams::default();
            bad.spectra.push(("ext_ior", spectrum));
            let e = DielectricIor::from_props(&bad).unwrap_err().to_string();
            assert!(e.contains("'ext_ior'") && e.contains(needle), "{e}");
        }
    }

    #[test]
    fn parameters_and_defaults() {
        let mut textures = MaterialTextures::default();
        let d = Dielectric::from_props(&mut TestParams::default(), &mut textures).unwrap();
        assert_eq!(d, Dielectric::default());
        let mut params = TestParams::default();
        params.strings.push(("int_ior", "water"));
        params.floats.push(("ext_ior", 1.0));
        let w = Dielectric::from_props(&mut params, &mut textures).unwrap();
        assert_eq!(w.eta, 1.333);
    }
}
