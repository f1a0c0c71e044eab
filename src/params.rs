//! The interface through which a plugin (a BSDF, a texture, ...) reads its
//! parameters: each plugin's `from_props` takes a [`PluginParams`], and the
//! loader implements it over a parsed Mitsuba XML object (type checks, use
//! tracking, file search paths, nested textures).
//!
//! It sits at the bottom of the layers (it needs only `math` and
//! `diagnostic`), so a plugin reads its own parameters without depending
//! upward on the loader, as pbrt-v4's `ParameterDictionary` sits in `util/`
//! below its materials and textures.

use std::path::PathBuf;

use glam::DMat4;

use crate::diagnostic::{Diagnostic, Location, Result};
use crate::math::Rgb;
use crate::spectrum::SampledSpectrum;

/// A texture the loader built for a parameter slot (`<texture name=...>` or
/// `<ref name=... id=...>`), as plain data: its index in the scene's texture
/// table and the statistics a plugin needs at load time.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureSlot {
    /// Index into the scene's textures.
    pub index: u32,
    /// Smallest value per channel.
    pub min: Rgb,
    /// Largest value per channel.
    pub max: Rgb,
    /// Mean over the unit uv square.
    pub mean: Rgb,
    /// Mitsuba's scalar `Texture::mean()` ([`crate::texture::Texture::mitsuba_mean`]).
    pub mitsuba_mean: f32,
    /// Where the texture is given.
    pub location: Location,
}

