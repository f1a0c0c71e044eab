//! Mitsuba's `area` emitter: a shape's surface emits constant radiance from
//! its front side (where the normal points).
//!
//! | Parameter  | Type        | Default | Meaning                 |
//! |------------|-------------|---------|-------------------------|
//! | `radiance` | rgb / float | 1       | emitted radiance L_e    |

use glam::Vec2;

use crate::geometry::{Shape, SurfaceInteraction};
use crate::math::Rgb;

use super::EmitterSample;

/// A diffuse area light on shape `shape`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaLight {
    /// Index of the emitting shape.
    pub shape: u32,
    /// L_e.
    pub radiance: Rgb,
}

impl AreaLight {
    /// Radiance leaving the hit point `si` toward `si.wi`: L_e on the front
    /// side (cos θ > 0 in the shading frame, as in Mitsuba), else 0.
    #[inline]
    pub fn eval(&self, si: &SurfaceInteraction) -> Rgb {
        if si.shading.n.dot(si.wi) > 0.0 {
            self.radiance
        } else {
            Rgb::ZERO
        }
    }

    /// Picks a point on the shape (by solid angle where the shape can, else by
    /// area) and returns the radiance it sends toward `si`.
    #[inline]
    pub fn sample(&self, shapes: &[Shape], si: &SurfaceInteraction, u: Vec2) -> Option<EmitterSample> {
        let ps = shapes[self.shape as usize].sample_direction(si.p, u)?;
        let to_light = ps.p - si.p;
        let dist = to_light.length();
        if !(dist > 0.0) {
            return None;
        }
        let wi = to_light / dist;
        if ps.n.dot(wi) >= 0.0 {
            return None; // back side of the emitter
        }
        Some(EmitterSample {
            wi,
            radiance: self.radiance,
            pdf: ps.pdf_solid_angle,
            delta: false,
            shadow_ray: si.spawn_ray_to(ps.p, ps.p_error, ps.n),
        })
    }
}
