//! Special functions in single precision, as Dr.Jit computes them
//! (drjit/math.h), so that code ported from Mitsuba takes the same values.

/// The error function erf(x) = 2/√π ∫₀ˣ e^(−t²) dt: Dr.Jit's single
/// precision fits (x·P(x²) on |x| < 1, 1 − 2^(Q(|x|)·|x|) beyond; at most
/// 3.8 ulp on [−6, 6]). erf(±∞) = ±1.
#[inline]
pub fn erf(x: f32) -> f32 {
    let xa = x.abs();
    if xa < 1.0 {
        let x2 = x * x;
        let c0 = horner(
            x2,
            &[
                f32::from_bits(0x3f906eba),  // 0x1.20dd74p+0
                -f32::from_bits(0x3ec09339), // 0x1.812672p-2
                f32::from_bits(0x3de7049a),  // 0x1.ce0934p-4
                -f32::from_bits(0x3cdad19a), // 0x1.b5a334p-6
                f32::from_bits(0x3ba1235a),  // 0x1.4246b4p-8
                -f32::from_bits(0x3a139fd6), // 0x1.273facp-11
            ],
        );
        return x * c0;
    }
    let c1 = horner(
        xa,
        &[
            -f32::from_bits(0x3fd06b8d), // 0x1.a0d71ap+0
            -f32::from_bits(0x3f6a8f1d), // 0x1.d51e3ap-1
            -f32::from_bits(0x3e1d4826), // 0x1.3a904cp-3
            f32::from_bits(0x3d0e1cae),  // 0x1.1c395cp-5
            -f32::from_bits(0x3bb42b5f), // 0x1.6856bep-8
            f32::from_bits(0x3a0c078f),  // 0x1.180f1ep-11
            -f32::from_bits(0x37c654fb), // 0x1.8ca9f6p-16
        ],
    );
    let xb = 1.0 - (c1 * xa).exp2();
    (if xb.is_finite() { xb } else { 1.0 }).copysign(x)
}

/// The inverse error function on (−1, 1), Giles' single precision
/// approximation ("Approximating the erfinv function", 2010), as Dr.Jit
/// has it: with w = −ln((1 − x)(1 + x)), erfinv(x) = x·P₁(w − 2.5) for
/// w < 5 and x·P₂(√w − 3) otherwise.
#[inline]
pub fn erfinv(x: f32) -> f32 {
    let w = -((1.0 - x) * (1.0 + x)).ln();
    let p = if w < 5.0 {
        horner(
            w - 2.5,
            &[
                1.501_409_4,
                0.246_640_73,
                -0.004_177_681_6,
                -0.001_253_725,
                0.000_218_580_87,
                -4.391_506_5e-6,
                -3.523_387_7e-6,
                3.432_739_4e-7,
                2.810_226_4e-8,
            ],
        )
    } else {
        horner(
            w.sqrt() - 3.0,
            &[
                2.832_976_8,
                1.001_674,
                0.009_438_870_5,
                -0.007_622_461_3,
                0.005_739_507_7,
                -0.003_673_428_4,
                0.001_349_343_2,
                0.000_100_950_56,
                -0.000_200_214_26,
            ],
        )
    };
    p * x
}

/// c₀ + c₁x + c₂x² + … by Horner's scheme.
#[inline(always)]
fn horner(x: f32, coefficients: &[f32]) -> f32 {
    coefficients.iter().rev().fold(0.0, |acc, &c| acc.mul_add(x, c))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// erf against its series / asymptotic values in f64, erfinv as its inverse.
    #[test]
    fn erf_and_its_inverse() {
        // erf(x) = 2/√π Σ (−1)ⁿ x^(2n+1) / (n! (2n+1)), summed in f64.
        let reference = |x: f64| {
            let (mut term, mut sum) = (x, 0.0);
            for n in 0..200 {
                sum += term / (2 * n + 1) as f64;
                term *= -x * x / (n + 1) as f64;
            }
            sum * 2.0 / std::f64::consts::PI.sqrt()
        };
        for i in -60..=60 {
            let x = i as f64 * 0.05;
            let e = erf(x as f32) as f64;
            assert!((e - reference(x)).abs() < 1e-6, "erf({x}) = {e}, want {}", reference(x));
        }
        assert_eq!(erf(f32::INFINITY), 1.0);
        assert_eq!(erf(f32::NEG_INFINITY), -1.0);
        assert_eq!(erf(10.0), 1.0);
        for i in -99..=99 {
            let y = i as f32 * 0.01;
            let x = erfinv(y);
            assert!((erf(x) - y).abs() < 2e-6, "erf(erfinv({y})) = {}", erf(x));
        }
    }
}
