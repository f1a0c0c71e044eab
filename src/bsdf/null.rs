//! Mitsuba's `null` BSDF: the surface does not interact with light. A ray
//! that meets it continues in the same direction, unchanged:
//!
//! f(wi, wo) = δ(wo + wi),
//!
//! a Dirac lobe of transmission (sampled with probability 1, throughput 1,
//! [`BsdfSample::delta`]); eval and pdf are 0 for every direction, so
//! next-event estimation never sees it. As in Mitsuba's `path` integrator,
//! the pass-through counts as a path vertex (it uses one unit of
//! `max_depth`) and a null surface still blocks shadow rays: light behind it
//! is found by BSDF sampling alone, with MIS weight 1.
//!
//! No parameters. Used on its own (e.g. an emitter's invisible proxy) and as
//! the transparent part of [`super::mask`].

use glam::{Vec2, Vec3};

use crate::math::Rgb;

use super::{BsdfModel, BsdfSample};

/// The null BSDF (no parameters).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NullBsdf;

impl BsdfModel for NullBsdf {
    dirac_lobes_only!();

    /// wo = −wi with probability 1 and throughput 1.
    #[inline]
    fn sample(&self, wi: Vec3, _u_lobe: f32, _u: Vec2) -> Option<BsdfSample> {
        Some(BsdfSample { wo: -wi, pdf: 1.0, weight: Rgb::ONE, delta: true, eta: 1.0 })
    }
    /// Nothing is reflected; everything passes through.
    #[inline]
    fn albedo(&self, _wi: Vec3) -> Rgb {
        Rgb::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::super::local_direction as local;
    use super::*;

    #[test]
    fn passes_straight_through_from_either_side() {
        for wi in [local(30.0, 40.0), local(150.0, 200.0), Vec3::Z] {
            let s = NullBsdf.sample(wi, 0.3, Vec2::new(0.2, 0.9)).unwrap();
            assert_eq!((s.wo, s.pdf, s.weight, s.delta), (-wi, 1.0, Rgb::ONE, true));
            assert_eq!(NullBsdf.eval_pdf(wi, -wi), (Rgb::ZERO, 0.0));
        }
        assert!(!NullBsdf.has_smooth_lobe());
    }
}
