//! A shape's material: the closed set of BSDFs, optionally two-sided (see
//! [`super::twosided`]), with its ambient reflectance and the textures of
//! its reflectances.
//!
//! A reflectance parameter is a constant or a texture ([`Reflectance`]).
//! Each BSDF's `from_props` records its textured parameters in a
//! [`MaterialTextures`]; at a hit, [`MaterialTextures::resolve`] has each
//! BSDF look its textures up (`resolve_textures`), so integrators only ever
//! see constant materials.
//!
//! An extension read from the parameters of every BSDF (the inner one of a
//! `twosided`), for the `opengl` integrator and the path tracer's ambient
//! approximation:
//!
//! | Parameter             | Type                  | Default                  | Meaning                       |
//! |-----------------------|-----------------------|--------------------------|-------------------------------|
//! | `ambient_reflectance` | rgb / float / texture | the diffuse reflectance  | OpenGL's ambient_m ∈ [0, 1]   |

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::{PluginParams, TextureSlot};
use crate::texture::{Texture, TextureHit};

use super::perturbed::PerturbedFrame;
use super::{
    BsdfModel, BsdfSample, Conductor, Dielectric, Diffuse, NullBsdf, Phong, Plastic, RoughConductor, RoughDielectric,
    RoughPlastic, ThinDielectric,
};

/// The closed set of BSDF models (dispatch by `match`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bsdf {
    /// Lambertian.
    Diffuse(Diffuse),
    /// Modified Phong.
    Phong(Phong),
    /// No interaction: rays pass straight through.
    Null(NullBsdf),
    /// Smooth dielectric interface.
    Dielectric(Dielectric),
    /// Thin dielectric slab.
    ThinDielectric(ThinDielectric),
    /// Rough dielectric interface (microfacet).
    RoughDielectric(RoughDielectric),
    /// Smooth conductor (a Dirac mirror lobe).
    Conductor(Conductor),
    /// Rough conductor (microfacet).
    RoughConductor(RoughConductor),
    /// Smooth plastic (a mirror coating over a diffuse base).
    Plastic(Plastic),
    /// Rough plastic (a microfacet coating over a diffuse base).
    RoughPlastic(RoughPlastic),
}

macro_rules! dispatch {
    ($self:expr, $b:ident => $e:expr) => {
        match $self {
            Bsdf::Diffuse($b) => $e,
            Bsdf::Phong($b) => $e,
            Bsdf::Null($b) => $e,
            Bsdf::Dielectric($b) => $e,
            Bsdf::ThinDielectric($b) => $e,
            Bsdf::RoughDielectric($b) => $e,
            Bsdf::Conductor($b) => $e,
            Bsdf::RoughConductor($b) => $e,
            Bsdf::Plastic($b) => $e,
            Bsdf::RoughPlastic($b) => $e,
        }
    };
}

impl From<Diffuse> for Bsdf {
    fn from(b: Diffuse) -> Self {
        Bsdf::Diffuse(b)
    }
}

impl From<Phong> for Bsdf {
    fn from(b: Phong) -> Self {
        Bsdf::Phong(b)
    }
}

impl From<Dielectric> for Bsdf {
    fn from(b: Dielectric) -> Self {
        Bsdf::Dielectric(b)
    }
}

impl From<ThinDielectric> for Bsdf {
    fn from(b: ThinDielectric) -> Self {
        Bsdf::ThinDielectric(b)
    }
}

impl From<RoughDielectric> for Bsdf {
    fn from(b: RoughDielectric) -> Self {
        Bsdf::RoughDielectric(b)
    }
}

impl From<Conductor> for Bsdf {
    fn from(b: Conductor) -> Self {
        Bsdf::Conductor(b)
    }
}

impl From<RoughConductor> for Bsdf {
    fn from(b: RoughConductor) -> Self {
        Bsdf::RoughConductor(b)
    }
}

impl From<Plastic> for Bsdf {
    fn from(b: Plastic) -> Self {
        Bsdf::Plastic(b)
    }
}

impl From<RoughPlastic> for Bsdf {
    fn from(b: RoughPlastic) -> Self {
        Bsdf::RoughPlastic(b)
    }
}

