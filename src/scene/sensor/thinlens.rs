//! Mitsuba's `thinlens` sensor: a perspective camera with a thin lens of
//! radius `aperture_radius` at its eye, focused at `focus_distance`: depth
//! of field.
//!
//! For a film position (sx, sy) ∈ [0,1]² (x right, y down) and an aperture
//! sample u ∈ [0,1]², in camera space (looking down +z, +x the image's
//! left, +y up; Mitsuba's `ThinLensCamera::sample_ray`):
//!
//! - the point on the focal plane z = f (f = `focus_distance`) that the
//!   pinhole ray through (sx, sy) reaches:
//!   p_f = f · (tan(fov_x/2)·(1 − 2sx), tan(fov_x/2)·(1 − 2sy)/aspect, 1);
//! - the lens point a = r · concentric(u), (a.x, a.y, 0), with
//!   `square_to_uniform_disk_concentric` (uniform in area on the disk of
//!   radius r = `aperture_radius`);
//! - the ray from a toward p_f: d = normalize(p_f − a), starting at the near
//!   clip plane and ending at the far one (t ∈ [near/d.z, far/d.z]).
//!
//! So every ray through one film point passes through the same p_f: the
//! plane z = f is sharp, and a point at depth z is blurred into a disk of
//! radius r·|z − f|/z on the focal plane. The aperture sample is the 2D
//! sample the sampler gives right after the film position's (Mitsuba's
//! `needs_aperture_sample`); each ray carries weight 1 (Mitsuba's importance
//! weight is 1 for a uniformly sampled lens and film position).
//!
//! | Parameter         | Type      | Default    | Meaning                                        |
//! |-------------------|-----------|------------|------------------------------------------------|
//! | `to_world`        | transform | identity   | camera → world: rotation and translation only (no scale, as in Mitsuba) |
//! | `aperture_radius` | float     | — (required) | radius of the lens (scene units); 0 is replaced by float ε with a warning, as in Mitsuba |
//! | `focus_distance`  | float     | `far_clip` | distance from the lens to the focal plane (> 0) |
//! | `fov`             | float     | —          | field of view (degrees), in (0, 180)           |
//! | `fov_axis`        | string    | `x`        | what `fov` spans: `x`, `y`, `diagonal`, `smaller`, `larger` |
//! | `focal_length`    | string    | `50mm`     | instead of `fov`: 35 mm film equivalent focal length (diagonal) |
//!
//! and the parameters of every projective camera ([`super`]: `near_clip`,
//! `far_clip`, `shutter_open`, `shutter_close`).

use glam::{DVec3, Vec2, Vec3};

use super::PerspectiveCamera;
use crate::diagnostic::{Diagnostic, Result};
use crate::math::Ray;
use crate::properties::Props;
use crate::sampling::warp::sample_concentric_disk;

/// A thin-lens camera in render space.
#[derive(Clone, Copy, Debug)]
pub struct ThinLensCamera {
    /// The pinhole camera through the lens center: film, frame, field of
    /// view, clip distances (no principal point offset).
    pub pinhole: PerspectiveCamera,
    /// Lens radius.
    pub aperture_radius: f32,
    /// Distance from the lens to the focal plane, along the axis.
    pub focus_distance: f32,
}

impl ThinLensCamera {
    /// Reads the parameters for a film of `(width, height)` pixels (a zero
    /// aperture's warning goes to `warnings`): the camera in render space and
    /// the world position of its lens center (the render-space origin).
    pub fn from_props(props: &Props, film_size: (u32, u32), warnings: &mut Vec<Diagnostic>) -> Result<(Self, DVec3)> {
        let (pinhole, offset, projective) = PerspectiveCamera::pinhole_from_props(props, film_size)?;
        let mut aperture_radius = props
            .float_opt("aperture_radius")?
            .ok_or_else(|| props.error("'aperture_radius' is required (the lens radius in scene units)"))?
            as f32;
        if aperture_radius == 0.0 {
            warnings.push(
                props.error(format!("a zero 'aperture_radius' is not possible: using {} (as Mitsuba)", f32::EPSILON)),
            );
            aperture_radius = f32::EPSILON;
        }
        if !aperture_radius.is_finite() {
            return Err(props.error(format!("'aperture_radius' must be finite, got {aperture_radius}")));
        }
        if !(projective.focus_distance > 0.0 && projective.focus_distance.is_finite()) {
            return Err(
                props.error(format!("'focus_distance' must be positive and finite, got {}", projective.focus_distance))
            );
        }
        Ok((ThinLensCamera { pinhole, aperture_radius, focus_distance: projective.focus_distance as f32 }, offset))
    }

