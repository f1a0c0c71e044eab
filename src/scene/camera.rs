//! Mitsuba's `perspective` sensor: a pinhole camera looking down +z of its
//! `to_world` frame, +x to the image's left, +y up.
//!
//! For a film position (sx, sy) ∈ [0,1]² (x right, y down), the camera-space
//! direction is (tan(fov_x/2)·(1 − 2sx), tan(fov_x/2)·(1 − 2sy)/aspect, 1),
//! exactly Mitsuba's `perspective_projection`. Rays start at `near_clip` and
//! end at `far_clip`, both measured along the optical axis.

use glam::{Mat3, Vec2, Vec3};

use crate::math::Ray;

/// Which axis `fov` spans (Mitsuba's `fov_axis`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    /// Horizontal.
    X,
    /// Vertical.
    Y,
    /// Diagonal.
    Diagonal,
    /// The smaller of the two image axes.
    Smaller,
    /// The larger of the two image axes.
    Larger,
}

/// Horizontal field of view (degrees) from `fov` along `axis` for an image of
/// aspect ratio w/h (Mitsuba's `parse_fov`).
pub fn horizontal_fov(fov: f64, axis: FovAxis, aspect: f64) -> f64 {
    let from_y = |fov: f64| 2.0 * ((fov.to_radians() / 2.0).tan() * aspect).atan().to_degrees();
    match axis {
        FovAxis::X => fov,
        FovAxis::Y => from_y(fov),
        FovAxis::Diagonal => {
            let diagonal = 2.0 * (fov.to_radians() / 2.0).tan();
            let width = diagonal / (1.0 + 1.0 / (aspect * aspect)).sqrt();
            2.0 * (width / 2.0).atan().to_degrees()
        }
        FovAxis::Smaller => {
            if aspect > 1.0 {
                from_y(fov)
            } else {
                fov
            }
        }
        FovAxis::Larger => {
            if aspect > 1.0 {
                fov
            } else {
                from_y(fov)
            }
        }
    }
}

/// A pinhole camera.
#[derive(Clone, Copy, Debug)]
pub struct PerspectiveCamera {
    /// Film width in pixels.
    pub width: u32,
    /// Film height in pixels.
    pub height: u32,
    /// Eye position.
    pub origin: Vec3,
    /// Columns: camera +x (image left), +y (up), +z (forward), unit length.
    pub frame: Mat3,
    /// tan(fov_x / 2).
    pub tan_half_fov_x: f32,
    /// Near clip distance along the axis.
    pub near_clip: f32,
    /// Far clip distance along the axis.
    pub far_clip: f32,
}

impl PerspectiveCamera {
    /// The ray through film position `film` in pixel units ([0,w) × [0,h)).
    #[inline]
    pub fn generate_ray(&self, film: Vec2) -> Ray {
        let aspect = self.width as f32 / self.height as f32;
        let sx = film.x / self.width as f32;
        let sy = film.y / self.height as f32;
        let local =
            Vec3::new(self.tan_half_fov_x * (1.0 - 2.0 * sx), self.tan_half_fov_x * (1.0 - 2.0 * sy) / aspect, 1.0);
        let inv_len = 1.0 / local.length();
        let cos_axis = inv_len; // local.z = 1
        let d = (self.frame * (local * inv_len)).normalize();
        Ray { o: self.origin, d, tmin: self.near_clip / cos_axis, tmax: self.far_clip / cos_axis }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> PerspectiveCamera {
        PerspectiveCamera {
            width: 200,
            height: 100,
            origin: Vec3::ZERO,
            frame: Mat3::IDENTITY,
            tan_half_fov_x: 1.0,
            near_clip: 0.01,
            far_clip: 100.0,
        }
    }

    #[test]
    fn image_corners_map_like_mitsuba() {
        let c = camera();
        let center = c.generate_ray(Vec2::new(100.0, 50.0));
        assert!((center.d - Vec3::Z).length() < 1e-6);
        let top_left = c.generate_ray(Vec2::ZERO).d;
        // Camera +x is the image's left, +y its top.
        assert!(top_left.x > 0.0 && top_left.y > 0.0);
        assert!((top_left.x / top_left.z - 1.0).abs() < 1e-6);
        assert!((top_left.y / top_left.z - 0.5).abs() < 1e-6);
    }

    #[test]
    fn fov_axes_convert() {
        assert!((horizontal_fov(40.0, FovAxis::X, 2.0) - 40.0).abs() < 1e-12);
        let y = horizontal_fov(40.0, FovAxis::Y, 2.0);
        assert!(((y.to_radians() / 2.0).tan() - 2.0 * (20f64.to_radians()).tan()).abs() < 1e-12);
        assert_eq!(horizontal_fov(40.0, FovAxis::Smaller, 2.0), y);
        assert_eq!(horizontal_fov(40.0, FovAxis::Larger, 0.5), horizontal_fov(40.0, FovAxis::Y, 0.5));
        let diag = horizontal_fov(90.0, FovAxis::Diagonal, 1.0);
        assert!(((diag.to_radians() / 2.0).tan() - 1.0 / 2f64.sqrt()).abs() < 1e-12);
    }
}
