//! Spectra, and their conversion to linear sRGB exactly as Mitsuba 3.9.1's
//! RGB variants (`scalar_rgb`, `llvm_ad_rgb`, …) convert them when a scene
//! is loaded (`Properties::get_texture_impl` and `spectrum_list_to_srgb`
//! in Mitsuba's `src/core/properties.cpp` and `src/core/spectrum.cpp`).
//!
//! # The conversion
//!
//! A spectrum s(λ) given as wavelength:value pairs (λ in nm, increasing) is
//! read by linear interpolation between the pairs and is zero outside
//! [λ_first, λ_last]. Its CIE XYZ tristimulus values are Mitsuba's Riemann sum
//! over N = 1000 wavelengths spread evenly over [360, 830] nm, both ends
//! included:
//!
//! ```text
//! λ_i = 360 + i/(N−1) · 470,   i = 0 … N−1
//! XYZ = (470/N) · Y_n · Σ_i s(λ_i) · (x̄, ȳ, z̄)(λ_i) · D(λ_i)
//! RGB = M · XYZ
//! ```
//!
//! with (x̄, ȳ, z̄) the CIE 1931 2° colour matching functions and D the CIE
//! D65 illuminant (tables in [`cie`], linearly interpolated),
//! Y_n = 1/106.75… (so that ∫ȳ·1 = 1) and M Mitsuba's XYZ → linear sRGB
//! (Rec. 709, D65 white) matrix. What D is, and how RGB is clamped, depends
//! on what the spectrum describes ([`SpectrumRole`]):
//!
//! | role | D(λ) | clamp | Mitsuba |
//! |---|---|---|---|
//! | [`SpectrumRole::Reflectance`] | D65 / 98.997… | to [0, 1] | a texture (`bounded`, `d65`) |
//! | [`SpectrumRole::Unbounded`] | D65 / 98.997… | to ≥ 0 | an unbounded texture (`eta`, `k`, …) |
//! | [`SpectrumRole::Emission`] | 1 | to ≥ 0 | an emitter's texture |
//!
//! So a reflectance is the colour of the surface under D65 light, the white
//! point of sRGB, and an emission is the colour of the light itself. A
//! *uniform* spectrum (`value="0.5"`) is not integrated: as a reflectance or
//! an unbounded value it is its constant in all three channels; as an
//! emission it is c · M·(1, 1, 1) = c · (1.204794, 0.948292, 0.908916), the
//! sRGB colour of an equal-energy light (Mitsuba does this "so that RGB
//! variants match the behavior of spectral variants"). Mitsuba computes the
//! sum in double precision from the `f32` tables and stores the colour as
//! `f32`; so does [`SampledSpectrum::to_srgb`].
//!
//! The sum covers only [360, 830] nm and weights its N points equally (470/N
//! each, not 470/(N−1)): a spectrum of constant value c over
//! 400–700 nm is *not* exactly c (for c = 0.78 Mitsuba gives
//! 0.776367, 0.779810, 0.776029); only uniform spectra are exact.
//!
//! # Blackbody
//!
//! [`Blackbody`] is Planck's law in Mitsuba's units (W m⁻² sr⁻¹ nm⁻¹, the
//! scene in metres). Mitsuba's RGB variants load `<spectrum
//! type="blackbody">` but fail when it is evaluated ("Not implemented for
//! non-spectral modes"); its spectral variants render it, and a spectral
//! render's pixel is ∫ L(λ) (r̄, ḡ, b̄)(λ) dλ · Y_n. So penumbra converts a
//! blackbody emission as the spectral variants would render it: that
//! integral over [360, 830] nm (emission role), by the trapezoid rule on the
//! sum's 1000 wavelengths. (The RGB-mode sum itself would be 0.1 % low: it
//! weights N points by 470/N, i.e. it is the integral times 999/1000.)
//! Agreement with a scalar_spectral render is tested in tests/spectra.rs.

pub mod cie;
mod d65;

pub use d65::D65;

use crate::math::Rgb;

use cie::{
    CIE1931_X, CIE1931_Y, CIE1931_Z, CIE_D65, CIE_D65_NORMALIZATION, CIE_MAX, CIE_MIN, CIE_SAMPLES, CIE_Y_NORMALIZATION,
};

