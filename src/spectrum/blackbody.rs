//! Mitsuba's `blackbody` spectrum (`src/spectra/blackbody.cpp`): Planck's
//! law, in W m⁻² sr⁻¹ nm⁻¹ with the scene in metres, unnormalized (Mitsuba
//! applies no scale: a 5000 K body has radiance ≈ 1.2·10⁴ at its peak).
//!
//! ```text
//! B(λ, T) = 10⁻⁹ · 2hc² / (λ⁵ (exp(hc / (λ k T)) − 1)),  λ in metres
//! ```
//!
//! on [`wavelength_min`, `wavelength_max`], 0 outside. Mitsuba's RGB variants
//! refuse to evaluate it; penumbra's RGB mode uses [`Blackbody::to_srgb`],
//! what a spectral render of it integrates to ([module documentation](super)).
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | temperature | float | (required) | the black body's temperature in K |
//! | wavelength_min | float | 360 | shortest wavelength emitted, nm |
//! | wavelength_max | float | 830 | longest wavelength emitted, nm |

use super::{integrate_to_srgb, Quadrature, SpectralFunction, SpectrumRole};
use crate::math::Rgb;

/// Planck's law: the spectral radiance of a black body at `temperature` (K)
/// at `wavelength` (nm), in W m⁻² sr⁻¹ nm⁻¹, with Mitsuba's constants
/// (`src/spectra/blackbody.cpp`):
///
/// B(λ, T) = 10⁻⁹ · 2hc² / (λ⁵ (exp(hc / (λ k T)) − 1)),  λ in metres.
pub fn blackbody_radiance(wavelength: f64, temperature: f64) -> f64 {
    const C: f64 = 2.99792458e+8; // speed of light, m/s
    const H: f64 = 6.62607004e-34; // Planck constant, J s
    const K: f64 = 1.38064852e-23; // Boltzmann constant, J/K
    let lambda = wavelength * 1e-9;
    let lambda5 = lambda.powi(5);
    1e-9 * (2.0 * H * C * C) / (lambda5 * ((H * C / K / (lambda * temperature)).exp_m1()))
}

/// Mitsuba's `blackbody` spectrum: Planck radiance at `temperature` (K),
/// zero outside [`wavelength_min`, `wavelength_max`] (nm).
///
/// | name | type | default | meaning |
/// |---|---|---|---|
/// | temperature | float | (required) | the black body's temperature in K |
/// | wavelength_min | float | 360 | shortest wavelength emitted, nm |
/// | wavelength_max | float | 830 | longest wavelength emitted, nm |
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Blackbody {
    /// Temperature in kelvin, > 0.
    pub temperature: f64,
    /// Shortest wavelength emitted (nm).
    pub wavelength_min: f64,
    /// Longest wavelength emitted (nm).
    pub wavelength_max: f64,
}

impl Blackbody {
    /// A black body; errors unless the temperature is positive and finite
    /// and 0 ≤ `wavelength_min` < `wavelength_max`, both finite.
    pub fn new(temperature: f64, wavelength_min: f64, wavelength_max: f64) -> Result<Self, String> {
        if !(temperature.is_finite() && temperature > 0.0) {
            return Err(format!("'temperature' must be positive (kelvin), got {temperature}"));
        }
        if !(wavelength_min.is_finite() && wavelength_max.is_finite() && 0.0 <= wavelength_min)
            || wavelength_min >= wavelength_max
        {
            return Err(format!(
                "'wavelength_min' and 'wavelength_max' must satisfy 0 <= min < max, got {wavelength_min} and \
                 {wavelength_max}"
            ));
        }
        Ok(Self { temperature, wavelength_min, wavelength_max })
    }

    /// The spectral radiance (W m⁻² sr⁻¹ nm⁻¹) at `wavelength` (nm); `None`
    /// outside the wavelength range.
    pub fn eval_in_range(&self, wavelength: f64) -> Option<f64> {
        (self.wavelength_min..=self.wavelength_max)
            .contains(&wavelength)
            .then(|| blackbody_radiance(wavelength, self.temperature))
    }

    /// The emitted radiance as linear sRGB, as Mitsuba's spectral variants
    /// render it: ∫ B (r̄, ḡ, b̄) dλ · Y_n by the trapezoid rule on the
    /// conversion's 1000 wavelengths (see the [module documentation](super)).
    pub fn to_srgb(&self) -> Rgb {
        integrate_to_srgb(|wavelength| self.eval_in_range(wavelength), SpectrumRole::Emission, Quadrature::Trapezoid)
    }
}

impl SpectralFunction for Blackbody {
    fn eval(&self, wavelength: f64) -> f64 {
        self.eval_in_range(wavelength).unwrap_or(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blackbody_obeys_wien_and_stefan_boltzmann() {
        let t = 5000.0;
        // Wien: the peak is at b / T (b = 2.897772e-3 m K).
        let peak = (1000..=1_000_000).map(|i| i as f64 * 1e-3).fold((0.0, 0.0), |best, w| {
            let b = blackbody_radiance(w, t);
            if b > best.1 {
                (w, b)
            } else {
                best
            }
        });
        assert!((peak.0 - 2.897772e-3 / t * 1e9).abs() < 0.01, "peak at {} nm", peak.0);
        // Stefan–Boltzmann: ∫B dλ = σT⁴/π (trapezoid in log λ from 50 nm to 1 mm).
        let n = 200_000;
        let (a, b) = (50.0f64.ln(), 1e6f64.ln());
        let h = (b - a) / n as f64;
        let f = |u: f64| blackbody_radiance(u.exp(), t) * u.exp();
        let integral = h * ((1..n).map(|i| f(a + i as f64 * h)).sum::<f64>() + 0.5 * (f(a) + f(b)));
        let sigma = 5.670374419e-8;
        let expected = sigma * t.powi(4) / std::f64::consts::PI;
        assert!((integral - expected).abs() <= 1e-4 * expected, "{integral}");
    }

    #[test]
    fn blackbody_parameters_are_checked() {
        assert!(Blackbody::new(0.0, 360.0, 830.0).is_err());
        assert!(Blackbody::new(f64::NAN, 360.0, 830.0).is_err());
        assert!(Blackbody::new(3000.0, 500.0, 500.0).is_err());
        assert!(Blackbody::new(3000.0, -1.0, 500.0).is_err());
        let narrow = Blackbody::new(3000.0, 500.0, 600.0).unwrap();
        assert_eq!(narrow.eval_in_range(499.0), None);
        assert_eq!(narrow.eval_in_range(550.0), Some(blackbody_radiance(550.0, 3000.0)));
    }
}
