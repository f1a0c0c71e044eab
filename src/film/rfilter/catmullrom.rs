//! Mitsuba's `catmullrom` filter: the Mitchell–Netravali cubic
//! ([`super::MitchellFilter`]) with B = 0, C = ½, i.e. the Catmull–Rom
//! spline, radius 2, evaluated as Mitsuba's build computes its own code
//! (the sum a₃x³ + a₂x² + a₁x + a₀ from the left, with the compiler's fused
//! multiply-adds: fma(a₁, x, fma(a₂, x², a₃x³)) + a₀), which near |x| = 2,
//! where the terms cancel, differs from `mitchell` with B = 0, C = ½ by
//! 5·10⁻⁵ relative:
//!
//! ```text
//! 6f(x) = 9|x|³ − 15|x|² + 6            for |x| < 1
//! 6f(x) = −3|x|³ + 15|x|² − 24|x| + 12  for 1 ≤ |x| < 2,  0 beyond
//! ```
//!
//! No parameters.

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::Props;

use super::mitchell::within_radius;
use super::ReconstructionFilter;

/// The Catmull–Rom filter (no parameters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CatmullRomFilter;

impl CatmullRomFilter {
    /// The Catmull–Rom filter (it takes no parameters).
    pub fn from_props(_props: &Props, _warnings: &mut Vec<Diagnostic>) -> Result<ReconstructionFilter> {
        Ok(ReconstructionFilter::CatmullRom)
    }

    /// f(x), the cubic above, as Mitsuba's `catmullrom.cpp` computes it.
    #[inline]
    pub fn eval(&self, x: f32) -> f32 {
        let (b, c) = (0.0f32, 0.5f32);
        let x = x.abs();
        let (x2, x3) = (x * x, x * x * x);
        let value = if x < 1.0 {
            (-18.0 + 12.0 * b + 6.0 * c).mul_add(x2, (12.0 - 9.0 * b - 6.0 * c) * x3) + (6.0 - 2.0 * b)
        } else {
            let cubic_and_square = (6.0 * b + 30.0 * c).mul_add(x2, (-b - 6.0 * c) * x3);
            (-12.0 * b - 48.0 * c).mul_add(x, cubic_and_square) + (8.0 * b + 24.0 * c)
        };
        within_radius(x, value)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{filter, matches_mitsuba};

    #[test]
    fn equals_mitsuba() {
        // mi.load_dict({'type': 'catmullrom'}).eval(x), Mitsuba 3.9.1 scalar_rgb, at tests::XS.
        let f = filter("catmullrom", "").unwrap();
        #[rustfmt::skip]
        matches_mitsuba(&f, 2.0, &[
            1.0, 0.9765000343322754, 0.8671875, 0.5625, 0.2265625, 0.0, -0.07350032031536102,
            -0.0625, -0.004500230308622122, 0.0, 0.0, 0.0,
        ]);
    }
}
