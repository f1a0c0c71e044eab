//! Mitsuba's `srgb` spectrum (`src/spectra/srgb.cpp`): an sRGB colour. In
//! RGB mode it is the colour itself; as a spectral function it is the colour's
//! smooth upsampled reflectance spectrum (Jakob and Hanika 2019,
//! [`super::upsampling`]),
//!
//! ```text
//! s(λ) = S(c₀ λ² + c₁ λ + c₂),   (c₀, c₁, c₂) = fetch(color)
//! ```
//!
//! whose colour under D65 is `color` (round trip within 1e-3 over the
//! gamut, tested in [`super::upsampling_fit`]). It is what a bare
//! `<rgb name="reflectance" value="…"/>` becomes in Mitsuba's spectral
//! variants (`Properties::get_texture_impl`), and `<rgb>` of an unbounded
//! quantity too (`unbounded`). For emission Mitsuba uses [`super::D65`]
//! with the colour instead.
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | color | color | (required) | the linear sRGB colour, in [0, 1] unless `unbounded` |
//! | unbounded | boolean | false | allow components outside [0, 1] (set by Mitsuba for unbounded quantities) |
//!
//! Mitsuba refuses a bounded colour outside [0, 1] ("Invalid RGB reflectance
//! value …, must be in the range [0, 1]!"); so does [`SrgbSpectrum::new`].
//! For an unbounded colour above 1 Mitsuba's table lookup extrapolates
//! linearly along the scale axis (checked in `scalar_spectral`: (2, 0.5,
//! 0.5) gives coefficients (9.5e-5, −0.094, 23.2), a spectrum of another
//! colour, still below 1); penumbra clamps to [0, 1] first (see
//! [`super::upsampling`]). Neither is the colour: an unbounded spectrum
//! should be scaled (pbrt's `RGBUnboundedSpectrum`) — left to the generic
//! colour refactor.

use super::upsampling::{srgb_table, SigmoidPolynomial};
use super::SpectralFunction;
use crate::math::Rgb;

/// Mitsuba's `srgb` spectrum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SrgbSpectrum {
    /// The `color` parameter.
    pub color: Rgb,
    /// The upsampled spectrum of the colour.
    pub spectrum: SigmoidPolynomial,
}

impl SrgbSpectrum {
    /// The spectrum of `color`; an error (Mitsuba's message) for a component
    /// outside [0, 1] unless `unbounded`, or a non-finite one.
    pub fn new(color: Rgb, unbounded: bool) -> Result<Self, String> {
        if !color.is_finite() {
            return Err(format!("Invalid RGB value {color}, must be finite!"));
        }
        if !unbounded && (color.min_element() < 0.0 || color.max_element() > 1.0) {
            return Err(format!("Invalid RGB reflectance value {color}, must be in the range [0, 1]!"));
        }
        Ok(Self { color, spectrum: srgb_table().fetch(color.to_array()) })
    }

    /// The colour in RGB mode (Mitsuba's RGB variants: the colour itself).
    pub fn to_srgb(&self) -> Rgb {
        self.color
    }
}

impl SpectralFunction for SrgbSpectrum {
    fn eval(&self, wavelength: f64) -> f64 {
        f64::from(self.spectrum.eval(wavelength as f32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::upsampling_fit::Observer;

    #[test]
    fn bounded_colours_must_be_reflectances() {
        assert!(SrgbSpectrum::new(Rgb::new(0.2, 1.2, 0.5), false).unwrap_err().contains("range [0, 1]"));
        assert!(SrgbSpectrum::new(Rgb::new(-0.1, 0.2, 0.5), false).is_err());
        assert!(SrgbSpectrum::new(Rgb::new(f32::NAN, 0.2, 0.5), true).is_err());
        assert!(SrgbSpectrum::new(Rgb::new(0.2, 1.2, 0.5), true).is_ok());
    }

    #[test]
    fn its_spectrum_has_its_colour_and_is_mitsubas_shape() {
        let color = Rgb::new(0.3, 0.6, 0.9);
        let s = SrgbSpectrum::new(color, false).unwrap();
        assert_eq!(s.to_srgb(), color);
        let back = Observer::with_subdivision(4).project(|x| s.eval(360.0 + 470.0 * x));
        for k in 0..3 {
            assert!((back[k] - f64::from(color[k])).abs() < 1e-3, "{back:?}");
        }
        // Mitsuba 3.9.1 scalar_spectral, the same colour at 400, 500, 600,
        // 700 nm: 0.937429, 0.749368, 0.417423, 0.305429. The fit is the same
        // problem (Mitsuba's matrix is not balanced and its table is
        // another fit), so the spectra agree closely, not exactly.
        let mitsuba = [0.937429, 0.749368, 0.417423, 0.305429];
        for (lambda, m) in [400.0, 500.0, 600.0, 700.0].iter().zip(mitsuba) {
            assert!((s.eval(*lambda) - m).abs() < 0.02, "{lambda}: {} vs {m}", s.eval(*lambda));
        }
        // Greys are constant, as Mitsuba's (0.9 → coefficients (0, 0,
        // 1.33333) = S⁻¹(0.9); here of the f32 0.9).
        let grey = SrgbSpectrum::new(Rgb::splat(0.9), false).unwrap();
        let c2 = crate::spectrum::upsampling::inverse_sigmoid(f64::from(0.9f32)) as f32;
        assert_eq!(grey.spectrum.coefficients, [0.0, 0.0, c2]);
        assert!((c2 - 4.0 / 3.0).abs() < 1e-6);
    }
}
