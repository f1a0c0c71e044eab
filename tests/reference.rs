//! penumbra against the committed Mitsuba 3.9.1 references (reference/):
//! expected values must agree, checked statistically (../shared/TESTING.md).
//!
//! Three checks per scene, at a fixed seed:
//! 1. block z-test: 16×16-pixel block means per channel (8×8 for the small
//!    sensor scenes, see `block_size`), max |z| below the
//!    Šidák critical value for an overall false-failure rate of 1e-3
//!    (≈ 4.9), or a larger calibrated threshold for scenes whose noise has
//!    heavy tails (with variances estimated from the samples, z is not
//!    exactly normal);
//! 2. the z's variance over the variance they should have
//!    (`BlockZTest::z_variance_expected`: below 1 where penumbra's estimator
//!    is better than Mitsuba's, as the z's divide by the larger of the two
//!    per-sample variances) lies within [0.6, 1.4] (`z_variance_range`),
//!    and their mean within ±0.2 (`z_mean_bound`). Path reuse is off here:
//!    the expected variance sums per-pixel variances, which needs
//!    independent pixels (tests/path_reuse.rs tests reuse);
//! 3. the whole-image mean per channel: |z| < 4.5 — a 2% light bias gives
//!    |z| > 20 here (see `biased_render_is_caught`).
//!
//! Calibration (`cargo test --profile ci --test reference -- --ignored
//! calibrate --nocapture`), 50 seeds per scene at 64 spp, on 2026-12-13:
//!
//! | scene          | max |z|: median, max | var(z) range  | max image |z| | failures |
//! |----------------|----------------------|---------------|---------------|----------|
//! | cornell-box    | 3.13, 3.84           | 0.840–1.134   | 3.04          | 0 / 50   |
//! | cornell-lights | 3.03, 4.04           | 0.774–1.149   | 3.26          | 0 / 50   |
//! | bunny          | 3.63, 5.03           | 0.756–1.099   | 3.76          | 0 / 50 at the calibrated 6.0 (1 / 50 at 4.87) |
//! | veach-mis      | 3.16, 3.98           | 0.791–1.100   | 2.73          | 0 / 50   |
//! | teapot-museum  | 3.16, 4.11           | 0.836–1.081   | 3.57          | 0 / 50 (2026-12-14, bilinear envmap density; critical 4.87) |
//! | textured-plane | 2.73, 4.22           | 0.642–1.380   | 2.46          | 0 / 50 at 256 spp (2026-12-14, critical 4.76; at 64 spp 1 / 50 var(z) = 1.41) |
//! | light-without-bsdf | 1.24, 1.95 | 0.137–0.295 | 2.25 | 0 / 50 (2026-12-17, critical 4.60; var(z) ≈ 0.2 by design, see `z_variance_range`) |
//! | mask-blend     | 2.22, 3.39           | 0.309–1.208   | 2.24          | 0 / 50 (2026-12-18, critical 4.39; var(z) from 0.2, see `z_variance_range`) |
//! | mask-blend, spatial emitter selection, var(z) over its expected value | 2.03, 3.28 | 0.626–1.434 | 2.19 | 0 / 50 in (0.2, 1.6) and \|mean(z)\| < 0.45 (−0.267 … 0.312; 7 / 50 beyond 0.2) (2026-12-18) |
//! | cornell-lights, the same | 2.64, 4.19 | 0.834–1.230 | 2.80 | 0 / 50 (2026-12-18; mean(z) −0.109 … 0.081) |
//! | veach-mis, the same | 2.26, 3.21 | 0.730–1.219 | 2.52 | 0 / 50 (2026-12-18; mean(z) −0.049 … 0.037) |
//! | bunny, the same | 3.06, 4.67 | 0.986–1.551 | 4.54 | 1 / 50 image \|z\| ≥ 4.5 (mean(z) −0.174 … −0.010 and image z < 0 on every seed, as before the change: main's seed 1 gave image z −2.4 … −3.0) (2026-12-18; var(z) range (0.6, 1.7)) |
//! | matpreview-serialized | 2.55, 3.48 | 0.592–1.241 | 2.97 | 1 / 50 var(z) = 0.592 (2026-12-18, critical 4.50; 144 z's; seed 1: 3.50, var(z) 1.353) |
//! | thinlens       | 2.89, 3.69           | 0.665–1.159   | 2.67          | 0 / 50 at 256 spp, 8×8 blocks (2026-12-18, critical 4.66) |
//! | orthographic   | 2.83, 4.32           | 0.717–1.308   | 2.59          | 0 / 50 at 256 spp, 8×8 blocks (2026-12-18, critical 4.66) |
//! | mesh-attributes | 2.69, 3.43          | 0.704–1.306   | 2.88          | 0 / 50 at 256 spp, 8×8 blocks (2026-12-18, critical 4.66) |
//! | revolved-tessellated | 2.75, 3.65     | 0.593–1.214   | 2.92          | 1 / 50 var(z) = 0.593 at 256 spp, 8×8 blocks (2026-12-18, critical 4.64; seed 1: 2.87, var(z) 0.996) |
//!
//! (textured-plane is rendered at 256 spp, see `test_spp`; its var(z) comes
//! from the few blocks with texel or shadow edges, the others are exact.)
//!
//! The fixed seed used in CI is 1, so CI itself cannot flake; the table
//! bounds how often a change of seed or sampler would.

mod common;

use std::path::{Path, PathBuf};

