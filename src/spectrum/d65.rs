//! Mitsuba's `d65` spectrum: the CIE standard illuminant D65, optionally
//! times an sRGB `color`, times `scale`.
//!
//! In Mitsuba's RGB variants D65 is the white of sRGB, so the plugin expands
//! (`D65Spectrum::expand` in `src/spectra/d65.cpp`) into a `uniform` spectrum
//! of value `scale`, or, with `color`, into an unbounded `srgb` spectrum of
//! colour `scale · color`: in RGB
//!
//! ```text
//! d65 = scale · color    (color = (1, 1, 1) when absent)
//! ```
//!
//! (checked with `mi.load_dict` in `scalar_rgb`: `{'type': 'd65', 'scale':
//! 2.5}` evaluates to (2.5, 2.5, 2.5), and with `'color': [0.2, 0.4, 0.8],
//! 'scale': 3` to (0.6, 1.2, 2.4)). A uniform D65 is therefore not the
//! equal-energy colour of a `<spectrum value="…"/>` emission (see the
//! [module documentation](super)).
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | color | rgb | (1, 1, 1) | sRGB colour multiplied with D65 |
//! | scale | float | 1 | scale factor |
//!
//! Mitsuba also takes a nested texture instead of `color` (in RGB the
//! texture itself, `scale` ignored); penumbra does not (an error).

use crate::math::Rgb;

/// Mitsuba's `d65` spectrum in an RGB variant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct D65 {
    /// The `color` parameter (white when absent).
    pub color: Rgb,
    /// The `scale` parameter.
    pub scale: f32,
}

impl D65 {
    /// The linear sRGB value, as Mitsuba's RGB variants expand it:
    /// `scale · color`.
    pub fn to_srgb(&self) -> Rgb {
        self.color * self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d65_is_scale_times_color_as_in_mitsuba_rgb() {
        // The values mi.load_dict gives in scalar_rgb.
        let white = D65 { color: Rgb::ONE, scale: 2.5 };
        assert_eq!(white.to_srgb(), Rgb::splat(2.5));
        let colored = D65 { color: Rgb::new(0.2, 0.4, 0.8), scale: 3.0 };
        let c = colored.to_srgb();
        assert!((c - Rgb::new(0.6, 1.2, 2.4)).abs().max_element() < 1e-6, "{c:?}");
    }
}
