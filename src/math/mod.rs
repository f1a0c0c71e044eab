//! The bottom layer: vectors, frames, transforms, rays, colors and robust floating point helpers.

pub mod dual;
pub mod expression;
mod float;
mod frame;
pub mod interval;
pub mod quadrature;
pub mod quartic;
mod ray;
pub mod special;
pub mod transform;

pub use float::{
    difference_of_products, gamma, next_float_down, next_float_up, offset_ray_origin, round_to_f16,
    stable_quadratic_roots,
};
pub use frame::{orthonormal_basis, BasisScalar, Frame};
pub use ray::Ray;

pub use glam::{DMat4, DVec3, Mat3, Vec2, Vec3};

/// Linear RGB radiometric quantity (radiance, reflectance, throughput, ...).
pub type Rgb = Vec3;

/// π as f32.
pub const PI: f32 = std::f32::consts::PI;
/// 1/π.
pub const INV_PI: f32 = std::f32::consts::FRAC_1_PI;
/// 1/(2π).
pub const INV_TWO_PI: f32 = 0.5 * std::f32::consts::FRAC_1_PI;
/// 1/(4π).
pub const INV_FOUR_PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;

/// Luminance Y of a linear sRGB / Rec. 709 color (the coefficients Mitsuba uses).
#[inline]
pub fn luminance(c: Rgb) -> f32 {
    0.212671 * c.x + 0.715160 * c.y + 0.072169 * c.z
}

/// True when all three channels are finite.
#[inline]
pub fn is_finite_rgb(c: Rgb) -> bool {
    c.x.is_finite() && c.y.is_finite() && c.z.is_finite()
}

/// `sqrt(max(x, 0))`: a square root that tolerates rounding below zero.
#[inline]
pub fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// `acos` clamped to [-1, 1].
#[inline]
pub fn safe_acos(x: f32) -> f32 {
    x.clamp(-1.0, 1.0).acos()
}
