//! Textures: reflectances that vary over a surface, as functions of its uv
//! coordinates (Mitsuba's `bitmap` and `checkerboard`), or of the mesh hit
//! (`mesh_attribute`: [`Texture::eval_at`] with a [`TextureHit`]).
//!
//! Texels are stored as linear RGB f32. A texture is evaluated only where a
//! textured material is hit (see [`crate::bsdf::MaterialTextures`]); scenes
//! without textures never compute uvs.

mod bitmap;
mod checkerboard;
mod mesh_attribute;
mod rawconstant;

pub use bitmap::{Bitmap, FilterType, WrapMode};
pub use checkerboard::Checkerboard;
pub use mesh_attribute::{MeshAttributeTexture, TextureHit};
pub use rawconstant::RawConstant;

use glam::Vec2;

use crate::diagnostic::Result;
use crate::math::Rgb;
use crate::params::PluginParams;

/// Mitsuba's `to_uv`: a 2D affine map applied to the surface uv before the
/// lookup, uv′ = A·uv + b. From a 4×4 XML `<transform>` Mitsuba keeps rows
/// and columns 0, 1 and 3 (so `translate`, `scale` and `rotate z` act on uv
/// as they do on x, y): A = [[m00, m01], [m10, m11]], b = (m03, m13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform {
    /// Row-major [[m00, m01, m03], [m10, m11, m13]].
    pub rows: [[f32; 3]; 2],
}

impl UvTransform {
    /// The identity.
    pub const IDENTITY: Self = Self { rows: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] };

    /// The `to_uv` parameter (identity when absent): rows and columns 0, 1
    /// and 3 of the 4×4 transform, as Mitsuba takes a 3×3 uv matrix from an
    /// XML `<transform>`.
    pub fn from_props(params: &dyn PluginParams) -> Result<Self> {
        Ok(match params.transform_opt("to_uv")? {
            None => Self::default(),
            Some(m) => {
                let e = |r: usize, c: usize| m.col(c)[r] as f32;
                Self { rows: [[e(0, 0), e(0, 1), e(0, 3)], [e(1, 0), e(1, 1), e(1, 3)]] }
            }
        })
    }

    /// uv′ = A·uv + b.
    #[inline]
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let [a, b] = self.rows;
        Vec2::new(a[0] * uv.x + a[1] * uv.y + a[2], b[0] * uv.x + b[1] * uv.y + b[2])
    }
}

impl Default for UvTransform {
    /// The identity.
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// A colour as a scalar: a grey value exactly, else its luminance (Mitsuba's
/// `eval_1` of a one-channel texture and of a three-channel one).
#[inline]
pub(crate) fn scalar_of(c: Rgb) -> f32 {
    if c.x == c.y && c.y == c.z {
        c.x
    } else {
        crate::math::luminance(c)
    }
}

/// Mitsuba's scalar `mean()` of a constant color in its RGB variants: the
/// channel average (a gray color, Mitsuba's uniform spectrum, is its value).
#[inline]
pub fn mitsuba_color_mean(c: Rgb) -> f32 {
    if c.x == c.y && c.y == c.z {
        c.x
    } else {
        (c.x + c.y + c.z) / 3.0
    }
}

/// The closed set of textures.
#[derive(Clone, Debug)]
pub enum Texture {
    /// An image.
    Bitmap(Bitmap),
    /// Two colors in a checker pattern.
    Checkerboard(Checkerboard),
    /// An attribute of the mesh hit.
    MeshAttribute(MeshAttributeTexture),
    /// One value, used as it is.
    RawConstant(RawConstant),
}

impl Texture {
    /// The value at surface coordinates `uv` (before `to_uv`); 0 for a
    /// `mesh_attribute`, which needs the hit ([`Self::eval_at`]).
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Rgb {
        self.eval_at(&TextureHit::at_uv(uv))
    }

    /// The value at a hit.
    #[inline]
    pub fn eval_at(&self, hit: &TextureHit) -> Rgb {
        match self {
            Texture::Bitmap(t) => t.eval(hit.uv),
            Texture::Checkerboard(t) => t.eval(hit.uv),
            Texture::MeshAttribute(t) => t.eval(hit),
            Texture::RawConstant(t) => t.value,
        }
    }

