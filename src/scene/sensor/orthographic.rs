//! Mitsuba's `orthographic` sensor: parallel rays along +z of its
//! `to_world` frame, whose scale gives the extent of the view.
//!
//! For a film position (sx, sy) ∈ [0,1]² (x right, y down), the ray starts
//! at the camera-space point (1 − 2sx, (1 − 2sy)/aspect, near_clip) mapped by
//! `to_world` (scale included), and runs along normalize(to_world · (0,0,1))
//! for far_clip − near_clip (Mitsuba's `orthographic_projection` and
//! `OrthographicCamera::sample_ray`). So without scale the film spans
//! [−1, 1] horizontally and [−1/aspect, 1/aspect] vertically (+x is the
//! image's left, +y up); `<scale x="s" y="s"/>` makes that [−s, s] ×
//! [−s/aspect, s/aspect].
//!
//! | Parameter  | Type      | Default  | Meaning                                             |
//! |------------|-----------|----------|-----------------------------------------------------|
//! | `to_world` | transform | identity | camera → world; its scale sets the view's extent (not singular) |
//!
//! and the parameters of every projective camera ([`super`]: `near_clip`,
//! `far_clip`, `focus_distance` (accepted and ignored, as in Mitsuba),
//! `shutter_open`, `shutter_close`).

use glam::{DMat3, DVec3, Mat3, Vec2, Vec3};

use super::{to_render_space, ProjectiveParams};
use crate::diagnostic::Result;
use crate::math::Ray;
use crate::properties::Props;

/// An orthographic camera in render space.
#[derive(Clone, Copy, Debug)]
pub struct OrthographicCamera {
    /// Film width in pixels.
    pub width: u32,
    /// Film height in pixels.
    pub height: u32,
    /// `to_world`'s translation in render space.
    pub origin: Vec3,
    /// `to_world`'s linear part (scale included).
    pub frame: Mat3,
    /// The ray direction, normalize(frame · z).
    pub direction: Vec3,
    /// Near clip distance (camera space z of the ray origins).
    pub near_clip: f32,
    /// Far clip distance.
    pub far_clip: f32,
}

impl OrthographicCamera {
    /// Reads the parameters for a film of `(width, height)` pixels: the
    /// camera in render space and the world position of its `to_world`
    /// translation (the render-space origin).
    pub fn from_props(props: &Props, (width, height): (u32, u32)) -> Result<(Self, DVec3)> {
        let to_world = props.transform("to_world")?;
        let projective = ProjectiveParams::from_props(props)?;
        let (m, offset) = to_render_space(to_world);
        let linear = DMat3::from_mat4(m);
        if !(linear.determinant().abs() > 0.0) {
            return Err(props.error("'to_world' is singular"));
        }
        let camera = OrthographicCamera {
            width,
            height,
            origin: m.w_axis.truncate().as_vec3(),
            frame: linear.as_mat3(),
            direction: linear.z_axis.normalize().as_vec3(),
            near_clip: projective.near_clip as f32,
            far_clip: projective.far_clip as f32,
        };
        Ok((camera, offset))
    }

    /// The ray through film position `film` in pixel units ([0,w) × [0,h)).
    #[inline]
    pub fn generate_ray(&self, film: Vec2) -> Ray {
        let aspect = self.width as f32 / self.height as f32;
        let sx = film.x / self.width as f32;
        let sy = film.y / self.height as f32;
        let local = Vec3::new(1.0 - 2.0 * sx, (1.0 - 2.0 * sy) / aspect, self.near_clip);
        Ray { o: self.origin + self.frame * local, d: self.direction, tmin: 0.0, tmax: self.far_clip - self.near_clip }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::sensor;
    use super::super::Sensor;
    use super::*;

    fn orthographic(xml: &str) -> Result<(OrthographicCamera, DVec3)> {
        match sensor("orthographic", xml)? {
            (Sensor::Orthographic(c), offset) => Ok((c, offset)),
            other => panic!("{other:?}"),
        }
    }

    /// A camera at (0, 0, 10) looking down −z, scaled by 3.
    const SCALED: &str = r#"<float name="near_clip" value="0.5"/><float name="far_clip" value="20"/>
        <transform name="to_world"><scale x="3" y="3"/>
        <lookat origin="0, 0, 10" target="0, 0, 0" up="0, 1, 0"/></transform>"#;

    /// Rays are parallel, along the view direction, and their origins span
    /// the scaled extent: the film's corners map to (±s, ±s/aspect).
    #[test]
    fn rays_are_parallel_with_the_scaled_extent() {
        let (c, offset) = orthographic(SCALED).unwrap();
        assert_eq!(offset, DVec3::new(0.0, 0.0, 10.0));
        let world = |p: Vec3| p + offset.as_vec3();
        let corners = [Vec2::ZERO, Vec2::new(200.0, 0.0), Vec2::new(0.0, 100.0), Vec2::new(200.0, 100.0)];
        let rays: Vec<Ray> = corners.iter().map(|&f| c.generate_ray(f)).collect();
        for r in &rays {
            assert!((r.d - Vec3::NEG_Z).length() < 1e-6, "{}", r.d);
            assert_eq!((r.tmin, r.tmax), (0.0, 19.5));
            assert!((world(r.o).z - 9.5).abs() < 1e-5, "starts on the near plane: {}", world(r.o));
        }
        // Camera +x (the image's left) is lookat's up × direction = world −x here.
        let (top_left, bottom_right) = (world(rays[0].o), world(rays[3].o));
        assert!((top_left.truncate() - Vec2::new(-3.0, 1.5)).length() < 1e-5, "{top_left}");
        assert!((bottom_right.truncate() - Vec2::new(3.0, -1.5)).length() < 1e-5, "{bottom_right}");
        // The center pixel looks along the axis through the camera position.
        let center = world(c.generate_ray(Vec2::new(100.0, 50.0)).o);
        assert!(center.truncate().length() < 1e-5, "{center}");
    }

    /// Rays of Mitsuba 3.9.1's `orthographic` (scalar_rgb `sample_ray`) for
    /// the camera above: film position → origin (directions (0, 0, −1), maxt
    /// 19.5 as checked above).
    #[test]
    fn rays_match_mitsuba() {
        let (c, offset) = orthographic(SCALED).unwrap();
        for (film, origin) in [([0.0, 0.0], [-3.0, 1.5, 9.5]), ([0.25, 0.8], [-1.5, -0.9, 9.5])] {
            let o = c.generate_ray(Vec2::new(film[0] * 200.0, film[1] * 100.0)).o + offset.as_vec3();
            assert!((o - Vec3::from_array(origin)).length() < 1e-5, "{o}");
        }
    }

    #[test]
    fn parameters_and_their_errors() {
        let (c, _) = orthographic("").unwrap();
        assert_eq!((c.near_clip, c.far_clip, c.frame, c.direction), (0.01, 1e4, Mat3::IDENTITY, Vec3::Z));
        // Mitsuba reads and ignores it.
        orthographic(r#"<float name="focus_distance" value="2"/>"#).unwrap();
        for (xml, message) in [
            (r#"<transform name="to_world"><scale x="0"/></transform>"#, "'to_world' is singular"),
            (r#"<float name="far_clip" value="0.001"/>"#, "need 0 < near_clip < far_clip"),
            (r#"<float name="fov" value="30"/>"#, "unknown parameter 'fov'"),
        ] {
            let e = orthographic(xml).unwrap_err();
            assert!(e.to_string().contains(message), "{e}");
        }
    }
}
