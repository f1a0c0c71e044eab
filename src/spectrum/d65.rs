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
//!
//! # As a spectral function
//!
//! In Mitsuba's spectral variants (`D65Spectrum::eval`) the plugin is the
//! D65 illuminant (normalized to luminance 1, [`super::cie_d65`]) times
//! `scale`, times, with a `color`, the upsampled emission shape of
//! [`super::upsampling::upsampled_emission`]:
//!
//! ```text
//! d65(λ) = scale · D65(λ) · f · s_{color/f}(λ),   f = 2 max(color)
//! ```
//!
//! (the colour scaled so its largest component is ½ before the lookup, then
//! scaled back). Without a colour (white) it is scale · D65(λ) exactly, which
//! the spectral film maps to RGB (scale, scale, scale)
//! ([`super::tristimulus`]).

use super::upsampling::upsampled_emission;
use super::{cie_d65, SpectralFunction};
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

impl SpectralFunction for D65 {
    /// scale · D65(λ) · f · s_{color/f}(λ) (the table lookup is made per
    /// call: a renderer keeps [`upsampled_emission`]'s result instead).
    fn eval(&self, wavelength: f64) -> f64 {
        let d65 = cie_d65(wavelength) * f64::from(self.scale);
        if self.color == Rgb::ONE {
            return d65;
        }
        let shape = upsampled_emission(self.color.to_array());
        d65 * f64::from(shape.factor) * f64::from(shape.shape.eval(wavelength as f32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn as_a_spectral_function_it_is_mitsubas() {
        let white = D65 { color: Rgb::ONE, scale: 2.5 };
        assert_eq!(white.eval(560.0), 2.5 * cie_d65(560.0));
        // Mitsuba 3.9.1 scalar_spectral, {'type': 'd65', 'color': [0.3, 0.6,
        // 0.9]} at 400, 500, 600, 700 nm (its own table: close, not equal).
        let colored = D65 { color: Rgb::new(0.3, 0.6, 0.9), scale: 1.0 };
        let mitsuba = [0.819588, 0.81118, 0.385007, 0.147364];
        for (lambda, m) in [400.0, 500.0, 600.0, 700.0].iter().zip(mitsuba) {
            let v = colored.eval(*lambda);
            assert!((v - m).abs() < 0.03 * m.max(0.3), "{lambda}: {v} vs {m}");
        }
    }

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
