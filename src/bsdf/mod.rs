//! BSDFs: a trait for the contract, a closed enum for dispatch in the inner
//! loop (no virtual calls per hit).
//!
//! # Conventions (all BSDFs)
//! Directions are unit vectors in the local shading frame: z is the shading
//! normal, cos θ of a direction is its z. `wi` points toward the previous path
//! vertex (the camera side), `wo` toward the next one (the light side).
//! [`BsdfModel::eval`] returns f(wi, wo)·cos θo — **the cosine is included**,
//! as in Mitsuba 3. [`BsdfModel::pdf`] is per steradian of `wo`.
//! [`BsdfModel::sample`] takes its random numbers from the caller and returns
//! `weight = eval(wi, wo) / pdf(wi, wo)` for the direction it chose, or, for
//! a Dirac lobe ([`BsdfSample::delta`]), the lobe's throughput divided by the
//! probability of choosing it. A BSDF that transmits (a dielectric) answers
//! queries with `wi` on either side (cos θi < 0 inside) itself; one that only
//! reflects returns 0 for `wi` and `wo` on opposite sides.
//!
//! # Plugins
//! One file per Mitsuba plugin, each with its math, its parameter table,
//! `from_props` (the one place that reads its parameters, through
//! [`crate::params::PluginParams`]), its `Default` (the one place that knows
//! its defaults), `sample`/`eval`/`pdf` and its unit tests: [`diffuse`],
//! [`phong`], [`plastic`], [`roughplastic`], [`twosided`], [`conductor`],
//! [`roughconductor`] (on the microfacet distributions of [`microfacet`]). [`normalmap`] and [`bumpmap`] evaluate
//! a nested BSDF in a perturbed shading frame ([`perturbed`]). [`material`] holds the closed [`Bsdf`] enum, the
//! [`Material`] a shape wears (with the `ambient_reflectance` extension) and
//! the textured reflectances.

/// The [`BsdfModel`] methods every BSDF of Dirac lobes only shares: `eval`
/// and `pdf` are 0 for every direction (each lobe sends light into one
/// direction, chosen with probability zero by any density), and
/// `has_smooth_lobe` is false, so next-event estimation never sees it. Used
/// inside `impl BsdfModel for …` (conductor, dielectric, thindielectric, null).
macro_rules! dirac_lobes_only {
    () => {
        #[inline]
        fn eval(&self, _wi: glam::Vec3, _wo: glam::Vec3) -> crate::math::Rgb {
            crate::math::Rgb::ZERO
        }
        #[inline]
        fn pdf(&self, _wi: glam::Vec3, _wo: glam::Vec3) -> f32 {
            0.0
        }
        #[inline]
        fn eval_pdf(&self, _wi: glam::Vec3, _wo: glam::Vec3) -> (crate::math::Rgb, f32) {
            (crate::math::Rgb::ZERO, 0.0)
        }
        #[inline]
        fn has_smooth_lobe(&self) -> bool {
            false
        }
    };
}

pub mod blendbsdf;
pub mod bumpmap;
pub mod conductor;
pub mod conductor_materials;
pub mod conductor_spectra;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod ior;
pub mod mask;
pub mod material;
pub mod microfacet;
pub mod mix;
pub mod normalmap;
pub mod null;
pub mod perturbed;
pub mod phong;
pub mod plastic;
pub mod roughconductor;
pub mod roughdielectric;
pub mod roughplastic;
pub mod thindielectric;
pub mod twosided;

pub use conductor::Conductor;
pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use material::{Bsdf, Material, MaterialTextures, Reflectance};
pub use mix::{MaterialMix, MixWeight};
pub use null::NullBsdf;
pub use perturbed::{FramePerturbation, PerturbedFrame};
pub use phong::Phong;
pub use plastic::{Plastic, PlasticCoating};
pub use roughconductor::RoughConductor;
pub use roughdielectric::RoughDielectric;
pub use roughplastic::RoughPlastic;
pub use thindielectric::ThinDielectric;
pub use twosided::{check_twosided_nesting, check_twosided_transmission};

use glam::{Vec2, Vec3};

use crate::math::Rgb;
use crate::spectrum::Color;

/// A direction chosen by a BSDF, its weight of colour type `C` (`Rgb`, or
/// [`crate::spectrum::Spectral4`] in spectral mode).
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample<C = Rgb> {
    /// The sampled direction (local frame).
    pub wo: Vec3,
    /// Its density per steradian.
    pub pdf: f32,
    /// eval(wi, wo) / pdf.
    pub weight: C,
    /// `wo` came from a Dirac lobe (a smooth mirror or refraction, a null
    /// pass-through): `pdf` is then the discrete probability of choosing
    /// that lobe, `weight` its throughput, and no other strategy can find
    /// `wo` (eval and pdf of it are 0), so MIS gives the sample weight 1.
    pub delta: bool,
    /// Relative index of refraction of the sampled event, η_t/η_i (Mitsuba's
    /// `BSDFSample3f::eta`): 1 for reflection, η entering and 1/η leaving a
    /// dielectric. The path integrator's Russian roulette divides the
    /// radiance factor 1/η² of refraction back out with it.
    pub eta: f32,
}

impl<C: Color> BsdfSample<C> {
    /// The sample of a smooth lobe that chose `wo`, from `eval_pdf(wi, wo)`:
    /// weight = f/pdf, or `None` where the density is not positive.
    #[inline]
    pub fn smooth(wo: Vec3, (f, pdf): (C, f32)) -> Option<Self> {
        (pdf > 0.0).then(|| BsdfSample { wo, pdf, weight: f / pdf, delta: false, eta: 1.0 })
    }
}

/// The contract every BSDF fulfils; see the module docs for conventions.
/// No method has a default: `sample` and `pdf` must be written as a pair.
/// `C` is the colour type of its values (`Rgb`; the models that spectral
/// mode renders also implement it for [`crate::spectrum::Spectral4`]).
pub trait BsdfModel<C = Rgb> {
    /// f(wi, wo)·cos θo.
    fn eval(&self, wi: Vec3, wo: Vec3) -> C;
    /// Density per steradian with which `sample(wi, ..)` returns `wo`.
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32;
    /// `(eval, pdf)` in one call (shares work; same values as the two calls).
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (C, f32);
    /// Samples `wo` from one number for the lobe choice and two for the direction.
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample<C>>;
    /// Directional albedo ∫ f(wi, wo) cos θo dωo, exact where known.
    fn albedo(&self, wi: Vec3) -> C;
    /// False when every lobe is a Dirac delta: next-event estimation can
    /// never reach such a BSDF (its eval is 0 everywhere), and integrators
    /// skip it, as Mitsuba does for BSDFs without the `Smooth` flag.
    fn has_smooth_lobe(&self) -> bool;
}

/// The unit vector at polar angle θ and azimuth φ (degrees) in the local
/// frame, for the BSDF tests.
#[cfg(test)]
fn local_direction(theta_deg: f32, phi_deg: f32) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}
