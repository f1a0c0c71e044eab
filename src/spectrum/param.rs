//! A colour parameter of the scene (a reflectance, an emitted radiance) as
//! spectral mode evaluates it at a path's wavelengths: what Mitsuba 3.9.1's
//! spectral variants make of each way a scene gives a colour
//! (`Properties::get_texture_impl` in `src/core/properties.cpp`):
//!
//! | the scene gives | not emitted (reflectance) | emitted |
//! |---|---|---|
//! | `<float value="v">` | uniform v | `d65` of colour (v, v, v): v · D65(λ) |
//! | `<rgb value="c">` | `srgb`: the Jakob–Hanika spectrum of c ([`super::upsampling`]) | `d65` of colour c: f · s_{c/f}(λ) · D65(λ), f = 2 max c |
//! | `<spectrum value="v">` | uniform v | uniform v (an equal-energy light) |
//! | `<spectrum value="λ:v, …">` | the pairs, linearly interpolated ([`SampledSpectrum`]) | the same |
//! | `<spectrum type="blackbody">` | — | Planck's law ([`Blackbody`]) |
//! | `<spectrum type="d65">` | — | scale · D65, times the upsampled shape of its `color` ([`super::D65`]) |
//!
//! A grey `<rgb>` reflectance is the uniform spectrum of its value (the
//! table's greys are exact constants; uniform is exact in `f32` too, so a
//! white furnace is exact at every wavelength).

use std::sync::Arc;

use super::upsampling::{srgb_table, upsampled_emission, SigmoidPolynomial, UpsampledEmission};
use super::wavelengths::HeroWavelengths;
use super::{Blackbody, SampledSpectrum, Spectral4, SpectralFunction};
use crate::math::Rgb;

/// A colour parameter as a function of wavelength (the table above).
#[derive(Clone, Debug, PartialEq)]
pub enum SpectralParam {
    /// The same value at every wavelength.
    Uniform(f32),
    /// An RGB reflectance's upsampled spectrum.
    Reflectance(SigmoidPolynomial),
    /// An RGB emission: f · shape · D65 (times a `d65` plugin's scale).
    Emission(UpsampledEmission),
    /// Wavelength:value pairs.
    Sampled(Arc<SampledSpectrum>),
    /// A blackbody's radiance.
    Blackbody(Blackbody),
    /// An RGB reflectance not upsampled yet: the loader records colours
    /// this way, and [`Self::prepared`] looks them up when spectral mode is
    /// turned on, so RGB renders never read the upsampling table.
    RgbReflectance(Rgb),
    /// An RGB emission not upsampled yet (as [`Self::RgbReflectance`]).
    RgbEmission(Rgb),
}

impl SpectralParam {
    /// The parameter with its RGB colour upsampled (the table lookup done).
    pub fn prepared(&self) -> Self {
        match self {
            SpectralParam::RgbReflectance(rgb) => Self::reflectance(*rgb),
            SpectralParam::RgbEmission(rgb) => Self::emission(*rgb),
            other => other.clone(),
        }
    }

    /// The spectrum of the linear sRGB reflectance `rgb`: uniform for a grey,
    /// else the upsampled spectrum (clamped to [0, 1]).
    pub fn reflectance(rgb: Rgb) -> Self {
        if rgb.x == rgb.y && rgb.y == rgb.z {
            SpectralParam::Uniform(rgb.x)
        } else {
            SpectralParam::Reflectance(srgb_table().fetch(rgb.to_array()))
        }
    }

    /// The spectrum of the linear sRGB emission `rgb` (Mitsuba's `d65` with
    /// that colour).
    pub fn emission(rgb: Rgb) -> Self {
        SpectralParam::Emission(upsampled_emission(rgb.to_array()))
    }

    /// The values at the four wavelengths of `hero`.
    #[inline]
    pub fn eval(&self, hero: &HeroWavelengths) -> Spectral4 {
        match self {
            SpectralParam::Uniform(v) => Spectral4::splat(*v),
            SpectralParam::Reflectance(s) => Spectral4::from_array(hero.wavelengths.map(|l| s.eval(l as f32))),
            SpectralParam::Emission(e) => Spectral4::from_array(hero.wavelengths.map(|l| e.eval(l as f32))),
            SpectralParam::Sampled(s) => Spectral4::from_array(hero.wavelengths.map(|l| s.eval(l) as f32)),
            SpectralParam::Blackbody(b) => Spectral4::from_array(hero.wavelengths.map(|l| b.eval(l) as f32)),
            SpectralParam::RgbReflectance(_) | SpectralParam::RgbEmission(_) => self.prepared().eval(hero),
        }
    }
}

/// The upsampled reflectance spectrum of `rgb` at `hero`'s wavelengths (a
/// texel, looked up per hit).
#[inline]
pub fn upsampled_reflectance_at(rgb: Rgb, hero: &HeroWavelengths) -> Spectral4 {
    SpectralParam::reflectance(rgb).eval(hero)
}

/// The upsampled emission spectrum of `rgb` at `hero`'s wavelengths (an
/// environment map's or a textured emitter's value, looked up per ray).
#[inline]
pub fn upsampled_emission_at(rgb: Rgb, hero: &HeroWavelengths) -> Spectral4 {
    let e = upsampled_emission(rgb.to_array());
    Spectral4::from_array(hero.wavelengths.map(|l| e.eval(l as f32)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn greys_are_uniform_and_colours_their_spectra() {
        let hero = HeroWavelengths::sample(0.3);
        assert_eq!(SpectralParam::reflectance(Rgb::splat(0.9)).eval(&hero), Spectral4::splat(0.9));
        let red = SpectralParam::reflectance(Rgb::new(0.8, 0.1, 0.1));
        let at =
            |l: f64| red.eval(&HeroWavelengths { wavelengths: [l; 4], pdfs: [1.0; 4], secondary_terminated: false }).x;
        assert!(at(650.0) > 0.6 && at(450.0) < 0.2, "{} {}", at(650.0), at(450.0));
        // A white emission of 1 is D65 itself.
        let white = SpectralParam::emission(Rgb::ONE).eval(&hero);
        for (v, l) in white.to_array().iter().zip(hero.wavelengths) {
            let d65 = super::super::cie_d65(l) as f32;
            assert!((v - d65).abs() <= 1e-5 * d65, "{l}: {v} vs {d65}");
        }
    }
}
