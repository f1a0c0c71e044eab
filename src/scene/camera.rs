//! Mitsuba's `perspective` sensor: a pinhole camera looking down +z of its
//! `to_world` frame, +x to the image's left, +y up.
//!
//! For a film position (sx, sy) ∈ [0,1]² (x right, y down), the camera-space
//! direction is (tan(fov_x/2)·(1 − 2sx), tan(fov_x/2)·(1 − 2sy)/aspect, 1),
//! exactly Mitsuba's `perspective_projection`. Rays start at `near_clip` and
//! end at `far_clip`, both measured along the optical axis.
//!
//! | Parameter      | Type      | Default  | Meaning                                          |
//! |----------------|-----------|----------|--------------------------------------------------|
//! | `to_world`     | transform | identity | camera → world: rotation and translation only (no scale, as in Mitsuba) |
//! | `fov`          | float     | —        | field of view (degrees), in (0, 180)             |
//! | `fov_axis`     | string    | `x`      | what `fov` spans: `x`, `y`, `diagonal`, `smaller`, `larger` |
//! | `focal_length` | string    | `50mm`   | instead of `fov`: focal length of a 36×24 mm full-frame camera (diagonal) |
//! | `near_clip`    | float     | 0.01     | near clip distance (> 0)                         |
//! | `far_clip`     | float     | 10000    | far clip distance (> near_clip)                  |
//!
//! Nested: one `<film>` (its resolution sets the aspect ratio; default
//! 768 × 576) and one `<sampler>`, read by the loader.

use glam::{DMat3, DMat4, DVec3, Mat3, Vec2, Vec3};

use crate::diagnostic::Result;
use crate::loader::props::Props;
use crate::math::Ray;

/// `fov_axis`' default.
const DEFAULT_FOV_AXIS: &str = "x";
/// `focal_length`'s default.
const DEFAULT_FOCAL_LENGTH: &str = "50mm";
/// `near_clip`'s default.
const DEFAULT_NEAR_CLIP: f64 = 1e-2;
/// `far_clip`'s default.
const DEFAULT_FAR_CLIP: f64 = 1e4;

/// The `perspective` sensor's parameters as given (world space, f64); the
/// camera in render space is [`Self::camera`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerspectiveSensor {
    /// Camera → world.
    pub to_world: DMat4,
    /// tan(fov_x / 2).
    pub tan_half_fov_x: f64,
    /// Near clip distance.
    pub near_clip: f64,
    /// Far clip distance.
    pub far_clip: f64,
    /// Film width in pixels.
    pub width: u32,
    /// Film height in pixels.
    pub height: u32,
}

