//! Mitsuba's `point` emitter: an isotropic point light.
//!
//! Irradiance at distance d facing the light: I/d².
//!
//! | Parameter   | Type        | Default | Meaning                       |
//! |-------------|-------------|---------|-------------------------------|
//! | `intensity` | rgb / float | 1       | radiant intensity I (W/sr)    |
//! | `position`  | point       | —       | or the translation of `to_world` |

use glam::Vec3;

use crate::geometry::SurfaceInteraction;
use crate::math::Rgb;

use super::EmitterSample;

/// An isotropic point light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// Position.
    pub position: Vec3,
    /// Intensity I.
    pub intensity: Rgb,
}

impl PointLight {
    /// The delta sample toward the light: radiance-equivalent I/d².
    #[inline]
    pub fn sample(&self, si: &SurfaceInteraction) -> Option<EmitterSample> {
        let to_light = self.position - si.p;
        let dist2 = to_light.length_squared();
        if !(dist2 > 0.0) {
            return None;
        }
        let wi = to_light / dist2.sqrt();
        Some(EmitterSample {
            wi,
            radiance: self.intensity / dist2,
            pdf: 1.0,
            delta: true,
            shadow_ray: si.spawn_ray_to(self.position, Vec3::ZERO, wi),
        })
    }
}