/// The number of wavelengths of the conversion sum (Mitsuba's `steps`).
pub const INTEGRATION_STEPS: usize = 1000;

/// Mitsuba's XYZ → linear sRGB matrix (rows), `xyz_to_srgb` in
/// `include/mitsuba/core/spectrum.h`, entries as the `f32` literals there.
#[allow(clippy::excessive_precision)] // Mitsuba's digits, as written there
const XYZ_TO_SRGB: [[f32; 3]; 3] =
    [[3.240479, -1.537150, -0.498535], [-0.969256, 1.875991, 0.041556], [0.055648, -0.204043, 1.057311]];

/// What a spectrum describes, which decides how it becomes RGB (the table in
/// the [module documentation](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumRole {
    /// A reflectance or other quantity in [0, 1]: seen under D65, clamped to
    /// [0, 1].
    Reflectance,
    /// A non-emitted quantity that may exceed 1 (an index of refraction):
    /// seen under D65, clamped to ≥ 0.
    Unbounded,
    /// Emitted radiance, intensity or irradiance: integrated as it is,
    /// clamped to ≥ 0.
    Emission,
}

/// Linear interpolation of one of the [`cie`] tables at `wavelength` (nm);
/// 0 outside [360, 830] nm. As Mitsuba's `cie1931_xyz`: the table index is
/// ⌊t⌋ clamped to [0, 93] with t = (λ − 360) · 94/470.
fn interpolate_table(table: &[f32; CIE_SAMPLES], wavelength: f64) -> f64 {
    if !(CIE_MIN..=CIE_MAX).contains(&wavelength) {
        return 0.0;
    }
    let t = (wavelength - CIE_MIN) * ((CIE_SAMPLES - 1) as f64 / (CIE_MAX - CIE_MIN));
    let i0 = (t as usize).min(CIE_SAMPLES - 2);
    let w1 = t - i0 as f64;
    let w0 = 1.0 - w1;
    w0.mul_add(f64::from(table[i0]), w1 * f64::from(table[i0 + 1]))
}

/// The CIE 1931 2° colour matching functions (x̄, ȳ, z̄) at `wavelength`
/// (nm), unnormalized (ȳ(555) ≈ 1); zero outside [360, 830] nm.
pub fn cie1931_xyz(wavelength: f64) -> [f64; 3] {
    [CIE1931_X, CIE1931_Y, CIE1931_Z].map(|table| interpolate_table(&table, wavelength))
}

/// The CIE D65 illuminant at `wavelength` (nm), normalized so that it
/// integrates to luminance 1 (Mitsuba's `cie_d65`); zero outside
/// [360, 830] nm.
pub fn cie_d65(wavelength: f64) -> f64 {
    interpolate_table(&CIE_D65, wavelength) * CIE_D65_NORMALIZATION
}

/// CIE XYZ → linear sRGB (Rec. 709 primaries, D65 white), Mitsuba's matrix.
pub fn xyz_to_srgb(xyz: [f64; 3]) -> [f64; 3] {
    XYZ_TO_SRGB.map(|row| row.iter().zip(xyz).map(|(m, v)| f64::from(*m) * v).sum())
}

/// The linear sRGB colour of the spectrum `spectrum(λ)` (λ in nm; `None`
/// where the spectrum is not defined, which counts as zero), by the sum in
/// the [module documentation](self), clamped as `role` says. The result is
/// Mitsuba's `spectrum_list_to_srgb` when `spectrum` interpolates pairs.
pub fn spectrum_to_srgb(spectrum: impl Fn(f64) -> Option<f64>, role: SpectrumRole) -> Rgb {
    integrate_to_srgb(spectrum, role, Quadrature::MitsubaSum)
}

/// How the N wavelengths λ_i of the conversion are weighted.
#[derive(Clone, Copy, PartialEq)]
enum Quadrature {
    /// Mitsuba's RGB-mode sum: 470/N each (its integral times (N−1)/N).
    MitsubaSum,
    /// The trapezoid rule on the same points: 470/(N−1), halved at the
    /// ends; the integral a spectral render estimates.
    Trapezoid,
}

