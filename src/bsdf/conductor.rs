//! Mitsuba 3's smooth conductor (`conductor`, src/bsdfs/conductor.cpp): a
//! perfect metal mirror whose reflectance is the conductor Fresnel term of
//! a complex index of refraction η + iκ per channel.
//!
//! In the local shading frame, for cos θi > 0 the only reflected direction
//! is the mirror direction R(wi) = (−wi.x, −wi.y, wi.z), with throughput
//!
//! f(wi, wo)·cos θo = specular_reflectance · F_cond(cos θi; η, κ) · δ(wo − R(wi)),
//!
//! F_cond from [`super::fresnel::fresnel_conductor`]. The lobe is a Dirac
//! delta: `eval` and `pdf` are 0 everywhere, `sample` returns R(wi) with
//! `pdf` = 1 (the probability of the only lobe) and `delta` set, and
//! [`BsdfModel::has_smooth_lobe`] is false. One-sided: black from below
//! (cos θi ≤ 0), unless wrapped in `twosided`.
//!
//! | Parameter              | Type                  | Default | Meaning                                           |
//! |------------------------|-----------------------|---------|---------------------------------------------------|
//! | `material`             | string                | `none`  | a named metal (below); `none`: η = 0, κ = 1       |
//! | `eta`                  | rgb / float           | 0       | η, real part of the index (instead of `material`) |
//! | `k`                    | rgb / float           | 1       | κ, imaginary part (instead of `material`)         |
//! | `specular_reflectance` | rgb / float / texture | 1       | factor on the reflection (not physical)           |
//!
//! `material` names the measured data of Mitsuba 3.9.1's data/ior, as its
//! RGB variants see them ([`CONDUCTOR_MATERIALS`]: "Au", "Ag", "Al", "Cu",
//! "Cr", "a-C", …; case-sensitive, as Mitsuba's file names); `eta`/`k` and a
//! `material` other than `none` exclude each other, as in Mitsuba. The
//! default, η = 0 and κ = 1, reflects everything at every angle
//! (F_cond = 1): Mitsuba's "100% reflecting mirror". Where Mitsuba accepts
//! a spectrum or texture for `eta` and `k`, penumbra accepts a constant
//! (rgb, float or uniform spectrum).

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::PluginParams;

use super::conductor_materials::CONDUCTOR_MATERIALS;
use super::fresnel::{fresnel_conductor, reflect};
use super::{BsdfModel, BsdfSample, MaterialTextures, Reflectance};

/// A smooth conductor: Fresnel-weighted mirror reflection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conductor {
    /// η, per channel.
    pub eta: Rgb,
    /// κ, per channel.
    pub k: Rgb,
    /// `specular_reflectance`.
    pub specular: Rgb,
}

impl Default for Conductor {
    /// Mitsuba's defaults: the perfect mirror of `material = none`.
    fn default() -> Self {
        Self { eta: Rgb::ZERO, k: Rgb::ONE, specular: Rgb::ONE }
    }
}

/// The complex index (η, κ) of a conductor plugin from `material` or
/// `eta`/`k` (the parameter table of [`Conductor`]; `roughconductor` reads
/// the same): `eta` given or `material` = "none" → `eta` (default 0) and `k`
/// (default 1), and then a `material` other than "none" is an error;
/// otherwise the named entry of [`CONDUCTOR_MATERIALS`], and an unknown
/// name is an error listing the valid ones.
pub fn complex_ior_from_props(params: &dyn PluginParams) -> Result<(Rgb, Rgb)> {
    let material = params.string("material", "none")?;
    if params.has("eta") || material == "none" {
        let eta = params.unbounded_color_opt("eta")?.unwrap_or(Rgb::ZERO);
        let k = params.unbounded_color_opt("k")?.unwrap_or(Rgb::ONE);
        if material != "none" {
            return Err(params.error("should specify either (eta, k) or material, not both"));
        }
        return Ok((eta, k));
    }
    match CONDUCTOR_MATERIALS.iter().find(|(name, _, _)| *name == material) {
        Some(&(_, eta, k)) => Ok((eta, k)),
        None => {
            let names: Vec<&str> = CONDUCTOR_MATERIALS.iter().map(|(name, _, _)| *name).collect();
            Err(params.error(&format!(
                "unknown conductor material '{material}'; valid names (case-sensitive): none, {}",
                names.join(", ")
            )))
        }
    }
}

impl Conductor {
    /// Reads the parameters (table above); a textured
    /// `specular_reflectance` is recorded in `textures.specular`.
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let defaults = Self::default();
        let specular = Reflectance::from_props(params, "specular_reflectance", defaults.specular)?;
        textures.specular = specular.texture();
        let (eta, k) = complex_ior_from_props(params)?;
        Ok(Self { eta, k, specular: specular.value() })
    }

    /// `specular_reflectance` looked up in its texture, if it has one.
    #[inline]
    pub fn resolve_textures(&mut self, textures: &MaterialTextures, lookup: impl Fn(u32) -> Rgb) {
        if let Some(t) = textures.specular {
            self.specular = lookup(t);
        }
    }

    /// The mirror's reflectance at incidence cos θi: specular · F_cond.
    #[inline]
    fn reflectance(&self, cos_theta_i: f32) -> Rgb {
        self.specular * fresnel_conductor(cos_theta_i, self.eta, self.k)
    }
}

