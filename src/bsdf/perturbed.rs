//! A BSDF evaluated in a perturbed shading frame: what Mitsuba's
//! [`super::normalmap`] and [`super::bumpmap`] do with their nested BSDF.
//!
//! Both build, at each hit, an orthonormal frame P = (s′, t′, n′) given in
//! the coordinates of the surface's own shading frame (Mitsuba's
//! `perturbed_frame_wrt_si`), and evaluate the nested BSDF f on the
//! directions expressed in P:
//!
//! f_P(wi, wo) = f(P⁻¹wi, P⁻¹wo) · G(n′, wo) · [cos θo · cos θ′o > 0],
//!
//! where cos θo = wo.z is the cosine in the unperturbed frame and cos θ′o =
//! (P⁻¹wo).z the one in P: a direction on opposite sides of the two frames
//! is black (Mitsuba's `active &= Frame3f::cos_theta(wo) *
//! Frame3f::cos_theta(perturbed_wo) > 0`). G is the shadowing term of
//! Estevez et al. 2019 ("A microfacet-based shadowing function to solve the
//! bump terminator problem", Mitsuba's `eval_shadow_terminator`), applied
//! when `use_shadowing_function` is set:
//!
//! α² = min(⅛ tan²θ(n′), 1),  G = 2 / (1 + √(1 + α² tan²θo)),
//!
//! with tan²θ(v) = max(1 − v_z², 0)/v_z². The pdf is the nested pdf of the
//! mapped directions (P is a rotation: solid angle is kept) on the same
//! condition, without G; sampling samples the nested BSDF at P⁻¹wi, maps
//! wo back with P and multiplies the weight by G (Mitsuba's sample; a
//! direction that fails the side condition ends the path, as its zero weight
//! does in Mitsuba). The flags (smooth or Dirac lobes, lobe choice) are the
//! nested BSDF's.

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;
use crate::math::{Frame, Rgb};
use crate::params::PluginParams;
use crate::spectrum::Color;

use super::bumpmap::BumpMap;
use super::normalmap::NormalMap;
use super::{BsdfModel, BsdfSample};

/// The perturbation a material applies to the shading frame at each hit
/// (indexed like the scene's materials).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FramePerturbation {
    /// Mitsuba's `normalmap`.
    NormalMap(NormalMap),
    /// Mitsuba's `bumpmap`.
    BumpMap(BumpMap),
}

/// The two options `normalmap` and `bumpmap` share, with Mitsuba's defaults:
///
/// | Parameter                | Type    | Default | Meaning                                |
/// |--------------------------|---------|---------|----------------------------------------|
/// | `flip_invalid_normals`   | boolean | true    | mirror normals facing away from wi     |
/// | `use_shadowing_function` | boolean | true    | Estevez et al.'s shadowing term G      |
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PerturbationOptions {
    /// `flip_invalid_normals` ([`flip_invalid`]).
    pub flip_invalid_normals: bool,
    /// `use_shadowing_function` ([`shadow_terminator`]).
    pub use_shadowing_function: bool,
}

impl Default for PerturbationOptions {
    /// Mitsuba's defaults: both on.
    fn default() -> Self {
        Self { flip_invalid_normals: true, use_shadowing_function: true }
    }
}

impl PerturbationOptions {
    /// Reads the table above.
    pub fn from_props(params: &dyn PluginParams) -> Result<Self> {
        let defaults = Self::default();
        Ok(Self {
            flip_invalid_normals: params.boolean("flip_invalid_normals", defaults.flip_invalid_normals)?,
            use_shadowing_function: params.boolean("use_shadowing_function", defaults.use_shadowing_function)?,
        })
    }

    /// The frame around the perturbed normal `n` (unit or not for a normal
    /// map: it is normalized after the flip) seen from `wi`, with tangent
    /// `s` made orthogonal to it ([`frame_around`]).
    #[inline]
    pub fn frame(&self, mut n: Vec3, wi: Vec3, normalize: bool, s: Vec3) -> PerturbedFrame {
        if self.flip_invalid_normals {
            n = flip_invalid(n, wi);
        }
        if normalize {
            n = n.normalize();
        }
        PerturbedFrame { frame: frame_around(n, s), shadowing: self.use_shadowing_function }
    }
}

