//! The modified Phong BSDF: sampling matches its pdf for exponents from 1 to
//! 1e5 (chi-square on a lobe-centred grid), the pdf integrates to one, the
//! sample weight is eval/pdf, reciprocity, exact albedo at normal incidence,
//! and finite values up to n = 1e9.

use penumbra::bsdf::{BsdfModel, Phong};
use penumbra::math::{Rgb, Vec2, Vec3};
use penumbra::sampling::Pcg32;
use penumbra::stats::chi2::{chi2_test_mapped, sidak, LobeMap};

fn local(theta_deg: f32, phi_deg: f32) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

fn mirror(w: Vec3) -> Vec3 {
    Vec3::new(-w.x, -w.y, w.z)
}

const EXPONENTS: [f32; 4] = [1.0, 30.0, 1000.0, 1e5];
const ANGLES: [f32; 3] = [0.0, 45.0, 80.0];

/// 12 chi-square tests (4 exponents × 3 incidence angles) at an overall
/// false-failure rate of 1e-3 (Šidák), fixed seeds.
#[test]
fn sampling_matches_pdf_for_sharp_and_broad_lobes() {
    let per_test = sidak(1e-3, EXPONENTS.len() * ANGLES.len());
    for (a, &n) in EXPONENTS.iter().enumerate() {
        for (b, &theta) in ANGLES.iter().enumerate() {
            let bsdf = Phong::new(Rgb::new(0.3, 0.2, 0.1), Rgb::new(0.4, 0.5, 0.6), n);
            let wi = local(theta, 20.0);
            let map = LobeMap::new(mirror(wi), n as f64);
            // The lobe choice gets its own random number, as the integrators give it.
            let mut lobe_rng = Pcg32::new(a as u64, b as u64);
            let r = chi2_test_mapped(
                |u| bsdf.sample(wi, lobe_rng.next_f32(), u).map(|s| s.wo),
                |w| bsdf.pdf(wi, w) as f64,
                &map,
                400_000,
                (48, 24),
                16,
                (a * 10 + b) as u64,
            );
            assert!(r.p_value > per_test, "n = {n}, θi = {theta}°: {r:?}");
            assert_eq!(r.invalid_fraction, 0.0);
            // The pdf integrates to the probability that a sample is returned
            // (1 minus the lobe mass below the horizon): at most 1.
            assert!(r.pdf_integral < 1.0 + 2e-3, "n = {n}, θi = {theta}°: ∫pdf = {}", r.pdf_integral);
            if theta == 0.0 {
                assert!((r.pdf_integral - 1.0).abs() < 2e-3, "n = {n}: ∫pdf = {}", r.pdf_integral);
            }
        }
    }
}

#[test]
fn sample_weight_is_eval_over_pdf_and_pdf_is_the_mixture() {
    let mut rng = Pcg32::new(5, 1);
    for n in [0.0f32, 1.0, 30.0, 1e3, 1e6, 1e9] {
        let bsdf = Phong::new(Rgb::new(0.2, 0.3, 0.1), Rgb::new(0.5, 0.4, 0.3), n);
        let lobe_only = Phong::new(Rgb::ZERO, Rgb::new(0.5, 0.4, 0.3), n);
        let ps = 0.212671 * 0.5 + 0.715160 * 0.4 + 0.072169 * 0.3;
        let pd = 0.212671 * 0.2 + 0.715160 * 0.3 + 0.072169 * 0.1;
        let specular_probability = ps / (ps + pd);
        for theta in [0.0f32, 30.0, 60.0, 89.9] {
            let wi = local(theta, 10.0);
            for _ in 0..200 {
                let u = Vec2::new(rng.next_f32(), rng.next_f32());
                let Some(s) = bsdf.sample(wi, rng.next_f32(), u) else { continue };
                assert!(s.wo.z > 0.0 && s.weight.is_finite() && s.pdf.is_finite() && s.pdf > 0.0);
                let (f, pdf) = bsdf.eval_pdf(wi, s.wo);
                assert_eq!(pdf, s.pdf);
                assert_eq!(f, bsdf.eval(wi, s.wo));
                assert_eq!(pdf, bsdf.pdf(wi, s.wo));
                assert!(((s.weight - f / pdf).abs() / (f / pdf).max(Rgb::splat(1e-30))).max_element() < 1e-5);
                let mixture = specular_probability * lobe_only.pdf(wi, s.wo)
                    + (1.0 - specular_probability) * s.wo.z / std::f32::consts::PI;
                assert!((pdf - mixture).abs() <= 1e-4 * mixture, "n {n}: {pdf} vs {mixture}");
            }
        }
    }
}

