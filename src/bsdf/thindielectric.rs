//! Mitsuba's `thindielectric`: a thin slab of dielectric (a window pane)
//! modelled as one surface, with the inter-reflections inside the slab
//! summed in closed form.
//!
//! In the local shading frame (z the normal), with R = F(|cos θi|, η) the
//! Fresnel reflectance of one interface ([`fresnel_dielectric`]) and
//! T = 1 − R, light bounces inside the slab; the reflected part is the
//! geometric series
//!
//! R′ = R + T²R + T²R³ + … = R + T²R/(1 − R²) = 2R/(1 + R),
//!
//! and the transmitted part T′ = 1 − R′. The two faces are parallel, so the
//! light leaves the slab in its incident direction: transmission is the
//! straight pass-through wo = −wi (Mitsuba's `Null` lobe, no refraction,
//! no radiance factor, [`BsdfSample::eta`] = 1), reflection the mirror
//! direction (−x, −y, z). Sampling picks reflection when u_lobe ≤ R′
//! (probability R′), with weight `specular_reflectance`, else transmission
//! (probability T′), with weight `specular_transmittance`. Both lobes are
//! Dirac deltas: `eval` and `pdf` are 0, and both sides of the surface
//! behave alike.
//!
//! | Parameter                | Type                  | Default | Meaning                              |
//! |--------------------------|-----------------------|---------|--------------------------------------|
//! | `int_ior`                | float / string        | "bk7"   | index of the slab (or a named material, [`super::ior`]) |
//! | `ext_ior`                | float / string        | "air"   | index around it                      |
//! | `specular_reflectance`   | rgb / float / texture | 1.0     | factor on reflection (not physical)  |
//! | `specular_transmittance` | rgb / float / texture | 1.0     | factor on transmission (not physical) |

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::PluginParams;

use super::dielectric::{relative_ior, DielectricTints};
use super::fresnel::{fresnel_dielectric, reflect};
use super::{BsdfModel, BsdfSample, MaterialTextures};

/// A thin dielectric slab of relative index η.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThinDielectric {
    /// η = η_int / η_ext.
    pub eta: f32,
    /// The reflection and transmission factors.
    pub tints: DielectricTints,
}

impl Default for ThinDielectric {
    /// The defaults of the parameter table (bk7 in air).
    fn default() -> Self {
        Self { eta: 1.5046 / 1.000277, tints: DielectricTints::default() }
    }
}

impl ThinDielectric {
    /// Reads the parameters of the table above.
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let eta = relative_ior(params)?;
        let tints = DielectricTints::from_props(params, textures)?;
        Ok(Self { eta, tints })
    }

    /// R′ = 2R/(1 + R) of the slab, R the reflectance of one face at wi.
    #[inline]
    pub fn slab_reflectance(&self, cos_theta_i: f32) -> f32 {
        let r = fresnel_dielectric(cos_theta_i.abs(), self.eta).reflectance;
        r * (2.0 / (1.0 + r))
    }
}

impl BsdfModel for ThinDielectric {
    dirac_lobes_only!();

    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, _u: Vec2) -> Option<BsdfSample> {
        let r = self.slab_reflectance(wi.z);
        let sample = if u_lobe <= r {
            BsdfSample { wo: reflect(wi), pdf: r, weight: self.tints.reflectance, delta: true, eta: 1.0 }
        } else {
            BsdfSample { wo: -wi, pdf: 1.0 - r, weight: self.tints.transmittance, delta: true, eta: 1.0 }
        };
        (sample.pdf > 0.0).then_some(sample)
    }

    fn albedo(&self, wi: Vec3) -> Rgb {
        let r = self.slab_reflectance(wi.z);
        self.tints.reflectance * r + self.tints.transmittance * (1.0 - r)
    }
}

#[cfg(test)]
mod tests {
    //! R′ is the sum of the series of inner reflections, the lobe
    //! probabilities sum to 1, transmission goes straight through, both sides
    //! alike, and Mitsuba's own samples at chosen directions.

    use super::super::local_direction as local;
    use super::*;
    use crate::params::TestParams;

    fn pane() -> ThinDielectric {
        ThinDielectric { eta: 1.5, tints: DielectricTints::default() }
    }

