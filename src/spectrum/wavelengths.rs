//! Wavelength sampling for spectral rendering, as Mitsuba 3.9.1's spectral
//! variants sample (`sample_rgb_spectrum`, `pdf_rgb_spectrum` and
//! `sample_wavelength` in `include/mitsuba/core/spectrum.h`, `sample_shifted`
//! in `include/mitsuba/core/math.h`).
//!
//! # The density
//!
//! One wavelength λ (nm) is drawn from the "RGB importance spectrum" of
//! Radziszewski, Boryczko and Alda ("An improved technique for full spectral
//! rendering", 2009), a sech² bump on [360, 830] nm that concentrates samples
//! where the sRGB colour matching functions are large:
//!
//! ```text
//! p(λ) = a / (t₊ − t₋) · sech²(a (λ − 538)),   λ ∈ [360, 830], 0 elsewhere
//! a = 0.0072 nm⁻¹,  t₋ = tanh(a (360 − 538)),  t₊ = tanh(a (830 − 538))
//! ```
//!
//! (measure: nm; it integrates to 1 because ∫ sech²(a x) dx = tanh(a x)/a).
//! The inverse of its CDF P(λ) = (tanh(a (λ − 538)) − t₋) / (t₊ − t₋) maps
//! u ∈ [0, 1] to λ(u) = 538 + atanh(t₋ + u (t₊ − t₋)) / a, so λ(0) = 360,
//! λ(1) = 830. Mitsuba writes the constants as decimals:
//! −t₋ = 0.8569106254698279, t₊ − t₋ = 1.8275019724092267, 1/a =
//! 138.88888888888889 and a / (t₊ − t₋) = 0.003939804229326285; here they are
//! computed from a and the bounds, and a test checks they are Mitsuba's.
//!
//! # Hero wavelengths
//!
//! A path carries [`HERO_WAVELENGTHS`] = 4 wavelengths (Mitsuba's
//! `Spectrum<Float, 4>`), one random number u giving all four: Wilkie et
//! al.'s hero wavelength sampling ("Hero wavelength spectral sampling",
//! EGSR 2014) rotates one hero wavelength by equal steps; Mitsuba rotates in
//! the primary sample space, u_i = u + i/4 (minus 1 where that exceeds 1),
//! then λ_i = λ(u_i). Each u_i alone is uniform on [0, 1], so **each λ_i is
//! distributed with density p** (the same marginal for all four), and the
//! four are stratified in P: exactly one falls in each quarter of the
//! density's mass. An estimator (1/4) Σ_i f(λ_i) / p(λ_i) is therefore
//! unbiased for ∫ f dλ over [360, 830] nm, with less variance than four
//! independent samples where f is smooth.

use super::cie::{CIE_MAX, CIE_MIN};

/// The number of wavelengths a path carries (Mitsuba's spectral variants: 4).
pub const HERO_WAVELENGTHS: usize = 4;

/// The density's centre (nm).
const CENTER: f64 = 538.0;
/// The density's rate a (1/nm).
const RATE: f64 = 0.0072;

/// tanh(a (λ − 538)) at the lower and upper end of [360, 830] nm.
fn tanh_bounds() -> (f64, f64) {
    ((RATE * (CIE_MIN - CENTER)).tanh(), (RATE * (CIE_MAX - CENTER)).tanh())
}

/// The wavelength (nm) whose CDF is `u` ∈ [0, 1] (the inverse CDF of the
/// [module's](self) density p): λ(u) = 538 + atanh(t₋ + u (t₊ − t₋)) / a.
pub fn sample_rgb_spectrum(u: f64) -> f64 {
    let (low, high) = tanh_bounds();
    CENTER + (low + u * (high - low)).atanh() / RATE
}

/// The density p(λ) of [`sample_rgb_spectrum`] per nm: a / (t₊ − t₋) ·
/// sech²(a (λ − 538)) on [360, 830] nm, 0 outside.
pub fn pdf_rgb_spectrum(wavelength: f64) -> f64 {
    if !(CIE_MIN..=CIE_MAX).contains(&wavelength) {
        return 0.0;
    }
    let (low, high) = tanh_bounds();
    let sech = 1.0 / (RATE * (wavelength - CENTER)).cosh();
    RATE / (high - low) * sech * sech
}

