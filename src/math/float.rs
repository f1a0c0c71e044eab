//! Floating point error bounds and ray origin offsets (pbrt-v4, ch. 6.8).
//!
//! Intersection routines return a point `p` together with a conservative bound
//! `p_error` on the absolute error of each coordinate. A ray leaving the surface
//! starts at `p` pushed along the normal just past that error box, so it cannot
//! re-hit the surface it starts on, at any scene scale: no fixed epsilon.

use glam::Vec3;

/// Half the distance between 1 and the next f32: the unit roundoff `u`.
const MACHINE_EPSILON: f32 = f32::EPSILON * 0.5;

/// γ(n) = n·u / (1 − n·u): the bound on the relative error of n chained
/// floating point operations (Higham 2002).
#[inline]
pub fn gamma(n: i32) -> f32 {
    let nu = n as f32 * MACHINE_EPSILON;
    nu / (1.0 - nu)
}

/// The smallest f32 greater than `v` (identity for +∞ and NaN).
#[inline]
pub fn next_float_up(v: f32) -> f32 {
    if v.is_infinite() && v > 0.0 || v.is_nan() {
        return v;
    }
    let v = if v == -0.0 { 0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v >= 0.0 { bits + 1 } else { bits - 1 };
    f32::from_bits(bits)
}

/// The largest f32 less than `v` (identity for −∞ and NaN).
#[inline]
pub fn next_float_down(v: f32) -> f32 {
    if v.is_infinite() && v < 0.0 || v.is_nan() {
        return v;
    }
    let v = if v == 0.0 { -0.0 } else { v };
    let bits = v.to_bits();
    let bits = if v > 0.0 { bits - 1 } else { bits + 1 };
    f32::from_bits(bits)
}

/// The roots t0 ≤ t1 of a·t² − 2b·t + c = 0 (a > 0) from its discriminant
/// given as b² − a·c = a·disc with disc ≥ 0, which the caller computes
/// without cancellation (e.g. from a ray's distance to a center or an axis):
/// q = b + sign(b)·√(a·disc), roots c/q and q/a, neither of which subtracts
/// nearly equal numbers (Numerical Recipes §5.6). (0, 0) when q = 0.
#[inline]
pub fn stable_quadratic_roots(a: f64, b: f64, c: f64, disc: f64) -> (f64, f64) {
    let q = b + b.signum() * (a * disc).sqrt();
    if q == 0.0 {
        return (0.0, 0.0);
    }
    let (x, y) = (c / q, q / a);
    if x < y {
        (x, y)
    } else {
        (y, x)
    }
}

/// a·b − c·d with a single rounding: the f32 products are exact in f64, so
/// only the final subtraction and conversion round (as accurate as Kahan's
/// FMA algorithm, and fast on CPUs without FMA, where `mul_add` is a libm call).
#[inline]
pub fn difference_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    (a as f64 * b as f64 - c as f64 * d as f64) as f32
}

/// The origin for a ray leaving a surface point `p` (absolute error bound
/// `p_error`, geometric normal `n`) in direction `w`: `p` offset along ±n by
/// d = |n|·p_error, to the side `w` points to, then moved at least one more
/// ulp away from `p` (pbrt-v4's `OffsetRayOrigin`, whose per-axis
/// `NextFloatUp/Down` is replaced by the branch-free nudge |po|·2⁻²³, which
/// is ≥ 1 ulp of po, or the smallest normal float at 0).
#[inline]
pub fn offset_ray_origin(p: Vec3, p_error: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let d = n.abs().dot(p_error);
    let offset = if w.dot(n) < 0.0 { -(n * d) } else { n * d };
    let po = p + offset;
    let nudge = (po.abs() * f32::EPSILON).max(Vec3::splat(f32::MIN_POSITIVE));
    let moved = po + Vec3::select(offset.cmpgt(Vec3::ZERO), nudge, -nudge);
    Vec3::select(offset.cmpeq(Vec3::ZERO), po, moved)
}

