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
//!
//! # Spectral rendering (issue 20): the pieces, and how they fit
//!
//! The foundation, each in its own file:
//!
//! | file | what |
//! |---|---|
//! | [`wavelengths`] | Mitsuba's sech² wavelength density on [360, 830] nm, its inverse CDF, hero sets of 4 (rotated in sample space) |
//! | [`tristimulus`] | a sample's XYZ estimate Y_n · ¼ Σ L(λ_i) c̄(λ_i)/p(λ_i); XYZ → linear sRGB balanced so D65 ↦ (1, 1, 1) exactly (proof there) |
//! | [`upsampling`] | Jakob–Hanika sigmoid polynomials: the committed table, trilinear `fetch`, emission = f · shape · D65 |
//! | [`upsampling_fit`] | the paper's Gauss–Newton fit in CIELAB and the table generator (`examples/srgb_upsampling_table.rs`) |
//! | `irregular.rs`, `blackbody.rs`, `d65.rs`, `srgb.rs` | the spectrum plugins as [`SpectralFunction`]s (`eval(λ)`), each with Mitsuba's parameter table |
//! | [`color`] | the [`Color`] trait of the render code: `Rgb` and [`Spectral4`] (a `glam::Vec4`, lane i at wavelength λ_i) |
//! | [`param`] | a colour parameter as spectral mode evaluates it ([`param::SpectralParam`]: Mitsuba's table of what each XML form becomes) |
//!
//! and, above this layer, `scene::spectral` (the spectral tables of a
//! scene, [`crate::scene::RenderColor`]), `loader::spectral` (reading them,
//! the refusals) and `render --mode spectral`.
//!
//! **What was built, and how it differs from the first plan.** The first
//! plan made every plugin generic over a colour type, with scene colour data
//! a `C::Param` resolved per hit. What is built keeps *one* scene, the RGB
//! one, and puts beside it the spectral form of each material's and
//! emitter's colours (`scene::SpectralTables`, read by the loader from the
//! same properties as the RGB values, upsampled only when spectral mode is
//! turned on, so RGB renders never read the table). Only the per-hit
//! arithmetic is generic: [`Color`] (`Rgb`, [`Spectral4`]) for the BSDFs
//! that spectral mode renders (`BsdfModel<C = Rgb>`, `Diffuse<C>`,
//! `Phong<C>`, `BsdfSample<C>`) and the integrators (`path`'s `trace` and
//! `direct` generic over `C: RenderColor`, with `Wavelengths` beside the
//! throughput: `()` for RGB). At a hit the RGB material (textures already
//! looked up) gives everything that does not depend on λ, and
//! `RenderColor::hit_bsdf` replaces its colours by their spectra at the
//! path's four wavelengths (a texel: its upsampled spectrum per lookup).
//! Emitters with a constant colour get the unit colour in the RGB scene
//! when spectral mode is on, so their RGB code returns the geometric
//! factor that the colour's spectrum multiplies; varying ones (`envmap`,
//! textured `area`/`spot`) have their RGB value upsampled as an emission
//! per lookup. The film gets `RenderColor::to_film(value, &wavelengths)`:
//! the identity for RGB, [`tristimulus::sample_xyz`] then
//! [`tristimulus::xyz_to_linear_srgb`] for spectral (the film stays RGB).
//! Why: no `C::Param` through 40 loader, texture and emitter files, and RGB
//! mode is literally the code it was (the same functions with `Rgb`
//! substituted); what it costs is that Phong's lobe choice keeps the
//! probabilities of the RGB colours (unbiased).
//!
//! **RGB stays bit-identical and as fast.** The mode is chosen once per
//! render pass (`render::render_pass_in`: `render_tiles::<…, Rgb, …>` or
//! `render_tiles::<…, Spectral4, …>`), so no sample branches on it, and the
//! RGB instances are today's code (`tools/check.sh`: all identical;
//! instruction counts in the issue's report).
//!
//! **Dispersion**: a `dielectric` whose `int_ior`/`ext_ior` is a spectrum
//! refracts each wavelength with its own η and terminates the other three
//! hero wavelengths where their directions part (pbrt-v4's
//! `TerminateSecondary`; `bsdf::dielectric`, which proves it unbiased).
//!
//! **Not yet in spectral mode** (each a load error naming the plugin's file
//! and line, "not supported with --mode spectral"): the `opengl` and
//! `radiosity` integrators (every BSDF renders, and `path`, `direct` and
//! `moment`/`aov` of them: `scene::spectral`). Tests: tests/spectral.rs (furnace and white sphere against RGB
//! mode, the block z-tests against `reference/cornell-box-spectral` and
//! `reference/blackbody`, metamerism, the refusals, parts).

mod blackbody;
pub mod cie;
pub mod color;
mod d65;
mod irregular;
pub mod param;
mod srgb;
pub mod tristimulus;
pub mod upsampling;
pub mod upsampling_fit;
pub mod wavelengths;

pub use blackbody::{blackbody_radiance, Blackbody};
pub use color::{Color, Spectral4};
pub use d65::D65;
pub use irregular::{SampledSpectrum, SpdError};
pub use srgb::SrgbSpectrum;

/// ∫ f dλ over [360, 830] nm by composite Simpson on `panels` panels (each
/// h/6 · (f(a) + 4 f(mid) + f(b))): exact for a piecewise quadratic whose
/// pieces are unions of panels. For tests.
#[cfg(test)]
pub(crate) fn simpson_over_cie_range(f: impl Fn(f64) -> f64, panels: usize) -> f64 {
    let h = (CIE_MAX - CIE_MIN) / panels as f64;
    (0..panels)
        .map(|p| {
            let a = CIE_MIN + p as f64 * h;
            h / 6.0 * (f(a) + 4.0 * f(a + 0.5 * h) + f(a + h))
        })
        .sum()
}

/// A spectrum as a function of wavelength, what a spectral render evaluates
/// at each path's wavelengths (each plugin's file gives its formula and
/// Mitsuba's parameter table).
pub trait SpectralFunction {
    /// The value at `wavelength` (nm); 0 where the spectrum is not defined.
    fn eval(&self, wavelength: f64) -> f64;
}

use crate::math::Rgb;

use cie::{
    CIE1931_X, CIE1931_Y, CIE1931_Z, CIE_D65, CIE_D65_NORMALIZATION, CIE_MAX, CIE_MIN, CIE_SAMPLES, CIE_Y_NORMALIZATION,
};

/// The number of wavelengths of the conversion sum (Mitsuba's `steps`).
pub const INTEGRATION_STEPS: usize = 1000;

/// Mitsuba's XYZ → linear sRGB matrix (rows), `xyz_to_srgb` in
/// `include/mitsuba/core/spectrum.h`, entries as the `f32` literals there.
#[allow(clippy::excessive_precision)] // Mitsuba's digits, as written there
pub(crate) const XYZ_TO_SRGB: [[f32; 3]; 3] =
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
pub(crate) enum Quadrature {
    /// Mitsuba's RGB-mode sum: 470/N each (its integral times (N−1)/N).
    MitsubaSum,
    /// The trapezoid rule on the same points: 470/(N−1), halved at the
    /// ends; the integral a spectral render estimates.
    Trapezoid,
}

pub(crate) fn integrate_to_srgb(
    spectrum: impl Fn(f64) -> Option<f64>,
    role: SpectrumRole,
    quadrature: Quadrature,
) -> Rgb {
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
}
