//! BSDF and warp contracts: sampling matches the pdf (chi-square), the pdf
//! integrates to one, and sample weights equal eval/pdf.

use penumbra::bsdf::{Bsdf, BsdfModel, Diffuse, Material};
use penumbra::math::{Rgb, Vec2, Vec3};
use penumbra::sampling::warp;
use penumbra::stats::chi2::{chi2_test_directions, sidak};

/// Overall false-failure rate of the chi-square tests in this file (Šidák
/// corrected over the tests below).
const ALPHA: f64 = 1e-4;
const TESTS: usize = 4;

#[test]
fn cosine_hemisphere_matches_its_pdf() {
    let r = chi2_test_directions(
        |u| Some(warp::sample_cosine_hemisphere(u)),
        |w| warp::cosine_hemisphere_pdf(w) as f64,
        1_000_000,
        (21, 42),
        4,
        11,
    );
    assert!((r.pdf_integral - 1.0).abs() < 2e-3, "{r:?}");
    assert!(r.p_value > sidak(ALPHA, TESTS), "{r:?}");
    assert_eq!(r.invalid_fraction, 0.0);
}

fn local(theta_deg: f32, phi_deg: f32) -> Vec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

#[test]
fn diffuse_samples_match_pdf_and_weight_is_eval_over_pdf() {
    let material = Material::new(Bsdf::Diffuse(Diffuse { reflectance: Rgb::new(0.2, 0.5, 0.9) }), false);
    for (k, theta) in [0.0f32, 60.0].iter().enumerate() {
        let wi = local(*theta, 30.0);
        let r = chi2_test_directions(
            |u| material.sample(wi, 0.5, u).map(|s| s.wo),
            |w| material.pdf(wi, w) as f64,
            500_000,
            (21, 42),
            4,
            20 + k as u64,
        );
        assert!(r.p_value > sidak(ALPHA, TESTS), "θi = {theta}: {r:?}");
        for i in 0..100 {
            let u = Vec2::new((i % 10) as f32 / 10.0 + 0.03, (i / 10) as f32 / 10.0 + 0.07);
            let s = material.sample(wi, 0.5, u).unwrap();
            let (f, pdf) = material.eval_pdf(wi, s.wo);
            assert!((s.pdf - pdf).abs() <= 1e-6 * pdf);
            assert!((s.weight - f / pdf).abs().max_element() < 1e-5);
            assert_eq!(f, material.eval(wi, s.wo));
        }
    }
}

#[test]
fn diffuse_is_one_sided_and_twosided_mirrors() {
    let d = Diffuse { reflectance: Rgb::splat(0.7) };
    let one = Material::new(Bsdf::Diffuse(d), false);
    let two = Material::new(Bsdf::Diffuse(d), true);
    let below = local(150.0, 10.0);
    let below_out = local(120.0, 200.0);
    assert_eq!(one.eval(below, below_out), Rgb::ZERO);
    assert!(one.sample(below, 0.5, Vec2::splat(0.3)).is_none());
    let f = two.eval(below, below_out);
    assert!((f.x - 0.7 / std::f32::consts::PI * below_out.z.abs()).abs() < 1e-6);
    let s = two.sample(below, 0.5, Vec2::splat(0.3)).unwrap();
    assert!(s.wo.z < 0.0, "two-sided sampling from below stays below");
    assert_eq!(two.albedo(below), Rgb::splat(0.7));
    // Reciprocity: f(wi, wo)/cos θo = f(wo, wi)/cos θi.
    let (a, b) = (local(20.0, 0.0), local(70.0, 100.0));
    assert!((one.eval(a, b) / b.z - one.eval(b, a) / a.z).abs().max_element() < 1e-6);
}
