//! Spectra given as wavelength:value pairs: Mitsuba's `irregular` spectrum
//! (and `regular`, its evenly spaced case), which Mitsuba's XML parser also
//! makes of `<spectrum name="…" value="λ₁:v₁, λ₂:v₂, …"/>` and of
//! `<spectrum name="…" filename="….spd"/>` (one `λ v` pair per line).
//!
//! The spectrum is the linear interpolant of the pairs, zero outside
//! [λ_first, λ_last] ([`SampledSpectrum::eval_in_range`]; as a
//! [`SpectralFunction`], 0 there). In RGB mode it is converted once by
//! [`SampledSpectrum::to_srgb`] ([module documentation](super)).
//!
//! | name | type | default | meaning |
//! |---|---|---|---|
//! | value | string | (required) | `λ:v` pairs, λ in nm increasing (the `<spectrum value=…>` form) |
//! | filename | string | (required instead of `value`) | an `.spd` file of `λ v` lines, `#` comments |
//! | wavelengths | string | (required) | `irregular`: the wavelengths, comma-separated |
//! | values | string | (required) | `irregular`: the values, as many |

use super::{spectrum_to_srgb, SpectralFunction, SpectrumRole};
use crate::math::Rgb;

/// A spectrum tabulated at increasing wavelengths (nm), read by linear
/// interpolation and zero outside its range: Mitsuba's `irregular` (and
/// `regular`) spectrum, or a `<spectrum value="λ:v, …"/>` /
/// `<spectrum filename="….spd"/>` property. At least two finite pairs,
/// wavelengths strictly increasing.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledSpectrum {
    wavelengths: Vec<f64>,
    values: Vec<f64>,
}

/// An error in an `.spd` file: its 1-based line and what is wrong (line 0:
/// the file as a whole).
#[derive(Clone, Debug, PartialEq)]
pub struct SpdError {
    /// 1-based line number, 0 for the whole file.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl SampledSpectrum {
    /// The spectrum with `values` at `wavelengths` (nm). Errors: fewer than
    /// two pairs, different lengths, non-finite numbers, wavelengths not
    /// strictly increasing (Mitsuba's checks, and finiteness).
    pub fn new(wavelengths: Vec<f64>, values: Vec<f64>) -> Result<Self, String> {
        if wavelengths.len() != values.len() {
            return Err(format!("{} wavelengths but {} values; they must be as many", wavelengths.len(), values.len()));
        }
        if wavelengths.len() < 2 {
            return Err(format!("a spectrum needs at least two wavelength:value pairs, got {}", wavelengths.len()));
        }
        if let Some(bad) = wavelengths.iter().chain(&values).find(|v| !v.is_finite()) {
            return Err(format!("wavelengths and values must be finite, got {bad}"));
        }
        if let Some(i) = (1..wavelengths.len()).find(|&i| wavelengths[i] <= wavelengths[i - 1]) {
            return Err(format!(
                "wavelengths must increase strictly, but {} (pair {}) follows {}",
                wavelengths[i],
                i + 1,
                wavelengths[i - 1]
            ));
        }
        Ok(Self { wavelengths, values })
    }

    /// Parses `"λ:v, λ:v, …"` (pairs separated by commas and/or whitespace,
    /// as Mitsuba's `Properties::Spectrum(std::string_view)`).
    pub fn parse_pairs(text: &str) -> Result<Self, String> {
        let mut wavelengths = Vec::new();
        let mut values = Vec::new();
        for token in text.split(|c: char| c == ',' || c.is_whitespace()).filter(|t| !t.is_empty()) {
            let parts: Vec<&str> = token.split(':').collect();
            let [wavelength, value] = parts.as_slice() else {
                return Err(format!("expected wavelength:value pairs, got '{token}'"));
            };
            match (parse_number(wavelength), parse_number(value)) {
                (Some(w), Some(v)) => {
                    wavelengths.push(w);
                    values.push(v);
                }
                _ => return Err(format!("cannot read the wavelength:value pair '{token}' as two numbers")),
            }
        }
        Self::new(wavelengths, values)
    }

    /// Parses Mitsuba's `.spd` text format: one `wavelength value` pair per
    /// line (separated by whitespace); empty lines and lines starting with
    /// `#` are skipped, and a `#` after the pair starts a comment. A third
    /// number on a line is an error (Mitsuba 3.9.1 ignores what follows the
    /// pair; its earlier reader refused more than two numbers).
    pub fn parse_spd(text: &str) -> Result<Self, SpdError> {
        let mut wavelengths = Vec::new();
        let mut values = Vec::new();
        for (index, raw) in text.lines().enumerate() {
            let line = index + 1;
            let content = raw.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let fields: Vec<&str> = content.split_whitespace().collect();
            let [wavelength, value] = fields.as_slice() else {
                return Err(SpdError {
                    line,
                    message: format!("expected 'wavelength value' (two numbers), got '{content}'"),
                });
            };
            let (Some(w), Some(v)) = (parse_number(wavelength), parse_number(value)) else {
                return Err(SpdError { line, message: format!("cannot read '{content}' as two numbers") });
            };
            if let Some(&previous) = wavelengths.last() {
                if w <= previous {
                    return Err(SpdError {
                        line,
                        message: format!("wavelengths must increase strictly, but {w} follows {previous}"),
                    });
                }
            }
            wavelengths.push(w);
            values.push(v);
        }
        Self::new(wavelengths, values).map_err(|message| SpdError { line: 0, message })
    }

