//! `null`, `mask` and `blendbsdf` (src/bsdf/mix.rs): closed-form images of a
//! plane in a uniform environment, where every expected pixel is known.

mod common;

use std::path::Path;

use common::sensor_xml;
use penumbra::film::Film;
use penumbra::loader::{load_str, LoadedScene};
use penumbra::render::render;

/// A unit-radiance `constant` environment and a rectangle filling the view
/// of a camera 1 unit in front of it (fov 40°: the rectangle of half-size 2
/// covers it), wearing `bsdf`; path tracer with `max_depth`.
fn plane_in_furnace(bsdf: &str, max_depth: i32, spp: u32) -> (LoadedScene, Film) {
    let xml = format!(
        r#"<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="{max_depth}"/></integrator>
        {}
        <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
        <shape type="rectangle"><transform name="to_world"><scale value="2"/></transform>{bsdf}</shape>
        </scene>"#,
        sensor_xml("40", r#"origin="0,0,1" target="0,0,0" up="0,1,0""#, &spp.to_string(), 16, 16)
    );
    let loaded = load_str(&xml, Path::new("mixes.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    let (film, _) = render(&loaded.scene, &loaded.integrator, loaded.seed, loaded.spp);
    (loaded, film)
}

/// Mean over all pixels of the red channel (the scenes are grey: the
/// channels are the same numbers, so they add no information), and its
/// standard error from the pixels' sample variances.
fn mean_and_standard_error(film: &Film) -> (f64, f64) {
    let n = film.pixels.len() as f64;
    let sum: f64 = film.pixels.iter().map(|px| px.mean()[0]).sum();
    let var: f64 =
        film.pixels.iter().enumerate().map(|(i, px)| film.sample_variance(i)[0] as f64 / px.count as f64).sum();
    (sum / n, var.sqrt() / n)
}

/// Every pixel of the image is `value` exactly.
fn assert_constant(film: &Film, value: f32) {
    for (i, px) in film.pixels.iter().enumerate() {
        assert_eq!(px.value(), penumbra::math::Rgb::splat(value), "pixel {i}");
    }
}

const BLACK: &str = r#"<bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>"#;
const WHITE: &str = r#"<bsdf type="diffuse"><rgb name="reflectance" value="1"/></bsdf>"#;

#[test]
fn null_surface_is_invisible() {
    let (_, film) = plane_in_furnace(r#"<bsdf type="null"/>"#, -1, 4);
    assert_constant(&film, 1.0);
    // The pass-through is a path vertex, as in Mitsuba: max_depth 1 ends there.
    let (_, film) = plane_in_furnace(r#"<bsdf type="null"/>"#, 1, 4);
    assert_constant(&film, 0.0);
}

/// Opacity α over a black surface: each sample sees the environment (1)
/// with probability 1 − α and black otherwise, a Bernoulli variable, so the
/// image mean over the N = 16·16·spp samples is
/// 1 − α within 5·sqrt(α(1 − α)/(16·16·spp)) (false-failure rate 6e-7);
/// opacities 0 and 1 are exact.
#[test]
fn mask_lets_one_minus_opacity_through() {
    let mask = |opacity: &str| format!(r#"<bsdf type="mask"><float name="opacity" value="{opacity}"/>{BLACK}</bsdf>"#);
    assert_constant(&plane_in_furnace(&mask("0"), -1, 4).1, 1.0);
    assert_constant(&plane_in_furnace(&mask("1"), -1, 4).1, 0.0);
    let (alpha, spp) = (0.3f64, 64u32);
    let (mean, _) = mean_and_standard_error(&plane_in_furnace(&mask("0.3"), -1, spp).1);
    let sigma = (alpha * (1.0 - alpha) / (16.0 * 16.0 * spp as f64)).sqrt();
    assert!((mean - (1.0 - alpha)).abs() < 5.0 * sigma, "mean {mean}, expected {}, sigma {sigma}", 1.0 - alpha);
}

/// A plane of diffuse reflectance ρ facing a unit environment reflects ρ
/// (irradiance π from its upper hemisphere, times ρ/π). A blend with weight
/// w of white (first) and black (second) reflects 1 − w; a mask of opacity
/// ½ around it shows ½ + ½(1 − w). Means within 5 standard errors
/// (false-failure rate 6e-7 each), and the test resolves 1% of the value.
#[test]
fn blend_reflects_the_weighted_reflectance_and_nests_in_a_mask() {
    let blend = format!(r#"<bsdf type="blendbsdf"><float name="weight" value="0.25"/>{WHITE}{BLACK}</bsdf>"#);
    let masked = format!(r#"<bsdf type="mask"><float name="opacity" value="0.5"/>{blend}</bsdf>"#);
    for (bsdf, expected) in [(blend.clone(), 0.75), (masked, 0.875)] {
        let (mean, se) = mean_and_standard_error(&plane_in_furnace(&bsdf, -1, 1024).1);
        assert!(5.0 * se < 0.01 * expected, "not sensitive: se {se}");
        assert!((mean - expected).abs() < 5.0 * se, "{bsdf}: mean {mean}, expected {expected}, se {se}");
    }
}

#[test]
fn mixes_need_their_nested_bsdfs_and_a_weight() {
    let load = |bsdf: &str| {
        let xml = format!(r#"<scene version="3.0.0"><shape type="sphere">{bsdf}</shape></scene>"#);
        load_str(&xml, Path::new("bad.xml"), &[]).err().map(|e| e.to_string()).unwrap_or_default()
    };
    assert!(load(r#"<bsdf type="mask"/>"#).contains("expected exactly one nested <bsdf>, got 0"));
    let e = load(&format!(r#"<bsdf type="blendbsdf">{WHITE}{BLACK}</bsdf>"#));
    assert!(e.contains("bad.xml:1:") && e.contains("missing required parameter 'weight'"), "{e}");
    let e = load(&format!(r#"<bsdf type="blendbsdf"><float name="weight" value="2"/>{WHITE}{BLACK}</bsdf>"#));
    assert!(e.contains("'weight' must be in [0, 1]"), "{e}");
}

/// A shape without a BSDF (the default material) before a textured one: the
/// material tables stay aligned (this used to index past the textures'
/// table and panic), and the textured sphere shows its checkerboard.
#[test]
fn textured_material_after_a_default_one() {
    let xml = format!(
        r#"<scene version="3.0.0">{}
        <shape type="sphere"><float name="radius" value="0.5"/><transform name="to_world"><translate x="-0.6"/></transform></shape>
        <shape type="sphere"><float name="radius" value="0.5"/><transform name="to_world"><translate x="0.6"/></transform>
            <bsdf type="diffuse"><texture name="reflectance" type="checkerboard"/></bsdf></shape>
        <emitter type="constant"/></scene>"#,
        sensor_xml("40", r#"origin="0,0,4" target="0,0,0" up="0,1,0""#, "16", 32, 16)
    );
    let loaded = load_str(&xml, Path::new("order.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    let (film, _) = render(&loaded.scene, &loaded.integrator, loaded.seed, loaded.spp);
    assert!(film.pixels.iter().all(|p| p.value().is_finite()));
    assert!(loaded.scene.materials.len() == 2 && loaded.scene.material_textures.len() == 2);
}
