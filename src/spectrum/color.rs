//! The colour a path carries, as a type parameter of the render code: [`Rgb`]
//! (three linear sRGB channels, `render --mode rgb`) or [`Spectral4`] (the
//! radiance at a path's four hero wavelengths, `render --mode spectral`).
//!
//! Code generic over [`Color`] is monomorphized per mode: with `C = Rgb`
//! every operation is the one the code did on `Rgb` before it was generic
//! (the same floats in the same order, bit-identical images), and the
//! spectral instance is a separate compilation, so no sample pays a
//! run-time branch on the mode.
//!
//! Both are glam vectors (`Vec3`, `Vec4`): the arithmetic is glam's, lane by
//! lane (for `Spectral4` lane i is wavelength λ_i of
//! [`super::wavelengths::HeroWavelengths`]).

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign};

use crate::math::Rgb;

/// The radiance (or throughput, reflectance) at a path's
/// [`super::wavelengths::HERO_WAVELENGTHS`] = 4 wavelengths (Mitsuba's
/// `Spectrum<Float, 4>`).
pub type Spectral4 = glam::Vec4;

/// What the render code does to a colour: lane-wise arithmetic, the
/// largest lane (Russian roulette) and the constants.
pub trait Color:
    Copy
    + Debug
    + PartialEq
    + Send
    + Sync
    + Add<Output = Self>
    + Mul<Output = Self>
    + Mul<f32, Output = Self>
    + Div<f32, Output = Self>
    + AddAssign
    + MulAssign
    + MulAssign<f32>
    + DivAssign<f32>
    + 'static
{
    /// All lanes 0.
    const ZERO: Self;
    /// All lanes 1.
    const ONE: Self;
    /// The largest lane.
    fn max_lane(self) -> f32;
}

/// `Color` for a glam vector type: its own constants and lane maximum.
macro_rules! glam_color {
    ($($t:ty),*) => {$(
        impl Color for $t {
            const ZERO: Self = <$t>::ZERO;
            const ONE: Self = <$t>::ONE;
            #[inline(always)]
            fn max_lane(self) -> f32 {
                self.max_element()
            }
        }
    )*};
}

glam_color!(Rgb, Spectral4);

#[cfg(test)]
mod tests {
    use super::*;

    fn generic_ops<C: Color>(a: C, b: C) -> (C, f32) {
        let mut c = a * b + C::ONE;
        c *= 2.0;
        c /= 4.0;
        (c, c.max_lane())
    }

    #[test]
    fn the_generic_arithmetic_is_the_types_own() {
        let (a, b) = (Rgb::new(0.1, 0.7, 0.3), Rgb::new(0.9, 0.2, 0.5));
        let (c, max) = generic_ops(a, b);
        assert_eq!(c, (a * b + Rgb::ONE) * 2.0 / 4.0);
        assert_eq!(max, c.max_element());
        let (s, max) = generic_ops(Spectral4::new(0.1, 0.2, 0.3, 0.9), Spectral4::splat(0.5));
        assert_eq!(s, Spectral4::new(0.525, 0.55, 0.575, 0.725));
        assert_eq!(max, 0.725);
    }
}