use common::{load, project_scene, shared_dir, shared_scene};
use penumbra::loader::{load_str, LoadedScene};
use penumbra::render::{render, render_with};
use penumbra::sampling::SamplerKind;
use penumbra::stats::compare::{block_z_test, image_z, sidak_z, Estimate, Reference};

const BLOCK: u32 = 16;
const ALPHA: f64 = 1e-3;
const Z_VARIANCE_RANGE: (f64, f64) = (0.6, 1.4);
const IMAGE_Z_MAX: f64 = 4.5;

fn reference_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reference").join(format!("{name}.exr"))
}

struct Check {
    max_abs_z: f64,
    critical: f64,
    /// var(z) over the variance the z's should have
    /// (`BlockZTest::z_variance_expected`): ≈ 1.
    z_variance: f64,
    z_mean: f64,
    image_z: [f64; 3],
}

/// The block threshold: Šidák's critical value, or a scene's calibrated one.
fn block_threshold(reference: &str, sidak_critical: f64) -> f64 {
    match reference {
        // Small bright light over a 69k-triangle mesh: heavy-tailed noise.
        "bunny" => 6.0,
        _ => sidak_critical,
    }
}

/// The range var(z) must fall in. The block test divides by the larger of
/// the two per-sample variances (see `block_z_test`), so where penumbra's
/// estimator is much better than Mitsuba's the z's have a variance well below
/// 1: light-without-bsdf's large, close light, which penumbra samples by solid
/// angle (spherical rectangles) and Mitsuba by area, with 4.4× the variance.
fn z_variance_range(reference: &str) -> (f64, f64) {
    match reference {
        "light-without-bsdf" => (0.0, Z_VARIANCE_RANGE.1),
        // 96×72 pixels give 30 blocks × 3 channels, so var(z) itself is
        // noisy, and penumbra shades a mix with one of its parts per hit
        // (src/bsdf/mix.rs) where Mitsuba evaluates both: more noise on the
        // blended sphere and the masks, smaller z's there.
        // 50 seeds with spatial emitter selection (2026-12-18): 0.626–1.434.
        "mask-blend" => (0.2, 1.6),
        // Heavy-tailed noise (a small bright light over 69k triangles): 64
        // samples underestimate a pixel's variance, and with it the
        // expected var(z). 50 seeds (2026-12-18): 0.986–1.551.
        "bunny" => (0.6, 1.7),
        // The same for plastic-spheres' large rectangle light (var(z) 0.33
        // at seed 1).
        "plastic-spheres" => (0.0, Z_VARIANCE_RANGE.1),
        _ => Z_VARIANCE_RANGE,
    }
}

/// The bound on |mean(z)|: 0.2, but mask-blend's mean(z) spreads −0.267 …
/// 0.312 over 50 seeds with spatial emitter selection (2026-12-18; sd
/// 0.13, centred: no bias), so 0.45 there (3.5 sd).
fn z_mean_bound(reference: &str) -> f64 {
    match reference {
        "mask-blend" => 0.45,
        _ => 0.2,
    }
}

/// Edge length of a scene's blocks: 8 for the 96×72 sensor scenes, so that
/// they have 108 blocks (with 16, only 30, and var(z) over 30 blocks × 3
/// strongly correlated channels is too noisy to test: it ranged 0.40–2.18
/// over 50 seeds).
fn block_size(reference: &str) -> u32 {
    match reference {
        "thinlens" | "orthographic" | "cylinder" | "mesh-attributes" => 8,
        "bump-normal-maps" | "anisotropic" => 8,
        "revolved-tessellated" => 8,
        _ => BLOCK,
    }
}

/// Samples per pixel of a scene's test render.
fn test_spp(reference: &str) -> u32 {
    match reference {
        // Noise only at texel and shadow edges: few noisy blocks, whose z's
        // have heavier tails at 64 spp (coverage of an edge is binomial).
        "textured-plane" => 256,
        // 96×72: few blocks, so more samples per block.
        "thinlens" | "orthographic" | "cylinder" | "mesh-attributes" => 256,
        "bump-normal-maps" | "anisotropic" => 256,
        "revolved-tessellated" => 256,
        _ => 64,
    }
}

/// The `-D` definitions a scene's test render needs.
fn scene_defines(reference: &str) -> Vec<(&'static str, String)> {
    match (reference, shared_dir()) {
        // The gallery's meshes, wherever ../shared is (the scene's default
        // path assumes the checkout's layout).
        ("matpreview-serialized", Some(shared)) => {
            vec![("meshes", shared.join("mitsuba-gallery/common/meshes").display().to_string())]
        }
        _ => Vec::new(),
    }
}

fn check(scene: &Path, reference: &str, spp: u32, seed: u64, light_scale: f32) -> Check {
    let defines = scene_defines(reference);
    let pairs: Vec<(&str, &str)> = defines.iter().map(|(k, v)| (*k, v.as_str())).collect();
    check_loaded(load(scene, &pairs), reference, spp, seed, light_scale)
}

