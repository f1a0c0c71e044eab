//! Sensors: Mitsuba's projective cameras, one file per plugin, a closed enum
//! [`Sensor`] for dispatch (one `match` per camera ray, no `dyn`).
//!
//! Every sensor looks down +z of its `to_world` frame, +x to the image's
//! left and +y up, and maps a film position (sx, sy) ∈ [0,1]² (x right, y
//! down) to a ray. Each is stored in *render space*: the world translated so
//! that its `to_world` translation is the origin ([`Sensor::from_props`]
//! returns that translation, the render-space origin in world coordinates).
//!
//! Parameters every projective camera takes (Mitsuba's `Sensor` and
//! `ProjectiveCamera` bases):
//!
//! | Parameter        | Type  | Default    | Meaning                                              |
//! |------------------|-------|------------|------------------------------------------------------|
//! | `near_clip`      | float | 0.01       | near clip distance (> 0), along the optical axis     |
//! | `far_clip`       | float | 10000      | far clip distance (> near_clip)                      |
//! | `focus_distance` | float | `far_clip` | distance to the focal plane: used by `thinlens`, accepted and ignored by `perspective` and `orthographic` (as in Mitsuba) |
//! | `shutter_open`   | float | 0          | shutter opening time: accepted (nothing in a penumbra scene moves, so time has no effect) |
//! | `shutter_close`  | float | 0          | shutter closing time, ≥ `shutter_open`               |
//!
//! Nested: one `<film>` (its resolution sets the aspect ratio) and one
//! `<sampler>`, read by the loader.

mod orthographic;
mod perspective;
mod thinlens;

pub use orthographic::OrthographicCamera;
pub use perspective::{horizontal_fov, FovAxis, PerspectiveCamera};
pub use thinlens::ThinLensCamera;

use glam::{DMat3, DMat4, DVec3, Vec2, Vec3};

use crate::diagnostic::{Diagnostic, Result};
use crate::math::Ray;
use crate::properties::Props;
use crate::sampling::Sampler;

/// `fov_axis`' default.
const DEFAULT_FOV_AXIS: &str = "x";
/// `focal_length`'s default.
const DEFAULT_FOCAL_LENGTH: &str = "50mm";
/// `near_clip`'s default.
const DEFAULT_NEAR_CLIP: f64 = 1e-2;
/// `far_clip`'s default.
const DEFAULT_FAR_CLIP: f64 = 1e4;

/// The sensor plugins: name → `from_props` (given the film's size; warnings
/// go to the vector).
type SensorConstructor = fn(&Props, (u32, u32), &mut Vec<Diagnostic>) -> Result<(Sensor, DVec3)>;
const SENSORS: &[(&str, SensorConstructor)] = &[
    ("perspective", |p, size, _| PerspectiveCamera::from_props(p, size).map(|(c, o)| (Sensor::Perspective(c), o))),
    ("thinlens", |p, size, w| ThinLensCamera::from_props(p, size, w).map(|(c, o)| (Sensor::ThinLens(c), o))),
    ("orthographic", |p, size, _| OrthographicCamera::from_props(p, size).map(|(c, o)| (Sensor::Orthographic(c), o))),
];

/// A camera in render space.
#[derive(Clone, Copy, Debug)]
pub enum Sensor {
    /// `perspective`: a pinhole.
    Perspective(PerspectiveCamera),
    /// `thinlens`: a thin lens of finite aperture (depth of field).
    ThinLens(ThinLensCamera),
    /// `orthographic`: parallel rays.
    Orthographic(OrthographicCamera),
}

impl Sensor {
    /// Reads plugin `plugin`'s parameters (`film_size` reads the nested
    /// film's width and height, once the plugin is known to exist): the
    /// camera in render space and the world position of the render-space
    /// origin (the camera's `to_world` translation). Warnings go to
    /// `warnings`. The caller reads the nested sampler and finishes `props`.
    pub fn from_props(
        plugin: &str,
        props: &Props,
        film_size: impl FnOnce() -> Result<(u32, u32)>,
        warnings: &mut Vec<Diagnostic>,
    ) -> Result<(Sensor, DVec3)> {
        let Some((_, from_props)) = SENSORS.iter().find(|(name, _)| *name == plugin) else {
            let names: Vec<&str> = SENSORS.iter().map(|(name, _)| *name).collect();
            return Err(props.error(format!("unsupported sensor type; supported: {}", names.join(", "))));
        };
        from_props(props, film_size()?, warnings)
    }

