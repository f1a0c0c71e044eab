//! A shape's material: the closed set of BSDFs, optionally two-sided.

use glam::{Vec2, Vec3};

use crate::math::Rgb;
use crate::texture::Texture;

use super::{BsdfModel, BsdfSample, Diffuse, Phong};

/// The closed set of BSDF models (dispatch by `match`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bsdf {
    /// Lambertian.
    Diffuse(Diffuse),
    /// Modified Phong.
    Phong(Phong),
}

macro_rules! dispatch {
    ($self:expr, $b:ident => $e:expr) => {
        match $self {
            Bsdf::Diffuse($b) => $e,
            Bsdf::Phong($b) => $e,
        }
    };
}

impl BsdfModel for Bsdf {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        dispatch!(self, b => b.eval(wi, wo))
    }
    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        dispatch!(self, b => b.pdf(wi, wo))
    }
    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        dispatch!(self, b => b.eval_pdf(wi, wo))
    }
    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        dispatch!(self, b => b.sample(wi, u_lobe, u))
    }
    #[inline]
    fn albedo(&self, wi: Vec3) -> Rgb {
        dispatch!(self, b => b.albedo(wi))
    }
}

impl Bsdf {
    /// The diffuse (Lambertian) reflectance: ρ, or Phong's kd.
    pub fn diffuse_reflectance(&self) -> Rgb {
        match self {
            Bsdf::Diffuse(d) => d.reflectance,
            Bsdf::Phong(p) => p.diffuse,
        }
    }

    /// True when sampling chooses between lobes with its `u_lobe` number
    /// (Phong: diffuse or glossy); the Lambertian sampler ignores it.
    #[inline]
    pub fn chooses_lobe(&self) -> bool {
        matches!(self, Bsdf::Phong(_))
    }

    /// The specular reflectance and exponent of a glossy lobe, if any.
    pub fn specular_lobe(&self) -> Option<(Rgb, f32)> {
        match self {
            Bsdf::Diffuse(_) => None,
            Bsdf::Phong(p) => Some((p.specular, p.exponent)),
        }
    }
}

/// A BSDF as a shape wears it. With `two_sided` (Mitsuba's `twosided`), a
/// query from below the surface is mirrored to the upper hemisphere
/// (wi.z, wo.z → −wi.z, −wo.z), so both sides reflect alike.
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
}

#[inline]
fn flip_z(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

impl Material {
    /// A material whose ambient reflectance is the diffuse reflectance.
    pub fn new(bsdf: Bsdf, two_sided: bool) -> Self {
        Self { bsdf, two_sided, ambient: bsdf.diffuse_reflectance() }
    }

    #[inline]
    fn mirrored(&self, wi: Vec3) -> bool {
        self.two_sided && wi.z < 0.0
    }
}

/// The reflectances of a material that come from textures (indices into
/// the scene's textures). At a hit, [`Self::resolve`] turns the material
/// into a plain constant [`Material`] for the integrator, so BSDFs never
/// see textures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MaterialTextures {
    /// `reflectance` of `diffuse`, `diffuse_reflectance` of `phong`.
    pub diffuse: Option<u32>,
    /// `specular_reflectance` of `phong`.
    pub specular: Option<u32>,
    /// `ambient_reflectance` (by default the diffuse texture).
    pub ambient: Option<u32>,
}

impl MaterialTextures {
    /// `base` with its textured reflectances looked up at `uv`. For Phong,
    /// kd and ks are scaled per channel where kd + ks > 1, the same rule the
    /// loader applies to constants.
    #[inline]
    pub fn resolve(&self, base: &Material, uv: Vec2, textures: &[Texture]) -> Material {
        let lookup = |t: u32| textures[t as usize].eval(uv);
        let mut m = *base;
        match &mut m.bsdf {
            Bsdf::Diffuse(d) => {
                if let Some(t) = self.diffuse {
                    d.reflectance = lookup(t);
                }
            }
            Bsdf::Phong(p) => {
                if self.diffuse.is_some() || self.specular.is_some() {
                    let mut kd = self.diffuse.map_or(p.diffuse, lookup);
                    let mut ks = self.specular.map_or(p.specular, lookup);
                    let sum = kd + ks;
                    if sum.max_element() > 1.0 {
                        let scale = Rgb::ONE / sum.max(Rgb::ONE);
                        kd *= scale;
                        ks *= scale;
                    }
                    *p = Phong::new(kd, ks, p.exponent);
                }
            }
        }
        if let Some(t) = self.ambient {
            m.ambient = lookup(t);
        }
        m
    }
}

impl BsdfModel for Material {
    #[inline]
    fn eval(&self, wi: Vec3, wo: Vec3) -> Rgb {
        if self.mirrored(wi) {
            self.bsdf.eval(flip_z(wi), flip_z(wo))
        } else {
            self.bsdf.eval(wi, wo)
        }
    }
    #[inline]
    fn pdf(&self, wi: Vec3, wo: Vec3) -> f32 {
        if self.mirrored(wi) {
            self.bsdf.pdf(flip_z(wi), flip_z(wo))
        } else {
            self.bsdf.pdf(wi, wo)
        }
    }
    #[inline]
    fn eval_pdf(&self, wi: Vec3, wo: Vec3) -> (Rgb, f32) {
        if self.mirrored(wi) {
            self.bsdf.eval_pdf(flip_z(wi), flip_z(wo))
        } else {
            self.bsdf.eval_pdf(wi, wo)
        }
    }
    #[inline]
    fn sample(&self, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if self.mirrored(wi) {
            self.bsdf.sample(flip_z(wi), u_lobe, u).map(|s| BsdfSample { wo: flip_z(s.wo), ..s })
        } else {
            self.bsdf.sample(wi, u_lobe, u)
        }
    }
    #[inline]
    fn albedo(&self, wi: Vec3) -> Rgb {
        if self.mirrored(wi) {
            self.bsdf.albedo(flip_z(wi))
        } else {
            self.bsdf.albedo(wi)
        }
    }
}