/// The frame P of one hit, relative to the surface's shading frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerturbedFrame {
    /// P = (s′, t′, n′) in the unperturbed local frame.
    pub frame: Frame,
    /// Apply Estevez et al.'s shadowing term G.
    pub shadowing: bool,
}

/// tan²θ of a local direction (Mitsuba's `Frame3f::tan_theta_2`).
#[inline]
fn tan_theta_2(v: Vec3) -> f32 {
    (1.0 - v.z * v.z).max(0.0) / (v.z * v.z)
}

/// Mitsuba's `eval_shadow_terminator(n′, wo)`: G of the module docs.
#[inline]
pub fn shadow_terminator(perturbed_n: Vec3, wo: Vec3) -> f32 {
    let alpha2 = (0.125 * tan_theta_2(perturbed_n)).min(1.0);
    2.0 / (1.0 + (1.0 + alpha2 * tan_theta_2(wo)).sqrt())
}

/// Mitsuba's frame of a perturbed normal `n` (unit, in the unperturbed
/// local frame) with the tangent `s` made orthogonal to it (Gram–Schmidt):
/// s′ = normalize(s − n (n·s)), t′ = n × s′.
#[inline]
pub fn frame_around(n: Vec3, s: Vec3) -> Frame {
    let s = (s - n * n.dot(s)).normalize();
    Frame { s, t: n.cross(s), n }
}

/// Mitsuba's `flip_invalid_normals`: a perturbed normal `n` that faces away
/// from the incident direction (cos θi · (wi·n) ≤ 0) is mirrored about the
/// unperturbed normal, (−n_x, −n_y, n_z).
#[inline]
pub fn flip_invalid(n: Vec3, wi: Vec3) -> Vec3 {
    if wi.z * wi.dot(n) <= 0.0 {
        Vec3::new(-n.x, -n.y, n.z)
    } else {
        n
    }
}

impl PerturbedFrame {
    /// True when `wo` (unperturbed) and `perturbed_wo` lie on the same side
    /// of their frames.
    #[inline]
    fn same_side(wo: Vec3, perturbed_wo: Vec3) -> bool {
        wo.z * perturbed_wo.z > 0.0
    }

    /// G, or 1 without the shadowing function.
    #[inline]
    fn shadowing(&self, wo: Vec3) -> f32 {
        if self.shadowing {
            shadow_terminator(self.frame.n, wo)
        } else {
            1.0
        }
    }

    /// f_P(wi, wo)·cos θ′o and the pdf, from the nested `bsdf`.
    #[inline(never)]
    pub fn eval_pdf<C: Color>(&self, bsdf: &impl BsdfModel<C>, wi: Vec3, wo: Vec3) -> (C, f32) {
        let perturbed_wo = self.frame.to_local(wo);
        if !Self::same_side(wo, perturbed_wo) {
            return (C::ZERO, 0.0);
        }
        let (f, pdf) = bsdf.eval_pdf(self.frame.to_local(wi), perturbed_wo);
        (f * self.shadowing(wo), pdf)
    }

    /// f_P(wi, wo)·cos θ′o.
    #[inline(never)]
    pub fn eval<C: Color>(&self, bsdf: &impl BsdfModel<C>, wi: Vec3, wo: Vec3) -> C {
        let perturbed_wo = self.frame.to_local(wo);
        if !Self::same_side(wo, perturbed_wo) {
            return C::ZERO;
        }
        bsdf.eval(self.frame.to_local(wi), perturbed_wo) * self.shadowing(wo)
    }

