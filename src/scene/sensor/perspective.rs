//! Mitsuba's `perspective` sensor: a pinhole camera looking down +z of its
//! `to_world` frame, +x to the image's left, +y up.
//!
//! For a film position (sx, sy) ∈ [0,1]² (x right, y down), shifted by the
//! principal point offset (px, py), the camera-space direction is
//! (tan(fov_x/2)·(1 − 2(sx + px)), tan(fov_x/2)·(1 − 2(sy + py))/aspect, 1),
//! exactly Mitsuba's `perspective_projection`. Rays start at `near_clip` and
//! end at `far_clip`, both measured along the optical axis.
//!
//! | Parameter      | Type      | Default  | Meaning                                          |
//! |----------------|-----------|----------|--------------------------------------------------|
//! | `to_world`     | transform | identity | camera → world: rotation and translation only (no scale, as in Mitsuba) |
//! | `fov`          | float     | —        | field of view (degrees), in (0, 180)             |
//! | `fov_axis`     | string    | `x`      | what `fov` spans: `x`, `y`, `diagonal`, `smaller`, `larger` |
//! | `focal_length` | string    | `50mm`   | instead of `fov`: focal length of a 36×24 mm full-frame camera (diagonal) |
//! | `principal_point_offset_x` | float | 0 | shift of the optical axis on the film, in units of the film width (+ moves the image content left) |
//! | `principal_point_offset_y` | float | 0 | the same vertically, in units of the film height (+ moves it up) |
//!
//! and the parameters of every projective camera ([`super`]: `near_clip`,
//! `far_clip`, `focus_distance` (accepted and ignored, as in Mitsuba),
//! `shutter_open`, `shutter_close`).

use glam::{DMat3, DVec3, Mat3, Vec2, Vec3};

use super::{field_of_view, rigid_to_world, to_render_space, ProjectiveParams};
use crate::diagnostic::Result;
use crate::math::Ray;
use crate::properties::Props;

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
    /// The principal point offset (px, py), in film units.
    pub principal_point_offset: Vec2,
}

impl PerspectiveCamera {
    /// Reads the parameters for a film of `(width, height)` pixels: the
    /// camera in render space and the world position of its eye (the
    /// render-space origin). The caller reads the nested film and sampler
    /// and finishes `props`.
    pub fn from_props(props: &Props, film_size: (u32, u32)) -> Result<(Self, DVec3)> {
        let (mut camera, offset, _) = Self::pinhole_from_props(props, film_size)?;
        camera.principal_point_offset = Vec2::new(
            props.float("principal_point_offset_x", 0.0)? as f32,
            props.float("principal_point_offset_y", 0.0)? as f32,
        );
        Ok((camera, offset))
    }

    /// What a pinhole shares with the thin lens (whose pinhole is the camera
    /// through its lens center): `to_world`, the field of view and the
    /// projective parameters, without a principal point offset; also returns
    /// the world position of the eye and the projective parameters.
    pub(super) fn pinhole_from_props(
        props: &Props,
        (width, height): (u32, u32),
    ) -> Result<(Self, DVec3, ProjectiveParams)> {
        let to_world = rigid_to_world(props)?;
        let aspect = width as f64 / height as f64;
        let fov_x = field_of_view(props, aspect)?;
        let projective = ProjectiveParams::from_props(props)?;
        let (m, offset) = to_render_space(to_world);
        let camera = PerspectiveCamera {
            width,
            height,
            origin: m.w_axis.truncate().as_vec3(),
            frame: DMat3::from_mat4(m).as_mat3(),
            tan_half_fov_x: (fov_x.to_radians() / 2.0).tan() as f32,
            near_clip: projective.near_clip as f32,
            far_clip: projective.far_clip as f32,
            principal_point_offset: Vec2::ZERO,
        };
        Ok((camera, offset, projective))
    }

    /// The camera-space direction with z = 1 through film position `film`
    /// in pixel units.
    #[inline]
    pub fn camera_direction(&self, film: Vec2) -> Vec3 {
        let aspect = self.width as f32 / self.height as f32;
        // Adding a zero offset is exact: without one, the rays are those of a
        // camera without the parameter, bit for bit.
        let sx = film.x / self.width as f32 + self.principal_point_offset.x;
        let sy = film.y / self.height as f32 + self.principal_point_offset.y;
        Vec3::new(self.tan_half_fov_x * (1.0 - 2.0 * sx), self.tan_half_fov_x * (1.0 - 2.0 * sy) / aspect, 1.0)
    }