fn check_loaded(mut loaded: LoadedScene, reference: &str, spp: u32, seed: u64, light_scale: f32) -> Check {
    let reference_name = reference;
    let reference = Reference::load(&reference_path(reference)).unwrap_or_else(|e| panic!("{e}"));
    for e in &mut loaded.scene.emitters {
        e.scale(light_scale);
    }
    // Path reuse off: the z's denominators sum per-pixel variances, which
    // needs independent pixels (reuse correlates a block's pixels: on the
    // Cornell box var(z) is 3× its prediction with it; tests/path_reuse.rs
    // tests reuse against the same references with variances over seeds).
    if let penumbra::integrator::Integrator::Path(path) = &mut loaded.integrator {
        path.reuse = 1;
    }
    let (film, _) = render(&loaded.scene, &loaded.integrator, seed, spp);
    let (mean, variance) = (film.image(), film.variance_image());
    let ours = Estimate { mean: &mean, variance: &variance, spp: spp as f64 };
    let blocks = block_z_test(ours, reference.estimate(), block_size(reference_name)).unwrap();
    let critical = block_threshold(reference_name, sidak_z(ALPHA, blocks.tests));
    Check {
        max_abs_z: blocks.max_abs_z,
        critical,
        z_variance: blocks.z_variance / blocks.z_variance_expected,
        z_mean: blocks.z_mean,
        image_z: image_z(ours, reference.estimate()).unwrap(),
    }
}

fn assert_matches(name: &str, c: &Check) {
    eprintln!(
        "{name}: max |z| {:.2} (critical {:.2}), var(z) {:.3}, mean(z) {:.3}, image z {:?}",
        c.max_abs_z, c.critical, c.z_variance, c.z_mean, c.image_z
    );
    assert!(c.max_abs_z < c.critical, "{name}: a block differs from the reference: |z| = {}", c.max_abs_z);
    let z_variance_range = z_variance_range(name);
    assert!(
        (z_variance_range.0..=z_variance_range.1).contains(&c.z_variance),
        "{name}: var(z) = {} (the noise does not match the reference's)",
        c.z_variance
    );
    assert!(c.z_mean.abs() < z_mean_bound(name), "{name}: mean z = {}", c.z_mean);
    assert!(c.image_z.iter().all(|z| z.abs() < IMAGE_Z_MAX), "{name}: whole-image bias: {:?}", c.image_z);
}

#[test]
fn cornell_box_matches_mitsuba() {
    // The project's scene is the same as ../shared's, so this runs everywhere.
    let c = check(&project_scene("cornell-box.xml"), "cornell-box", 64, 1, 1.0);
    assert_matches("cornell-box", &c);
}

#[test]
fn cornell_lights_matches_mitsuba() {
    let Some(scene) = shared_scene("cornell-lights.xml") else { return };
    assert_matches("cornell-lights", &check(&scene, "cornell-lights", 64, 1, 1.0));
}

#[test]
fn bunny_matches_mitsuba() {
    let Some(scene) = shared_scene("bunny.xml") else { return };
    assert_matches("bunny", &check(&scene, "bunny", 64, 1, 1.0));
}

#[test]
fn veach_mis_matches_mitsuba() {
    // Phong plates with exponents 30 to 10000 under four spherical lights;
    // Mitsuba rendered the same model through compare/phong.py.
    let Some(scene) = shared_scene("veach-mis.xml") else { return };
    assert_matches("veach-mis", &check(&scene, "veach-mis", 64, 1, 1.0));
}

#[test]
fn teapot_museum_matches_mitsuba() {
    // Phong glaze (compare/phong.py in Mitsuba) under the museum.exr envmap:
    // envmap lookup, orientation and importance sampling with MIS.
    let Some(scene) = shared_scene("teapot-museum.xml") else { return };
    assert_matches("teapot-museum", &check(&scene, "teapot-envmap", 64, 1, 1.0));
}

#[test]
fn textured_plane_matches_mitsuba() {
    // Bitmaps (8- and 16-bit sRGB, raw, nearest/bilinear, mirror/clamp/repeat,
    // to_uv), checkerboards, rectangle, OBJ and sphere uvs under a
    // directional light (the project's scene; textures from ../shared).
    if shared_scene("../textures/carrot.png").is_none() {
        return;
    }
    let scene = project_scene("textured-plane.xml");
    assert_matches("textured-plane", &check(&scene, "textured-plane", test_spp("textured-plane"), 1, 1.0));
    // Pixels inside one texel or checker square are exact: zero variance on
    // both sides, and the values agree to float rounding (1e-5 relative).
    let reference = Reference::load(&reference_path("textured-plane")).unwrap();
    let loaded = load(&scene, &[]);
    let (film, _) = render(&loaded.scene, &loaded.integrator, 1, 64);
    let (mean, variance) = (film.image(), film.variance_image());
    let (mut exact, mut worst) = (0, 0.0f32);
    for i in 0..mean.pixels.len() {
        let (a, b) = (mean.pixels[i], reference.mean.pixels[i]);
        if variance.pixels[i].max_element() == 0.0
            && reference.variance.pixels[i].max_element() == 0.0
            && b.max_element() > 0.0
        {
            let relative = (a - b).abs().max_element() / b.max_element();
            assert!(relative <= 1e-5, "pixel {i}: {a} vs Mitsuba {b}");
            worst = worst.max(relative);
            exact += 1;
        }
    }
    eprintln!("textured-plane: {exact} noise-free lit pixels agree with Mitsuba to {worst:.1e} relative");
    assert!(exact > 500, "{exact}");
}

#[test]
fn matpreview_serialized_matches_mitsuba() {
    // Mitsuba's serialized meshes (the gallery's matpreview.serialized,
    // meshes 0, 1 and 2, vertex normals from the file) and a shapegroup
    // instanced twice, diffuse, under a constant environment and a sphere light.
    if shared_scene("../mitsuba-gallery/common/meshes/matpreview.serialized").is_none() {
        return;
    }
    let scene = project_scene("matpreview-serialized.xml");
    assert_matches("matpreview-serialized", &check(&scene, "matpreview-serialized", 64, 1, 1.0));
}