    /// As [`Self::eval_1`], at a hit.
    #[inline]
    pub fn eval_1_at(&self, hit: &TextureHit) -> f32 {
        match self {
            Texture::Bitmap(t) => scalar_of(t.eval(hit.uv)),
            Texture::Checkerboard(t) => t.eval_1(hit.uv),
            Texture::MeshAttribute(t) => t.eval_1(hit),
            Texture::RawConstant(t) => scalar_of(t.value),
        }
    }

    /// The `mesh_attribute` texture, if this is one (the loader asks the
    /// mesh it is on for the attribute).
    pub fn mesh_attribute(&self) -> Option<&MeshAttributeTexture> {
        match self {
            Texture::MeshAttribute(t) => Some(t),
            _ => None,
        }
    }

    /// The texture as a scalar at `uv`, as Mitsuba's `eval_1` gives it to
    /// scalar parameters (a mask's opacity, a blend weight, a roughness): a
    /// grey value as it is, a colour's luminance; a checkerboard swaps its
    /// colours there, as Mitsuba 3.9.1 does ([`Checkerboard::eval_1`]).
    #[inline]
    pub fn eval_1(&self, uv: Vec2) -> f32 {
        self.eval_1_at(&TextureHit::at_uv(uv))
    }

    /// The uv gradient of [`Self::eval_1`] (Mitsuba's `eval_1_grad`): a
    /// bitmap's [`Bitmap::eval_1_grad`]; 0 for a checkerboard (piecewise
    /// constant; Mitsuba has no gradient for it and the `bumpmap` loader
    /// refuses it).
    #[inline]
    pub fn eval_1_grad(&self, uv: Vec2) -> Vec2 {
        match self {
            Texture::Bitmap(t) => t.eval_1_grad(uv),
            Texture::Checkerboard(_) | Texture::RawConstant(_) | Texture::MeshAttribute(_) => Vec2::ZERO,
        }
    }

    /// Largest value of each channel anywhere (a `mesh_attribute`, whose
    /// values depend on the mesh: `scale`, as for attributes in [0, 1]).
    pub fn max_value(&self) -> Rgb {
        match self {
            Texture::Bitmap(t) => t.max_value(),
            Texture::Checkerboard(t) => t.color0.max(t.color1),
            Texture::MeshAttribute(t) => Rgb::splat(t.scale),
            Texture::RawConstant(t) => t.value,
        }
    }

    /// Smallest value of each channel anywhere (a `mesh_attribute`: 0, as
    /// for attributes in [0, 1]).
    pub fn min_value(&self) -> Rgb {
        match self {
            Texture::Bitmap(t) => t.min_value(),
            Texture::Checkerboard(t) => t.color0.min(t.color1),
            Texture::MeshAttribute(_) => Rgb::ZERO,
            Texture::RawConstant(t) => t.value,
        }
    }

    /// Mean value over the unit uv square (a stand-in where a single color is
    /// needed, e.g. a material's summary; a `mesh_attribute`: scale/2, the
    /// middle of its assumed range, as Mitsuba has no mean for it).
    pub fn mean(&self) -> Rgb {
        match self {
            Texture::Bitmap(t) => t.mean(),
            Texture::Checkerboard(t) => (t.color0 + t.color1) * 0.5,
            Texture::MeshAttribute(t) => Rgb::splat(0.5 * t.scale),
            Texture::RawConstant(t) => t.value,
        }
    }

    /// Mitsuba's scalar `Texture::mean()` in its RGB variants, which BSDFs
    /// use to choose lobes: a bitmap's mean luminance, a checkerboard's
    /// ½(mean(color0) + mean(color1)) with the mean of a color its channel
    /// average.
    pub fn mitsuba_mean(&self) -> f32 {
        match self {
            Texture::Bitmap(t) => crate::math::luminance(t.mean()),
            Texture::Checkerboard(t) => 0.5 * (mitsuba_color_mean(t.color0) + mitsuba_color_mean(t.color1)),
            Texture::MeshAttribute(t) => 0.5 * t.scale,
            Texture::RawConstant(t) => (t.value.x + t.value.y + t.value.z) / 3.0,
        }
    }
}
