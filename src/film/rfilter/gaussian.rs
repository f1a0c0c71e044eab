//! Mitsuba's `gaussian` filter: a Gaussian of standard deviation σ, cut off
//! at r = 4σ and shifted down to reach 0 there,
//!
//! ```text
//! f(x) = max(0, P(x²)),   P(t) ≈ exp(−t/(2σ²)) − exp(−r²/(2σ²))  on t ∈ [0, r²]
//! ```
//!
//! with P Mitsuba's degree-9 minimax polynomial of exp(−u/2) on u ∈ [0, 16]
//! (coefficients cₖ/σ²ᵏ in f32, c₀ lowered by P(r²) so that P(r²) = 0),
//! evaluated by Estrin's scheme with fused multiply-adds as Dr.Jit does:
//! f(0) = 0.99925, f(σ) = 0.6064. This is what Mitsuba's CPU variants
//! evaluate (its CUDA variants use exp2 instead; the two differ by < 10⁻³).
//! The default filter of a film without `<rfilter>`.
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | `stddev` | float | 0.5 | the standard deviation σ in pixels (> 0); the radius is 4σ |

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::Props;

use super::ReconstructionFilter;

/// Mitsuba's default standard deviation.
pub(super) const DEFAULT_STDDEV: f32 = 0.5;

/// Mitsuba's Remez fit to exp(−u/2) on [0, 16] (`gaussian.cpp`).
const REMEZ: [f64; 10] = [
    9.992604880e-1,
    -4.977025247e-1,
    1.222248550e-1,
    -1.932406282e-2,
    2.136713061e-3,
    -1.679873860e-4,
    9.202145248e-6,
    -3.329417433e-7,
    7.128382794e-9,
    -6.821193280e-11,
];

/// The Gaussian filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaussianFilter {
    stddev: f32,
    radius: f32,
    coefficients: [f32; 10],
}

/// Dr.Jit's `estrin_impl`: pairs c₂ᵢ + t·c₂ᵢ₊₁, then recursively in t².
fn estrin(t: f32, coefficients: &[f32]) -> f32 {
    if coefficients.len() == 1 {
        return coefficients[0];
    }
    let mut paired: Vec<f32> =
        coefficients.chunks(2).map(|c| if c.len() == 2 { t.mul_add(c[1], c[0]) } else { c[0] }).collect();
    if paired.len() == 1 {
        return paired.remove(0);
    }
    estrin(t * t, &paired)
}

impl GaussianFilter {
    /// The filter of standard deviation `stddev` (> 0).
    pub fn new(stddev: f32) -> Self {
        let radius = 4.0 * stddev;
        let mut coefficients = [0f32; 10];
        let mut scale = 1f64;
        for (c, remez) in coefficients.iter_mut().zip(REMEZ) {
            *c = (remez * scale) as f32;
            scale /= (stddev as f64) * (stddev as f64);
        }
        coefficients[0] -= estrin(radius * radius, &coefficients);
        Self { stddev, radius, coefficients }
    }

    /// Reads `stddev`.
    pub fn from_props(props: &Props, _warnings: &mut Vec<Diagnostic>) -> Result<ReconstructionFilter> {
        let stddev = props.float("stddev", DEFAULT_STDDEV as f64)? as f32;
        if !(stddev > 0.0) {
            return Err(props.error(format!("parameter 'stddev' must be positive, got {stddev}")));
        }
        Ok(ReconstructionFilter::Gaussian(GaussianFilter::new(stddev)))
    }

    /// The standard deviation σ.
    pub fn stddev(&self) -> f32 {
        self.stddev
    }

    /// The radius 4σ.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// max(0, P(x²)).
    #[inline]
    pub fn eval(&self, x: f32) -> f32 {
        let c = &self.coefficients;
        // estrin() unrolled for 10 coefficients (no allocation per call).
        let t = x * x;
        let t2 = t * t;
        let t4 = t2 * t2;
        let p01 = t.mul_add(c[1], c[0]);
        let p23 = t.mul_add(c[3], c[2]);
        let p45 = t.mul_add(c[5], c[4]);
        let p67 = t.mul_add(c[7], c[6]);
        let p89 = t.mul_add(c[9], c[8]);
        let q0 = t2.mul_add(p23, p01);
        let q1 = t2.mul_add(p67, p45);
        let q2 = p89;
        let r0 = t4.mul_add(q1, q0);
        let r1 = q2;
        (t4 * t4).mul_add(r1, r0).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{filter, matches_mitsuba};
    use super::*;

    #[test]
    fn equals_mitsuba() {
        // mi.load_dict({'type': 'gaussian', ...}).eval(x), Mitsuba 3.9.1 scalar_rgb, at tests::XS.
        let f = filter("gaussian", "").unwrap();
        #[rustfmt::skip]
        matches_mitsuba(&f, 2.0, &[
            0.999247133731842, 0.979533314704895, 0.8821667432785034, 0.606423020362854,
            0.32424256205558777, 0.13496048748493195, 0.033704567700624466, 0.010758209973573685,
            0.0003878818533848971, 0.0, 0.0, 0.0,
        ]);
        let f = filter("gaussian", r#"<float name="stddev" value="0.25"/>"#).unwrap();
        #[rustfmt::skip]
        matches_mitsuba(&f, 1.0, &[
            0.999247133731842, 0.9226658940315247, 0.606423020362854, 0.13496048748493195,
            0.010758209973573685, 1.9073486328125e-06, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ]);
        // Just beyond the radius the polynomial is positive again, in Mitsuba
        // too (the splat never evaluates it there: it visits only the pixels
        // whose centres are within the radius).
        assert_eq!(f.eval(1.001) as f64, 7.248421752592549e-06);
    }

    #[test]
    fn the_unrolled_polynomial_is_estrins_scheme() {
        let f = GaussianFilter::new(0.7);
        for x in [0.0f32, 0.3, 1.1, 2.0, 2.7] {
            assert_eq!(f.eval(x), estrin(x * x, &f.coefficients).max(0.0), "at {x}");
            let exact = (-(x as f64).powi(2) / (2.0 * 0.49)).exp() - (-8.0f64).exp();
            assert!((f.eval(x) as f64 - exact).abs() < 1e-3, "at {x}: {} vs {exact}", f.eval(x));
        }
    }

    #[test]
    fn bad_stddev_is_an_error() {
        for bad in ["0", "-0.5"] {
            let e = filter("gaussian", &format!(r#"<float name="stddev" value="{bad}"/>"#)).unwrap_err().to_string();
            assert!(e.contains("parameter 'stddev' must be positive"), "{e}");
        }
    }
}