    /// The camera moved to `position` in render space: the sensor built by
    /// [`Self::from_props`] sits at the origin of its own render space, and
    /// one whose render space has another origin (the scene file's camera,
    /// for `-D` values that move the camera) sits at its offset from it.
    /// Only the position changes: the frame and the projection do not
    /// depend on the origin.
    pub fn placed_at(self, position: Vec3) -> Self {
        match self {
            Sensor::Perspective(c) => Sensor::Perspective(PerspectiveCamera { origin: position, ..c }),
            Sensor::ThinLens(c) => {
                Sensor::ThinLens(ThinLensCamera { pinhole: PerspectiveCamera { origin: position, ..c.pinhole }, ..c })
            }
            Sensor::Orthographic(c) => Sensor::Orthographic(OrthographicCamera { origin: position, ..c }),
        }
    }

    /// The pinhole camera, if the sensor is one.
    pub fn as_perspective(&self) -> Option<&PerspectiveCamera> {
        match self {
            Sensor::Perspective(c) => Some(c),
            _ => None,
        }
    }

    /// Film width in pixels.
    #[inline]
    pub fn width(&self) -> u32 {
        match self {
            Sensor::Perspective(c) => c.width,
            Sensor::ThinLens(c) => c.pinhole.width,
            Sensor::Orthographic(c) => c.width,
        }
    }

    /// Film height in pixels.
    #[inline]
    pub fn height(&self) -> u32 {
        match self {
            Sensor::Perspective(c) => c.height,
            Sensor::ThinLens(c) => c.pinhole.height,
            Sensor::Orthographic(c) => c.height,
        }
    }

    /// The ray through film position `film` in pixel units ([0,w) × [0,h)),
    /// drawing from `sampler` what the sensor needs beyond the film position
    /// (the thin lens: one 2D sample for the aperture, as Mitsuba's
    /// `needs_aperture_sample`; the others: nothing).
    ///
    /// The pinhole is inline in the render loop; the other sensors are one
    /// out-of-line call away.
    #[inline(always)]
    pub fn sample_ray<S: Sampler + ?Sized>(&self, film: Vec2, sampler: &mut S) -> Ray {
        match self {
            Sensor::Perspective(c) => c.generate_ray(film),
            _ => self.sample_ray_other(film, sampler),
        }
    }

    #[inline(never)]
    fn sample_ray_other<S: Sampler + ?Sized>(&self, film: Vec2, sampler: &mut S) -> Ray {
        match self {
            Sensor::Perspective(c) => c.generate_ray(film),
            Sensor::ThinLens(c) => c.generate_ray(film, sampler.next_2d()),
            Sensor::Orthographic(c) => c.generate_ray(film),
        }
    }
}

/// What every projective camera reads (Mitsuba's `Sensor` and
/// `ProjectiveCamera` constructors): clip distances, the focal distance and
/// the shutter interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ProjectiveParams {
    /// Near clip distance.
    pub near_clip: f64,
    /// Far clip distance.
    pub far_clip: f64,
    /// Distance to the focal plane.
    pub focus_distance: f64,
}

impl ProjectiveParams {
    /// Reads and checks them (Mitsuba's messages).
    pub fn from_props(props: &Props) -> Result<Self> {
        let near_clip = props.float("near_clip", DEFAULT_NEAR_CLIP)?;
        let far_clip = props.float("far_clip", DEFAULT_FAR_CLIP)?;
        if !(near_clip > 0.0 && far_clip > near_clip) {
            return Err(props
                .error(format!("need 0 < near_clip < far_clip, got near_clip = {near_clip}, far_clip = {far_clip}")));
        }
        let focus_distance = props.float("focus_distance", far_clip)?;
        let shutter_open = props.float("shutter_open", 0.0)?;
        let shutter_close = props.float("shutter_close", 0.0)?;
        if !(shutter_close >= shutter_open) {
            return Err(props.error(format!(
                "the shutter must open before it closes, got shutter_open = {shutter_open}, shutter_close = \
                 {shutter_close}"
            )));
        }
        Ok(Self { near_clip, far_clip, focus_distance })
    }
}

