//! Spectral film math: per-wavelength radiance samples → CIE 1931 XYZ →
//! linear sRGB, the colour a spectral render's pixel holds.
//!
//! # The estimator
//!
//! A pixel's XYZ is X = Y_n ∫ L(λ) x̄(λ) dλ over [360, 830] nm (and Y, Z
//! with ȳ, z̄), with x̄ȳz̄ the CIE 1931 2° tables of [`super::cie`] read by
//! linear interpolation ([`super::cie1931_xyz`]). One path sample carries
//! radiance L(λ_i) at the [`HeroWavelengths`] λ_1…λ_4, each with marginal
//! density p(λ_i), so its estimate ([`sample_xyz`]) is, as Mitsuba's
//! `spectrum_to_xyz` (the mean over the wavelengths, times Y_n) applied to
//! the radiance times the sensor's ray weight 1/p,
//!
//! ```text
//! XYẐ = Y_n · (1/4) Σ_i L(λ_i) · (x̄, ȳ, z̄)(λ_i) / p(λ_i),     E(XYẐ) = XYZ
//! ```
//!
//! and the pixel is the mean of its samples' estimates. Linear sRGB is
//! [`xyz_to_linear_srgb`] of that (a linear map, so it commutes with the
//! mean: the film may accumulate XYZ or RGB).
//!
//! # Normalization: D65 is exactly sRGB white
//!
//! penumbra's two constants differ from Mitsuba's on purpose:
//!
//! - Y_n = 1 / ∫ȳ dλ with the integral of the interpolated table itself,
//!   [`Y_NORMALIZATION`] = 1/106.857… (Mitsuba: 1/106.750…, the integral by
//!   its RGB-mode sum, 999/1000 of it), so an equal-energy unit spectrum has
//!   Y = 1 exactly;
//! - the XYZ → sRGB matrix is Mitsuba's M (Rec. 709 primaries, D65 white,
//!   [`super::xyz_to_srgb`]) with each row k divided by (M W)_k, where W is
//!   the XYZ of the D65 illuminant, [`D65_XYZ`]: M̃ = diag(M W)⁻¹ M
//!   ([`XYZ_TO_LINEAR_SRGB`]). Unbalanced, M W = (0.99899, 0.99888,
//!   0.99880) with this Y_n, and (0.99999, 0.99987, 0.99980) with Mitsuba's
//!   (the D65 table's normalization 1/98.997… was made for Mitsuba's sum, and
//!   M's digits are rounded), not (1, 1, 1). (Mitsuba's spectral white
//!   sphere reads 0.16–0.34 % *high*, issue 20: that comes on top of this,
//!   from its upsampled greys, which are not exactly constant.)
//!
//! **Claim.** A D65 emitter seen directly (or through any path whose
//! throughput T is the same at every wavelength) gives, in expectation,
//! exactly T · (1, 1, 1) in linear sRGB, the RGB renderer's value.
//!
//! **Proof.** L(λ) = T · D65(λ) with D65 the normalized illuminant
//! ([`super::cie_d65`]). Each λ_i has density p, positive on [360, 830]
//! where the tables are supported, so E(L(λ_i) c̄(λ_i)/p(λ_i)) = ∫ L c̄ dλ
//! for each colour matching function c̄, and the mean of four such terms has
//! the same expectation: E(XYẐ) = T · Y_n ∫ D65 (x̄, ȳ, z̄) dλ = T · W, by
//! W's definition. Then E(RGB) = M̃ E(XYẐ) = T · diag(M W)⁻¹ M W = T ·
//! (1, 1, 1). The integral W is exact, not a quadrature: D65 and c̄ are both
//! linear on each 5 nm interval [λ_j, λ_j+1] of the tables (h = 5), so their
//! product is quadratic there and
//! ∫ = h/6 · (2 f_j g_j + f_j g_j+1 + f_j+1 g_j + 2 f_j+1 g_j+1)
//! holds exactly ([`D65_XYZ`] sums it in `f64`). ∎
//!
//! So what is left of a white furnace in spectral mode is the wavelength
//! sampling's noise (the ratios D65 c̄ / p vary with λ), with mean the RGB
//! value; the tests check the mean within its standard error. The
//! upsampling fit ([`super::upsampling_fit`]) projects reflectances with
//! the same D65, the same Y_n and M̃, so a fitted RGB reflectance under D65
//! renders, in expectation, as that RGB.