    /// The point on the focal plane (camera space) that film position
    /// `film` (pixel units) sees.
    #[inline]
    pub fn focus_point(&self, film: Vec2) -> Vec3 {
        self.pinhole.camera_direction(film) * self.focus_distance
    }

    /// The ray through film position `film` in pixel units ([0,w) × [0,h))
    /// and the lens point of aperture sample `aperture` ∈ [0,1]².
    #[inline]
    pub fn generate_ray(&self, film: Vec2, aperture: Vec2) -> Ray {
        let c = &self.pinhole;
        let lens = self.aperture_radius * sample_concentric_disk(aperture);
        let lens = Vec3::new(lens.x, lens.y, 0.0);
        let local = (self.focus_point(film) - lens).normalize();
        let d = (c.frame * local).normalize();
        Ray { o: c.origin + c.frame * lens, d, tmin: c.near_clip / local.z, tmax: c.far_clip / local.z }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::sensor;
    use super::super::Sensor;
    use super::*;
    use crate::sampling::Pcg32;

    fn thinlens(xml: &str) -> Result<ThinLensCamera> {
        match sensor("thinlens", xml)?.0 {
            Sensor::ThinLens(c) => Ok(c),
            other => panic!("{other:?}"),
        }
    }

    /// A camera at (1, 2, 3) looking along −x, focused at 4, lens radius 0.3.
    fn camera() -> ThinLensCamera {
        let xml = r#"<float name="aperture_radius" value="0.3"/><float name="focus_distance" value="4"/>
            <float name="fov" value="50"/>
            <transform name="to_world"><lookat origin="1, 2, 3" target="0, 2, 3" up="0, 0, 1"/></transform>"#;
        thinlens(xml).unwrap()
    }

    /// Rays through one film point from different lens points meet on the
    /// focal plane: the plane at focus_distance is sharp.
    #[test]
    fn rays_through_one_film_point_meet_at_the_focus_distance() {
        let c = camera();
        let mut rng = Pcg32::new(7, 1);
        for film in [Vec2::new(100.0, 50.0), Vec2::new(3.5, 97.25), Vec2::new(180.0, 10.0)] {
            let pinhole = c.pinhole.frame * c.focus_point(film); // the focal-plane point, render space
            let mut spread = 0.0f32;
            for _ in 0..64 {
                let aperture = Vec2::new(rng.next_f32(), rng.next_f32());
                let ray = c.generate_ray(film, aperture);
                // The lens point lies in the lens plane, within the radius.
                let lens = c.pinhole.frame.transpose() * (ray.o - c.pinhole.origin);
                assert!(lens.z.abs() < 1e-6 && lens.truncate().length() <= 0.3 + 1e-6, "{lens}");
                // The ray reaches the focal plane (camera z = 4) at the pinhole's point.
                let t = (4.0 - lens.z) / (c.pinhole.frame.transpose() * ray.d).z;
                let hit = ray.o + t * ray.d;
                assert!((hit - pinhole).length() < 1e-5, "{hit} vs {pinhole}");
                // Off the focal plane (z = 2) the rays spread out.
                let t2 = 2.0 / (c.pinhole.frame.transpose() * ray.d).z;
                spread = spread.max((ray.o + t2 * ray.d - 0.5 * pinhole).length());
                assert!((ray.d.length() - 1.0).abs() < 1e-6);
            }
            assert!(spread > 0.05, "rays off the focal plane do not spread: {spread}");
        }
        // The center of the lens gives the pinhole ray: the perspective camera's.
        let ray = c.generate_ray(Vec2::new(100.0, 50.0), Vec2::splat(0.5));
        assert!((ray.d - Vec3::NEG_X).length() < 1e-6 && ray.o == Vec3::ZERO, "{:?}", ray);
    }

    /// Lens points are uniform on the disk: over a grid of aperture samples
    /// the mean is the center and E[|a|²] = r²/2.
    #[test]
    fn lens_points_cover_the_disk_uniformly() {
        let c = camera();
        let n = 200;
        let (mut sum, mut square) = (Vec3::ZERO, 0.0f64);
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let o = c.generate_ray(Vec2::new(100.0, 50.0), u).o;
                sum += o;
                square += o.length_squared() as f64;
            }
        }
        let count = (n * n) as f64;
        assert!((sum / count as f32).length() < 1e-4);
        assert!((square / count - 0.09 / 2.0).abs() < 1e-4, "{}", square / count);
    }

    /// Rays of Mitsuba 3.9.1's `thinlens` (scalar_rgb `sample_ray`, whose
    /// origin is moved to the near plane) for the same camera:
    /// (film position, aperture sample) → (origin, direction, maxt).
    #[test]
    fn rays_match_mitsuba() {
        let xml = r#"<float name="aperture_radius" value="0.3"/><float name="focus_distance" value="4"/>
            <float name="fov" value="50"/>
            <transform name="to_world"><lookat origin="1, 2, 3" target="0, 2, 3" up="0, 0, 1"/></transform>"#;
        let (Sensor::ThinLens(c), offset) = sensor("thinlens", xml).unwrap() else { panic!() };
        for (film, aperture, origin, direction, maxt) in [
            ([0.3, 0.7], [0.1, 0.9], [0.99, 2.167416, 3.168349], [-0.96636224, -0.22124813, -0.13112365], 10348.076),
            ([0.9, 0.2], [0.6, 0.35], [0.99, 1.958843, 2.9236515], [-0.92328405, 0.35481438, 0.14715107], 10830.893),
        ] {
            let ray = c.generate_ray(Vec2::new(film[0] * 200.0, film[1] * 100.0), Vec2::from_array(aperture));
            let start = ray.o + ray.tmin * ray.d + offset.as_vec3();
            assert!((start - Vec3::from_array(origin)).length() < 1e-5, "{start}");
            assert!((ray.d - Vec3::from_array(direction)).length() < 1e-5, "{}", ray.d);
            assert!(((ray.tmax - ray.tmin) / maxt - 1.0).abs() < 1e-5, "{}", ray.tmax - ray.tmin);
        }
    }

    #[test]
    fn clip_distances_are_along_the_axis() {
        let c = camera();
        let ray = c.generate_ray(Vec2::new(0.0, 0.0), Vec2::new(0.9, 0.1));
        let z = (c.pinhole.frame.transpose() * ray.d).z;
        assert!((ray.tmin * z - 0.01).abs() < 1e-7 && (ray.tmax * z - 1e4).abs() < 1e-1);
    }

    #[test]
    fn parameters_and_their_errors() {
        let c = camera();
        assert_eq!((c.aperture_radius, c.focus_distance, c.pinhole.width, c.pinhole.height), (0.3, 4.0, 200, 100));
        let (_, offset) = sensor(
            "thinlens",
            r#"<float name="aperture_radius" value="1"/>
            <transform name="to_world"><translate x="1" y="2" z="3"/></transform>"#,
        )
        .unwrap();
        assert_eq!(offset, DVec3::new(1.0, 2.0, 3.0));
        // focus_distance defaults to far_clip.
        let far = thinlens(r#"<float name="aperture_radius" value="1"/><float name="far_clip" value="50"/>"#).unwrap();
        assert_eq!(far.focus_distance, 50.0);
        for (xml, message) in [
            ("", "'aperture_radius' is required"),
            (
                r#"<float name="aperture_radius" value="1"/><float name="focus_distance" value="0"/>"#,
                "'focus_distance' must be positive",
            ),
            (
                r#"<float name="aperture_radius" value="1"/><transform name="to_world"><scale value="2"/></transform>"#,
                "scale factors",
            ),
            (r#"<float name="aperture_radius" value="1"/><float name="fov" value="0"/>"#, "'fov' must be in (0, 180)"),
            (
                r#"<float name="aperture_radius" value="1"/><float name="principal_point_offset_x" value="0"/>"#,
                "unknown parameter",
            ),
        ] {
            let e = thinlens(xml).unwrap_err();
            assert!(e.to_string().contains(message), "{xml}: {e}");
        }
    }

    #[test]
    fn a_zero_aperture_is_epsilon_with_a_warning() {
        let mut warnings = Vec::new();
        let text = r#"<scene version="3.0.0"><sensor type="thinlens"><float name="aperture_radius" value="0"/></sensor></scene>"#;
        let tree = crate::loader::xml::parse_str(text, std::path::Path::new("t.xml"), &[]).unwrap();
        let props = Props::new(&tree.root.children[0].object);
        let (c, _) = ThinLensCamera::from_props(&props, (4, 4), &mut warnings).unwrap();
        assert_eq!(c.aperture_radius, f32::EPSILON);
        assert!(warnings[0].to_string().contains("zero 'aperture_radius'"), "{warnings:?}");
    }
}