/// The two models of the lecture's scenes, Lambert and Phong, are matched
/// first and inline; every other model goes through one out-of-line call
/// (`Bsdf::other_*`). A scene of diffuse and Phong surfaces thus pays one
/// compare per query for the other eight models, not a jump table, and the
/// other models' code stays out of the integrators' inner loops.
macro_rules! hot_dispatch {
    ($self:expr, $b:ident => $e:expr, $other:expr) => {
        match $self {
            Bsdf::Diffuse($b) => $e,
            Bsdf::Phong($b) => $e,
            _ => $other,
        }
    };
}

impl BsdfModel for Bsdf {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        hot_dispatch!(self, b => b.eval(wi, wo), self.other_eval(wi, wo))
    }
    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        hot_dispatch!(self, b => b.pdf(wi, wo), self.other_pdf(wi, wo))
    }
    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        hot_dispatch!(self, b => b.eval_pdf(wi, wo), self.other_eval_pdf(wi, wo))
    }
    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        hot_dispatch!(self, b => b.sample(wi, u_lobe, u), self.other_sample(wi, u_lobe, u))
    }
    #[inline]
    fn albedo(&self, wi: Vec3) -> Rgb {
        dispatch!(self, b => b.albedo(wi))
    }
    #[inline]
    fn has_smooth_lobe(&self) -> bool {
        dispatch!(self, b => b.has_smooth_lobe())
    }
}

/// The out-of-line half of [`hot_dispatch`]: the models other than Diffuse
/// and Phong.
impl Bsdf {
    #[inline(never)]
    fn other_eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        dispatch!(self, b => b.eval(wi, wo))
    }
    #[inline(never)]
    fn other_pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        dispatch!(self, b => b.pdf(wi, wo))
    }
    #[inline(never)]
    fn other_eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        dispatch!(self, b => b.eval_pdf(wi, wo))
    }
    #[inline(never)]
    fn other_sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        dispatch!(self, b => b.sample(wi, u_lobe, u))
    }
}

impl Bsdf {
    /// The diffuse (Lambertian) reflectance: ρ, or Phong's kd, or the base ρ
    /// of a plastic (Mitsuba's `eval_diffuse_reflectance`); 0 for the
    /// dielectrics and conductors (no diffuse lobe: black to radiosity and OpenGL).
    pub fn diffuse_reflectance(&self) -> Rgb {
        match self {
            Bsdf::Diffuse(d) => d.reflectance,
            Bsdf::Phong(p) => p.diffuse,
            Bsdf::Null(_) => Rgb::ZERO,
            Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) | Bsdf::RoughDielectric(_) => Rgb::ZERO,
            Bsdf::Conductor(_) | Bsdf::RoughConductor(_) => Rgb::ZERO,
            Bsdf::Plastic(p) => p.diffuse,
            Bsdf::RoughPlastic(p) => p.diffuse,
        }
    }

    /// True when sampling chooses between lobes with its `u_lobe` number
    /// (Phong: diffuse or glossy; dielectrics: reflection or transmission;
    /// the plastics: coating or base); the Lambertian sampler ignores it.
    #[inline]
    pub fn chooses_lobe(&self) -> bool {
        matches!(
            self,
            Bsdf::Phong(_)
                | Bsdf::Dielectric(_)
                | Bsdf::ThinDielectric(_)
                | Bsdf::RoughDielectric(_)
                | Bsdf::Plastic(_)
                | Bsdf::RoughPlastic(_)
        )
    }

    /// True for a BSDF with a transmission lobe (the dielectrics): it answers
    /// queries from both sides itself, and Mitsuba's `twosided` refuses it
    /// unless `allow_transmission` is set.
    pub fn transmits(&self) -> bool {
        matches!(self, Bsdf::Dielectric(_) | Bsdf::ThinDielectric(_) | Bsdf::RoughDielectric(_))
    }

    /// True for a microfacet BSDF with α_u ≠ α_v (x along the shading
    /// frame's s): it needs Mitsuba's tangent frame. Isotropic BSDFs are
    /// invariant under rotations about the normal.
    pub fn is_anisotropic(&self) -> bool {
        match self {
            Bsdf::RoughConductor(r) => r.distribution.alpha_u != r.distribution.alpha_v,
            Bsdf::RoughDielectric(r) => r.distribution.alpha_u != r.distribution.alpha_v,
            _ => false,
        }
    }

    /// The specular reflectance and exponent of a glossy lobe, if any (none
    /// for Dirac lobes: a plastic's mirror, whose `opengl` view shows its
    /// base; rough models give their Phong equivalent).
    pub fn specular_lobe(&self) -> Option<(Rgb, f32)> {
        match self {
            Bsdf::Diffuse(_)
            | Bsdf::Null(_)
            | Bsdf::Dielectric(_)
            | Bsdf::ThinDielectric(_)
            | Bsdf::RoughDielectric(_)
            | Bsdf::Conductor(_)
            | Bsdf::Plastic(_) => None,
            Bsdf::Phong(p) => Some((p.specular, p.exponent)),
            Bsdf::RoughConductor(r) => Some(r.phong_equivalent()),
            Bsdf::RoughPlastic(p) => Some(p.phong_lobe()),
        }
    }
}

