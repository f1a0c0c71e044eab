//! Warps from the unit square [0,1)² to points and directions, each with its
//! density (the measure is stated) and its inverse.

use glam::{Vec2, Vec3};

use crate::math::{safe_sqrt, INV_FOUR_PI, INV_PI, INV_TWO_PI, PI};

/// Shirley–Chiu concentric map of the square onto the unit disk: area
/// preserving up to the constant π/4, low distortion. Density 1/π (area).
#[inline]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let offset = 2.0 * u - Vec2::ONE;
    if offset.x == 0.0 && offset.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if offset.x.abs() > offset.y.abs() {
        (offset.x, 0.25 * PI * (offset.y / offset.x))
    } else {
        (offset.y, 0.5 * PI - 0.25 * PI * (offset.x / offset.y))
    };
    let (sin, cos) = theta.sin_cos();
    Vec2::new(r * cos, r * sin)
}

/// Inverse of [`sample_concentric_disk`].
pub fn invert_concentric_disk(p: Vec2) -> Vec2 {
    let r = p.length();
    if r == 0.0 {
        return Vec2::splat(0.5);
    }
    let mut phi = p.y.atan2(p.x);
    if phi < -0.25 * PI {
        phi += 2.0 * PI;
    }
    let (a, b) = if phi < 0.25 * PI {
        (r, phi * a_factor(r))
    } else if phi < 0.75 * PI {
        (-(phi - 0.5 * PI) * a_factor(r), r)
    } else if phi < 1.25 * PI {
        (-r, -(phi - PI) * a_factor(r))
    } else {
        ((phi - 1.5 * PI) * a_factor(r), -r)
    };
    Vec2::new(0.5 * (a + 1.0), 0.5 * (b + 1.0))
}

#[inline]
fn a_factor(r: f32) -> f32 {
    4.0 * r / PI
}

/// Cosine-weighted direction on the hemisphere z ≥ 0 (Malley's method on the
/// concentric disk). Density [`cosine_hemisphere_pdf`] in solid angle.
#[inline]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_concentric_disk(u);
    let z = safe_sqrt(1.0 - d.length_squared());
    Vec3::new(d.x, d.y, z)
}

/// cos θ / π for z > 0, else 0 (per steradian).
#[inline]
pub fn cosine_hemisphere_pdf(w: Vec3) -> f32 {
    if w.z > 0.0 {
        w.z * INV_PI
    } else {
        0.0
    }
}

/// Inverse of [`sample_cosine_hemisphere`].
pub fn invert_cosine_hemisphere(w: Vec3) -> Vec2 {
    invert_concentric_disk(Vec2::new(w.x, w.y))
}

/// Uniform direction on the unit sphere. Density 1/(4π) per steradian.
#[inline]
pub fn sample_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = safe_sqrt(1.0 - z * z);
    let (sin, cos) = (2.0 * PI * u.y).sin_cos();
    Vec3::new(r * cos, r * sin, z)
}

/// 1/(4π) per steradian.
#[inline]
pub fn uniform_sphere_pdf() -> f32 {
    INV_FOUR_PI
}

/// Inverse of [`sample_uniform_sphere`].
pub fn invert_uniform_sphere(w: Vec3) -> Vec2 {
    let mut phi = w.y.atan2(w.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    Vec2::new(0.5 * (1.0 - w.z), phi * INV_TWO_PI)
}

/// Uniform direction in the cone of half-angle θmax around +z, given
/// 1 − cos θmax (passed directly so tiny cones keep their precision).
/// Density [`uniform_cone_pdf`] per steradian.
#[inline]
pub fn sample_uniform_cone(u: Vec2, one_minus_cos_max: f32) -> Vec3 {
    let one_minus_cos = u.x * one_minus_cos_max;
    let cos = 1.0 - one_minus_cos;
    // sin² = (1 − cos)(1 + cos), accurate when cos ≈ 1.
    let sin = safe_sqrt(one_minus_cos * (2.0 - one_minus_cos));
    let (sp, cp) = (2.0 * PI * u.y).sin_cos();
    Vec3::new(sin * cp, sin * sp, cos)
}

/// 1 / (2π (1 − cos θmax)) per steradian.
#[inline]
pub fn uniform_cone_pdf(one_minus_cos_max: f32) -> f32 {
    INV_TWO_PI / one_minus_cos_max
}

/// Uniform point on a triangle as barycentrics (b1, b2) of vertices 1 and 2
/// (b0 = 1 − b1 − b2). Density 2 per unit of the triangle's parameter area,
/// i.e. 1/A on a triangle of area A.
#[inline]
pub fn sample_uniform_triangle(u: Vec2) -> Vec2 {
    let t = safe_sqrt(1.0 - u.x);
    Vec2::new(1.0 - t, t * u.y)
}

/// Inverse of [`sample_uniform_triangle`].
pub fn invert_uniform_triangle(b: Vec2) -> Vec2 {
    let t = 1.0 - b.x;
    let ux = 1.0 - t * t;
    let uy = if t > 0.0 { b.y / t } else { 0.0 };
    Vec2::new(ux, uy)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> impl Iterator<Item = Vec2> {
        (0..n * n).map(move |i| Vec2::new(((i % n) as f32 + 0.37) / n as f32, ((i / n) as f32 + 0.61) / n as f32))
    }

    #[test]
    fn warps_invert() {
        for u in grid(23) {
            let w = sample_cosine_hemisphere(u);
            assert!((w.length() - 1.0).abs() < 1e-5 && w.z >= 0.0);
            assert!((invert_cosine_hemisphere(w) - u).length() < 1e-4, "{u:?}");
            let s = sample_uniform_sphere(u);
            assert!((invert_uniform_sphere(s) - u).length() < 1e-4);
            let b = sample_uniform_triangle(u);
            assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0 + 1e-6);
            assert!((invert_uniform_triangle(b) - u).length() < 1e-4);
        }
    }

    #[test]
    fn cone_samples_stay_in_the_cone_even_when_tiny() {
        for omc in [1.0f32, 0.3, 1e-4, 1e-12] {
            for u in grid(9) {
                let w = sample_uniform_cone(u, omc);
                assert!((w.length() - 1.0).abs() < 1e-5);
                assert!(1.0 - w.z <= omc * 1.0001 + 1e-7);
            }
            assert!(uniform_cone_pdf(omc).is_finite());
        }
    }

    /// ∫ pdf dω = 1, by midpoint quadrature in (cos θ, φ).
    #[test]
    fn cosine_pdf_integrates_to_one() {
        let n = 400;
        let mut sum = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let z = (i as f32 + 0.5) / n as f32 * 2.0 - 1.0;
                let phi = (j as f32 + 0.5) / n as f32 * 2.0 * PI;
                let r = safe_sqrt(1.0 - z * z);
                let w = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                sum += cosine_hemisphere_pdf(w) as f64 * (2.0 / n as f64) * (2.0 * std::f64::consts::PI / n as f64);
            }
        }
        assert!((sum - 1.0).abs() < 1e-4, "{sum}");
    }
}
