//! Mitsuba's `directional` emitter: light from infinitely far away along one
//! direction; a surface facing it receives irradiance E.
//!
//! | Parameter    | Type        | Default  | Meaning                                   |
//! |--------------|-------------|----------|-------------------------------------------|
//! | `irradiance` | rgb / float | 1        | E (W/m²) on a surface facing the light    |
//! | `direction`  | vector      | (0,0,1)  | direction the light travels (or `to_world` +z) |

use glam::Vec3;

use crate::geometry::SurfaceInteraction;
use crate::math::Rgb;

use super::EmitterSample;

/// A directional light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionalLight {
    /// Unit direction in which the light travels.
    pub direction: Vec3,
    /// Irradiance E.
    pub irradiance: Rgb,
}

impl DirectionalLight {
    /// The delta sample: wi = −direction, arriving E.
    #[inline]
    pub fn sample(&self, si: &SurfaceInteraction) -> Option<EmitterSample> {
        let wi = -self.direction;
        Some(EmitterSample {
            wi,
            radiance: self.irradiance,
            pdf: 1.0,
            delta: true,
            shadow_ray: si.spawn_ray_infinite(wi),
        })
    }
}
