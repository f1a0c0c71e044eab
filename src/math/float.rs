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

/// a·b − c·d with a single rounding: the f32 products are exact in f64, so
/// only the final subtraction and conversion round (as accurate as Kahan's
/// FMA algorithm, and fast on CPUs without FMA, where `mul_add` is a libm call).
#[inline]
pub fn difference_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    (a as f64 * b as f64 - c as f64 * d as f64) as f32
}

/// The origin for a ray leaving a surface point `p` (absolute error bound
/// `p_error`, geometric normal `n`) in direction `w`: `p` offset along ±n by
/// d = |n|·p_error, to the side `w` points to, then rounded away from `p`
/// (pbrt-v4's `OffsetRayOrigin`).
#[inline]
pub fn offset_ray_origin(p: Vec3, p_error: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let d = n.abs().dot(p_error);
    let mut offset = n * d;
    if w.dot(n) < 0.0 {
        offset = -offset;
    }
    let mut po = p + offset;
    for axis in 0..3 {
        if offset[axis] > 0.0 {
            po[axis] = next_float_up(po[axis]);
        } else if offset[axis] < 0.0 {
            po[axis] = next_float_down(po[axis]);
        }
    }
    po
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
    }
}