#[test]
fn reciprocal() {
    let bsdf = Phong::new(Rgb::splat(0.3), Rgb::splat(0.6), 50.0);
    for (a, b) in [((10.0, 0.0), (20.0, 170.0)), ((45.0, 30.0), (50.0, 200.0)), ((80.0, 0.0), (5.0, 90.0))] {
        let (wi, wo) = (local(a.0, a.1), local(b.0, b.1));
        let f1 = bsdf.eval(wi, wo) / wo.z;
        let f2 = bsdf.eval(wo, wi) / wi.z;
        assert!((f1 - f2).abs().max_element() <= 1e-5 * f1.max_element());
    }
}

/// At normal incidence the albedo is kd + ks exactly; elsewhere the lobe is
/// clipped by the horizon and it is at most kd + ks. The albedo function is
/// checked against a Monte Carlo estimate of ∫ eval (the mean sample weight),
/// within 5 standard errors (false-failure rate 6e-7 per case).
#[test]
fn albedo_is_exact_at_normal_incidence_and_bounded() {
    let (kd, ks) = (Rgb::new(0.2, 0.1, 0.3), Rgb::new(0.5, 0.6, 0.4));
    for n in [0.0f32, 1.0, 30.0, 1e3, 1e6] {
        let bsdf = Phong::new(kd, ks, n);
        assert_eq!(bsdf.albedo(Vec3::Z), kd + ks, "n = {n}");
        let mut rng = Pcg32::new(n as u64 + 3, 7);
        for theta in [20.0f32, 45.0, 70.0, 85.0] {
            let wi = local(theta, 0.0);
            let albedo = bsdf.albedo(wi);
            assert!(albedo.cmple(kd + ks + Rgb::splat(1e-6)).all(), "n {n} θ {theta}: {albedo}");
            let count = 200_000;
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for _ in 0..count {
                let w = bsdf
                    .sample(wi, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()))
                    .map(|s| s.weight.y as f64)
                    .unwrap_or(0.0);
                sum += w;
                sum2 += w * w;
            }
            let mean = sum / count as f64;
            let se = ((sum2 / count as f64 - mean * mean) / count as f64).sqrt();
            assert!(
                (mean - albedo.y as f64).abs() < 5.0 * se + 1e-6,
                "n {n} θ {theta}: MC {mean} ± {se}, albedo {}",
                albedo.y
            );
        }
    }
}

#[test]
fn huge_exponents_stay_finite_and_underflow_to_exact_zero() {
    for n in [1e6f32, 1e9, 1e12] {
        let bsdf = Phong::new(Rgb::splat(0.1), Rgb::splat(0.8), n);
        let wi = local(40.0, 0.0);
        let r = mirror(wi);
        // At the peak: finite, (n+2)/(2π)-sized.
        let (f, pdf) = bsdf.eval_pdf(wi, r);
        assert!(f.is_finite() && pdf.is_finite() && pdf > 0.0, "n {n}: {f} {pdf}");
        // One degree off the peak the lobe underflows to exactly 0.
        let off = local(41.0, 180.0);
        let f_off = bsdf.eval(wi, off);
        assert_eq!(f_off, Rgb::splat(0.1) / std::f32::consts::PI * off.z, "n {n}");
        let mut rng = Pcg32::new(9, 9);
        for _ in 0..10_000 {
            if let Some(s) = bsdf.sample(wi, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32())) {
                assert!(s.weight.is_finite() && s.pdf.is_finite() && s.wo.is_finite());
            }
        }
    }
}

/// The chi-square harness has teeth: a pdf with a 10% wrong exponent fails.
#[test]
fn chi_square_detects_a_wrong_exponent() {
    let bsdf = Phong::new(Rgb::splat(0.1), Rgb::splat(0.8), 1000.0);
    let wrong = Phong::new(Rgb::splat(0.1), Rgb::splat(0.8), 1100.0);
    let wi = local(45.0, 0.0);
    let mut lobe_rng = Pcg32::new(1, 2);
    let r = chi2_test_mapped(
        |u| bsdf.sample(wi, lobe_rng.next_f32(), u).map(|s| s.wo),
        |w| wrong.pdf(wi, w) as f64,
        &LobeMap::new(mirror(wi), 1000.0),
        400_000,
        (48, 24),
        8,
        77,
    );
    assert!(r.p_value < 1e-9, "{r:?}");
}