    /// The wavelengths (nm), strictly increasing.
    pub fn wavelengths(&self) -> &[f64] {
        &self.wavelengths
    }

    /// The values at [`Self::wavelengths`].
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The linear interpolant at `wavelength` (nm); `None` outside
    /// [λ_first, λ_last]. Mitsuba's formula: v = ((λ − λ₁) v₀ + (λ₀ − λ) v₁)
    /// / (λ₀ − λ₁) on the interval [λ₀, λ₁] holding λ.
    pub fn eval_in_range(&self, wavelength: f64) -> Option<f64> {
        let (first, last) = (self.wavelengths[0], self.wavelengths[self.wavelengths.len() - 1]);
        if !(first..=last).contains(&wavelength) {
            return None;
        }
        let below = self.wavelengths.partition_point(|&w| w <= wavelength);
        let i = below.saturating_sub(1).min(self.wavelengths.len() - 2);
        let (w0, w1) = (self.wavelengths[i], self.wavelengths[i + 1]);
        let (v0, v1) = (self.values[i], self.values[i + 1]);
        Some(((wavelength - w1) * v0 + (w0 - wavelength) * v1) / (w0 - w1))
    }

    /// The linear sRGB colour as Mitsuba's RGB variants give it for `role`.
    pub fn to_srgb(&self, role: SpectrumRole) -> Rgb {
        spectrum_to_srgb(|wavelength| self.eval_in_range(wavelength), role)
    }
}

impl SpectralFunction for SampledSpectrum {
    fn eval(&self, wavelength: f64) -> f64 {
        self.eval_in_range(wavelength).unwrap_or(0.0)
    }
}

/// A finite number as Mitsuba's `stof` reads it (surrounding whitespace
/// allowed, NaN and infinities refused).
fn parse_number(text: &str) -> Option<f64> {
    text.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_mitsubas() {
        let s = SampledSpectrum::new(vec![400.0, 500.0, 700.0], vec![1.0, 3.0, -1.0]).unwrap();
        assert_eq!(s.eval_in_range(400.0), Some(1.0));
        assert_eq!(s.eval_in_range(450.0), Some(2.0));
        assert_eq!(s.eval_in_range(500.0), Some(3.0));
        assert_eq!(s.eval_in_range(600.0), Some(1.0));
        assert_eq!(s.eval_in_range(700.0), Some(-1.0));
        assert_eq!(s.eval_in_range(399.0), None);
        assert_eq!(s.eval_in_range(700.5), None);
    }

    #[test]
    fn pairs_and_spd_text_parse() {
        let pairs = SampledSpectrum::parse_pairs(" 400:0.5,500:1e-1\n 600 : 1").unwrap_err();
        assert!(pairs.contains("got '600'"), "{pairs}");
        let s = SampledSpectrum::parse_pairs(" 400:0.5,500:1e-1\t600:+1 ").unwrap();
        assert_eq!((s.wavelengths(), s.values()), (&[400.0, 500.0, 600.0][..], &[0.5, 0.1, 1.0][..]));
        let spd = SampledSpectrum::parse_spd("# header\n\n400 0.5\r\n  500\t0.25 # note\n600 1\n").unwrap();
        assert_eq!((spd.wavelengths(), spd.values()), (&[400.0, 500.0, 600.0][..], &[0.5, 0.25, 1.0][..]));
    }

    #[test]
    fn spd_errors_name_their_line() {
        let err = |text: &str| SampledSpectrum::parse_spd(text).unwrap_err();
        assert_eq!(err("400 0.5\n500\n").line, 2);
        assert!(err("400 0.5\n500\n").message.contains("two numbers"));
        assert_eq!(err("# c\n400 0.5\n500 0.1 7\n").line, 3);
        assert_eq!(err("400 0.5\n500 x\n").line, 2);
        let order = err("400 0.5\n500 0.1\n450 0.2\n");
        assert_eq!(order.line, 3);
        assert!(order.message.contains("450 follows 500"), "{}", order.message);
        let one = err("# only\n400 0.5\n");
        assert_eq!(one.line, 0);
        assert!(one.message.contains("at least two"));
        assert_eq!(err("").line, 0);
    }

    #[test]
    fn as_a_spectral_function_it_is_zero_outside() {
        let s = SampledSpectrum::new(vec![400.0, 500.0], vec![1.0, 3.0]).unwrap();
        assert_eq!(SpectralFunction::eval(&s, 450.0), 2.0);
        assert_eq!(SpectralFunction::eval(&s, 399.0), 0.0);
        assert_eq!(SpectralFunction::eval(&s, 501.0), 0.0);
    }
}