/// The CDF of [`pdf_rgb_spectrum`] at `wavelength` (nm), clamped to [0, 1].
pub fn cdf_rgb_spectrum(wavelength: f64) -> f64 {
    let (low, high) = tanh_bounds();
    let clamped = wavelength.clamp(CIE_MIN, CIE_MAX);
    ((RATE * (clamped - CENTER)).tanh() - low) / (high - low)
}

/// The wavelengths a path carries and their densities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeroWavelengths {
    /// The wavelengths λ_i (nm), in the order of their rotated samples.
    pub wavelengths: [f64; HERO_WAVELENGTHS],
    /// p(λ_i) per nm ([`pdf_rgb_spectrum`]), each the marginal density of
    /// its wavelength.
    pub pdfs: [f64; HERO_WAVELENGTHS],
    /// The path has terminated λ_1…λ_3 (a dispersive refraction,
    /// `bsdf::dielectric::DispersiveDielectric`): λ_0 carries the estimate
    /// from there on. The densities stay (the film's weights do not change;
    /// the hero's throughput took the factor 4 once, when this was set).
    pub secondary_terminated: bool,
}

impl HeroWavelengths {
    /// Four wavelengths from one uniform number `u` ∈ [0, 1): the rotated
    /// samples u_i = u + i/4 (minus 1 above 1, as Mitsuba's `sample_shifted`)
    /// mapped by [`sample_rgb_spectrum`].
    pub fn sample(u: f64) -> Self {
        let wavelengths = std::array::from_fn(|i| {
            let mut shifted = u + i as f64 / HERO_WAVELENGTHS as f64;
            if shifted > 1.0 {
                shifted -= 1.0;
            }
            sample_rgb_spectrum(shifted)
        });
        Self { wavelengths, pdfs: wavelengths.map(pdf_rgb_spectrum), secondary_terminated: false }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg32;
    use crate::stats::chi2::{chi2_survival, pooled_statistic};

    #[test]
    fn constants_are_mitsubas() {
        let (low, high) = tanh_bounds();
        // Mitsuba's digits agree to 1e-12 relative (its span was rounded
        // elsewhere: 1.8275019724092267 against 1.8275019724100978 here).
        assert!((-low / 0.8569106254698279 - 1.0).abs() < 1e-12, "{}", -low);
        assert!(((high - low) / 1.8275019724092267 - 1.0).abs() < 1e-12, "{}", high - low);
        assert!((1.0 / RATE - 138.88888888888889).abs() < 1e-12);
        assert!((RATE / (high - low) / 0.003939804229326285 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_sampler_inverts_the_cdf_and_covers_the_range() {
        assert!((sample_rgb_spectrum(0.0) - CIE_MIN).abs() < 1e-9);
        assert!((sample_rgb_spectrum(1.0) - CIE_MAX).abs() < 1e-9);
        for k in 0..=100 {
            let u = k as f64 / 100.0;
            assert!((cdf_rgb_spectrum(sample_rgb_spectrum(u)) - u).abs() < 1e-12, "{u}");
        }
        assert_eq!(pdf_rgb_spectrum(359.99), 0.0);
        assert_eq!(pdf_rgb_spectrum(830.01), 0.0);
        // dλ/du = 1/p: the density is the derivative of the CDF.
        for lambda in [361.0, 450.0, 538.0, 700.0, 829.0] {
            let h = 1e-4;
            let derivative = (cdf_rgb_spectrum(lambda + h) - cdf_rgb_spectrum(lambda - h)) / (2.0 * h);
            assert!((derivative / pdf_rgb_spectrum(lambda) - 1.0).abs() < 1e-7, "{lambda}");
        }
    }

    #[test]
    fn the_density_integrates_to_one() {
        // Composite Simpson over [360, 830] nm, 2350 panels.
        let integral = super::super::simpson_over_cie_range(pdf_rgb_spectrum, 2350);
        assert!((integral - 1.0).abs() < 1e-12, "{integral}");
    }

    /// Pearson's chi-square of 4·10⁵ hero sets (1.6·10⁶ wavelengths, each set
    /// contributing all four: they have the same marginal) in 94 bins of
    /// 5 nm against the bins' CDF differences; rejected when P(χ² ≥ x) <
    /// 1e-4. With a correct sampler the false-failure rate would be 1e-4
    /// (the four of a set are not independent, but their stratification only
    /// lowers the statistic); the seed is fixed, so the test is
    /// deterministic.
    #[test]
    fn hero_wavelengths_follow_the_density_chi_square() {
        let bins = 94;
        let sets = 400_000;
        let mut observed = vec![0.0; bins];
        let mut rng = Pcg32::new(20, 1);
        for _ in 0..sets {
            let hero = HeroWavelengths::sample(f64::from(rng.next_f32()));
            for (lambda, pdf) in hero.wavelengths.iter().zip(hero.pdfs) {
                assert!((CIE_MIN..=CIE_MAX).contains(lambda));
                assert_eq!(pdf, pdf_rgb_spectrum(*lambda));
                let bin = (((lambda - CIE_MIN) / 5.0) as usize).min(bins - 1);
                observed[bin] += 1.0;
            }
        }
        let total = (sets * HERO_WAVELENGTHS) as f64;
        let expected: Vec<f64> = (0..bins)
            .map(|b| {
                let (l0, l1) = (CIE_MIN + 5.0 * b as f64, CIE_MIN + 5.0 * (b + 1) as f64);
                total * (cdf_rgb_spectrum(l1) - cdf_rgb_spectrum(l0))
            })
            .collect();
        let (statistic, dof) = pooled_statistic(&observed, &expected);
        let p = chi2_survival(statistic, dof as f64);
        assert!(p > 1e-4, "chi2 {statistic} with {dof} dof, p = {p}");
    }

    #[test]
    fn a_hero_set_is_stratified_in_the_cdf() {
        // Exactly one wavelength of a set in each quarter of the mass, and
        // the set's CDF values are u + i/4 (wrapped).
        let mut rng = Pcg32::new(7, 3);
        for _ in 0..1000 {
            let u = f64::from(rng.next_f32());
            let hero = HeroWavelengths::sample(u);
            let mut quarters = [0; 4];
            for (i, lambda) in hero.wavelengths.iter().enumerate() {
                let c = cdf_rgb_spectrum(*lambda);
                let expected = (u + i as f64 / 4.0).fract();
                assert!((c - expected).abs() < 1e-9 || (c - 1.0).abs() < 1e-9, "{c} {expected}");
                quarters[((c * 4.0) as usize).min(3)] += 1;
            }
            assert_eq!(quarters, [1; 4], "u = {u}");
        }
    }

    /// The estimator (1/4) Σ f(λ_i)/p(λ_i) of ∫ f over [360, 830] for a
    /// smooth f (here ȳ, the CIE table linearly interpolated, whose integral
    /// is the trapezoid sum of its nodes, ≈ 106.86): the mean of 10⁵
    /// sets within 4 standard errors (two-sided normal false-failure rate
    /// 6·10⁻⁵; fixed seed).
    #[test]
    fn the_hero_estimator_is_unbiased() {
        let f = |lambda: f64| super::super::cie1931_xyz(lambda)[1];
        let n = 100_000;
        let mut rng = Pcg32::new(3, 9);
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..n {
            let hero = HeroWavelengths::sample(f64::from(rng.next_f32()));
            let estimate: f64 = hero.wavelengths.iter().zip(hero.pdfs).map(|(l, p)| f(*l) / p).sum::<f64>() / 4.0;
            sum += estimate;
            sum2 += estimate * estimate;
        }
        let mean = sum / n as f64;
        let standard_error = ((sum2 / n as f64 - mean * mean) / (n - 1) as f64).sqrt();
        let nodes = &super::super::cie::CIE1931_Y;
        let exact = 5.0
            * (nodes.iter().map(|&y| f64::from(y)).sum::<f64>()
                - 0.5 * (f64::from(nodes[0]) + f64::from(nodes[nodes.len() - 1])));
        assert!((mean - exact).abs() < 4.0 * standard_error, "{mean} vs {exact} ± {standard_error}");
    }
}
