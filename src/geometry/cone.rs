//! Analytic cone (pbrt-v3's `cone`, issue 19): x² + y² = (r/h)²(z − h)²,
//! 0 ≤ z ≤ h, φ ≤ φ_max, apex at (0, 0, h). It is the segment
//! (r, 0, 0) → (0, 0, h) swept about z, so its intersection, normal, uv,
//! dp/du, dp/dv and area sampling are the [`hyperboloid`](super::hyperboloid)'s
//! of that segment, and coincide with pbrt-v3's: u = φ/φ_max with
//! φ = atan2(y, x) in [0, 2π), v = z/h, dp/du = φ_max(−y, x, 0),
//! dp/dv = (−x/(1 − v), −y/(1 − v), h), normal dp/du × dp/dv normalized
//! (outward, away from the axis), area φ_max r√(r² + h²)/2. Sampling: the
//! exact marginal of v, ∝ 1 − v (the swept segment's formula with m = 0),
//! φ = φ_max u₂; the pdf is exactly 1/area.
//!
//! | Parameter      | Type      | Default  | Meaning                                      |
//! |----------------|-----------|----------|----------------------------------------------|
//! | `radius`       | float     | 1        | radius of the base circle at z = 0 (> 0)     |
//! | `height`       | float     | 1        | height h of the apex (≠ 0)                   |
//! | `phimax`       | float     | 360      | sweep angle in degrees, clamped to [0, 360]  |
//! | `flip_normals` | boolean   | false    | normals reversed                             |
//! | `to_world`     | transform | identity | object → world; a similarity                 |

use glam::{DMat4, DVec3};

use crate::diagnostic::Result;
use crate::properties::Props;

use super::hyperboloid::place;
use super::revolved::SurfaceOfRevolution;

/// pbrt-v3's cone (a [`super::Profile::Hyperboloid`] once placed).
pub struct Cone;

impl Cone {
    /// The `cone` shape: reads `radius`, `height` and `phimax` and places them
    /// by `to_world` (render space, read by the loader with `flip_normals`).
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<SurfaceOfRevolution> {
        let radius = props.float("radius", 1.0)?;
        let height = props.float("height", 1.0)?;
        let phimax = props.float("phimax", 360.0)?;
        if !(radius > 0.0) {
            return Err(props.error(format!("'radius' must be positive, got {radius}")));
        }
        if !(height.abs() > 0.0) {
            return Err(props.error(format!("'height' must be nonzero, got {height}")));
        }
        let segment = (DVec3::new(radius, 0.0, 0.0), DVec3::new(0.0, 0.0, height), phimax);
        place(props, segment, to_world, flip_normals, "cone")
    }
}

/// The cone's own parameters; its intersection, uv, derivatives and the
/// chi-square of its area sampling are tested with the other swept shapes in
/// [`super::revolved`]'s tests.
#[cfg(test)]
mod tests {
    use super::*;
    use crate::properties::with_props;

    fn read(xml: &str) -> Result<SurfaceOfRevolution> {
        with_props(&format!(r#"<shape type="cone">{xml}</shape>"#), |p| Cone::from_props(p, DMat4::IDENTITY, false))
    }

    #[test]
    fn defaults_are_pbrts_and_the_area_is_the_closed_form() {
        // r = h = 1, φ_max = 2π: area φ_max·r·√(r² + h²)/2 = π√2.
        let unit = read("").unwrap();
        let expected = std::f64::consts::PI * 2f64.sqrt();
        assert!((unit.area() as f64 - expected).abs() < 1e-5 * expected, "{}", unit.area());
        // A half cone of radius 2, height 3: φ_max·2·√13/2.
        let half = read(
            r#"<float name="radius" value="2"/><float name="height" value="3"/><float name="phimax" value="180"/>"#,
        )
        .unwrap();
        let expected = std::f64::consts::PI * 13f64.sqrt();
        assert!((half.area() as f64 - expected).abs() < 1e-5 * expected, "{}", half.area());
    }

    #[test]
    fn bad_parameters_are_errors() {
        for (xml, needle) in [
            (r#"<float name="radius" value="0"/>"#, "'radius' must be positive, got 0"),
            (r#"<float name="radius" value="-1"/>"#, "'radius' must be positive"),
            (r#"<float name="height" value="0"/>"#, "'height' must be nonzero, got 0"),
        ] {
            let e = read(xml).err().unwrap_or_else(|| panic!("{xml} is accepted"));
            assert!(e.to_string().contains(needle), "{xml}: {e}");
        }
    }
}