/// Mitsuba's dielectrics (scenes/glass.xml): a smooth glass sphere, a rough
/// (GGX) water sphere and a tinted thin pane over a checkerboard under an
/// area light and a dim sky; refraction with its η² radiance factor, total
/// internal reflection, caustics, Russian roulette with η².
#[test]
fn glass_matches_mitsuba() {
    let c = check(&project_scene("glass.xml"), "glass", 256, 1, 1.0);
    assert_matches("glass", &c);
}

#[test]
fn conductors_match_mitsuba() {
    // conductor (Au) and roughconductor (Beckmann and GGX, visible and
    // all-normals sampling, a checkerboard alpha texture, named materials)
    // under an area light and a constant environment (the project's scene).
    let scene = project_scene("conductors.xml");
    assert_matches("conductors", &check(&scene, "conductors", 64, 1, 1.0));
}

/// Mitsuba gives a shape with an emitter and no BSDF a black diffuse BSDF
/// (issue 23): with the 0.5 default of other shapes, the light's surface
/// reflects the floor's light back and the floor reads brighter.
#[test]
fn light_without_bsdf_is_black_as_in_mitsuba() {
    let c = check(&project_scene("light-without-bsdf.xml"), "light-without-bsdf", 64, 1, 1.0);
    assert_matches("light-without-bsdf", &c);
}