    /// The ray through film position `film` in pixel units ([0,w) × [0,h)).
    #[inline]
    pub fn generate_ray(&self, film: Vec2) -> Ray {
        let local = self.camera_direction(film);
        let inv_len = 1.0 / local.length();
        let cos_axis = inv_len; // local.z = 1
        let d = (self.frame * (local * inv_len)).normalize();
        Ray { o: self.origin, d, tmin: self.near_clip / cos_axis, tmax: self.far_clip / cos_axis }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::sensor;
    use super::super::Sensor;
    use super::*;

    fn perspective(xml: &str) -> Result<PerspectiveCamera> {
        match sensor("perspective", xml)?.0 {
            Sensor::Perspective(c) => Ok(c),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn parameters_and_their_errors() {
        let default = perspective("").unwrap();
        assert_eq!((default.near_clip, default.far_clip, default.width, default.height), (1e-2, 1e4, 200, 100));
        let fov = 2.0 * (43.266615f64 / 100.0).atan().to_degrees(); // 50 mm: the diagonal's field of view
        let expected = horizontal_fov(fov, FovAxis::Diagonal, 2.0);
        assert!((default.tan_half_fov_x as f64 - (expected.to_radians() / 2.0).tan()).abs() < 1e-6);
        let given = perspective(r#"<float name="fov" value="90"/>"#).unwrap();
        assert!((given.tan_half_fov_x - 1.0).abs() < 1e-6);
        let (camera, offset) =
            sensor("perspective", r#"<transform name="to_world"><translate x="5"/></transform>"#).unwrap();
        assert_eq!(offset, DVec3::new(5.0, 0.0, 0.0));
        let Sensor::Perspective(camera) = camera else { panic!() };
        assert_eq!(camera.origin, Vec3::ZERO);
        // Mitsuba reads and ignores these.
        perspective(r#"<float name="focus_distance" value="6"/>"#).unwrap();
        for (xml, message) in [
            (r#"<float name="fov" value="180"/>"#, "'fov' must be in (0, 180) degrees, got 180"),
            (r#"<float name="fov" value="30"/><string name="focal_length" value="35mm"/>"#, "not both"),
            (r#"<string name="focal_length" value="wide"/>"#, "must be a length in mm"),
            (
                r#"<float name="near_clip" value="0"/>"#,
                "need 0 < near_clip < far_clip, got near_clip = 0, far_clip = 10000",
            ),
            (r#"<transform name="to_world"><scale value="2"/></transform>"#, "scale factors in the sensor's"),
            (r#"<float name="aperture_radius" value="1"/>"#, "unknown parameter 'aperture_radius'"),
        ] {
            let e = perspective(xml).unwrap_err();
            assert!(e.to_string().contains(message), "{e}");
        }
    }

    fn camera() -> PerspectiveCamera {
        PerspectiveCamera {
            width: 200,
            height: 100,
            origin: Vec3::ZERO,
            frame: Mat3::IDENTITY,
            tan_half_fov_x: 1.0,
            near_clip: 0.01,
            far_clip: 100.0,
            principal_point_offset: Vec2::ZERO,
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

    /// A principal point offset of (px, py) makes film position (sx, sy)
    /// look where (sx + px, sy + py) looked without it (Mitsuba's
    /// `sample_ray`), and a zero offset changes no bit.
    #[test]
    fn principal_point_offset_shifts_the_film() {
        let shifted = PerspectiveCamera { principal_point_offset: Vec2::new(0.25, -0.1), ..camera() };
        let plain = camera();
        let a = shifted.generate_ray(Vec2::new(50.0, 50.0)).d;
        let b = plain.generate_ray(Vec2::new(100.0, 40.0)).d;
        assert!((a - b).length() < 1e-6, "{a} vs {b}");
        let read = perspective(
            r#"<float name="principal_point_offset_x" value="0.25"/><float name="principal_point_offset_y" value="-0.1"/>"#,
        )
        .unwrap();
        assert_eq!(read.principal_point_offset, Vec2::new(0.25, -0.1));
        let zero = PerspectiveCamera { principal_point_offset: Vec2::ZERO, ..camera() };
        for film in [Vec2::new(0.3, 7.9), Vec2::new(199.99, 0.01)] {
            let (r, s) = (zero.generate_ray(film), plain.generate_ray(film));
            assert_eq!((r.d.to_array(), r.tmin, r.tmax), (s.d.to_array(), s.tmin, s.tmax));
        }
    }

    /// A ray of Mitsuba 3.9.1's `perspective` with a principal point offset
    /// (scalar_rgb `sample_ray`, origin moved to the near plane).
    #[test]
    fn rays_with_a_principal_point_offset_match_mitsuba() {
        let xml = r#"<float name="fov" value="50"/><float name="principal_point_offset_x" value="0.1"/>
            <float name="principal_point_offset_y" value="-0.2"/>
            <transform name="to_world"><lookat origin="1, 2, 3" target="0, 2, 3" up="0, 0, 1"/></transform>"#;
        let (Sensor::Perspective(c), offset) = sensor("perspective", xml).unwrap() else { panic!() };
        let ray = c.generate_ray(Vec2::new(0.3 * 200.0, 0.7 * 100.0));
        let start = ray.o + ray.tmin * ray.d + offset.as_vec3();
        assert!((start - Vec3::new(0.99, 1.9990674, 3.0)).length() < 1e-5, "{start}");
        assert!((ray.d - Vec3::new(-0.9956792, -0.092858605, 0.0)).length() < 1e-5, "{}", ray.d);
        assert!(((ray.tmax - ray.tmin) / 10043.386 - 1.0).abs() < 1e-5);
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
