//! Mitsuba's `mitchell` filter: the Mitchell–Netravali cubic of parameters
//! (B, C), radius 2,
//!
//! ```text
//!        ⎧ (12 − 9B − 6C)|x|³ + (−18 + 12B + 6C)|x|² + (6 − 2B)                  |x| < 1
//! 6f(x) =⎨ (−B − 6C)|x|³ + (6B + 30C)|x|² + (−12B − 48C)|x| + (8B + 24C)       1 ≤ |x| < 2
//!        ⎩ 0                                                                   otherwise
//! ```
//!
//! (Mitchell & Netravali 1988), evaluated with fused multiply-adds as
//! Mitsuba does. Negative lobes for 1 < |x| < 2. (Mitsuba's documentation
//! names the parameters A and B; its code reads `B` and `C`, as here.)
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | `B` | float | 1/3 | B of the paper |
//! | `C` | float | 1/3 | C of the paper |

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::Props;

use super::ReconstructionFilter;

/// The radius of the Mitchell–Netravali (and Catmull–Rom) filter.
pub(super) const RADIUS: f32 = 2.0;

/// The Mitchell–Netravali filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MitchellFilter {
    b: f32,
    c: f32,
}

impl MitchellFilter {
    /// The filter with parameters `b` and `c`.
    pub fn new(b: f32, c: f32) -> Self {
        Self { b, c }
    }

    /// Reads `B` and `C`.
    pub fn from_props(props: &Props, _warnings: &mut Vec<Diagnostic>) -> Result<ReconstructionFilter> {
        let b = props.float("B", 1.0 / 3.0)? as f32;
        let c = props.float("C", 1.0 / 3.0)? as f32;
        Ok(ReconstructionFilter::Mitchell(MitchellFilter::new(b, c)))
    }

    /// f(x), the piecewise cubic above.
    #[inline]
    pub fn eval(&self, x: f32) -> f32 {
        let (b, c) = (self.b, self.c);
        let x = x.abs();
        let (x2, x3) = (x * x, x * x * x);
        let inner = || (12.0 - 9.0 * b - 6.0 * c).mul_add(x3, (-18.0 + 12.0 * b + 6.0 * c).mul_add(x2, 6.0 - 2.0 * b));
        let outer = || {
            (-b - 6.0 * c)
                .mul_add(x3, (6.0 * b + 30.0 * c).mul_add(x2, (-12.0 * b - 48.0 * c).mul_add(x, 8.0 * b + 24.0 * c)))
        };
        within_radius(x, if x < 1.0 { inner() } else { outer() })
    }
}

/// f(x) from 6f(x) = `six_f`: (1/6)·6f inside the radius, 0 outside (the
/// tail both `mitchell` and `catmullrom` end with).
#[inline]
pub(super) fn within_radius(x: f32, six_f: f32) -> f32 {
    if x < RADIUS {
        (1.0 / 6.0) * six_f
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{filter, matches_mitsuba};

    #[test]
    fn equals_mitsuba() {
        // mi.load_dict({'type': 'mitchell', ...}).eval(x), Mitsuba 3.9.1 scalar_rgb, at tests::XS.
        let f = filter("mitchell", "").unwrap();
        #[rustfmt::skip]
        matches_mitsuba(&f, 2.0, &[
            0.888888955116272, 0.870055615901947, 0.7821180820465088, 0.5347222685813904,
            0.2560764253139496, 0.05555562302470207, -0.029944485053420067, -0.034721966832876205,
            -0.0029442464001476765, 0.0, 0.0, 0.0,
        ]);
        let f = filter("mitchell", r#"<float name="B" value="0.2"/><float name="C" value="0.4"/>"#).unwrap();
        #[rustfmt::skip]
        matches_mitsuba(&f, 2.0, &[
            0.9333333373069763, 0.9126333594322205, 0.8161457777023315, 0.5458332896232605,
            0.24427072703838348, 0.0333331823348999, -0.04736695438623428, -0.04583357274532318,
            -0.0035669850185513496, 0.0, 0.0, 0.0,
        ]);
    }
}
