//! Mitsuba's `lanczos` filter: the sinc windowed by a wider sinc, radius
//! r = `lobes`,
//!
//! ```text
//! f(x) = sin(π|x|)·sin(π|x|/r) / ((π|x|)·(π|x|/r))   for ε ≤ |x| ≤ r,
//! f(x) = 1 for |x| < ε = 2⁻²⁴,   0 for |x| > r.
//! ```
//!
//! Negative lobes between the integers beyond 1: ringing at sharp edges.
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | `lobes` | integer | 3 | the number of lobes on each side, the radius (1 to 32) |

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::Props;

use super::{ReconstructionFilter, MAX_RADIUS};

/// The Lanczos sinc filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LanczosFilter {
    radius: f32,
}

impl LanczosFilter {
    /// Reads `lobes`.
    pub fn from_props(props: &Props, _warnings: &mut Vec<Diagnostic>) -> Result<ReconstructionFilter> {
        let lobes = props.integer_in("lobes", 3, 1, MAX_RADIUS as i64)?;
        Ok(ReconstructionFilter::Lanczos(LanczosFilter { radius: lobes as f32 }))
    }

    /// The radius (the number of lobes).
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// f(x) as above, in f32 as Mitsuba computes it.
    #[inline]
    pub fn eval(&self, x: f32) -> f32 {
        let x = x.abs();
        if x < f32::EPSILON / 2.0 {
            return 1.0;
        }
        if x > self.radius {
            return 0.0;
        }
        let x1 = std::f32::consts::PI * x;
        let x2 = x1 / self.radius;
        (x1.sin() * x2.sin()) / (x1 * x2)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{filter, matches_mitsuba};

    #[test]
    fn equals_mitsuba() {
        // mi.load_dict({'type': 'lanczos', ...}).eval(x), Mitsuba 3.9.1 scalar_rgb, at tests::XS.
        let f = filter("lanczos", "").unwrap();
        #[rustfmt::skip]
        matches_mitsuba(&f, 3.0, &[
            1.0, 0.9818348288536072, 0.8900670409202576, 0.6079270839691162, 0.2701898217201233,
            -2.3013184247133722e-08, -0.1423301249742508, -0.13509491086006165, -0.023769866675138474,
            0.027432696893811226, 0.001167455455288291, 0.0,
        ]);
        let f = filter("lanczos", r#"<integer name="lobes" value="2"/>"#).unwrap();
        #[rustfmt::skip]
        matches_mitsuba(&f, 2.0, &[
            1.0, 0.9795916080474854, 0.8773541450500488, 0.5731591582298279, 0.23534667491912842,
            -1.7715557021347195e-08, -0.08643349260091782, -0.06368435174226761, -0.002713549416512251,
            0.0, 0.0, 0.0,
        ]);
    }

    #[test]
    fn bad_lobes_are_an_error() {
        for bad in ["0", "-2", "100"] {
            let e = filter("lanczos", &format!(r#"<integer name="lobes" value="{bad}"/>"#)).unwrap_err().to_string();
            assert!(e.contains("lobes"), "{e}");
        }
    }
}