    /// The nested pdf of the mapped directions (per steradian of `wo`).
    #[inline(never)]
    pub fn pdf<C>(&self, bsdf: &impl BsdfModel<C>, wi: Vec3, wo: Vec3) -> f32 {
        let perturbed_wo = self.frame.to_local(wo);
        if !Self::same_side(wo, perturbed_wo) {
            return 0.0;
        }
        bsdf.pdf(self.frame.to_local(wi), perturbed_wo)
    }

    /// The nested sample at P⁻¹wi, mapped back to the unperturbed frame.
    #[inline(never)]
    pub fn sample<C: Color>(&self, bsdf: &impl BsdfModel<C>, wi: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample<C>> {
        let s = bsdf.sample(self.frame.to_local(wi), u_lobe, u)?;
        let wo = self.frame.to_world(s.wo);
        if !Self::same_side(s.wo, wo) || s.weight == C::ZERO {
            return None;
        }
        Some(BsdfSample { wo, weight: s.weight * self.shadowing(wo), ..s })
    }

    /// The nested albedo at P⁻¹wi (G left out: a summary for deterministic views).
    #[inline(never)]
    pub fn albedo(&self, bsdf: &impl BsdfModel, wi: Vec3) -> Rgb {
        bsdf.albedo(self.frame.to_local(wi))
    }
}

/// For the tests of the plugins: at 200 sampled directions of `bsdf` in
/// frame `p` from `wi`, the sample's pdf is `pdf` and its weight eval/pdf.
#[cfg(test)]
pub(crate) fn assert_weight_is_eval_over_pdf(
    p: &PerturbedFrame,
    bsdf: &impl BsdfModel,
    wi: Vec3,
    rng: &mut crate::sampling::Pcg32,
) {
    for _ in 0..200 {
        let (ul, u) = (rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()));
        let Some(s) = p.sample(bsdf, wi, ul, u) else { continue };
        let (f, pdf) = p.eval_pdf(bsdf, wi, s.wo);
        assert!((s.pdf - pdf).abs() <= 1e-3 * pdf, "pdf {} vs {pdf}", s.pdf);
        assert!((s.weight - f / pdf).abs().max_element() <= 1e-3 * (f / pdf).max_element() + 1e-6);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shadow_terminator_is_one_for_the_unperturbed_normal_and_falls_at_grazing_angles() {
        let wo = Vec3::new(0.6, 0.0, 0.8);
        assert_eq!(shadow_terminator(Vec3::Z, wo), 1.0);
        let tilted = Vec3::new(0.5, 0.0, 0.75f32.sqrt());
        let g_steep = shadow_terminator(tilted, Vec3::new(0.1, 0.0, 0.99f32.sqrt()));
        let g_grazing = shadow_terminator(tilted, Vec3::new(0.99f32.sqrt(), 0.0, 0.1));
        assert!(g_grazing < g_steep && g_steep < 1.0 && g_grazing > 0.0);
        // α² = ⅛·tan²(30°) = 1/24, tan²θo = 99: G = 2/(1 + √(1 + 99/24)).
        assert!((g_grazing - 2.0 / (1.0 + (1.0f32 + 99.0 / 24.0).sqrt())).abs() < 1e-5);
    }

    #[test]
    fn frames_around_are_orthonormal_and_flips_keep_the_normal_length() {
        let n = Vec3::new(0.3, -0.2, 0.9).normalize();
        let f = frame_around(n, Vec3::X);
        assert!((f.s.length() - 1.0).abs() < 1e-6 && (f.t.length() - 1.0).abs() < 1e-6);
        assert!(f.s.dot(f.t).abs() < 1e-6 && f.s.dot(n).abs() < 1e-6 && (f.s.cross(f.t) - n).length() < 1e-6);
        // wi on the side n leans away from: flipped about z.
        let wi = Vec3::new(-0.99, 0.0, 0.1).normalize();
        assert!(wi.dot(n) < 0.0);
        let flipped = flip_invalid(n, wi);
        assert_eq!(flipped, Vec3::new(-n.x, -n.y, n.z));
        assert_eq!(flip_invalid(n, Vec3::Z), n);
    }
}
