//! Mitsuba's `constant` emitter: uniform radiance from every direction at
//! infinity. Sampled uniformly over the sphere (pdf 1/(4π)), like Mitsuba.
//!
//! | Parameter  | Type        | Default | Meaning     |
//! |------------|-------------|---------|-------------|
//! | `radiance` | rgb / float | 1       | L_e         |

use glam::Vec2;

use crate::geometry::SurfaceInteraction;
use crate::math::Rgb;
use crate::sampling::warp;

use super::EmitterSample;

/// A uniform environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantLight {
    /// L_e.
    pub radiance: Rgb,
}

impl ConstantLight {
    /// A uniformly distributed direction.
    #[inline]
    pub fn sample(&self, si: &SurfaceInteraction, u: Vec2) -> Option<EmitterSample> {
        let wi = warp::sample_uniform_sphere(u);
        Some(EmitterSample {
            wi,
            radiance: self.radiance,
            pdf: warp::uniform_sphere_pdf(),
            delta: false,
            shadow_ray: si.spawn_ray_infinite(wi),
        })
    }
}
