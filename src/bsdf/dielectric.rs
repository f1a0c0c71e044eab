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
//! | `int_ior`                | float / string        | "bk7"   | interior index (or a named material, [`super::ior`]) |
//! | `ext_ior`                | float / string        | "air"   | exterior index                        |
//! | `specular_reflectance`   | rgb / float / texture | 1.0     | R, factor on reflection (not physical) |
//! | `specular_transmittance` | rgb / float / texture | 1.0     | T, factor on refraction (not physical) |
//!
//! [`DielectricTints`] and [`relative_ior`] read the parameters shared with
//! [`super::thindielectric`] and [`super::roughdielectric`].

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::PluginParams;

use super::fresnel::{fresnel_dielectric, reflect, refract};
use super::ior::ior_from_props;
use super::{BsdfModel, BsdfSample, MaterialTextures, Reflectance};

/// The relative index η = `int_ior` / `ext_ior` (defaults "bk7" and "air"),
/// in f32 as Mitsuba's scalar variants compute it.
pub fn relative_ior(params: &dyn PluginParams) -> Result<f32> {
    let int_ior = ior_from_props(params, "int_ior", "bk7")?;
    let ext_ior = ior_from_props(params, "ext_ior", "air")?;
    Ok(int_ior / ext_ior)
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
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let eta = relative_ior(params)?;
        let tints = DielectricTints::from_props(params, textures)?;
        Ok(Self { eta, tints })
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