/// A plugin's parameters. Every read marks the parameter as known and used,
/// so the loader rejects the ones no plugin asked for.
pub trait PluginParams {
    /// `<tag type="...">` of the object, for messages.
    fn describe(&self) -> String;
    /// An error at the object's declaration, prefixed with [`Self::describe`].
    fn error(&self, message: &str) -> Diagnostic;
    /// A warning at the object's declaration.
    fn warn(&mut self, message: &str);
    /// A warning at `location`, prefixed with [`Self::describe`].
    fn warn_at(&mut self, location: &Location, message: &str);
    /// True when the parameter is given as a value (not as a nested object).
    fn has(&self, name: &'static str) -> bool;
    /// True when the parameter is given as a `<string>`.
    fn is_string(&self, name: &'static str) -> bool;
    /// A finite float (integers accepted) with a default.
    fn float(&self, name: &'static str, default: f64) -> Result<f64>;
    /// A boolean with a default.
    fn boolean(&self, name: &'static str, default: bool) -> Result<bool>;
    /// A string that must be one of `choices` (case-insensitive), lowercased.
    fn choice(&self, name: &'static str, default: &'static str, choices: &[&'static str]) -> Result<String>;
    /// A `<string>` as given (case kept), `default` when absent.
    fn string(&self, name: &'static str, default: &'static str) -> Result<String>;
    /// A color (`<rgb>`, `<spectrum>` or a gray `<float>`) with finite
    /// channels, if given; a spectrum is converted as a reflectance (seen
    /// under D65, clamped to [0, 1]: [`crate::spectrum`]).
    fn color_opt(&self, name: &'static str) -> Result<Option<Rgb>>;
    /// As [`Self::color_opt`], but a spectrum may exceed 1 (Mitsuba's
    /// unbounded textures: a conductor's `eta` and `k`); clamped to ≥ 0.
    fn unbounded_color_opt(&self, name: &'static str) -> Result<Option<Rgb>>;
    /// A constant reflectance in [0, 1] per channel, with a default.
    fn reflectance(&self, name: &'static str, default: Rgb) -> Result<Rgb>;
    /// The parameter as a `<spectrum>` of wavelength:value pairs (given as
    /// pairs or as an `.spd` file), with where it is given; None when it is
    /// absent or given any other way (a uniform `<spectrum>` included).
    fn sampled_spectrum_opt(&self, name: &'static str) -> Option<(SampledSpectrum, Location)>;
    /// A `<transform>` with finite entries, if given.
    fn transform_opt(&self, name: &'static str) -> Result<Option<DMat4>>;
    /// The texture nested or referenced in the slot `name`, built (once) by
    /// the loader; `None` when the slot is empty. A slot holding anything
    /// but a texture is an error.
    fn texture(&mut self, name: &'static str) -> Result<Option<TextureSlot>>;
    /// As [`Self::texture`], for a slot the plugin reads as a float
    /// (Mitsuba's `eval_1`: a roughness, a weight), which the loader checks
    /// a `mesh_attribute` against.
    fn float_texture(&mut self, name: &'static str) -> Result<Option<TextureSlot>> {
        self.texture(name)
    }
    /// The required `filename` of an image, resolved along the scene's
    /// search paths: (the path found, the name as given).
    fn image_file(&self) -> Result<(PathBuf, String)>;
}

/// A duration given in seconds (a time budget, a checkpoint interval): a
/// positive number, else `None`. Finite values too large for a `Duration`
/// (`1e20`, `1e300`: about 3·10¹² years and more) saturate at
/// `Duration::MAX`, a request for no limit in practice, rather than being
/// refused: the user's meaning is plain. Every duration read from a flag or
/// a parameter goes through here (`Duration::from_secs_f64` panics on them).
pub fn positive_duration(seconds: f64) -> Option<std::time::Duration> {
    match seconds > 0.0 {
        // NaN is not > 0; +∞ is refused too: not a number of seconds.
        true if seconds.is_finite() => {
            Some(std::time::Duration::try_from_secs_f64(seconds).unwrap_or(std::time::Duration::MAX))
        }
        _ => None,
    }
}

/// Parameters given in code, for the plugins' unit tests: floats and colors
/// by name, everything else at its default; warnings are collected.
#[cfg(test)]
#[derive(Default)]
pub(crate) struct TestParams {
    /// `<float>` values.
    pub floats: Vec<(&'static str, f64)>,
    /// `<rgb>` values.
    pub colors: Vec<(&'static str, Rgb)>,
    /// `<string>` values.
    pub strings: Vec<(&'static str, &'static str)>,
    /// `<spectrum>` values of wavelength:value pairs.
    pub spectra: Vec<(&'static str, SampledSpectrum)>,
    /// Warnings given.
    pub warnings: Vec<String>,
}

#[cfg(test)]
impl TestParams {
    fn find<T: Copy>(values: &[(&'static str, T)], name: &str) -> Option<T> {
        values.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }
}

#[cfg(test)]
impl PluginParams for TestParams {
    fn describe(&self) -> String {
        "<test>".to_string()
    }
    fn error(&self, message: &str) -> Diagnostic {
        Diagnostic::new(format!("{}: {message}", self.describe()))
    }
    fn warn(&mut self, message: &str) {
        self.warnings.push(message.to_string());
    }
    fn warn_at(&mut self, _location: &Location, message: &str) {
        self.warnings.push(message.to_string());
    }
    fn has(&self, name: &'static str) -> bool {
        Self::find(&self.floats, name).is_some()
            || Self::find(&self.colors, name).is_some()
            || Self::find(&self.strings, name).is_some()
            || self.spectra.iter().any(|(n, _)| *n == name)
    }
    fn is_string(&self, name: &'static str) -> bool {
        Self::find(&self.strings, name).is_some()
    }
    fn float(&self, name: &'static str, default: f64) -> Result<f64> {
        Ok(Self::find(&self.floats, name).unwrap_or(default))
    }
    fn boolean(&self, _name: &'static str, default: bool) -> Result<bool> {
        Ok(default)
    }
    fn choice(&self, name: &'static str, default: &'static str, choices: &[&'static str]) -> Result<String> {
        let value = Self::find(&self.strings, name).unwrap_or(default).to_ascii_lowercase();
        if choices.contains(&value.as_str()) {
            Ok(value)
        } else {
            Err(self.error(&format!("parameter '{name}' must be one of {}, got '{value}'", choices.join(", "))))
        }
    }
    fn string(&self, name: &'static str, default: &'static str) -> Result<String> {
        Ok(Self::find(&self.strings, name).unwrap_or(default).to_string())
    }
    fn color_opt(&self, name: &'static str) -> Result<Option<Rgb>> {
        Ok(Self::find(&self.colors, name))
    }
    fn unbounded_color_opt(&self, name: &'static str) -> Result<Option<Rgb>> {
        Ok(Self::find(&self.colors, name))
    }
    fn reflectance(&self, name: &'static str, default: Rgb) -> Result<Rgb> {
        Ok(Self::find(&self.colors, name).unwrap_or(default))
    }
    fn sampled_spectrum_opt(&self, name: &'static str) -> Option<(SampledSpectrum, Location)> {
        let spectrum = self.spectra.iter().find(|(n, _)| *n == name)?.1.clone();
        Some((spectrum, Location::file("<test>")))
    }
    fn transform_opt(&self, _name: &'static str) -> Result<Option<DMat4>> {
        Ok(None)
    }
    fn texture(&mut self, _name: &'static str) -> Result<Option<TextureSlot>> {
        Ok(None)
    }
    fn image_file(&self) -> Result<(PathBuf, String)> {
        Err(self.error("no files in unit tests"))
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;

    #[test]
    fn durations_saturate_and_refuse_what_is_no_positive_number() {
        assert_eq!(positive_duration(1.5), Some(Duration::from_millis(1500)));
        assert_eq!(positive_duration(1e20), Some(Duration::MAX));
        assert_eq!(positive_duration(1e300), Some(Duration::MAX));
        assert_eq!(positive_duration(f64::MAX), Some(Duration::MAX));
        assert_eq!(positive_duration(1e-300), Some(Duration::ZERO), "rounds down to 0 ns: no panic");
        for bad in [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(positive_duration(bad), None, "{bad}");
        }
    }
}