    /// R′ against the explicit series Σ of the paths that bounce 2k times
    /// inside: R + Σ_k T²R^(2k−1), and R′ = R + T²R/(1 − R²).
    #[test]
    fn slab_reflectance_is_the_series_of_inner_reflections() {
        let b = pane();
        for theta in [0.0f32, 30.0, 60.0, 85.0, 89.5] {
            let cos = theta.to_radians().cos();
            let r = fresnel_dielectric(cos, 1.5).reflectance as f64;
            let t = 1.0 - r;
            let series: f64 = r + (1..200).map(|k| t * t * r.powi(2 * k - 1)).sum::<f64>();
            let closed = r + t * t * r / (1.0 - r * r);
            assert!((series - closed).abs() < 1e-9);
            assert!((b.slab_reflectance(cos) as f64 - closed).abs() < 1e-6, "θ {theta}");
            assert_eq!(b.slab_reflectance(-cos), b.slab_reflectance(cos), "both sides alike");
        }
        // Normal incidence of glass: R = 0.04, R′ = 0.08/1.04.
        assert!((b.slab_reflectance(1.0) - 0.08 / 1.04).abs() < 1e-6);
    }

    #[test]
    fn lobes_sum_to_one_and_transmission_goes_straight_through() {
        let b = pane();
        for theta in [0.0f32, 45.0, 80.0, 135.0, 170.0] {
            let wi = local(theta, 25.0);
            let r = b.slab_reflectance(wi.z);
            let refl = b.sample(wi, r * 0.999, Vec2::ZERO).unwrap();
            let trans = b.sample(wi, r + (1.0 - r) * 1e-3, Vec2::ZERO).unwrap();
            assert!((refl.pdf + trans.pdf - 1.0).abs() < 1e-6);
            assert_eq!((refl.wo, trans.wo), (reflect(wi), -wi));
            assert!(refl.delta && trans.delta && trans.eta == 1.0 && trans.weight == Rgb::ONE);
            assert!((b.albedo(wi) - Rgb::ONE).abs().max_element() < 1e-6, "a clear pane loses nothing");
        }
        assert!(!b.has_smooth_lobe());
        assert_eq!(b.eval(Vec3::Z, -Vec3::Z), Rgb::ZERO);
    }

    /// Mitsuba 3.9.1 (scalar_rgb, `mi.load_dict({"type": "thindielectric",
    /// "int_ior": 1.5, "ext_ior": 1.0, "specular_reflectance": 0.8,
    /// "specular_transmittance": 0.6})`, `bsdf.sample(ctx, si, u, [0, 0])`):
    /// (wi, u_lobe, wo, pdf, weight).
    #[test]
    fn samples_match_mitsuba() {
        let b = ThinDielectric {
            eta: 1.5,
            tints: DielectricTints { reflectance: Rgb::splat(0.8), transmittance: Rgb::splat(0.6) },
        };
        type MitsubaSample = ([f32; 3], f32, [f32; 3], f32, f32);
        const MITSUBA: [MitsubaSample; 5] = [
            ([0.4698463, 0.17101008, 0.8660254], 0.05, [-0.4698463, -0.17101008, 0.8660254], 0.07973448, 0.8),
            ([0.4698463, 0.17101008, 0.8660254], 0.5, [-0.4698463, -0.17101008, -0.8660254], 0.9202655, 0.6),
            ([-0.9254166, -0.3368241, 0.17364818], 0.5, [0.9254166, 0.3368241, 0.17364818], 0.55877084, 0.8),
            ([-0.9254166, -0.3368241, 0.17364818], 0.2, [0.9254166, 0.3368241, 0.17364818], 0.55877084, 0.8),
            ([0.35355338, 0.35355338, -0.8660254], 0.5, [-0.35355338, -0.35355338, 0.8660254], 0.9202655, 0.6),
        ];
        for (wi, u, wo, pdf, weight) in MITSUBA {
            let s = b.sample(Vec3::from(wi), u, Vec2::ZERO).unwrap();
            assert!((s.wo - Vec3::from(wo)).length() < 1e-6, "{wi:?}: {} vs {wo:?}", s.wo);
            assert!((s.pdf - pdf).abs() < 1e-6, "{wi:?}: {} vs {pdf}", s.pdf);
            assert!((s.weight.x - weight).abs() < 1e-6 && s.eta == 1.0);
        }
    }

    #[test]
    fn parameters_and_defaults() {
        let mut textures = MaterialTextures::default();
        let d = ThinDielectric::from_props(&mut TestParams::default(), &mut textures).unwrap();
        assert_eq!(d, ThinDielectric::default());
    }
}
