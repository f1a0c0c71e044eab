//! Mitsuba's `spot` emitter: a point light emitting into a cone around the
//! local +z axis of `to_world`, with Mitsuba's linear angular falloff:
//!
//! falloff(θ) = 1 for θ ≤ beam_width, (cutoff − θ)/(cutoff − beam_width) for
//! beam_width < θ < cutoff, 0 beyond. Arriving irradiance: I·falloff(θ)/d².
//!
//! | Parameter      | Type        | Default         | Meaning                    |
//! |----------------|-------------|-----------------|----------------------------|
//! | `intensity`    | rgb / float | 1               | intensity on the axis (W/sr) |
//! | `cutoff_angle` | float       | 20              | cone half-angle (degrees)  |
//! | `beam_width`   | float       | ¾·cutoff_angle  | full-intensity half-angle (degrees) |
//! | `to_world`     | transform   | identity        | position and orientation   |

use glam::Vec3;

use crate::geometry::SurfaceInteraction;
use crate::math::{Rgb, PI};

use super::EmitterSample;

/// A spot light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotLight {
    /// Position.
    pub position: Vec3,
    /// Unit axis of the cone (world).
    pub axis: Vec3,
    /// Intensity on the axis.
    pub intensity: Rgb,
    /// Cone half-angle (radians).
    pub cutoff: f32,
    /// Full-intensity half-angle (radians), ≤ cutoff.
    pub beam_width: f32,
}

impl SpotLight {
    /// Mitsuba's falloff for a direction at cos θ from the axis.
    #[inline]
    pub fn falloff(&self, cos_theta: f32) -> f32 {
        if cos_theta <= self.cutoff.cos() {
            return 0.0;
        }
        if cos_theta >= self.beam_width.cos() {
            return 1.0;
        }
        let theta = cos_theta.clamp(-1.0, 1.0).acos();
        ((self.cutoff - theta) / (self.cutoff - self.beam_width)).clamp(0.0, 1.0)
    }

    /// The delta sample toward the light.
    #[inline]
    pub fn sample(&self, si: &SurfaceInteraction) -> Option<EmitterSample> {
        let to_light = self.position - si.p;
        let dist2 = to_light.length_squared();
        if !(dist2 > 0.0) {
            return None;
        }
        let wi = to_light / dist2.sqrt();
        let falloff = self.falloff(self.axis.dot(-wi));
        if falloff <= 0.0 {
            return None;
        }
        Some(EmitterSample {
            wi,
            radiance: self.intensity * (falloff / dist2),
            pdf: 1.0,
            delta: true,
            shadow_ray: si.spawn_ray_to(self.position, Vec3::ZERO, wi),
        })
    }

    /// Emitted power: I·2π·∫ falloff(θ) sin θ dθ (approximated by the cone of
    /// the mean of beam width and cutoff; used only for light selection).
    pub fn power(&self) -> Rgb {
        let half = 0.5 * (self.cutoff + self.beam_width);
        self.intensity * (2.0 * PI * (1.0 - half.cos()))
    }
}