/// A BSDF as a shape wears it. With `two_sided` (Mitsuba's `twosided`, see
/// [`super::twosided`]), a query from below the surface is mirrored to the
/// upper hemisphere, so both sides reflect alike.
///
/// `ambient` is OpenGL's ambient reflectance ambient_m (the
/// `ambient_reflectance` parameter, default: the diffuse reflectance): the
/// fraction of the scene's ambient radiance that the surface returns, used
/// by the `opengl` integrator and by the path tracer's ambient approximation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// The model.
    pub bsdf: Bsdf,
    /// Both sides reflect.
    pub two_sided: bool,
    /// Ambient reflectance ambient_m.
    pub ambient: Rgb,
    /// `bsdf.has_smooth_lobe()` and `bsdf.chooses_lobe()`, kept at
    /// construction: properties of the model, not of its parameters (a
    /// texture lookup keeps them), asked at every path vertex.
    smooth_lobe: bool,
    chooses_lobe: bool,
    /// The shading frame of a `normalmap` or `bumpmap` at this hit (set by
    /// the scene at each hit; `None` otherwise): the BSDF is evaluated in it
    /// ([`super::perturbed`]), after the two-sided mirroring.
    pub perturbation: Option<PerturbedFrame>,
}

impl Material {
    /// A material whose ambient reflectance is the diffuse reflectance.
    pub fn new(bsdf: Bsdf, two_sided: bool) -> Self {
        Self::with_ambient(bsdf, two_sided, bsdf.diffuse_reflectance())
    }

    /// A material with ambient reflectance `ambient`.
    pub fn with_ambient(bsdf: Bsdf, two_sided: bool, ambient: Rgb) -> Self {
        Self {
            bsdf,
            two_sided,
            ambient,
            smooth_lobe: bsdf.has_smooth_lobe(),
            chooses_lobe: bsdf.chooses_lobe(),
            perturbation: None,
        }
    }

    /// True when sampling reads its `u_lobe` number ([`Bsdf::chooses_lobe`]).
    #[inline]
    pub fn chooses_lobe(&self) -> bool {
        self.chooses_lobe
    }

    /// [`BsdfModel::has_smooth_lobe`] of the model, without a dispatch.
    #[inline]
    pub(super) fn smooth_lobe(&self) -> bool {
        self.smooth_lobe
    }

    /// `bsdf`, read by its plugin's `from_props` from `params` (its textured
    /// reflectances in `textures`), with `ambient_reflectance` read from the
    /// same parameters (the table above).
    pub fn from_props(
        params: &mut dyn PluginParams,
        bsdf: Bsdf,
        two_sided: bool,
        textures: &mut MaterialTextures,
    ) -> Result<Self> {
        let ambient = match Reflectance::from_props_opt(params, "ambient_reflectance")? {
            Some(a) => {
                textures.ambient = a.texture();
                a.value()
            }
            None => {
                textures.ambient = textures.diffuse;
                bsdf.diffuse_reflectance()
            }
        };
        Ok(Self::with_ambient(bsdf, two_sided, ambient))
    }
}

/// A reflectance parameter as given: an `<rgb>`/`<float>` in [0, 1], or a
/// texture nested or referenced in its slot.
#[derive(Clone, Debug, PartialEq)]
pub enum Reflectance {
    /// A constant.
    Constant(Rgb),
    /// A texture (its values are used as they are, even outside [0, 1]).
    Texture(TextureSlot),
}

impl Reflectance {
    /// The parameter `name`, `default` when absent.
    pub fn from_props(params: &mut dyn PluginParams, name: &'static str, default: Rgb) -> Result<Self> {
        Ok(match params.texture(name)? {
            Some(slot) => Self::textured(params, name, slot),
            None => Reflectance::Constant(params.reflectance(name, default)?),
        })
    }