/// `to_world` of a camera that must be a rigid motion (rotation and
/// translation; Mitsuba refuses scale factors, which would silently change
/// the clip distances).
pub(crate) fn rigid_to_world(props: &Props) -> Result<DMat4> {
    let to_world = props.transform("to_world")?;
    let m3 = DMat3::from_mat4(to_world);
    if !(m3.determinant().abs() > 0.0) {
        return Err(props.error("'to_world' is singular"));
    }
    if [m3.x_axis, m3.y_axis, m3.z_axis].iter().any(|c| (c.length() - 1.0).abs() > 1e-3) {
        return Err(props.error("scale factors in the sensor's 'to_world' are not allowed (as in Mitsuba)"));
    }
    Ok(to_world)
}

/// `to_world` in render space (translated so that its own translation is
/// the origin) and that translation.
pub(crate) fn to_render_space(to_world: DMat4) -> (DMat4, DVec3) {
    let offset = to_world.w_axis.truncate();
    (DMat4::from_translation(-offset) * to_world, offset)
}

/// Horizontal field of view in degrees from `fov` with `fov_axis`, or from
/// `focal_length` (Mitsuba's `parse_fov`), for an image of aspect w/h.
pub(crate) fn field_of_view(props: &Props, aspect: f64) -> Result<f64> {
    if props.has("focal_length") && props.has("fov") {
        return Err(props.error("give either 'fov' or 'focal_length', not both"));
    }
    if props.has("fov") {
        let fov = props.float("fov", 0.0)?;
        if !(fov > 0.0 && fov < 180.0) {
            return Err(props.error(format!("'fov' must be in (0, 180) degrees, got {fov}")));
        }
        let axis =
            match props.choice("fov_axis", DEFAULT_FOV_AXIS, &["x", "y", "diagonal", "smaller", "larger"])?.as_str() {
                "y" => FovAxis::Y,
                "diagonal" => FovAxis::Diagonal,
                "smaller" => FovAxis::Smaller,
                "larger" => FovAxis::Larger,
                _ => FovAxis::X,
            };
        Ok(horizontal_fov(fov, axis, aspect))
    } else {
        let text = props.string("focal_length", DEFAULT_FOCAL_LENGTH)?;
        let mm: f64 = text.trim().trim_end_matches("mm").trim().parse().map_err(|_| {
            props.error(format!("'focal_length' must be a length in mm such as \"50mm\", got '{text}'"))
        })?;
        if !(mm > 0.0 && mm.is_finite()) {
            return Err(props.error(format!("'focal_length' must be positive, got {mm}")));
        }
        let diagonal_fov = 2.0 * ((36f64 * 36.0 + 24.0 * 24.0).sqrt() / (2.0 * mm)).atan().to_degrees();
        Ok(horizontal_fov(diagonal_fov, FovAxis::Diagonal, aspect))
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    use super::*;

    /// A sensor of plugin `plugin` with the parameters `xml`, on a 200×100
    /// film; unknown parameters are errors, as in the loader.
    pub fn sensor(plugin: &str, xml: &str) -> Result<(Sensor, DVec3)> {
        let text = format!(r#"<scene version="3.0.0"><sensor type="{plugin}">{xml}</sensor></scene>"#);
        let tree = crate::loader::xml::parse_str(&text, std::path::Path::new("test.xml"), &[])?;
        let props = Props::new(&tree.root.children[0].object);
        let built = Sensor::from_props(plugin, &props, || Ok((200, 100)), &mut Vec::new())?;
        props.finish()?;
        Ok(built)
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::sensor;

    #[test]
    fn common_parameters_and_their_errors() {
        for plugin in ["perspective", "thinlens", "orthographic"] {
            let aperture = if plugin == "thinlens" { r#"<float name="aperture_radius" value="0.1"/>"# } else { "" };
            let ok = format!(
                r#"{aperture}<float name="focus_distance" value="3"/><float name="shutter_open" value="0.5"/>
                <float name="shutter_close" value="1"/>"#
            );
            sensor(plugin, &ok).unwrap_or_else(|e| panic!("{plugin}: {e}"));
            for (xml, message) in [
                (r#"<float name="near_clip" value="0"/>"#, "need 0 < near_clip < far_clip"),
                (r#"<float name="far_clip" value="0.001"/>"#, "need 0 < near_clip < far_clip"),
                (r#"<float name="shutter_open" value="2"/>"#, "the shutter must open before it closes"),
                (r#"<float name="srf" value="1"/>"#, "unknown parameter 'srf'"),
            ] {
                let e = sensor(plugin, &format!("{aperture}{xml}")).unwrap_err();
                assert!(e.to_string().contains(message), "{plugin}: {e}");
            }
        }
    }
}
