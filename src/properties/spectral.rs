//! A colour parameter read for spectral mode ([`SpectralParam`], the table
//! of [`crate::spectrum::param`]), beside the RGB value the plugin's
//! `from_props` reads from the same property.

use super::{Props, Value};
use crate::diagnostic::{Location, Result};
use crate::math::Rgb;
use crate::spectrum::param::SpectralParam;
use crate::spectrum::Blackbody;

impl Props<'_> {
    /// The property or `<spectrum>` child `name` as a spectrum, read as an
    /// emitted quantity when `emitted`; None when absent (or a texture).
    /// The plugin's own `from_props` has checked the value already.
    pub fn spectral_color(&self, name: &'static str, emitted: bool) -> Result<Option<SpectralParam>> {
        if let Some(child) = self.object.children.iter().find(|c| c.name.as_deref() == Some(name)) {
            if child.object.tag != "spectrum" {
                return Ok(None);
            }
            let props = Props::new(&child.object);
            return Ok(Some(match child.object.plugin_type.as_str() {
                "d65" => {
                    let color = props.unbounded_color_opt("color")?.unwrap_or(Rgb::ONE);
                    SpectralParam::RgbEmission(color * props.float("scale", 1.0)? as f32)
                }
                _ => {
                    let temperature = props.float("temperature", 6504.0)?;
                    let wavelength_min = props.float("wavelength_min", crate::spectrum::cie::CIE_MIN)?;
                    let wavelength_max = props.float("wavelength_max", crate::spectrum::cie::CIE_MAX)?;
                    let blackbody =
                        Blackbody::new(temperature, wavelength_min, wavelength_max).map_err(|m| props.error(m))?;
                    SpectralParam::Blackbody(blackbody)
                }
            }));
        }
        let Some(p) = self.find(name) else { return Ok(None) };
        let grey = |v: f64| Rgb::splat(v as f32);
        Ok(match &p.value {
            Value::Rgb(c) => {
                let rgb = Rgb::new(c[0] as f32, c[1] as f32, c[2] as f32);
                Some(if emitted { SpectralParam::RgbEmission(rgb) } else { SpectralParam::RgbReflectance(rgb) })
            }
            Value::Float(v) if emitted => Some(SpectralParam::RgbEmission(grey(*v))),
            Value::Integer(v) if emitted => Some(SpectralParam::RgbEmission(grey(*v as f64))),
            Value::Float(v) | Value::UniformSpectrum(v) => Some(SpectralParam::Uniform(*v as f32)),
            Value::Integer(v) => Some(SpectralParam::Uniform(*v as f32)),
            Value::Spectrum(s) => Some(SpectralParam::Sampled(std::sync::Arc::new(s.clone()))),
            _ => None,
        })
    }
}

impl Props<'_> {
    /// The property `name` if it is a `<spectrum>` of wavelength:value
    /// pairs (or read from an `.spd` file), with where it is given
    /// ([`crate::params::PluginParams::sampled_spectrum_opt`]).
    pub fn sampled_spectrum_opt(&self, name: &'static str) -> Option<(crate::spectrum::SampledSpectrum, Location)> {
        let p = self.find(name)?;
        match &p.value {
            Value::Spectrum(s) => Some((s.clone(), p.location.clone())),
            _ => None,
        }
    }
}
