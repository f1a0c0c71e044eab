//! Mitsuba's `tent` filter: f(x) = max(0, 1 − |x|/r), radius r.
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | `radius` | float | 1.0 | the radius r of the tent, in pixels (> 0) |

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::Props;

use super::ReconstructionFilter;

/// The tent (triangle) filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TentFilter {
    radius: f32,
    inv_radius: f32,
}

impl TentFilter {
    /// Reads `radius`.
    pub fn from_props(props: &Props, _warnings: &mut Vec<Diagnostic>) -> Result<ReconstructionFilter> {
        let radius = props.float("radius", 1.0)? as f32;
        if !(radius > 0.0) {
            return Err(props.error(format!("parameter 'radius' must be positive, got {radius}")));
        }
        Ok(ReconstructionFilter::Tent(TentFilter { radius, inv_radius: 1.0 / radius }))
    }

    /// The radius r.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// max(0, 1 − |x·(1/r)|), as Mitsuba computes it.
    #[inline]
    pub fn eval(&self, x: f32) -> f32 {
        (1.0 - (x * self.inv_radius).abs()).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{filter, matches_mitsuba};

    #[test]
    fn equals_mitsuba() {
        // mi.load_dict({'type': 'tent', ...}).eval(x), Mitsuba 3.9.1 scalar_rgb, at tests::XS.
        let f = filter("tent", "").unwrap();
        matches_mitsuba(&f, 1.0, &[1.0, 0.9, 0.75, 0.5, 0.25, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let f = filter("tent", r#"<float name="radius" value="1.25"/>"#).unwrap();
        matches_mitsuba(&f, 1.25, &[1.0, 0.92, 0.8, 0.6, 0.39999998, 0.19999999, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(f.border(), 1);
    }

    #[test]
    fn bad_radius_is_an_error() {
        for bad in ["0", "-1"] {
            let e = filter("tent", &format!(r#"<float name="radius" value="{bad}"/>"#)).unwrap_err().to_string();
            assert!(e.contains("parameter 'radius' must be positive"), "{e}");
        }
    }
}