use super::cie::{CIE1931_X, CIE1931_Y, CIE1931_Z, CIE_D65, CIE_D65_NORMALIZATION, CIE_MAX, CIE_MIN, CIE_SAMPLES};
use super::wavelengths::{HeroWavelengths, HERO_WAVELENGTHS};
use super::{cie1931_xyz, XYZ_TO_SRGB};

/// ∫ f g dλ over [360, 830] nm of two tables linearly interpolated on the
/// same 5 nm nodes (exact: the product is quadratic on each interval).
const fn product_integral(f: &[f32; CIE_SAMPLES], f_scale: f64, g: &[f32; CIE_SAMPLES]) -> f64 {
    let h = (CIE_MAX - CIE_MIN) / (CIE_SAMPLES - 1) as f64;
    let mut sum = 0.0;
    let mut j = 0;
    while j + 1 < CIE_SAMPLES {
        let (f0, f1) = (f[j] as f64 * f_scale, f[j + 1] as f64 * f_scale);
        let (g0, g1) = (g[j] as f64, g[j + 1] as f64);
        sum += 2.0 * f0 * g0 + f0 * g1 + f1 * g0 + 2.0 * f1 * g1;
        j += 1;
    }
    sum * h / 6.0
}

/// A table of ones (the equal-energy spectrum on the 5 nm nodes).
const ONES: [f32; CIE_SAMPLES] = [1.0; CIE_SAMPLES];

/// Y_n = 1 / ∫ȳ dλ, the integral of the linearly interpolated table
/// (exact): an equal-energy unit spectrum has Y = 1.
pub const Y_NORMALIZATION: f64 = 1.0 / product_integral(&ONES, 1.0, &CIE1931_Y);

/// The XYZ of the D65 illuminant as the film integrates it: W = Y_n ∫ D65
/// (x̄, ȳ, z̄) dλ, exact (see the [module documentation](self)).
pub const D65_XYZ: [f64; 3] = [
    Y_NORMALIZATION * product_integral(&CIE_D65, CIE_D65_NORMALIZATION, &CIE1931_X),
    Y_NORMALIZATION * product_integral(&CIE_D65, CIE_D65_NORMALIZATION, &CIE1931_Y),
    Y_NORMALIZATION * product_integral(&CIE_D65, CIE_D65_NORMALIZATION, &CIE1931_Z),
];

/// Mitsuba's XYZ → sRGB matrix with each row k divided by its response to
/// D65, (M W)_k: M̃ = diag(M W)⁻¹ M, so that M̃ W = (1, 1, 1).
pub const XYZ_TO_LINEAR_SRGB: [[f64; 3]; 3] = {
    let mut balanced = [[0.0; 3]; 3];
    let mut k = 0;
    while k < 3 {
        let row = XYZ_TO_SRGB[k];
        let (m0, m1, m2) = (row[0] as f64, row[1] as f64, row[2] as f64);
        let white = m0 * D65_XYZ[0] + m1 * D65_XYZ[1] + m2 * D65_XYZ[2];
        balanced[k] = [m0 / white, m1 / white, m2 / white];
        k += 1;
    }
    balanced
};

/// CIE XYZ → linear sRGB by [`XYZ_TO_LINEAR_SRGB`] (D65 → (1, 1, 1)).
pub fn xyz_to_linear_srgb(xyz: [f64; 3]) -> [f64; 3] {
    XYZ_TO_LINEAR_SRGB.map(|row| row[0] * xyz[0] + row[1] * xyz[1] + row[2] * xyz[2])
}

/// One path sample's XYZ estimate from its radiance at the hero wavelengths
/// (see the [module documentation](self)): Y_n · (1/4) Σ_i L_i c̄(λ_i) /
/// p(λ_i). A wavelength of density 0 (never sampled) contributes nothing.
pub fn sample_xyz(radiance: &[f64; HERO_WAVELENGTHS], hero: &HeroWavelengths) -> [f64; 3] {
    let mut xyz = [0.0; 3];
    for ((value, lambda), pdf) in radiance.iter().zip(hero.wavelengths).zip(hero.pdfs) {
        if pdf <= 0.0 {
            continue;
        }
        let weight = value / pdf;
        for (sum, cmf) in xyz.iter_mut().zip(cie1931_xyz(lambda)) {
            *sum += weight * cmf;
        }
    }
    xyz.map(|v| v * (Y_NORMALIZATION / HERO_WAVELENGTHS as f64))
}

