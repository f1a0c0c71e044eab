//! Dielectrics in the path integrator: white furnaces (a closed glass object
//! in a uniform environment of radiance 1 renders 1 everywhere, in
//! expectation) and Russian roulette that accounts for the η² radiance
//! factor as Mitsuba's does.

mod common;

use penumbra::film::Film;
use penumbra::loader::{load_str, LoadedScene};

/// A sphere of radius 1 wearing `bsdf` inside a constant environment of
/// radiance 1, seen from 4 units away, path traced with `integrator`'s
/// parameters at `spp` samples on a 32×32 box-filtered film.
fn furnace_scene(bsdf: &str, integrator: &str, spp: u32) -> (LoadedScene, Film) {
    let xml = format!(
        r#"<scene version="3.0.0">
        <integrator type="path">{integrator}</integrator>
        {sensor}
        <emitter type="constant"><rgb name="radiance" value="1, 1, 1"/></emitter>
        <shape type="sphere"><float name="radius" value="1"/>{bsdf}</shape>
    </scene>"#,
        sensor =
            common::sensor_xml("40", r#"origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0""#, &spp.to_string(), 32, 32)
    );
    let loaded = load_str(&xml, std::path::Path::new("furnace.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    let (film, _) = penumbra::render::render(&loaded.scene, &loaded.integrator, loaded.seed, loaded.spp);
    (loaded, film)
}

/// Mean over all pixels and channels of the film, its standard error, and
/// the mean per-pixel sample variance.
fn film_statistics(film: &Film) -> (f64, f64, f64) {
    let (mut sum, mut var, mut n, mut variances) = (0.0f64, 0.0f64, 0usize, 0.0f64);
    for (i, px) in film.pixels.iter().enumerate() {
        for c in 0..3 {
            sum += px.mean()[c];
            let v = film.sample_variance(i)[c] as f64;
            var += v / px.count as f64;
            variances += v;
            n += 1;
        }
    }
    (sum / n as f64, (var / (n * n) as f64).sqrt(), variances / n as f64)
}

const GLASSES: [&str; 3] = [
    r#"<bsdf type="dielectric"><float name="int_ior" value="1.5"/><float name="ext_ior" value="1"/></bsdf>"#,
    r#"<bsdf type="dielectric"><string name="int_ior" value="water"/></bsdf>"#,
    r#"<bsdf type="thindielectric"/>"#,
];

/// Every pixel of a closed smooth glass sphere (η = 1.5, or 1.333/1.000277
/// from `int_ior="water"`) or a thin-walled one in a uniform environment of
/// radiance 1 has expected value exactly 1: a Dirac lobe chosen with its
/// Fresnel probability has weight 1 (reflection) or 1/η² entering and η²
/// leaving, and every path leaves (inside a sphere the angle to the normal
/// stays that of refraction, so no total internal reflection traps a path).
/// Without Russian roulette (`rr_depth` 10⁶) every sample is then 1 up to f32
/// rounding: every pixel's mean is within 1e-5 of 1, deterministically.
#[test]
fn closed_glass_in_a_white_furnace_is_exactly_one() {
    for bsdf in GLASSES {
        let (_, film) = furnace_scene(bsdf, r#"<integer name="rr_depth" value="1000000"/>"#, 16);
        for (i, px) in film.pixels.iter().enumerate() {
            let error = px.mean().iter().map(|m| (m - 1.0).abs()).fold(0.0, f64::max);
            assert!(error < 1e-5, "{bsdf}: pixel {i} has mean {:?}", px.mean());
        }
    }
}

/// With roulette from the first bounce, the η² of Mitsuba's roulette keeps
/// the survival probability inside glass at the cap 0.9999 (throughput·η² =
/// 1), so samples are 0 (rarely) or 1/0.9999^k: the mean sample variance is
/// below 1e-3 (measured 4.6e-5) and the film mean within 1e-3 of 1 and 5
/// standard errors + 1e-4 (the skew of the rare zeros; false-failure rate
/// below 1e-6). Without the η² factor the survival probability inside would
/// be 1/η² ≈ 0.44 and the mean variance is 0.45 (measured): the test fails.
#[test]
fn roulette_accounts_for_the_radiance_factor_of_refraction() {
    for bsdf in GLASSES {
        let (_, film) = furnace_scene(bsdf, r#"<integer name="rr_depth" value="1"/>"#, 64);
        let (mean, se, variance) = film_statistics(&film);
        assert!((mean - 1.0).abs() < (5.0 * se + 1e-4).min(1e-3), "{bsdf}: {mean} ± {se}");
        assert!(variance < 1e-3, "{bsdf}: mean sample variance {variance}");
    }
}

/// A path cut by `max_depth` loses light inside glass: the furnace is then
/// darker than 1 where the sphere is seen, so the test above can fail.
#[test]
fn a_cut_path_is_darker_than_the_furnace() {
    let bsdf = r#"<bsdf type="dielectric"/>"#;
    let (_, film) = furnace_scene(bsdf, r#"<integer name="max_depth" value="3"/>"#, 16);
    let (mean, se, _) = film_statistics(&film);
    assert!(mean < 1.0 - 10.0 * se - 1e-3, "{mean} ± {se}");
}

/// `twosided` refuses a transmissive BSDF unless `allow_transmission` is
/// set, as Mitsuba does.
#[test]
fn twosided_refuses_a_dielectric_unless_allowed() {
    let scene = |allow: &str| {
        format!(
            r#"<scene version="3.0.0">{sensor}
            <shape type="sphere"><bsdf type="twosided">{allow}<bsdf type="dielectric"/></bsdf></shape></scene>"#,
            sensor = common::sensor_xml("40", r#"origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0""#, "1", 4, 4)
        )
    };
    let path = std::path::Path::new("twosided.xml");
    let e = load_str(&scene(""), path, &[]).err().map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("only materials without a transmission component can be nested"), "{e}");
    let allowed = scene(r#"<boolean name="allow_transmission" value="true"/>"#);
    assert!(load_str(&allowed, path, &[]).is_ok());
}

/// A rough glass sphere in the furnace loses the energy that single
/// scattering on microfacets loses, as much as in Mitsuba: the film mean is
/// below 1 (by more than 5 standard errors) and within 5 standard errors plus
/// 2e-3 of Mitsuba 3.9.1's (llvm_ad_rgb, the same scene at 2048 spp, film
/// mean 0.8890 for GGX α 0.3 and 0.9943 for Beckmann α 0.1 with all-normal
/// sampling; its noise is below 5e-4).
#[test]
fn rough_glass_in_a_white_furnace_loses_what_mitsuba_loses() {
    for (bsdf, mitsuba) in [
        (
            r#"<bsdf type="roughdielectric"><float name="alpha" value="0.3"/><string name="distribution" value="ggx"/></bsdf>"#,
            0.8890,
        ),
        (
            r#"<bsdf type="roughdielectric"><float name="alpha" value="0.1"/><boolean name="sample_visible" value="false"/></bsdf>"#,
            0.9943,
        ),
    ] {
        let (_, film) = furnace_scene(bsdf, "", 32);
        let (mean, se, _) = film_statistics(&film);
        assert!(mean < 1.0 - 5.0 * se, "{bsdf}: {mean} ± {se}");
        assert!((mean - mitsuba).abs() < 5.0 * se + 2e-3, "{bsdf}: {mean} ± {se} vs Mitsuba {mitsuba}");
    }
}