/// The same scene with an explicit `reflectance 0.5` BSDF on the light must be
/// brighter than Mitsuba's image of the scene without one: the test above
/// could not pass with the old default, and this one shows by how much.
#[test]
fn light_with_grey_bsdf_is_brighter() {
    let path = project_scene("light-without-bsdf.xml");
    let text = std::fs::read_to_string(&path).unwrap();
    let grey = r#"<bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
        <emitter type="area">"#;
    assert_eq!(text.matches(r#"<emitter type="area">"#).count(), 1);
    let text = text.replace(r#"<emitter type="area">"#, grey);
    let loaded = load_str(&text, &path, &[]).unwrap_or_else(|e| panic!("{e}"));
    let c = check_loaded(loaded, "light-without-bsdf", 64, 1, 1.0);
    eprintln!("grey light: image z {:?}", c.image_z);
    assert!(c.image_z.iter().all(|&z| z > 3.0 * IMAGE_Z_MAX), "not brighter: image z {:?}", c.image_z);
}

/// Depth of field: the `thinlens` sensor (the project's scene: spheres in
/// and out of focus on a checkerboard floor) against Mitsuba's render.
#[test]
fn thinlens_matches_mitsuba() {
    let c = check(&project_scene("thinlens.xml"), "thinlens", test_spp("thinlens"), 1, 1.0);
    assert_matches("thinlens", &c);
}

/// The thin-lens test has teeth: the same view through a pinhole (sharp
/// everywhere) differs from Mitsuba's depth of field.
#[test]
fn a_pinhole_is_not_a_thin_lens() {
    let path = project_scene("thinlens.xml");
    let text = std::fs::read_to_string(&path).unwrap();
    let aperture = r#"<float name="aperture_radius" value="0.25"/>"#;
    assert!(text.contains(aperture) && text.contains(r#"<sensor type="thinlens">"#));
    let pinhole = text.replace(aperture, "").replace(r#"<sensor type="thinlens">"#, r#"<sensor type="perspective">"#);
    let loaded = load_str(&pinhole, &path, &[]).unwrap_or_else(|e| panic!("{e}"));
    let c = check_loaded(loaded, "thinlens", test_spp("thinlens"), 1, 1.0);
    eprintln!("pinhole against thinlens: max |z| {:.2} (critical {:.2})", c.max_abs_z, c.critical);
    assert!(c.max_abs_z > 2.0 * c.critical, "a pinhole passes for a thin lens: max |z| {}", c.max_abs_z);
}

/// The `orthographic` sensor (its `to_world` scale sets the extent) on the
/// same objects, against Mitsuba's render.
#[test]
fn orthographic_matches_mitsuba() {
    let c = check(&project_scene("orthographic.xml"), "orthographic", test_spp("orthographic"), 1, 1.0);
    assert_matches("orthographic", &c);
}

/// Mitsuba's `plastic` and `roughplastic` (issue 16), smooth and rough
/// coatings, linear and nonlinear, a checkerboard diffuse_reflectance:
/// scenes/plastic-spheres.xml (needs nothing from ../shared).
#[test]
fn plastic_spheres_match_mitsuba() {
    let c = check(&project_scene("plastic-spheres.xml"), "plastic-spheres", 64, 1, 1.0);
    assert_matches("plastic-spheres", &c);
}

/// Mitsuba's `cylinder` (issue 19): scenes/cylinder.xml, an open two-sided
/// checkerboard cylinder (uv, inside and outside) under a rectangle light and
/// an emitting cylinder (area sampling of a curved emitter).
#[test]
fn cylinder_matches_mitsuba() {
    let c = check(&project_scene("cylinder.xml"), "cylinder", test_spp("cylinder"), 1, 1.0);
    assert_matches("cylinder", &c);
}

/// penumbra's analytic `torus`, `cone`, `paraboloid` and `hyperboloid`
/// (issue 19), which Mitsuba lacks, against Mitsuba's render of fine meshes
/// of the same surfaces: scenes/revolved-analytic.xml (rendered here) and
/// scenes/revolved-tessellated.xml (the reference; meshes from
/// reference/tessellate_revolved.py, chord error ≤ 3e-4 of the shapes' size,
/// < 1% of a pixel). One-sided diffuse shapes test the orientation (the
/// flipped paraboloid's outside is black), the checkered torus its uv, the
/// emitting thin torus its area sampling.
#[test]
fn revolved_shapes_match_mitsuba_on_meshes() {
    let name = "revolved-tessellated";
    assert_matches(name, &check(&project_scene("revolved-analytic.xml"), name, test_spp(name), 1, 1.0));
}

/// The first test of the meshes themselves: penumbra renders the analytic
/// scene and the meshed one alike (seeds 1 and 2, 256 spp, 8×8 blocks,
/// Šidák critical value for a false-failure rate of 1e-3), so the meshes'
/// orientation, uv and discretization are right before Mitsuba sees them.
#[test]
fn revolved_shapes_match_their_meshes() {
    let render_estimate = |file: &str, seed: u64| {
        let loaded = load(&project_scene(file), &[]);
        let (film, _) = render(&loaded.scene, &loaded.integrator, seed, 256);
        (film.image(), film.variance_image())
    };
    let (analytic, analytic_var) = render_estimate("revolved-analytic.xml", 1);
    let (meshed, meshed_var) = render_estimate("revolved-tessellated.xml", 2);
    let a = Estimate { mean: &analytic, variance: &analytic_var, spp: 256.0 };
    let m = Estimate { mean: &meshed, variance: &meshed_var, spp: 256.0 };
    let blocks = block_z_test(a, m, 8).unwrap();
    let c = Check {
        max_abs_z: blocks.max_abs_z,
        critical: sidak_z(ALPHA, blocks.tests),
        z_variance: blocks.z_variance / blocks.z_variance_expected,
        z_mean: blocks.z_mean,
        image_z: image_z(a, m).unwrap(),
    };
    assert_matches("revolved analytic vs meshed", &c);
}

/// Textured emitters (issue 16): a checkerboard `area` radiance on a
/// rectangle (sampled by solid angle) and, through a `<ref>`, on a sphere
/// (sampled by its visible cone), and a `spot` projecting a checkerboard:
/// scenes/textured-emitters.xml (needs nothing from ../shared).
#[test]
fn textured_emitters_match_mitsuba() {
    let c = check(&project_scene("textured-emitters.xml"), "textured-emitters", 64, 1, 1.0);
    assert_matches("textured-emitters", &c);
}

/// The checks have teeth: the Cornell box with its light 2% too bright fails.
#[test]
fn biased_render_is_caught() {
    let c = check(&project_scene("cornell-box.xml"), "cornell-box", 64, 1, 1.02);
    eprintln!("biased: image z {:?}, max |z| {:.2}", c.image_z, c.max_abs_z);
    assert!(c.image_z.iter().all(|z| *z > IMAGE_Z_MAX), "a 2% bias must fail the whole-image test: {:?}", c.image_z);
}

/// Block z-scores of the low-discrepancy sampler against the reference.
///
/// The per-sample variance of a quasi-Monte Carlo render does not measure
/// its error, so the variance comes from independent scrambles instead: K
/// renders with seeds 1..=K (every seed is a new Owen scramble of every
/// pixel, so the K pixel estimates are i.i.d. and each is unbiased if the
/// sampler is). Per pixel, x̄ = mean over seeds and Var(x̄) = s²/K with s²
/// the sample variance over seeds; per 16×16 block and channel,
/// z = (Σ x̄ − Σ r)/k / sqrt(Σ Var(x̄)/k² + Σ Var(r)/k²) with the reference's
/// variance of its mean. Returns (max |z|, number of z's, var(z), whole-image z).
/// (Not `block_z_test`: it takes per-sample variances and floors ours at the
/// reference's, which would hide the lower variance of QMC.)
fn ldsampler_z(light_scale: f32, seeds: u64, spp_per_seed: u32) -> (f64, usize, f64, [f64; 3]) {
    let reference = Reference::load(&reference_path("cornell-box")).unwrap_or_else(|e| panic!("{e}"));
    let mut loaded = load(&project_scene("cornell-box.xml"), &[]);
    for e in &mut loaded.scene.emitters {
        e.scale(light_scale);
    }
    // Path reuse off: the block variance below sums per-pixel variances,
    // which needs independent pixels (tests/path_reuse.rs tests reuse).
    if let penumbra::integrator::Integrator::Path(path) = &mut loaded.integrator {
        path.reuse = 1;
    }
    let renders: Vec<_> = (1..=seeds)
        .map(|seed| {
            render_with(&loaded.scene, &loaded.integrator, SamplerKind::LowDiscrepancy, seed, spp_per_seed).0.image()
        })
        .collect();
    let (w, h) = (renders[0].width, renders[0].height);
    let k = seeds as f64;
    let pixel_stats = |x: u32, y: u32, c: usize| {
        let values: Vec<f64> = renders.iter().map(|r| r.get(x, y)[c] as f64).collect();
        let mean = values.iter().sum::<f64>() / k;
        let variance = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (k - 1.0);
        (mean, variance / k)
    };
    let reference_spp = reference.estimate().spp;
    let (mut zs, mut image) = (Vec::new(), [(0.0f64, 0.0f64, 0.0f64); 3]);
    for by in 0..h.div_ceil(BLOCK) {
        for bx in 0..w.div_ceil(BLOCK) {
            for (c, image_c) in image.iter_mut().enumerate() {
                let (mut ours, mut theirs, mut variance) = (0.0, 0.0, 0.0);
                for y in by * BLOCK..((by + 1) * BLOCK).min(h) {
                    for x in bx * BLOCK..((bx + 1) * BLOCK).min(w) {
                        let (mean, variance_of_mean) = pixel_stats(x, y, c);
                        ours += mean;
                        theirs += reference.mean.get(x, y)[c] as f64;
                        variance += variance_of_mean + reference.variance.get(x, y)[c] as f64 / reference_spp;
                    }
                }
                image_c.0 += ours;
                image_c.1 += theirs;
                image_c.2 += variance;
                if variance > 0.0 {
                    zs.push((ours - theirs) / variance.sqrt());
                }
            }
        }
    }
    z_summary(&zs, image)
}

/// (max |z|, number of z's, var(z), whole-image z) of block z's `zs` and
/// the whole image's (ours, theirs, variance) per channel.
fn z_summary(zs: &[f64], image: [(f64, f64, f64); 3]) -> (f64, usize, f64, [f64; 3]) {
    let mean_z = zs.iter().sum::<f64>() / zs.len() as f64;
    let var_z = zs.iter().map(|z| (z - mean_z) * (z - mean_z)).sum::<f64>() / (zs.len() - 1) as f64;
    let max_z = zs.iter().fold(0.0f64, |m, z| m.max(z.abs()));
    (max_z, zs.len(), var_z, image.map(|(a, b, v)| (a - b) / v.sqrt()))
}

/// The ldsampler is unbiased: 16 scrambles × 4 spp of the Cornell box agree
/// with Mitsuba (block z below Šidák's critical value for a 1e-3
/// false-failure rate, var(z) in range, whole-image |z| < 4.5), and a light
/// 2% too bright fails the whole-image test (|z| > 4.5).
#[test]
fn ldsampler_matches_mitsuba() {
    let (max_z, tests, var_z, image) = ldsampler_z(1.0, 16, 4);
    let critical = sidak_z(ALPHA, tests);
    eprintln!("ldsampler: max |z| {max_z:.2} (critical {critical:.2}), var(z) {var_z:.3}, image z {image:?}");
    assert!(max_z < critical, "a block differs from the reference: |z| = {max_z}");
    assert!((Z_VARIANCE_RANGE.0..=Z_VARIANCE_RANGE.1).contains(&var_z), "var(z) = {var_z}");
    assert!(image.iter().all(|z| z.abs() < IMAGE_Z_MAX), "whole-image bias: {image:?}");
    let (_, _, _, biased) = ldsampler_z(1.02, 16, 4);
    eprintln!("ldsampler, light ×1.02: image z {biased:?}");
    assert!(biased.iter().all(|z| *z > IMAGE_Z_MAX), "a 2% bias must fail: {biased:?}");
}

/// The opacity texture of scenes/mask-blend.xml, relative to ../shared/scenes.
const MASK_TEXTURE: &str = "../mitsuba-gallery/common/textures/leaf_mask.png";

#[test]
fn mask_blend_matches_mitsuba() {
    // mask (opacity from Mitsuba's leaf_mask.png, and a constant one), a
    // blendbsdf with a checkerboard weight, and a null pane, under an area
    // light with full global illumination (the project's scene).
    if shared_scene(MASK_TEXTURE).is_none() {
        return;
    }
    assert_matches("mask-blend", &check(&project_scene("mask-blend.xml"), "mask-blend", 64, 1, 1.0));
}

/// Mitsuba's `mesh_attribute` texture (issue 16): a grid's vertex colours
/// (interpolated), its face colours (scaled) and its per-face weights as a
/// roughconductor's roughness, scenes/mesh-attributes.xml with the committed
/// scenes/meshes/attribute-grid.ply (needs nothing from ../shared).
#[test]
fn mesh_attributes_match_mitsuba() {
    let c = check(&project_scene("mesh-attributes.xml"), "mesh-attributes", test_spp("mesh-attributes"), 1, 1.0);
    assert_matches("mesh-attributes", &c);
}

/// The textures of scenes/bump-normal-maps.xml, relative to ../shared/scenes.
const NORMAL_MAP_TEXTURE: &str = "../mitsuba-gallery/common/textures/floor_tiles_normalmap.jpg";

#[test]
fn bump_and_normal_maps_match_mitsuba() {
    // normalmap (diffuse on a sphere, an anisotropic roughconductor on a
    // rectangle) and bumpmap (roughplastic on a rotated sphere) with
    // Mitsuba's floor_tiles textures: Mitsuba's tangent frames, perturbed
    // frames, side condition and shadowing term (the project's scene).
    if shared_scene(NORMAL_MAP_TEXTURE).is_none() {
        return;
    }
    let reference = "bump-normal-maps";
    let c = check(&project_scene("bump-normal-maps.xml"), reference, test_spp(reference), 1, 1.0);
    assert_matches(reference, &c);
}

#[test]
fn anisotropic_roughness_matches_mitsuba() {
    // alpha_u ≠ alpha_v on a rotated sphere, a mesh rectangle and a disk:
    // the anisotropy follows Mitsuba's s = dp/du (the project's scene).
    let reference = "anisotropic";
    let c = check(&project_scene("anisotropic.xml"), reference, test_spp(reference), 1, 1.0);
    assert_matches(reference, &c);
}

/// Offline calibration of the thresholds over 50 seeds (not run in CI).
#[test]
#[ignore]
fn calibrate() {
    let mut scenes = vec![
        (project_scene("cornell-box.xml"), "cornell-box"),
        (project_scene("light-without-bsdf.xml"), "light-without-bsdf"),
        (project_scene("thinlens.xml"), "thinlens"),
        (project_scene("orthographic.xml"), "orthographic"),
        (project_scene("plastic-spheres.xml"), "plastic-spheres"),
        (project_scene("mesh-attributes.xml"), "mesh-attributes"),
        (project_scene("revolved-analytic.xml"), "revolved-tessellated"),
    ];
    if shared_scene("../textures/carrot.png").is_some() {
        scenes.push((project_scene("textured-plane.xml"), "textured-plane"));
    }
    if shared_scene(MASK_TEXTURE).is_some() {
        scenes.push((project_scene("mask-blend.xml"), "mask-blend"));
    }
    scenes.push((project_scene("anisotropic.xml"), "anisotropic"));
    if shared_scene(NORMAL_MAP_TEXTURE).is_some() {
        scenes.push((project_scene("bump-normal-maps.xml"), "bump-normal-maps"));
    }
    if shared_scene("../mitsuba-gallery/common/meshes/matpreview.serialized").is_some() {
        scenes.push((project_scene("matpreview-serialized.xml"), "matpreview-serialized"));
    }
    for (file, name) in [
        ("cornell-lights.xml", "cornell-lights"),
        ("bunny.xml", "bunny"),
        ("veach-mis.xml", "veach-mis"),
        ("teapot-museum.xml", "teapot-envmap"),
    ] {
        if let Some(p) = shared_scene(file) {
            scenes.push((p, name));
        }
    }
    // PENUMBRA_CALIBRATE=name1,name2 restricts the run to those scenes.
    let only = std::env::var("PENUMBRA_CALIBRATE").ok();
    for (path, name) in scenes {
        if only.as_deref().is_some_and(|o| !o.split(',').any(|n| n == name)) {
            continue;
        }
        let (mut fail_block, mut fail_var, mut fail_image, mut fail_mean) = (0, 0, 0, 0);
        let mut worst = Vec::new();
        let mut means = Vec::new();
        for seed in 100..150 {
            let c = check(&path, name, test_spp(name), seed, 1.0);
            fail_block += (c.max_abs_z >= c.critical) as u32;
            let range = z_variance_range(name);
            fail_var += !(range.0..=range.1).contains(&c.z_variance) as u32;
            fail_image += c.image_z.iter().any(|z| z.abs() >= IMAGE_Z_MAX) as u32;
            fail_mean += (c.z_mean.abs() >= z_mean_bound(name)) as u32;
            means.push(c.z_mean);
            worst.push((c.max_abs_z, c.z_variance, c.image_z.iter().fold(0.0f64, |m, z| m.max(z.abs()))));
        }
        worst.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
        let vars: Vec<f64> = worst.iter().map(|w| w.1).collect();
        let images: Vec<f64> = worst.iter().map(|w| w.2).collect();
        eprintln!(
            "{name}: 50 seeds: block failures {fail_block}, var failures {fail_var}, image failures {fail_image}, \
             mean failures {fail_mean}; max|z| median {:.2} max {:.2}; var(z) min {:.3} max {:.3}; max image |z| {:.2}; \
             mean(z) min {:.3} max {:.3}",
            worst[25].0,
            worst[49].0,
            vars.iter().cloned().fold(f64::INFINITY, f64::min),
            vars.iter().cloned().fold(0.0, f64::max),
            images.iter().cloned().fold(0.0, f64::max),
            means.iter().cloned().fold(f64::INFINITY, f64::min),
            means.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        );
    }
}

/// Block z-scores of `scenes/filter-edges.xml` rendered with the
/// reconstruction filter `filter` against Mitsuba's `filter-edges-FILTER`.
///
/// With a filter a sample reaches several pixels, so neighbouring pixels are
/// correlated and a pixel's own samples do not give the variance of its
/// value. The variance comes from independent renders instead (as the
/// reference's, see reference/README.md): K renders with seeds
/// `first_seed..first_seed + K` of `spp` samples; per 8×8 block and channel
/// the block sum's variance is taken across the K renders (so it includes
/// the correlations), and the reference's block variance is the sum of its
/// pixel variances times the ratio of the two for our renders (the same
/// filter correlates its pixels the same way). A pixel's variance is
/// floored at (10⁻⁶·value)² on both sides: where every sample sees the same
/// radiance, A / W is exact up to the rounding of Mitsuba's f32 film.
/// Returns (max |z|, number of z's, var(z), whole-image z).
fn filter_z(filter: &str, first_seed: u64, seeds: u64, spp: u32) -> (f64, usize, f64, [f64; 3]) {
    const FILTER_BLOCK: u32 = 8;
    let reference = Reference::load(&reference_path(&format!("filter-edges-{filter}"))).unwrap();
    let loaded = load(&project_scene("filter-edges.xml"), &[("filter", filter)]);
    let renders: Vec<_> = (first_seed..first_seed + seeds)
        .map(|seed| penumbra::render::render_loaded(&loaded, SamplerKind::Independent, seed, spp).0.image())
        .collect();
    let (w, h) = (renders[0].width, renders[0].height);
    let k = seeds as f64;
    let floor = |v: f64| (1e-6 * v) * (1e-6 * v);
    let (mut zs, mut image) = (Vec::new(), [(0.0f64, 0.0f64, 0.0f64); 3]);
    for by in 0..h.div_ceil(FILTER_BLOCK) {
        for bx in 0..w.div_ceil(FILTER_BLOCK) {
            let pixels: Vec<(u32, u32)> = (by * FILTER_BLOCK..((by + 1) * FILTER_BLOCK).min(h))
                .flat_map(|y| (bx * FILTER_BLOCK..((bx + 1) * FILTER_BLOCK).min(w)).map(move |x| (x, y)))
                .collect();
            for (c, image_c) in image.iter_mut().enumerate() {
                let sums: Vec<f64> =
                    renders.iter().map(|r| pixels.iter().map(|&(x, y)| r.get(x, y)[c] as f64).sum()).collect();
                let ours = sums.iter().sum::<f64>() / k;
                let block_variance = sums.iter().map(|s| (s - ours) * (s - ours)).sum::<f64>() / (k - 1.0) / k;
                let pixel_variances: f64 = pixels
                    .iter()
                    .map(|&(x, y)| {
                        let values: Vec<f64> = renders.iter().map(|r| r.get(x, y)[c] as f64).collect();
                        let mean = values.iter().sum::<f64>() / k;
                        values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (k - 1.0) / k
                    })
                    .sum();
                let correlation = if pixel_variances > 0.0 { block_variance / pixel_variances } else { 1.0 };
                let theirs: f64 = pixels.iter().map(|&(x, y)| reference.mean.get(x, y)[c] as f64).sum();
                let reference_variance: f64 =
                    pixels.iter().map(|&(x, y)| reference.variance.get(x, y)[c] as f64 / reference.spp).sum::<f64>()
                        * correlation;
                let rounding: f64 = pixels.iter().map(|&(x, y)| 2.0 * floor(reference.mean.get(x, y)[c] as f64)).sum();
                let variance = block_variance + reference_variance + rounding;
                image_c.0 += ours;
                image_c.1 += theirs;
                image_c.2 += block_variance + reference_variance;
                if variance > 0.0 {
                    zs.push((ours - theirs) / variance.sqrt());
                }
            }
        }
    }
    z_summary(&zs, image)
}

/// Seeds, spp per seed of the filter tests.
const FILTER_SEEDS: (u64, u32) = (64, 16);
/// Block threshold and var(z) range of the filter tests, calibrated
/// (`calibrate_filters`, 8 seed sets × 5 filters, 2026-12-18): max |z|
/// 1.93–4.60 (Šidák's 4.54 for 180 z's would fail 1 of the 40), var(z)
/// 0.84–1.50 (mean 1.15: the z's are ~7% wider than normal; 3% of it is
/// the t distribution of a variance from 64 renders), whole-image |z| ≤ 2.3.
/// The same seed set gives similar numbers for every filter (the same
/// samples), so the 40 runs are about 8 independent ones.
const FILTER_BLOCK_THRESHOLD: f64 = 5.0;
const FILTER_Z_VARIANCE_RANGE: (f64, f64) = (0.6, 1.7);

fn assert_filter_matches(filter: &str) {
    let (max_z, tests, var_z, image) = filter_z(filter, 1, FILTER_SEEDS.0, FILTER_SEEDS.1);
    let critical = FILTER_BLOCK_THRESHOLD.max(sidak_z(ALPHA, tests));
    eprintln!("filter {filter}: max |z| {max_z:.2} (critical {critical:.2}, {tests} z's), var(z) {var_z:.3}, image z {image:?}");
    assert!(max_z < critical, "{filter}: a block differs from the reference: |z| = {max_z}");
    assert!((FILTER_Z_VARIANCE_RANGE.0..=FILTER_Z_VARIANCE_RANGE.1).contains(&var_z), "{filter}: var(z) = {var_z}");
    assert!(image.iter().all(|z| z.abs() < IMAGE_Z_MAX), "{filter}: whole-image bias: {image:?}");
}

#[test]
fn gaussian_filter_matches_mitsuba() {
    assert_filter_matches("gaussian");
}

#[test]
fn tent_filter_matches_mitsuba() {
    assert_filter_matches("tent");
}

#[test]
fn mitchell_filter_matches_mitsuba() {
    assert_filter_matches("mitchell");
}

#[test]
fn catmullrom_filter_matches_mitsuba() {
    assert_filter_matches("catmullrom");
}

#[test]
fn lanczos_filter_matches_mitsuba() {
    assert_filter_matches("lanczos");
}

/// The filter tests have teeth: the box filter, which is what penumbra
/// rendered for every filter before, fails against Mitsuba's Gaussian.
#[test]
fn box_filter_differs_from_mitsubas_gaussian() {
    let reference = Reference::load(&reference_path("filter-edges-gaussian")).unwrap();
    let loaded = load(&project_scene("filter-edges.xml"), &[("filter", "box")]);
    let (film, _) = penumbra::render::render_loaded(&loaded, SamplerKind::Independent, 1, 64);
    let (mean, variance) = (film.image(), film.variance_image());
    let blocks =
        block_z_test(Estimate { mean: &mean, variance: &variance, spp: 64.0 }, reference.estimate(), 8).unwrap();
    eprintln!("box against Mitsuba's gaussian: max |z| {:.1}", blocks.max_abs_z);
    assert!(blocks.max_abs_z > 2.0 * sidak_z(ALPHA, blocks.tests), "{}", blocks.max_abs_z);
}

/// Offline calibration of the filter tests over seed sets (not run in CI).
#[test]
#[ignore]
fn calibrate_filters() {
    for filter in ["gaussian", "tent", "mitchell", "catmullrom", "lanczos"] {
        for set in 0..8 {
            let (max_z, tests, var_z, image) =
                filter_z(filter, 1 + set * FILTER_SEEDS.0, FILTER_SEEDS.0, FILTER_SEEDS.1);
            eprintln!("calibrate {filter} set {set}: max |z| {max_z:.2} ({tests} z's), var(z) {var_z:.3}, image z {image:.2?}");
        }
    }
}