    /// The parameter `name`, if given.
    pub fn from_props_opt(params: &mut dyn PluginParams, name: &'static str) -> Result<Option<Self>> {
        Ok(match params.texture(name)? {
            Some(slot) => Some(Self::textured(params, name, slot)),
            None if params.has(name) => Some(Reflectance::Constant(params.reflectance(name, Rgb::ZERO)?)),
            None => None,
        })
    }

    /// A texture given as a reflectance; warns if it leaves [0, 1].
    fn textured(params: &mut dyn PluginParams, name: &str, slot: TextureSlot) -> Self {
        let (lo, hi) = (slot.min, slot.max);
        if lo.min_element() < 0.0 || hi.max_element() > 1.0 {
            params.warn_at(
                &slot.location,
                &format!(
                    "the texture for '{name}' has values outside [0, 1] (from {lo} to {hi}); they are used as they are"
                ),
            );
        }
        Reflectance::Texture(slot)
    }

    /// The texture's index, if textured.
    pub fn texture(&self) -> Option<u32> {
        match self {
            Reflectance::Constant(_) => None,
            Reflectance::Texture(t) => Some(t.index),
        }
    }

    /// The constant, or the texture's mean as its stand-in.
    pub fn value(&self) -> Rgb {
        match self {
            Reflectance::Constant(c) => *c,
            Reflectance::Texture(t) => t.mean,
        }
    }

    /// Mitsuba's scalar `mean()` of the parameter: a constant's
    /// [`crate::texture::mitsuba_color_mean`], a texture's
    /// [`TextureSlot::mitsuba_mean`].
    pub fn mitsuba_mean(&self) -> f32 {
        match self {
            Reflectance::Constant(c) => crate::texture::mitsuba_color_mean(*c),
            Reflectance::Texture(t) => t.mitsuba_mean,
        }
    }

    /// The largest value per channel.
    pub fn max(&self) -> Rgb {
        match self {
            Reflectance::Constant(c) => *c,
            Reflectance::Texture(t) => t.max,
        }
    }
}

/// The reflectances of a material that come from textures (indices into
/// the scene's textures). At a hit, [`Self::resolve`] turns the material
/// into a plain constant [`Material`] for the integrator, so BSDFs never
/// see textures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MaterialTextures {
    /// `reflectance` of `diffuse`, `diffuse_reflectance` of `phong` and
    /// the plastics.
    pub diffuse: Option<u32>,
    /// `specular_reflectance` of `phong`, the dielectrics and the plastics.
    pub specular: Option<u32>,
    /// `specular_transmittance` of the dielectrics.
    pub transmittance: Option<u32>,
    /// Roughness `alpha_u` (or `alpha`) of `roughconductor` and
    /// `roughdielectric`, a float texture.
    pub alpha_u: Option<u32>,
    /// Roughness `alpha_v` (or `alpha`) of `roughconductor` and
    /// `roughdielectric`, a float texture.
    pub alpha_v: Option<u32>,
    /// `ambient_reflectance` (by default the diffuse texture).
    pub ambient: Option<u32>,
}

impl MaterialTextures {
    /// `base` with its textured reflectances looked up at `hit`, each BSDF
    /// resolving its own.
    #[inline]
    pub fn resolve(&self, base: &Material, hit: &TextureHit, textures: &[Texture]) -> Material {
        let lookup = |t: u32| textures[t as usize].eval_at(hit);
        let lookup_1 = |t: u32| textures[t as usize].eval_1_at(hit);
        let mut m = *base;
        match &mut m.bsdf {
            Bsdf::Diffuse(d) => d.resolve_textures(self, lookup),
            Bsdf::Phong(p) => p.resolve_textures(self, lookup),
            Bsdf::Null(_) => {}
            Bsdf::Dielectric(d) => d.tints.resolve_textures(self, lookup),
            Bsdf::ThinDielectric(d) => d.tints.resolve_textures(self, lookup),
            Bsdf::RoughDielectric(d) => {
                d.tints.resolve_textures(self, lookup);
                d.distribution.resolve_textures(self, lookup_1);
            }
            Bsdf::Conductor(c) => c.resolve_textures(self, lookup),
            Bsdf::RoughConductor(r) => r.resolve_textures(self, lookup, lookup_1),
            Bsdf::Plastic(p) => p.resolve_textures(self, lookup),
            Bsdf::RoughPlastic(p) => p.resolve_textures(self, lookup),
        }
        if let Some(t) = self.ambient {
            m.ambient = lookup(t);
        }
        m
    }
}