impl PerspectiveSensor {
    /// Reads the parameters; `film_size` reads the nested film (its width and
    /// height), called after `to_world` is checked and before the field of
    /// view, which needs the aspect ratio. The caller reads the nested
    /// sampler and finishes `props`.
    pub fn from_props(props: &Props, film_size: impl FnOnce() -> Result<(u32, u32)>) -> Result<Self> {
        let to_world = props.transform("to_world")?;
        let m3 = DMat3::from_mat4(to_world);
        if !(m3.determinant().abs() > 0.0) {
            return Err(props.error("'to_world' is singular"));
        }
        if [m3.x_axis, m3.y_axis, m3.z_axis].iter().any(|c| (c.length() - 1.0).abs() > 1e-3) {
            // Mitsuba refuses them too: clip distances would silently change.
            return Err(props.error("scale factors in the sensor's 'to_world' are not allowed (as in Mitsuba)"));
        }
        let (width, height) = film_size()?;
        let aspect = width as f64 / height as f64;
        let fov_x = if props.has("focal_length") && props.has("fov") {
            return Err(props.error("give either 'fov' or 'focal_length', not both"));
        } else if props.has("fov") {
            let fov = props.float("fov", 0.0)?;
            if !(fov > 0.0 && fov < 180.0) {
                return Err(props.error(format!("'fov' must be in (0, 180) degrees, got {fov}")));
            }
            let axis = match props
                .choice("fov_axis", DEFAULT_FOV_AXIS, &["x", "y", "diagonal", "smaller", "larger"])?
                .as_str()
            {
                "y" => FovAxis::Y,
                "diagonal" => FovAxis::Diagonal,
                "smaller" => FovAxis::Smaller,
                "larger" => FovAxis::Larger,
                _ => FovAxis::X,
            };
            horizontal_fov(fov, axis, aspect)
        } else {
            let text = props.string("focal_length", DEFAULT_FOCAL_LENGTH)?;
            let mm: f64 = text.trim().trim_end_matches("mm").trim().parse().map_err(|_| {
                props.error(format!("'focal_length' must be a length in mm such as \"50mm\", got '{text}'"))
            })?;
            if !(mm > 0.0 && mm.is_finite()) {
                return Err(props.error(format!("'focal_length' must be positive, got {mm}")));
            }
            let diagonal_fov = 2.0 * ((36f64 * 36.0 + 24.0 * 24.0).sqrt() / (2.0 * mm)).atan().to_degrees();
            horizontal_fov(diagonal_fov, FovAxis::Diagonal, aspect)
        };
        let near_clip = props.float("near_clip", DEFAULT_NEAR_CLIP)?;
        let far_clip = props.float("far_clip", DEFAULT_FAR_CLIP)?;
        if !(near_clip > 0.0 && far_clip > near_clip) {
            return Err(props
                .error(format!("need 0 < near_clip < far_clip, got near_clip = {near_clip}, far_clip = {far_clip}")));
        }
        Ok(Self { to_world, tan_half_fov_x: (fov_x.to_radians() / 2.0).tan(), near_clip, far_clip, width, height })
    }

    /// The camera in render space, whose origin is at world position `offset`.
    pub fn camera(&self, offset: DVec3) -> PerspectiveCamera {
        let m = DMat4::from_translation(-offset) * self.to_world;
        PerspectiveCamera {
            width: self.width,
            height: self.height,
            origin: m.w_axis.truncate().as_vec3(),
            frame: DMat3::from_mat4(m).as_mat3(),
            tan_half_fov_x: self.tan_half_fov_x as f32,
            near_clip: self.near_clip as f32,
            far_clip: self.far_clip as f32,
        }
    }
}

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
    use crate::loader::props::with_props;

    fn sensor(xml: &str) -> Result<PerspectiveSensor> {
        with_props(&format!(r#"<sensor type="perspective">{xml}</sensor>"#), |p| {
            PerspectiveSensor::from_props(p, || Ok((200, 100)))
        })
    }

    #[test]
    fn parameters_and_their_errors() {
        let default = sensor("").unwrap();
        assert_eq!((default.near_clip, default.far_clip, default.width, default.height), (1e-2, 1e4, 200, 100));
        let fov = 2.0 * (43.266615f64 / 100.0).atan().to_degrees(); // 50 mm: the diagonal's field of view
        let expected = horizontal_fov(fov, FovAxis::Diagonal, 2.0);
        assert!((default.tan_half_fov_x - (expected.to_radians() / 2.0).tan()).abs() < 1e-6);
        let given = sensor(r#"<float name="fov" value="90"/>"#).unwrap();
        assert!((given.tan_half_fov_x - 1.0).abs() < 1e-12);
        let camera = sensor(r#"<transform name="to_world"><translate x="5"/></transform>"#)
            .unwrap()
            .camera(DVec3::new(5.0, 0.0, 0.0));
        assert_eq!(camera.origin, Vec3::ZERO);
        for (xml, message) in [
            (r#"<float name="fov" value="180"/>"#, "'fov' must be in (0, 180) degrees, got 180"),
            (r#"<float name="fov" value="30"/><string name="focal_length" value="35mm"/>"#, "not both"),
            (r#"<string name="focal_length" value="wide"/>"#, "must be a length in mm"),
            (
                r#"<float name="near_clip" value="0"/>"#,
                "need 0 < near_clip < far_clip, got near_clip = 0, far_clip = 10000",
            ),
            (r#"<transform name="to_world"><scale value="2"/></transform>"#, "scale factors in the sensor's"),
        ] {
            let e = sensor(xml).unwrap_err();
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
