//! Lambertian reflection (Mitsuba's `diffuse`).
//!
//! f(wi, wo) = ρ/π for wi, wo both above the surface, else 0 (one-sided).
//! Sampling is cosine-weighted: pdf(wo) = cos θo/π, so eval/pdf = ρ exactly.
//!
//! Directions are in the local shading frame (z the normal); `eval` includes
//! cos θo and `pdf` is per steradian, as for every BSDF (see [`super`]).
//!
//! | Parameter     | Type                  | Default | Meaning            |
//! |---------------|-----------------------|---------|--------------------|
//! | `reflectance` | rgb / float / texture | 0.5     | albedo ρ ∈ [0, 1]  |

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::{Rgb, INV_PI};
use crate::params::PluginParams;
use crate::sampling::warp;
use crate::spectrum::Color;

use super::{BsdfModel, BsdfSample, MaterialTextures, Reflectance};

/// Lambertian BSDF with reflectance ρ (of colour type `C`: `Rgb`, or
/// [`crate::spectrum::Spectral4`] at a path's wavelengths in spectral mode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diffuse<C = Rgb> {
    /// ρ per channel.
    pub reflectance: C,
}

impl Default for Diffuse {
    /// The defaults of the parameter table.
    fn default() -> Self {
        Self { reflectance: Rgb::splat(0.5) }
    }
}

impl Diffuse {
    /// Reads the parameters of the table above; a textured `reflectance` is
    /// recorded in `textures` (its mean stands in for it here).
    pub fn from_props(params: &mut dyn PluginParams, textures: &mut MaterialTextures) -> Result<Self> {
        let reflectance = Reflectance::from_props(params, "reflectance", Self::default().reflectance)?;
        textures.diffuse = reflectance.texture();
        Ok(Self { reflectance: reflectance.value() })
    }

    /// ρ looked up in its texture, if it has one.
    #[inline]
    pub fn resolve_textures(&mut self, textures: &MaterialTextures, lookup: impl Fn(u32) -> Rgb) {
        if let Some(t) = textures.diffuse {
            self.reflectance = lookup(t);
        }
    }
}

impl<C: Color> BsdfModel<C> for Diffuse<C> {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> C {
        if wi.z > 0.0 && wo.z > 0.0 {
            self.reflectance * (INV_PI * wo.z)
        } else {
            C::ZERO
        }
    }

    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        if wi.z > 0.0 {
            warp::cosine_hemisphere_pdf(wo)
        } else {
            0.0
        }
    }

    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (C, f32) {
        (self.eval(wi, wo), self.pdf(wi, wo))
    }

    #[inline]
    fn sample(&self, wi: Vec3, _u_lobe: f32, u: Vec2) -> Option<BsdfSample<C>> {
        if wi.z <= 0.0 {
            return None;
        }
        let wo = warp::sample_cosine_hemisphere(u);
        let pdf = warp::cosine_hemisphere_pdf(wo);
        // wo.z = 0 happens on the disk's rim: a direction with zero density.
        (pdf > 0.0).then_some(BsdfSample { wo, pdf, weight: self.reflectance, delta: false, eta: 1.0 })
    }

    #[inline]
    fn albedo(&self, wi: Vec3) -> C {
        if wi.z > 0.0 {
            self.reflectance
        } else {
            C::ZERO
        }
    }
    #[inline]
    fn has_smooth_lobe(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    //! Sampling matches the pdf (chi-square) and sample weights equal eval/pdf.

    use super::super::local_direction as local;
    use super::*;
    use crate::bsdf::{Bsdf, Material};
    use crate::params::TestParams;
    use crate::stats::chi2::{chi2_test_directions, sidak};

    /// Overall false-failure rate of the chi-square tests below (Šidák
    /// corrected over them and tests/bsdf.rs's warp test, as when they
    /// shared that file).
    const ALPHA: f64 = 1e-4;
    const TESTS: usize = 4;

    #[test]
    fn samples_match_pdf_and_weight_is_eval_over_pdf() {
        let diffuse = Diffuse { reflectance: Rgb::new(0.2, 0.5, 0.9) };
        for (k, theta) in [0.0f32, 60.0].iter().enumerate() {
            let wi = local(*theta, 30.0);
            let r = chi2_test_directions(
                |u| diffuse.sample(wi, 0.5, u).map(|s| s.wo),
                |w| diffuse.pdf(wi, w) as f64,
                500_000,
                (21, 42),
                4,
                20 + k as u64,
            );
            assert!(r.p_value > sidak(ALPHA, TESTS), "θi = {theta}: {r:?}");
            for i in 0..100 {
                let u = Vec2::new((i % 10) as f32 / 10.0 + 0.03, (i / 10) as f32 / 10.0 + 0.07);
                let s = diffuse.sample(wi, 0.5, u).unwrap();
                let (f, pdf) = diffuse.eval_pdf(wi, s.wo);
                assert!((s.pdf - pdf).abs() <= 1e-6 * pdf);
                assert!((s.weight - f / pdf).abs().max_element() < 1e-5);
                assert_eq!(f, diffuse.eval(wi, s.wo));
            }
        }
    }

    /// The default, a given value, and the ambient reflectance that follows
    /// the diffuse one unless given.
    #[test]
    fn from_props_defaults_and_ambient() {
        let mut textures = MaterialTextures::default();
        let mut params = TestParams::default();
        let d = Diffuse::from_props(&mut params, &mut textures).unwrap();
        assert_eq!(d, Diffuse::default());
        let m = Material::from_props(&mut params, Bsdf::Diffuse(d), false, &mut textures).unwrap();
        assert_eq!(m.ambient, Rgb::splat(0.5));

        let mut params = TestParams {
            colors: vec![("reflectance", Rgb::new(0.1, 0.2, 0.3)), ("ambient_reflectance", Rgb::splat(0.05))],
            ..Default::default()
        };
        let d = Diffuse::from_props(&mut params, &mut textures).unwrap();
        assert_eq!(d.reflectance, Rgb::new(0.1, 0.2, 0.3));
        let m = Material::from_props(&mut params, Bsdf::Diffuse(d), true, &mut textures).unwrap();
        assert_eq!((m.ambient, m.two_sided), (Rgb::splat(0.05), true));
        assert_eq!(textures, MaterialTextures::default());
    }
}