/// The chromaticity (x, y) = (X, Y) / (X + Y + Z).
pub fn chromaticity(xyz: [f64; 3]) -> [f64; 2] {
    let sum = xyz[0] + xyz[1] + xyz[2];
    [xyz[0] / sum, xyz[1] / sum]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg32;
    use crate::spectrum::cie_d65;

    use crate::spectrum::simpson_over_cie_range as simpson;

    #[test]
    fn the_exact_integrals_agree_with_quadrature() {
        // Simpson with one panel per 5 nm interval is exact for the
        // piecewise quadratic products; independent of product_integral.
        let n = 94;
        let y = simpson(|l| cie1931_xyz(l)[1], n);
        assert!((Y_NORMALIZATION * y - 1.0).abs() < 1e-13, "{}", Y_NORMALIZATION * y);
        for (k, exact) in D65_XYZ.iter().enumerate() {
            let w = Y_NORMALIZATION * simpson(|l| cie_d65(l) * cie1931_xyz(l)[k], n);
            assert!((w - exact).abs() < 1e-13, "{k}: {w} vs {exact}");
        }
        // D65's chromaticity is the sRGB white point (0.3127, 0.3290) to the
        // 4 digits of the 5 nm tables.
        let [x, y] = chromaticity(D65_XYZ);
        assert!((x - 0.3127).abs() < 2e-4 && (y - 0.3290).abs() < 2e-4, "{x} {y}");
    }

    #[test]
    fn d65_maps_to_white_and_mitsubas_matrix_does_not_quite() {
        let white = xyz_to_linear_srgb(D65_XYZ);
        for c in white {
            assert!((c - 1.0).abs() < 1e-15, "{white:?}");
        }
        // The balancing is a small correction of Mitsuba's matrix: < 0.2 %
        // per row (0.10–0.12 % here), and it is needed (> 0.02 %).
        let mitsuba = super::super::xyz_to_srgb(D65_XYZ);
        for c in mitsuba {
            assert!((c - 1.0).abs() < 2e-3, "{mitsuba:?}");
        }
        assert!(mitsuba.iter().any(|c| (c - 1.0).abs() > 2e-4), "{mitsuba:?}");
    }

    /// The mean linear sRGB of `n` sample estimates of a radiance spectrum
    /// `radiance(λ)` (hero sets from a fixed seed), with its standard error,
    /// per channel.
    fn spectral_mean(radiance: impl Fn(f64) -> f64, n: usize, seed: u64) -> [(f64, f64); 3] {
        let mut rng = Pcg32::new(seed, 2);
        let (mut sum, mut sum2) = ([0.0f64; 3], [0.0f64; 3]);
        for _ in 0..n {
            let hero = HeroWavelengths::sample(f64::from(rng.next_f32()));
            let rgb = xyz_to_linear_srgb(sample_xyz(&hero.wavelengths.map(&radiance), &hero));
            for k in 0..3 {
                sum[k] += rgb[k];
                sum2[k] += rgb[k] * rgb[k];
            }
        }
        std::array::from_fn(|k| {
            let mean = sum[k] / n as f64;
            (mean, ((sum2[k] / n as f64 - mean * mean) / (n - 1) as f64).sqrt())
        })
    }

    /// D65 light through a wavelength-independent throughput T = 0.37: the
    /// mean of 2·10⁵ sample estimates equals T·(1, 1, 1) within 4 standard
    /// errors per channel (false-failure rate ≤ 3 · 6·10⁻⁵ = 2·10⁻⁴; fixed
    /// seed). This is the white furnace's argument in the proof above.
    #[test]
    fn a_d65_sample_estimator_gives_rgb_white_within_its_standard_error() {
        let throughput = 0.37;
        for (k, (mean, se)) in spectral_mean(|l| throughput * cie_d65(l), 200_000, 65).into_iter().enumerate() {
            assert!((mean - throughput).abs() < 4.0 * se, "channel {k}: {mean} ± {se}");
            // and the noise is small: the hero set is stratified
            assert!(se < 2e-3 * throughput, "channel {k}: se {se}");
        }
    }

    /// Issue 20's white sphere in spectral mode, as far as the colour
    /// pipeline decides it: the RGB emission (1, 1, 1) upsampled (Mitsuba's
    /// `d65` convention) and the grey reflectance 0.9 upsampled give, at
    /// every wavelength, L(λ) = D65(λ) · Σ_{k<16} 0.9^k, so the spectral
    /// estimate's mean must be the RGB value (1 − 0.9¹⁶)/(1 − 0.9) in each
    /// channel within 4 standard errors (false-failure rate ≤ 2·10⁻⁴, fixed
    /// seed), where Mitsuba's `llvm_ad_spectral` reads 0.16–0.34 % high.
    #[test]
    fn the_white_sphere_in_spectral_mode_has_the_rgb_value() {
        use crate::spectrum::upsampling::{srgb_table, upsampled_emission};
        let emission = upsampled_emission([1.0; 3]);
        let albedo = srgb_table().fetch([0.9; 3]);
        let depth = 16;
        let rgb_value = (1.0 - 0.9f64.powi(depth)) / (1.0 - 0.9);
        let radiance = |l: f64| {
            let rho = f64::from(albedo.eval(l as f32));
            let series: f64 = (0..depth).map(|k| rho.powi(k)).sum();
            f64::from(emission.eval(l as f32)) * series
        };
        for (k, (mean, se)) in spectral_mean(radiance, 100_000, 16).into_iter().enumerate() {
            // f32 evaluation of D65 and the sigmoid: ≤ 1e-6 relative
            let bias_allowance = 1e-6 * rgb_value;
            assert!((mean - rgb_value).abs() < 4.0 * se + bias_allowance, "channel {k}: {mean} ± {se} vs {rgb_value}");
            assert!(se < 2e-3 * rgb_value, "se {se}");
        }
    }

    /// A monochromatic light at 550 nm: a Dirac δ(λ − 550) of power 1 has
    /// XYZ = Y_n (x̄, ȳ, z̄)(550), i.e. chromaticity (x̄, ȳ)/(x̄+ȳ+z̄) at
    /// 550 nm. Expected value independently: the CIE 1931 2° table at 550 nm
    /// is x̄ = 0.4334499, ȳ = 0.9949501, z̄ = 0.0087500 (CIE 015:2004, also
    /// Mitsuba's node 38), so (x, y) = (0.301604, 0.692308). A narrow box
    /// spectrum 549.9–550.1 nm (what a "550 nm light" is in a renderer) gives
    /// the same chromaticity to 5e-5 through the sampled estimator (the box
    /// averages the tables' kink at the 550 nm node: ~2e-5 here).
    #[test]
    fn a_monochromatic_550_nm_light_has_the_expected_chromaticity() {
        let (xbar, ybar, zbar): (f64, f64, f64) = (0.4334499, 0.9949501, 0.0087500);
        let expected = [xbar / (xbar + ybar + zbar), ybar / (xbar + ybar + zbar)];
        assert!((expected[0] - 0.301604).abs() < 1e-6 && (expected[1] - 0.692308).abs() < 1e-6);
        let direct = chromaticity(cie1931_xyz(550.0));
        assert!((direct[0] - expected[0]).abs() < 1e-6 && (direct[1] - expected[1]).abs() < 1e-6, "{direct:?}");
        // The estimator on a 1 nm box: every sample's estimate lies on the
        // line's chromaticity up to the table's slope across 1 nm.
        let mut rng = Pcg32::new(550, 0);
        let mut xyz = [0.0; 3];
        let mut hits = 0;
        for _ in 0..400_000 {
            let hero = HeroWavelengths::sample(f64::from(rng.next_f32()));
            let radiance = hero.wavelengths.map(|l| if (549.9..=550.1).contains(&l) { 1.0 } else { 0.0 });
            hits += radiance.iter().filter(|&&v| v > 0.0).count();
            let s = sample_xyz(&radiance, &hero);
            for k in 0..3 {
                xyz[k] += s[k];
            }
        }
        assert!(hits > 500, "{hits}");
        let c = chromaticity(xyz);
        assert!((c[0] - expected[0]).abs() < 5e-5 && (c[1] - expected[1]).abs() < 5e-5, "{c:?} vs {expected:?}");
        // It is far outside the sRGB gamut: red and blue negative.
        let rgb = xyz_to_linear_srgb(xyz);
        assert!(rgb[0] < 0.0 && rgb[2] < 0.0 && rgb[1] > 0.0, "{rgb:?}");
    }
}