/// `x` rounded to the nearest IEEE half-precision value (ties to even), as
/// f32: what storing a value in an f16 texture keeps. Overflow gives ±∞.
pub fn round_to_f16(x: f64) -> f32 {
    if !x.is_finite() || x == 0.0 {
        return x as f32;
    }
    let a = x.abs();
    // Largest finite half is 65504; values from 65520 on round to infinity.
    if a >= 65520.0 {
        return f32::INFINITY.copysign(x as f32);
    }
    // Exponent of a, floored at the smallest normal half (2^-14); half has
    // 10 fraction bits, so the spacing there is 2^(e - 10).
    let e = (((a.to_bits() >> 52) & 0x7ff) as i32 - 1023).max(-14);
    let step = 2f64.powi(e - 10);
    ((a / step).round_ties_even() * step).copysign(x) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_float_steps_one_ulp() {
        assert_eq!(next_float_up(1.0), 1.0 + f32::EPSILON);
        assert_eq!(next_float_down(1.0), 1.0 - f32::EPSILON / 2.0);
        assert!(next_float_up(0.0) > 0.0);
        assert!(next_float_down(0.0) < 0.0);
        assert_eq!(next_float_up(-1.0), -1.0 + f32::EPSILON / 2.0);
        assert_eq!(next_float_up(f32::INFINITY), f32::INFINITY);
    }

    #[test]
    fn difference_of_products_is_exact_where_naive_is_not() {
        let a = 33962.035f32;
        let b = 41563.4f32;
        let c = 7926.323f32;
        let d = 178085.0f32;
        let exact = a as f64 * b as f64 - c as f64 * d as f64;
        let dop = difference_of_products(a, b, c, d) as f64;
        assert!((dop - exact).abs() <= exact.abs() * 1e-7);
    }

    #[test]
    fn offset_moves_to_the_side_of_w_and_past_the_error() {
        let p = Vec3::new(1.0, 2.0, 3.0);
        let err = Vec3::splat(1e-6);
        let n = Vec3::Z;
        let up = offset_ray_origin(p, err, n, Vec3::new(0.3, 0.0, 1.0));
        let down = offset_ray_origin(p, err, n, Vec3::new(0.3, 0.0, -1.0));
        assert!(up.z > p.z + 1e-6 * 0.999);
        assert!(down.z < p.z - 1e-6 * 0.999);
        assert_eq!(up.x, p.x);
        // Always strictly past the offset point, also where the offset is tiny.
        let tiny = offset_ray_origin(Vec3::new(1e6, 0.0, 0.0), Vec3::splat(1e-30), Vec3::X, Vec3::X);
        assert!(tiny.x > 1e6);
        let zero = offset_ray_origin(Vec3::ZERO, Vec3::splat(0.0), Vec3::Z, Vec3::Z);
        assert_eq!(zero, Vec3::ZERO, "no error, no offset");
    }

    #[test]
    fn quadratic_roots_keep_both_digits() {
        // t² − 2e8·t + 1 = 0: roots 1e8 ± √(1e16 − 1); the naive small root
        // (b − √(b² − ac))/a cancels to 0 or 1.49e-8, the true one is 5e-9.
        let (small, large) = stable_quadratic_roots(1.0, 1e8, 1.0, 1e16 - 1.0);
        assert!((small - 5e-9).abs() <= 1e-24 && (large - 2e8).abs() <= 1e-7, "{small} {large}");
        // Sign of b negative: both roots negative, still ordered.
        assert_eq!(stable_quadratic_roots(1.0, -3.0, 8.0, 1.0), (-4.0, -2.0));
        assert_eq!(stable_quadratic_roots(2.0, 0.0, 0.0, 0.0), (0.0, 0.0));
    }

    #[test]
    fn half_rounding() {
        assert_eq!(round_to_f16(1.0), 1.0);
        assert_eq!(round_to_f16(0.79332835), 1625.0 / 2048.0); // measured in Mitsuba's 16-bit PNG textures
        assert_eq!(round_to_f16(1.0 + 1.0 / 2048.0), 1.0); // tie to even
        assert_eq!(round_to_f16(1.0 + 3.0 / 2048.0), 1.0 + 2.0 / 1024.0);
        assert_eq!(round_to_f16(65504.0), 65504.0);
        assert_eq!(round_to_f16(1e6), f32::INFINITY);
        assert_eq!(round_to_f16(-2.0f64.powi(-24)), -(2.0f32.powi(-24))); // smallest subnormal
        assert_eq!(round_to_f16(2.0f64.powi(-26)), 0.0);
    }
}
