//! Warp contracts: sampling matches the pdf (chi-square) and the pdf
//! integrates to one. The BSDFs' own tests (chi-square, eval/pdf, albedo,
//! reciprocity, twosided) are unit tests at the bottom of `src/bsdf/*.rs`.

use penumbra::sampling::warp;
use penumbra::stats::chi2::{chi2_test_directions, sidak};

/// Overall false-failure rate of the chi-square tests here and in
/// `src/bsdf/diffuse.rs` (Šidák corrected over all of them, as when they
/// shared this file).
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
