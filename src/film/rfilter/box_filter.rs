//! Mitsuba's `box` filter: f(x) = 1 for −½ ≤ x < ½, else 0; radius ½.
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | `radius` | float | 0.5 | not a parameter in Mitsuba 3 (its box is always ½); accepted, other values render as ½ with a warning |
//!
//! Each sample lands in its own pixel with weight 1, so a pixel is the mean
//! of its own samples: the film's fast path, with no splatting at all.

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::Props;

use super::ReconstructionFilter;

/// The box filter's radius.
pub(super) const RADIUS: f32 = 0.5;

/// The box filter (no parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxFilter;

impl BoxFilter {
    /// Reads `radius` (only ½ is rendered as given).
    pub fn from_props(props: &Props, warnings: &mut Vec<Diagnostic>) -> Result<ReconstructionFilter> {
        let radius = props.float("radius", RADIUS as f64)?;
        if radius != RADIUS as f64 {
            warnings.push(props.error("box filters other than radius 0.5 are rendered as radius 0.5"));
        }
        Ok(ReconstructionFilter::Box)
    }

    /// f(x) = 1 on [−½, ½).
    #[inline]
    pub fn eval(&self, x: f32) -> f32 {
        f32::from(u8::from((-0.5..0.5).contains(&x)))
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{filter, XS};

    #[test]
    fn equals_mitsuba() {
        // mi.load_dict({'type': 'box'}).eval(x), Mitsuba 3.9.1 scalar_rgb, at tests::XS.
        let mitsuba = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let f = filter("box", "").unwrap();
        assert!(f.is_box());
        for (&x, e) in XS.iter().zip(mitsuba) {
            assert_eq!(f.eval(x), e, "at {x}");
        }
        // 1 on [−½, ½): the one point where it is not even is ½.
        assert_eq!((f.eval(-0.5), f.eval(0.5), f.eval(-0.25)), (1.0, 0.0, 1.0));
        assert_eq!((f.radius(), f.border(), f.max_footprint()), (0.5, 0, 2));
    }

    #[test]
    fn other_radii_warn() {
        let mut warnings = Vec::new();
        let text = r#"<rfilter type="box"><float name="radius" value="1"/></rfilter>"#;
        let f = crate::properties::with_props(text, |p| super::BoxFilter::from_props(p, &mut warnings)).unwrap();
        assert!(f.is_box());
        assert!(warnings[0].to_string().contains("rendered as radius 0.5"), "{warnings:?}");
    }
}
