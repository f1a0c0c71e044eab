//! Materials made of other materials, chosen at random at each hit:
//! Mitsuba's [`super::mask`] (a material or nothing) and
//! [`super::blendbsdf`] (one of two materials).
//!
//! A mix of materials A (`first`) and B (`second`) with weight w ∈ [0, 1]
//! (a constant or a texture looked up at the hit's uv) has the BSDF
//!
//! f = (1 − w)·f_A + w·f_B.
//!
//! penumbra estimates it by choosing B with probability w, else A, with one
//! uniform number u per hit (B when u < w), and then shading with the chosen
//! material alone, next-event estimation and BSDF sampling alike. The
//! expectation over the choice is (1 − w)·(estimate with f_A) +
//! w·(estimate with f_B), which is the estimate with f, so the image is
//! Mitsuba's in expectation; Mitsuba evaluates both materials at each hit
//! instead (the same mean; its noise differs a little). Each material keeps
//! its own textures and its own lobes (a Dirac lobe of one part stays a
//! Dirac lobe, with MIS weight 1). Mixes nest: the number is rescaled to the
//! chosen branch (u/w or (u − w)/(1 − w)) and used again.
//!
//! Where one part has a Dirac lobe (a smooth `conductor` in a `blendbsdf`),
//! Mitsuba's own estimate differs: its `blendbsdf::sample` divides by the
//! mixed "pdf" w·1 + (1 − w)·pdf₀(wo), a discrete probability plus a
//! density, which is not the mixture's sampling density. On the gallery's
//! `bsdf_blendbsdf.xml` the two renderers disagree (block z-test max |z|
//! 12.3); with a rough conductor in its place they agree (3.18 < 4.66).
//!
//! This is the lecture's translucency, (1 − α)·Z₀ + α·(…), in expectation: a
//! mask of opacity α keeps the surface with probability α and lets the ray
//! pass with probability 1 − α.
//!
//! A scene without mixes draws no number for them and does no work for them
//! (its table of mixes is empty).

use crate::diagnostic::Result;
use crate::params::PluginParams;
use crate::texture::{Texture, TextureHit};

/// The weight w of a mix: a constant, or a texture's scalar value
/// ([`Texture::eval_1`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MixWeight {
    /// A constant in [0, 1].
    Constant(f32),
    /// A texture (index into the scene's textures), clamped to [0, 1].
    Texture(u32),
}

impl MixWeight {
    /// The parameter `name`: a `<float>` in [0, 1] or a texture; `default`
    /// when absent, an error when absent without a default.
    pub fn from_props(params: &mut dyn PluginParams, name: &'static str, default: Option<f32>) -> Result<Self> {
        if let Some(slot) = params.float_texture(name)? {
            return Ok(MixWeight::Texture(slot.index));
        }
        if !params.has(name) {
            return match default {
                Some(w) => Ok(MixWeight::Constant(w)),
                None => Err(params.error(&format!("missing required parameter '{name}' (<float> or <texture>)"))),
            };
        }
        let w = params.float(name, 0.0)?;
        if !(0.0..=1.0).contains(&w) {
            return Err(params.error(&format!("'{name}' must be in [0, 1], got {w}")));
        }
        Ok(MixWeight::Constant(w as f32))
    }

    /// w at `hit`, in [0, 1] (Mitsuba clamps a mask's opacity the same way).
    #[inline]
    pub fn at(&self, hit: &TextureHit, textures: &[Texture]) -> f32 {
        match *self {
            MixWeight::Constant(w) => w,
            MixWeight::Texture(t) => textures[t as usize].eval_1_at(hit).clamp(0.0, 1.0),
        }
    }

    /// True when the weight is a texture (needs the hit's uv).
    pub fn is_textured(&self) -> bool {
        matches!(self, MixWeight::Texture(_))
    }
}

/// A mix of two materials (indices into the scene's materials).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialMix {
    /// w: the probability of `second`.
    pub weight: MixWeight,
    /// Chosen with probability 1 − w.
    pub first: u32,
    /// Chosen with probability w.
    pub second: u32,
}

impl MaterialMix {
    /// The branch `u` chooses at `hit`, and `u` rescaled to a fresh uniform
    /// number for that branch.
    #[inline]
    pub fn choose(&self, u: f32, hit: &TextureHit, textures: &[Texture]) -> (u32, f32) {
        let w = self.weight.at(hit, textures);
        if u < w {
            (self.second, (u / w).min(ONE_BELOW))
        } else {
            (self.first, ((u - w) / (1.0 - w)).clamp(0.0, ONE_BELOW))
        }
    }
}

/// The largest f32 below 1: rescaled numbers stay in [0, 1).
const ONE_BELOW: f32 = 1.0 - f32::EPSILON / 2.0;

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    /// Over a stratified set of u, B is chosen in the fraction w of cases,
    /// and the rescaled numbers of each branch are again stratified in [0, 1).
    #[test]
    fn chooses_in_proportion_and_rescales_uniformly() {
        for w in [0.0f32, 0.25, 0.7, 1.0] {
            let mix = MaterialMix { weight: MixWeight::Constant(w), first: 1, second: 2 };
            let n = 1000;
            let mut rescaled = [Vec::new(), Vec::new()];
            for i in 0..n {
                let u = (i as f32 + 0.5) / n as f32;
                let (chosen, v) = mix.choose(u, &TextureHit::at_uv(Vec2::ZERO), &[]);
                assert!((0.0..1.0).contains(&v));
                rescaled[(chosen - 1) as usize].push(v);
            }
            assert_eq!(rescaled[1].len(), (w * n as f32).round() as usize, "w = {w}");
            for branch in &rescaled {
                let k = branch.len();
                for (j, v) in branch.iter().enumerate() {
                    // The j-th of k stratified points lies in [j/k, (j+1)/k).
                    assert!(*v >= j as f32 / k as f32 - 1e-4 && *v < (j + 1) as f32 / k as f32 + 1e-4);
                }
            }
        }
    }
}