impl BsdfModel for Conductor {
    dirac_lobes_only!();

    #[inline]
    fn sample(&self, wi: Vec3, _u_lobe: f32, _u: Vec2) -> Option<BsdfSample> {
        if wi.z <= 0.0 {
            return None;
        }
        Some(BsdfSample { wo: reflect(wi), pdf: 1.0, weight: self.reflectance(wi.z), delta: true, eta: 1.0 })
    }
    fn albedo(&self, wi: Vec3) -> Rgb {
        if wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        self.reflectance(wi.z)
    }
}

#[cfg(test)]
mod tests {
    //! The mirror direction with Fresnel weight, Mitsuba's values for named
    //! materials, the perfect mirror default, and the parameter rules.

    use super::super::local_direction as local;
    use super::*;
    use crate::params::TestParams;

    fn conductor(params: &mut TestParams) -> Result<Conductor> {
        Conductor::from_props(params, &mut MaterialTextures::default())
    }

    /// The default is a perfect mirror (weight 1 at every angle, a white
    /// furnace returns exactly what it receives); nothing is seen from below
    /// and eval/pdf are 0.
    #[test]
    fn default_is_a_perfect_mirror() {
        let c = conductor(&mut TestParams::default()).unwrap();
        assert_eq!(c, Conductor::default());
        for theta in [0.0, 30.0, 60.0, 89.0] {
            let wi = local(theta, 40.0);
            let s = c.sample(wi, 0.3, Vec2::new(0.2, 0.9)).unwrap();
            assert!(s.delta && s.pdf == 1.0 && (s.wo - reflect(wi)).length() < 1e-7);
            assert!((s.weight - Rgb::ONE).abs().max_element() < 1e-6, "{theta}: {}", s.weight);
            assert_eq!(c.eval(wi, s.wo), Rgb::ZERO);
            assert_eq!(c.pdf(wi, s.wo), 0.0);
            assert!((c.albedo(wi) - Rgb::ONE).abs().max_element() < 1e-6);
        }
        assert!(c.sample(local(100.0, 0.0), 0.5, Vec2::splat(0.5)).is_none());
        assert!(!c.has_smooth_lobe());
    }

    /// Mitsuba 3.9.1, scalar_rgb: `{'type': 'conductor', 'material': 'Au'}`
    /// and `{'type': 'conductor', 'eta': 1.5, 'k': 2.0, 'specular_reflectance': 0.5}`
    /// sampled at wi = (θ 0°), (θ 60°, φ 30°): the sample weights.
    #[test]
    fn weights_equal_mitsubas() {
        let mut gold = TestParams { strings: vec![("material", "Au")], ..Default::default() };
        let gold = conductor(&mut gold).unwrap();
        let mut custom = TestParams {
            colors: vec![("eta", Rgb::splat(1.5)), ("k", Rgb::splat(2.0)), ("specular_reflectance", Rgb::splat(0.5))],
            ..Default::default()
        };
        let custom = conductor(&mut custom).unwrap();
        let cases = [
            (gold, 0.0, Rgb::new(0.966_679_3, 0.802_009_94, 0.324_121_48)),
            (gold, 60.0, Rgb::new(0.962_210_4, 0.804_370_8, 0.371_175_17)),
            (custom, 0.0, Rgb::splat(0.207_317_07)),
            (custom, 60.0, Rgb::splat(0.220_071_97)),
        ];
        for (c, theta, want) in cases {
            let s = c.sample(local(theta, 30.0), 0.5, Vec2::splat(0.5)).unwrap();
            assert!((s.weight - want).abs().max_element() < 2e-6, "θ {theta}: {} vs {want}", s.weight);
        }
    }

    #[test]
    fn material_and_eta_rules() {
        let e = conductor(&mut TestParams { strings: vec![("material", "unobtainium")], ..Default::default() })
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown conductor material 'unobtainium'") && e.contains("none, Ag, Al, AlAs"), "{e}");
        assert!(e.contains("Au") && e.contains("a-C") && e.contains("Cu"), "{e}");
        // Case-sensitive, as Mitsuba's file names.
        assert!(conductor(&mut TestParams { strings: vec![("material", "au")], ..Default::default() }).is_err());
        let mut both = TestParams {
            strings: vec![("material", "Au")],
            colors: vec![("eta", Rgb::splat(0.2))],
            ..Default::default()
        };
        let e = conductor(&mut both).unwrap_err().to_string();
        assert!(e.contains("either (eta, k) or material, not both"), "{e}");
        let mut only_k = TestParams { colors: vec![("k", Rgb::splat(3.0))], ..Default::default() };
        let c = conductor(&mut only_k).unwrap();
        assert_eq!((c.eta, c.k), (Rgb::ZERO, Rgb::splat(3.0)));
        let mut none = TestParams { strings: vec![("material", "none")], ..Default::default() };
        assert_eq!(conductor(&mut none).unwrap(), Conductor::default());
    }
}