fn integrate_to_srgb(spectrum: impl Fn(f64) -> Option<f64>, role: SpectrumRole, quadrature: Quadrature) -> Rgb {
    let mut xyz = [0.0f64; 3];
    let last = INTEGRATION_STEPS - 1;
    for i in 0..INTEGRATION_STEPS {
        let wavelength = CIE_MIN + (i as f64 / last as f64) * (CIE_MAX - CIE_MIN);
        let Some(value) = spectrum(wavelength) else { continue };
        let illuminant = if role == SpectrumRole::Emission { 1.0 } else { cie_d65(wavelength) };
        let end_weight = if quadrature == Quadrature::Trapezoid && (i == 0 || i == last) { 0.5 } else { 1.0 };
        for (sum, cmf) in xyz.iter_mut().zip(cie1931_xyz(wavelength)) {
            *sum += cmf * value * illuminant * end_weight;
        }
    }
    let intervals = match quadrature {
        Quadrature::MitsubaSum => INTEGRATION_STEPS,
        Quadrature::Trapezoid => last,
    };
    let scale = (CIE_MAX - CIE_MIN) * CIE_Y_NORMALIZATION / intervals as f64;
    let rgb = xyz_to_srgb(xyz.map(|v| v * scale));
    let clamped = rgb.map(|c| match role {
        SpectrumRole::Reflectance => c.clamp(0.0, 1.0),
        SpectrumRole::Unbounded | SpectrumRole::Emission => c.max(0.0),
    });
    Rgb::new(clamped[0] as f32, clamped[1] as f32, clamped[2] as f32)
}

/// The linear sRGB colour of a uniform spectrum of value `value` (see the
/// [module documentation](self)): the constant itself, except as an
/// emission, where it is `value` · M·(1, 1, 1) computed in `f32` as
/// Mitsuba does. Not clamped.
pub fn uniform_to_srgb(value: f64, role: SpectrumRole) -> Rgb {
    let value = value as f32;
    match role {
        SpectrumRole::Reflectance | SpectrumRole::Unbounded => Rgb::splat(value),
        SpectrumRole::Emission => {
            let white = XYZ_TO_SRGB.map(|[a, b, c]| a + b + c);
            Rgb::from_array(white) * value
        }
    }
}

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
    pub fn eval(&self, wavelength: f64) -> Option<f64> {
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
        spectrum_to_srgb(|wavelength| self.eval(wavelength), role)
    }
}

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
    pub fn eval(&self, wavelength: f64) -> Option<f64> {
        (self.wavelength_min..=self.wavelength_max)
            .contains(&wavelength)
            .then(|| blackbody_radiance(wavelength, self.temperature))
    }

    /// The emitted radiance as linear sRGB, as Mitsuba's spectral variants
    /// render it: ∫ B (r̄, ḡ, b̄) dλ · Y_n by the trapezoid rule on the
    /// conversion's 1000 wavelengths (see the [module documentation](self)).
    pub fn to_srgb(&self) -> Rgb {
        integrate_to_srgb(|wavelength| self.eval(wavelength), SpectrumRole::Emission, Quadrature::Trapezoid)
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

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(1e-12)
    }

    #[test]
    fn tables_are_read_at_their_nodes_and_linearly_between() {
        // 555 nm is node 39, where ȳ = 1; 557.5 nm is halfway to node 40.
        assert_eq!(cie1931_xyz(555.0)[1], 1.0);
        let mid = 0.5 * (f64::from(CIE1931_X[39]) + f64::from(CIE1931_X[40]));
        assert!(close(cie1931_xyz(557.5)[0], mid, 1e-15));
        assert_eq!(cie1931_xyz(830.0)[2], f64::from(CIE1931_Z[94]));
        assert_eq!(cie1931_xyz(359.9), [0.0; 3]);
        assert_eq!(cie1931_xyz(830.1), [0.0; 3]);
        assert!(close(cie_d65(560.0), 100.0 * CIE_D65_NORMALIZATION, 1e-15));
    }

    #[test]
    fn a_unit_emission_has_luminance_one_and_a_unit_reflectance_is_white() {
        // The normalizations: ∫ȳ·1 = 1 (emission, Y = luminance) and the
        // D65-weighted unit reflectance is sRGB's white (1, 1, 1), up to the
        // sum's 1/1000 quadrature error.
        let flat = SampledSpectrum::new(vec![CIE_MIN, CIE_MAX], vec![1.0, 1.0]).unwrap();
        let emitted = flat.to_srgb(SpectrumRole::Emission);
        assert!((crate::math::luminance(emitted) - 1.0).abs() < 2e-3, "{emitted}");
        let white = flat.to_srgb(SpectrumRole::Unbounded);
        for c in white.to_array() {
            assert!((c - 1.0).abs() < 3e-3, "{white}");
        }
        // Scaling the spectrum scales the colour (no clamping involved).
        let half = SampledSpectrum::new(vec![CIE_MIN, CIE_MAX], vec![0.5, 0.5]).unwrap();
        assert_eq!(half.to_srgb(SpectrumRole::Unbounded), white * 0.5);
    }

    #[test]
    fn uniform_spectra_are_their_constant_except_as_emission() {
        assert_eq!(uniform_to_srgb(0.37, SpectrumRole::Reflectance), Rgb::splat(0.37));
        assert_eq!(uniform_to_srgb(2.5, SpectrumRole::Unbounded), Rgb::splat(2.5));
        // Mitsuba 3.9.1 (scalar_rgb), an area emitter's radiance of
        // <spectrum value="0.5"/>, read with mi.traverse.
        let e = uniform_to_srgb(0.5, SpectrumRole::Emission);
        let mitsuba = [0.6023969650268555_f64, 0.4741455018520355, 0.4544580280780792];
        assert_eq!(e, Rgb::from_array(mitsuba.map(|v| v as f32)));
    }

    #[test]
    fn clamping_follows_the_role() {
        let bright = SampledSpectrum::new(vec![400.0, 700.0], vec![2.0, 2.0]).unwrap();
        assert_eq!(bright.to_srgb(SpectrumRole::Reflectance), Rgb::ONE);
        assert!(bright.to_srgb(SpectrumRole::Unbounded).min_element() > 1.9);
        // A narrow green line is outside the sRGB gamut: red and blue < 0.
        let line = SampledSpectrum::new(vec![540.0, 550.0, 560.0], vec![0.0, 1.0, 0.0]).unwrap();
        for role in [SpectrumRole::Reflectance, SpectrumRole::Unbounded, SpectrumRole::Emission] {
            let c = line.to_srgb(role);
            assert_eq!((c.x, c.z), (0.0, 0.0), "{role:?}");
            assert!(c.y > 0.1);
        }
    }

    #[test]
    fn interpolation_is_mitsubas() {
        let s = SampledSpectrum::new(vec![400.0, 500.0, 700.0], vec![1.0, 3.0, -1.0]).unwrap();
        assert_eq!(s.eval(400.0), Some(1.0));
        assert_eq!(s.eval(450.0), Some(2.0));
        assert_eq!(s.eval(500.0), Some(3.0));
        assert_eq!(s.eval(600.0), Some(1.0));
        assert_eq!(s.eval(700.0), Some(-1.0));
        assert_eq!(s.eval(399.0), None);
        assert_eq!(s.eval(700.5), None);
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
        assert!(close(integral, sigma * t.powi(4) / std::f64::consts::PI, 1e-4), "{integral}");
    }

    #[test]
    fn blackbody_parameters_are_checked() {
        assert!(Blackbody::new(0.0, 360.0, 830.0).is_err());
        assert!(Blackbody::new(f64::NAN, 360.0, 830.0).is_err());
        assert!(Blackbody::new(3000.0, 500.0, 500.0).is_err());
        assert!(Blackbody::new(3000.0, -1.0, 500.0).is_err());
        let narrow = Blackbody::new(3000.0, 500.0, 600.0).unwrap();
        assert_eq!(narrow.eval(499.0), None);
        assert_eq!(narrow.eval(550.0), Some(blackbody_radiance(550.0, 3000.0)));
    }
}
