//! Spectral mode (`render --mode spectral`, issue 20): the furnace and the
//! white sphere against RGB mode, the block z-tests against Mitsuba 3.9.1's
//! `llvm_ad_spectral` references, metamerism, and the refusals.
//!
//! Statistical checks use fixed seeds; each states its false-failure rate
//! (for a normal statistic; the seeds are fixed, so CI itself cannot flake).

mod common;

use std::path::Path;

use common::{load, project_scene, sensor_xml, shared_dir};
use glam::Vec3;
use penumbra::film::{Film, RgbImage};
use penumbra::loader::{load_file, load_str, LoadedScene};
use penumbra::math::{Ray, Rgb};
use penumbra::render::render;
use penumbra::sampling::{IndependentSampler, Sampler};
use penumbra::scene::RenderColor;
use penumbra::spectrum::wavelengths::HeroWavelengths;
use penumbra::spectrum::{cie1931_xyz, cie_d65, SampledSpectrum, Spectral4, SpectrumRole};
use penumbra::stats::compare::{block_z_test, image_z, sidak_z, Estimate, Reference};

/// Per-channel mean of an image and the standard error of that mean
/// (pixels independent; `variance` per sample, `spp` samples per pixel).
fn mean_and_error(film: &Film, spp: u32) -> [(f64, f64); 3] {
    let (mean, variance) = (film.image(), film.variance_image());
    let n = mean.pixels.len() as f64;
    std::array::from_fn(|c| {
        let m = mean.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / n;
        let v = variance.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / n;
        (m, (v / spp as f64 / n).sqrt())
    })
}

/// The image means of an RGB-mode and a spectral-mode film agree within
/// 4.5 combined standard errors per channel (false-failure rate 2e-5 for
/// normal means).
fn assert_means_agree(label: &str, rgb: &Film, spectral: &Film, spp: u32) {
    let (a, b) = (mean_and_error(rgb, spp), mean_and_error(spectral, spp));
    for c in 0..3 {
        let z = (b[c].0 - a[c].0) / (a[c].1.powi(2) + b[c].1.powi(2)).sqrt();
        eprintln!("{label} channel {c}: rgb {:?} spectral {:?} z {z:.2}", a[c], b[c]);
        assert!(z.abs() < 4.5, "{label} channel {c}: spectral {:?} vs rgb {:?} (z {z})", b[c], a[c]);
    }
}

fn spectral(mut loaded: LoadedScene) -> LoadedScene {
    loaded.use_spectral_mode().unwrap_or_else(|e| panic!("{e}"));
    loaded
}

/// A 16×16, 64 spp scene with `integrator`, a constant environment
/// emitter of radiance `light` (XML) and the shape `shape` (XML), the
/// camera at z = 4 looking down −z with a field of view of `fov` degrees.
fn lit_scene(integrator: &str, fov: &str, light: &str, shape: &str) -> LoadedScene {
    let sensor = sensor_xml(fov, r#"origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0""#, "64", 16, 16);
    let xml = format!(
        r#"<scene version="3.0.0">{integrator}{sensor}<emitter type="constant">{light}</emitter>{shape}</scene>"#
    );
    load_str(&xml, Path::new("spectral-test.xml"), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// A sphere of albedo `albedo` under a constant environment of RGB
/// radiance 1 (Mitsuba's `d65` of white in spectral mode), seen whole.
fn furnace(albedo: f32) -> LoadedScene {
    lit_scene(
        r#"<integrator type="path"><integer name="max_depth" value="16"/></integrator>"#,
        "30",
        r#"<rgb name="radiance" value="1"/>"#,
        &format!(
            r#"<shape type="sphere"><bsdf type="diffuse"><rgb name="reflectance" value="{albedo}"/></bsdf></shape>"#
        ),
    )
}

/// Every wavelength sees the same albedo: a diffuse ρ of 0.9 gives the BSDF
/// sample weight 0.9 exactly in all four lanes, and the environment's white
/// is D65 at each wavelength.
#[test]
fn every_wavelength_sees_the_same_albedo() {
    let loaded = spectral(furnace(0.9));
    let scene = &loaded.scene;
    let si = scene.intersect(&Ray::new(Vec3::new(0.0, 0.0, 4.0), Vec3::new(0.0, 0.0, -1.0))).unwrap();
    let hero = HeroWavelengths::sample(0.37);
    let mut resolved = None;
    let material = scene.material_at(&si, 0.0, &mut resolved);
    let bsdf = Spectral4::hit_bsdf(scene, &si, material, 0.0, &hero);
    let wi = si.shading.to_local(si.wi);
    for u in [[0.1, 0.2], [0.7, 0.9], [0.5, 0.01]] {
        let s = Spectral4::sample::<penumbra::scene::GeneralKernel>(material, &bsdf, wi, 0.5, u.into(), &mut { hero })
            .unwrap();
        assert_eq!(s.weight, Spectral4::splat(0.9));
    }
    let environment = Spectral4::emission(scene, 0, scene.environment_radiance(Vec3::Z), &hero);
    for (v, l) in environment.to_array().iter().zip(hero.wavelengths) {
        assert!((f64::from(*v) / cie_d65(l) - 1.0).abs() < 1e-5, "{l} nm: {v}");
    }
}

/// A smooth gold mirror in spectral mode reflects with the conductor
/// Fresnel term of gold's measured η(λ), κ(λ) at each of the path's
/// wavelengths (to f32 rounding), not of its RGB η and κ.
#[test]
fn conductors_reflect_with_their_measured_index_per_wavelength() {
    use penumbra::bsdf::conductor_spectra::conductor_spectra;
    use penumbra::bsdf::fresnel::fresnel_conductor;
    let loaded = spectral(lit_scene(
        r#"<integrator type="path"/>"#,
        "30",
        r#"<rgb name="radiance" value="1"/>"#,
        r#"<shape type="sphere"><bsdf type="conductor"><string name="material" value="Au"/></bsdf></shape>"#,
    ));
    let scene = &loaded.scene;
    let origin = Vec3::new(0.3, 0.2, 4.0);
    let si = scene.intersect(&Ray::new(origin, (Vec3::new(0.3, 0.2, 0.0) - origin).normalize())).unwrap();
    let (eta, k) = conductor_spectra("Au").unwrap();
    for u in [0.05, 0.5, 0.93] {
        let hero = HeroWavelengths::sample(u);
        let mut resolved = None;
        let material = scene.material_at(&si, 0.0, &mut resolved);
        let bsdf = Spectral4::hit_bsdf(scene, &si, material, 0.0, &hero);
        let wi = si.shading.to_local(si.wi);
        let s =
            Spectral4::sample::<penumbra::scene::GeneralKernel>(material, &bsdf, wi, 0.5, [0.3, 0.6].into(), &mut {
                hero
            })
            .unwrap();
        assert!(s.delta);
        for (value, l) in s.weight.to_array().iter().zip(hero.wavelengths) {
            let at = |s: &penumbra::spectrum::SampledSpectrum| Rgb::splat(s.eval_in_range(l).unwrap() as f32);
            let expected = fresnel_conductor(wi.z, at(&eta), at(&k)).x;
            assert!((value - expected).abs() <= 1e-6, "{l} nm: {value} vs {expected}");
        }
    }
}

/// The white furnace (ρ = 1) and the white sphere (ρ = 0.9, max_depth 16,
/// the issue's Mitsuba comparison, where `llvm_ad_spectral` reads 0.16–0.34%
/// high): spectral mode's image mean equals RGB mode's within 4.5 combined
/// standard errors per channel (false-failure rate 4e-5 over the 6
/// comparisons). Both are exact in expectation: white is D65, which the
/// film's balanced matrix maps to (1, 1, 1).
#[test]
fn furnace_and_white_sphere_match_rgb_mode() {
    const SPP: u32 = 64;
    for albedo in [1.0, 0.9] {
        let rgb = furnace(albedo);
        let (rgb_film, _) = render(&rgb.scene, &rgb.integrator, 5, SPP);
        let spectral = spectral(furnace(albedo));
        let (spectral_film, _) = render(&spectral.scene, &spectral.integrator, 5, SPP);
        assert_means_agree(&format!("albedo {albedo}"), &rgb_film, &spectral_film, SPP);
    }
}

/// A glass sphere (`dielectric`, constant η, untinted) under the white
/// environment: spectral mode's image mean equals RGB mode's within 4.5
/// combined standard errors per channel (false-failure rate 2e-5).
#[test]
fn glass_matches_rgb_mode() {
    const SPP: u32 = 64;
    let glass = || {
        lit_scene(
            r#"<integrator type="path"><integer name="max_depth" value="16"/></integrator>"#,
            "30",
            r#"<rgb name="radiance" value="1"/>"#,
            r#"<shape type="sphere"><bsdf type="dielectric"/></shape>
               <shape type="rectangle"><transform name="to_world"><translate z="-2"/><scale value="3"/></transform>
                 <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.5, 0.8"/></bsdf></shape>"#,
        )
    };
    let rgb = glass();
    let (rgb_film, _) = render(&rgb.scene, &rgb.integrator, 4, SPP);
    let spectral_scene = spectral(glass());
    let (spectral_film, _) = render(&spectral_scene.scene, &spectral_scene.integrator, 4, SPP);
    assert_means_agree("glass", &rgb_film, &spectral_film, SPP);
}

/// Spectral mode against a Mitsuba `llvm_ad_spectral` reference: the block
/// z-test of tests/reference.rs (Šidák critical value for an overall
/// false-failure rate of 1e-3, var(z) in [0.6, 1.4], mean(z) within ±0.2,
/// image |z| < 4.5).
///
/// Calibration (`calibrate` below), seeds 1–20 at 64 spp, 2026-12-18:
///
/// | reference | max |z|: max (critical) | var(z) range | mean(z) range | max image |z| |
/// |---|---|---|---|---|
/// | cornell-box-spectral | 3.60 (4.43) | 0.651–1.189 | −0.284 – 0.175 | 3.38 |
/// | blackbody (8×8 blocks) | 3.90 (4.66) | 0.817–1.418 | −0.631 – −0.171 | 4.38 |
/// | blackbody-spectral-surfaces | 3.94 (4.66) | 0.818–1.402 | −0.636 – −0.177 | 4.40 |
/// | metamerism (d65) | 3.72 (4.70) | 0.839–1.167 | −0.092 – 0.135 | 3.45 |
/// | metamerism-lines | 3.71 (4.70) | 0.823–1.142 | −0.060 – 0.025 | 2.18 |
/// | cornell-box-narrowband (8×8 blocks) | 3.89 (4.72) | 0.749–1.132 | −0.050 – 0.036 | 2.33 |
/// | conductors-spectral (8×8 blocks) | 3.68 (4.78) | 0.824–1.046 | −0.070 – 0.099 | 1.96 |
/// | prism-spectral (8×8 blocks, constant η) | 3.59 (4.64) | 0.579–1.313 | −0.251 – 0.161 | 2.94 |
/// | plastic-spheres-spectral (8×8 blocks) | 3.46 (4.66) | 0.734–1.072 | −0.149 – 0.273 | 3.76 |
/// | glass-spectral (8×8 blocks) | 3.36 (4.66) | 0.733–1.043 | −0.092 – 0.177 | 1.92 |
/// | mask-blend-spectral (8×8 blocks) | 3.81 (4.66) | 0.795–1.133 | −0.101 – 0.208 | 2.19 |
/// | bump-normal-maps-spectral (8×8 blocks) | 3.28 (4.66) | 0.745–1.159 | −0.143 – 0.189 | 2.59 |
///
/// Failures over the 20 seeds: one each for cornell-box-spectral (mean(z)
/// −0.284 at one seed), blackbody and blackbody-spectral-surfaces (var(z)
/// 1.418 and 1.402 at seed 2), two for prism-spectral (mean(z) −0.251 at
/// seed 2, var(z) 0.579 at seed 15: 96 blocks, most of them black, so
/// var(z) and mean(z) over the few bright ones are noisy),
/// plastic-spheres-spectral (mean(z) 0.273 at seed 19) and
/// mask-blend-spectral (mean(z) 0.208 at seed 18), none for the others;
/// the tests run seed 1. (The blackbody rows were re-run after the
/// small-cone fix of `Sphere::sample_direction`; before it: var(z) to
/// 1.419 / 1.403, mean(z) from −0.632 / −0.637. The plastic, glass,
/// mask-blend and bump-normal-maps rows were calibrated against references
/// rendered 2026-12-18: plastic-spheres and mask-blend 8192 spp, glass and
/// bump-normal-maps 4096 spp.)
///
/// The two blackbody scenes' mean(z) bound is [−0.8, 0.2], not ±0.2,
/// because Mitsuba 3.9.1's references are biased high there, not penumbra:
/// - it is the light transport both modes share: with the blackbodies
///   replaced by their RGB radiances, penumbra RGB mode (4096 spp) against
///   Mitsuba `llvm_ad_rgb` (16384 spp) reads 0.06 %, 0.22 %, 0.37 % low
///   (8×8-block mean z −2.67), direct light alone too, and the offset
///   vanishes with both sphere lights 10 times larger (ratio 0.9997). The
///   upsampling, the emitters and the film are not it (spectral surfaces
///   give the same mean(z); a constant environment of 2700 K and 9000 K
///   agrees within 0.01 %).
/// - Mitsuba's sphere `sample_direction` takes the cone's pdf
///   1/(2π(1 − cos θmax)) with cos θmax = √(1 − sin²θmax) in f32: near 1 its
///   rounding (≈ 3e-8, and on average upward in 1 − cos θmax: √ of
///   1 − k·2⁻²⁴ with k odd rounds down) swamps 1 − cos θmax ≈ (r/d)²/2.
///   Against the exact irradiance of a sphere light (`tests/stiff.rs`,
///   `tiny_lights_give_exact_irradiance`) Mitsuba (scalar_rgb and
///   llvm_ad_rgb alike) reads −5.9e-5, +1.4e-4, +0.67 %, +7.3 % at r/d =
///   3e-2, 1e-2, 3e-3, 1e-3 and black from 1e-4; penumbra within 1.4e-7.
///   Here r/d is about 0.017 (2700 K, r 0.035) and 0.0015–0.003 (9000 K,
///   r 0.006).
/// - penumbra with Mitsuba's f32 cone emulated (an experiment, not kept)
///   renders this scene +0.21 %, +0.31 %, +0.39 % brighter (spectral, 512
///   spp, same seed), and its mean(z) over seeds 1–20 becomes −0.30 … 0.16
///   (average −0.014; blackbody-spectral-surfaces −0.30 … 0.16, average
///   −0.019) instead of −0.63 … −0.17 (average −0.35).
///
/// So the bound stays widened below zero for these two references only,
/// until they are rendered by a Mitsuba without that rounding.
fn assert_matches_spectral_reference(loaded: LoadedScene, reference: &str, spp: u32, seed: u64) {
    let (max_abs_z, critical, z_variance, z_mean, image) = spectral_z(loaded, reference, spp, seed);
    assert!(max_abs_z < critical, "{reference}: a block differs: |z| = {max_abs_z}");
    assert!((0.6..=1.4).contains(&z_variance), "{reference}: var(z) = {z_variance}");
    let z_mean_range = if reference.starts_with("blackbody") { (-0.8, 0.2) } else { (-0.2, 0.2) };
    assert!((z_mean_range.0..z_mean_range.1).contains(&z_mean), "{reference}: mean z = {z_mean}");
    assert!(image.iter().all(|z| z.abs() < 4.5), "{reference}: whole-image bias: {image:?}");
}

/// The block size of a reference's z-test: 8 for the small scenes (the
/// 96×72 blackbody scenes: 108 blocks; with 16, var(z) and mean(z) over 30
/// blocks of correlated channels are too noisy to test, as
/// tests/reference.rs found), 16 for the 256² Cornell box.
fn spectral_block(reference: &str) -> u32 {
    if reference == "cornell-box-spectral" {
        16
    } else {
        8
    }
}

/// (max |z|, critical, var(z), mean(z), image z) of a spectral render.
fn spectral_z(loaded: LoadedScene, reference: &str, spp: u32, seed: u64) -> (f64, f64, f64, f64, [f64; 3]) {
    let reference_estimate = load_reference(reference);
    let loaded = spectral(loaded);
    let (film, _) = render(&loaded.scene, &loaded.integrator, seed, spp);
    let (mean, variance): (RgbImage, RgbImage) = (film.image(), film.variance_image());
    let ours = Estimate { mean: &mean, variance: &variance, spp: spp as f64 };
    let blocks = block_z_test(ours, reference_estimate.estimate(), spectral_block(reference)).unwrap();
    let critical = sidak_z(1e-3, blocks.tests);
    let image = image_z(ours, reference_estimate.estimate()).unwrap();
    eprintln!(
        "{reference} seed {seed}: max |z| {:.2} (critical {critical:.2}), var(z) {:.3}, mean(z) {:.3}, image z {image:.2?}",
        blocks.max_abs_z, blocks.z_variance, blocks.z_mean
    );
    (blocks.max_abs_z, critical, blocks.z_variance / blocks.z_variance_expected, blocks.z_mean, image)
}

/// The committed Mitsuba reference `reference/NAME.exr` with its variance.
fn load_reference(name: &str) -> Reference {
    let path = project_scene("..").join("reference").join(format!("{name}.exr"));
    Reference::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The references of the spectral z-tests.
const SPECTRAL_REFERENCES: [&str; 12] = [
    "cornell-box-spectral",
    "blackbody",
    "blackbody-spectral-surfaces",
    "metamerism",
    "metamerism-lines",
    "cornell-box-narrowband",
    "conductors-spectral",
    "prism-spectral",
    "plastic-spheres-spectral",
    "glass-spectral",
    "mask-blend-spectral",
    "bump-normal-maps-spectral",
];

/// The scene of a spectral reference (`metamerism-lines` is metamerism.xml
/// with `-D light=lines`); None with a note for the Cornell boxes, which
/// need the gallery's meshes, when ../shared is missing.
fn spectral_case(reference: &str) -> Option<LoadedScene> {
    let scene = |name: &str, pairs: &[(&str, &str)]| Some(load(&project_scene(name), pairs));
    match reference {
        "metamerism" => scene("metamerism.xml", &[("light", "d65")]),
        "metamerism-lines" => scene("metamerism.xml", &[("light", "lines")]),
        "blackbody" | "blackbody-spectral-surfaces" => scene(&format!("{reference}.xml"), &[]),
        "conductors-spectral" => scene("conductors.xml", &[]),
        "prism-spectral" => scene("prism.xml", &[("glass", "constant")]),
        "plastic-spheres-spectral" => scene("plastic-spheres.xml", &[]),
        "glass-spectral" => scene("glass.xml", &[]),
        // Their textures are in ../shared (the scenes' default path to it).
        "mask-blend-spectral" | "bump-normal-maps-spectral" => {
            if shared_dir().is_none() {
                eprintln!("note: ../shared is missing; skipping {reference}");
                return None;
            }
            scene(&format!("{}.xml", reference.trim_end_matches("-spectral")), &[])
        }
        _ => {
            let Some(shared) = shared_dir() else {
                eprintln!("note: ../shared is missing; skipping {reference}");
                return None;
            };
            let meshes = shared.join("mitsuba-gallery/common/meshes").display().to_string();
            scene(&format!("{reference}.xml"), &[("meshes", meshes.as_str())])
        }
    }
}

/// The z-test of `reference` at 64 spp, seed 1 (skipped as [`spectral_case`] says).
fn check_spectral_reference(reference: &str) {
    if let Some(loaded) = spectral_case(reference) {
        assert_matches_spectral_reference(loaded, reference, 64, 1);
    }
}

/// The calibration of the tests above: seeds 1–20 (`cargo test
/// --profile ci --test spectral -- --ignored calibrate --nocapture`;
/// `SPECTRAL_REFERENCE=NAME` for one reference only).
#[test]
#[ignore]
fn calibrate() {
    let only = std::env::var("SPECTRAL_REFERENCE").ok();
    for seed in 1..=20 {
        for reference in SPECTRAL_REFERENCES.into_iter().filter(|r| only.as_deref().is_none_or(|o| o == *r)) {
            if let Some(loaded) = spectral_case(reference) {
                spectral_z(loaded, reference, 64, seed);
            }
        }
    }
}

/// Mitsuba's spectral Cornell box (wavelength:value reflectances and light).
#[test]
fn cornell_box_spectral_matches_mitsuba_spectral() {
    check_spectral_reference("cornell-box-spectral");
}

/// Two blackbody lights (2700 K, 9000 K) over upsampled sRGB reflectances.
#[test]
fn blackbody_matches_mitsuba_spectral() {
    check_spectral_reference("blackbody");
}

/// The blackbody scene with every reflectance a `<spectrum>` (no upsampling).
#[test]
fn blackbody_spectral_surfaces_matches_mitsuba_spectral() {
    check_spectral_reference("blackbody-spectral-surfaces");
}

/// The spectral Cornell box under a narrow-band light (scenes/cornell-box-narrowband.xml).
#[test]
fn cornell_box_narrowband_matches_mitsuba_spectral() {
    check_spectral_reference("cornell-box-narrowband");
}

/// The SF11 prism (scenes/prism.xml) with the constant η = n_d that Mitsuba
/// renders (`-D glass=constant`).
#[test]
fn prism_constant_eta_matches_mitsuba_spectral() {
    check_spectral_reference("prism-spectral");
}

/// Gold, copper, aluminium and chromium, smooth and rough, with their
/// measured η(λ), κ(λ) (scenes/conductors.xml).
#[test]
fn conductors_match_mitsuba_spectral() {
    check_spectral_reference("conductors-spectral");
}

/// The metamerism scene (scenes/metamerism.xml) under D65 and under two
/// narrow lines, block z-tested.
#[test]
fn metamerism_matches_mitsuba_spectral() {
    check_spectral_reference("metamerism");
    check_spectral_reference("metamerism-lines");
}

/// Mean and standard error of the mean per channel over pixels
/// `columns` × `rows` of an estimate.
fn patch_mean(
    e: Estimate,
    columns: std::ops::RangeInclusive<u32>,
    rows: std::ops::RangeInclusive<u32>,
) -> [(f64, f64); 3] {
    let pixels: Vec<(u32, u32)> = rows.flat_map(|y| columns.clone().map(move |x| (x, y))).collect();
    let n = pixels.len() as f64;
    std::array::from_fn(|c| {
        let m = pixels.iter().map(|&(x, y)| f64::from(e.mean.get(x, y)[c])).sum::<f64>() / n;
        let v = pixels.iter().map(|&(x, y)| f64::from(e.variance.get(x, y)[c])).sum::<f64>() / n;
        (m, (v / e.spp / n).sqrt())
    })
}

/// (patch A, patch B) of the metamerism scene: rows 8–55, A columns 9–56,
/// B the mirrored columns 71–118.
fn metamerism_patches(e: Estimate) -> [[(f64, f64); 3]; 2] {
    [patch_mean(e, 9..=56, 8..=55), patch_mean(e, 71..=118, 8..=55)]
}

/// The metamers in spectral mode (penumbra at 256 spp, seed 3), against
/// Mitsuba's `llvm_ad_spectral` at 65536 spp: under `light=lines` patch A,
/// patch B and B − A (Mitsuba: A ≈ (0.8672, −0.0669, 0.6110), B ≈ (1.4398,
/// −0.0314, 0.1686), B − A ≈ (+0.5726, +0.0356, −0.4424)) agree with
/// Mitsuba's within 4.5 combined standard errors per channel, and B − A is
/// far from 0 in red and blue (over 20 standard errors); under D65, B − A is
/// 0 within 4.5 standard errors of penumbra's own render. 15 normal
/// comparisons at 4.5σ: false-failure rate 1e-4. (A and B are independent
/// pixels, so the error of B − A is the root sum of squares.)
#[test]
fn metamers_match_mitsuba_under_lines_and_agree_under_d65() {
    const SPP: u32 = 256;
    let ours = |light: &str| {
        let loaded = spectral(load(&project_scene("metamerism.xml"), &[("light", light)]));
        let (film, _) = render(&loaded.scene, &loaded.integrator, 3, SPP);
        (film.image(), film.variance_image())
    };
    let difference = |[a, b]: [[(f64, f64); 3]; 2]| -> [(f64, f64); 3] {
        std::array::from_fn(|c| (b[c].0 - a[c].0, a[c].1.hypot(b[c].1)))
    };
    let (mean, variance) = ours("lines");
    let estimate = Estimate { mean: &mean, variance: &variance, spp: f64::from(SPP) };
    let mitsuba = load_reference("metamerism-lines");
    let [a, b] = metamerism_patches(estimate);
    let [ma, mb] = metamerism_patches(mitsuba.estimate());
    let (d, md) = (difference([a, b]), difference([ma, mb]));
    for (name, x, y) in [("A", a, ma), ("B", b, mb), ("B - A", d, md)] {
        for c in 0..3 {
            let z = (x[c].0 - y[c].0) / x[c].1.hypot(y[c].1);
            eprintln!("lines, {name} channel {c}: penumbra {:?}, Mitsuba {:?}, z {z:.2}", x[c], y[c]);
            assert!(z.abs() < 4.5, "lines, {name} channel {c}: penumbra {:?} vs Mitsuba {:?}", x[c], y[c]);
        }
    }
    for c in [0, 2] {
        assert!(d[c].0.abs() > 20.0 * d[c].1, "lines: B - A channel {c} is {:?}", d[c]);
    }
    let (mean, variance) = ours("d65");
    let d = difference(metamerism_patches(Estimate { mean: &mean, variance: &variance, spp: f64::from(SPP) }));
    for (c, (value, error)) in d.iter().enumerate() {
        eprintln!("d65, B - A channel {c}: {value} ± {error}");
        assert!(value.abs() < 4.5 * error, "d65: the metamers differ in channel {c}: {value} ± {error}");
    }
}

/// The node wavelengths of the metamerism test's spectra: 360, 365, …, 830 nm.
fn nodes() -> Vec<f64> {
    (0..=94).map(|i| 360.0 + 5.0 * i as f64).collect()
}

/// A triangle bump of half-width 30 nm at `center`, at the nodes.
fn bump(center: f64) -> Vec<f64> {
    nodes().iter().map(|l| (1.0 - (l - center).abs() / 30.0).max(0.0)).collect()
}

/// XYZ under D65 of the node values `v` (linearly interpolated), by
/// Mitsuba's 1000-point sum (what RGB mode's conversion computes, up to
/// the matrix).
fn xyz_under_d65(v: &[f64]) -> [f64; 3] {
    let s = SampledSpectrum::new(nodes(), v.to_vec()).unwrap();
    let mut xyz = [0.0; 3];
    for i in 0..1000 {
        let l = 360.0 + 470.0 * i as f64 / 999.0;
        let value = s.eval_in_range(l).unwrap_or(0.0) * cie_d65(l);
        for (sum, c) in xyz.iter_mut().zip(cie1931_xyz(l)) {
            *sum += value * c;
        }
    }
    xyz
}

fn pairs(v: &[f64]) -> String {
    nodes().iter().zip(v).map(|(l, v)| format!("{l}:{v}")).collect::<Vec<_>>().join(", ")
}

/// A surface of reflectance `reflectance` (wavelength:value pairs) facing
/// the camera under a constant light of radiance `light`.
fn lit_plane(reflectance: &str, light: &str) -> LoadedScene {
    let bsdf = format!(r#"<bsdf type="diffuse"><spectrum name="reflectance" value="{reflectance}"/></bsdf>"#);
    lit_scene(r#"<integrator type="direct"/>"#, "20", light, &format!(r#"<shape type="rectangle">{bsdf}</shape>"#))
}

/// Metamerism: reflectance S₁ = 0.5 and S₂ = S₁ + b, b a metameric black
/// (a combination of four bumps with zero XYZ under D65, the null vector of
/// their 3×4 XYZ matrix), have the same RGB under D65, so RGB mode renders
/// them alike under any light; under a narrow-band light at the bump where
/// b is largest spectral mode tells them apart (a 30% difference, 10
/// standard errors; under the white light they agree within 4.5: overall
/// false-failure rate below 1e-5).
#[test]
fn metamers_differ_under_a_narrow_band_light_in_spectral_mode_only() {
    let centers = [450.0, 510.0, 570.0, 630.0];
    let columns: Vec<[f64; 3]> = centers.iter().map(|c| xyz_under_d65(&bump(*c))).collect();
    // The null vector of the 3×4 matrix: signed 3×3 minors.
    let minor = |skip: usize| {
        let m: Vec<&[f64; 3]> = columns.iter().enumerate().filter(|(j, _)| *j != skip).map(|(_, c)| c).collect();
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[1][0] * (m[0][1] * m[2][2] - m[0][2] * m[2][1])
            + m[2][0] * (m[0][1] * m[1][2] - m[0][2] * m[1][1])
    };
    let null: Vec<f64> = (0..4).map(|j| if j % 2 == 0 { minor(j) } else { -minor(j) }).collect();
    let largest = (0..4).max_by(|a, b| null[*a].abs().total_cmp(&null[*b].abs())).unwrap();
    let scale = 0.3 / null[largest].abs();
    let black: Vec<f64> =
        (0..nodes().len()).map(|i| (0..4).map(|j| null[j] * scale * bump(centers[j])[i]).sum::<f64>()).collect();
    let xyz = xyz_under_d65(&black);
    assert!(xyz.iter().all(|v| v.abs() < 1e-9 * xyz_under_d65(&bump(510.0))[1]), "not a metameric black: {xyz:?}");
    let s1 = vec![0.5; nodes().len()];
    let s2: Vec<f64> = s1.iter().zip(&black).map(|(a, b)| a + b).collect();
    assert!(s2.iter().all(|v| (0.0..=1.0).contains(v)));
    let rgb = |v: &[f64]| SampledSpectrum::new(nodes(), v.to_vec()).unwrap().to_srgb(SpectrumRole::Reflectance);
    let (rgb1, rgb2) = (rgb(&s1), rgb(&s2));
    assert!((rgb1 - rgb2).abs().max_element() < 1e-5, "{rgb1} vs {rgb2}");

    let center = centers[largest];
    let narrow = format!(r#"<spectrum name="radiance" value="{}:0, {center}:20, {}:0"/>"#, center - 5.0, center + 5.0);
    let white = r#"<rgb name="radiance" value="1"/>"#.to_string();
    const SPP: u32 = 64;
    let images = |light: &str, spectral_mode: bool| {
        [&s1, &s2].map(|s| {
            let mut loaded = lit_plane(&pairs(s), light);
            if spectral_mode {
                loaded.use_spectral_mode().unwrap();
            }
            render(&loaded.scene, &loaded.integrator, 9, SPP).0
        })
    };
    // RGB mode: the same image (up to the last bits of the colours).
    for light in [&narrow, &white] {
        let [a, b] = images(light, false);
        let (a, b) = (a.image(), b.image());
        for (p, q) in a.pixels.iter().zip(&b.pixels) {
            assert!((*p - *q).abs().max_element() <= 1e-4 * p.max_element().max(1e-3), "RGB mode: {p} vs {q}");
        }
    }
    // Spectral mode: the channel the narrow band lights most differs.
    let [a, b] = images(&narrow, true);
    let (ma, mb) = (mean_and_error(&a, SPP), mean_and_error(&b, SPP));
    let c = (0..3).max_by(|x, y| ma[*x].0.abs().total_cmp(&ma[*y].0.abs())).unwrap();
    let z = (mb[c].0 - ma[c].0) / (ma[c].1.powi(2) + mb[c].1.powi(2)).sqrt();
    let relative = (mb[c].0 - ma[c].0) / ma[c].0;
    eprintln!(
        "narrow band at {center} nm, channel {c}: S1 {:?}, S2 {:?}, z {z:.1}, relative {relative:.3}",
        ma[c], mb[c]
    );
    assert!(z.abs() > 10.0 && relative.abs() > 0.3, "metamers alike under a narrow band: {z}, {relative}");
    let [a, b] = images(&white, true);
    let (ma, mb) = (mean_and_error(&a, SPP), mean_and_error(&b, SPP));
    for c in 0..3 {
        let z = (mb[c].0 - ma[c].0) / (ma[c].1.powi(2) + mb[c].1.powi(2)).sqrt();
        assert!(z.abs() < 4.5, "metamers differ under white light, channel {c}: {:?} vs {:?}", ma[c], mb[c]);
    }
}

/// What spectral mode does not render yet is refused at load, naming the
/// plugin's file and line: (scene, line, what the message names).
#[test]
fn unsupported_plugins_are_refused_with_their_location() {
    let cases = [
        ("opengl.xml", 2, "<integrator type=\"opengl\"> is not supported with --mode spectral"),
        ("radiosity.xml", 2, "<integrator type=\"radiosity\"> is not supported with --mode spectral"),
        ("moment_of_opengl.xml", 3, "<integrator type=\"opengl\"> is not supported with --mode spectral"),
    ];
    let dir = project_scene("..").join("tests/bad_input/spectral");
    for (file, line, needle) in cases {
        let mut loaded = load_file(&dir.join(file), &[]).unwrap_or_else(|e| panic!("{file} loads in RGB mode: {e}"));
        let error = loaded.use_spectral_mode().expect_err(file).to_string();
        assert!(error.contains(&format!("{file}:{line}:")), "{file}: no location in: {error}");
        assert!(error.contains(needle), "{file}: expected '{needle}' in: {error}");
    }
}

/// The wavelengths a path carries are drawn from the sampler, after the
/// camera ray's numbers: a spectral render is deterministic for its seed.
#[test]
fn spectral_renders_are_deterministic() {
    let a = spectral(furnace(0.5));
    let (f1, _) = render(&a.scene, &a.integrator, 3, 4);
    let (f2, _) = render(&a.scene, &a.integrator, 3, 4);
    assert_eq!(f1.image().pixels, f2.image().pixels);
    let mut sampler = IndependentSampler::new(1);
    sampler.start_sample(glam::UVec2::ZERO, 0);
    let hero = Spectral4::sample_wavelengths(&mut sampler);
    assert!(hero.wavelengths.iter().all(|l| (360.0..=830.0).contains(l)));
    let _: Rgb = Spectral4::splat(0.0).to_film(&hero);
}

/// `penumbra` with `args`: (success, stdout + stderr).
fn penumbra(args: &[&str]) -> (bool, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_penumbra")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr))
}

/// Parts record the mode: two spectral parts merge into the whole spectral
/// render bit for bit, a spectral and an RGB part are refused, naming
/// both; the summary names the mode.
#[test]
fn parts_record_the_mode() {
    let dir = std::env::temp_dir().join(format!("penumbra-spectral-parts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = project_scene("blackbody.xml");
    let scene = scene.to_str().unwrap();
    let out = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let render = |extra: &[&str], name: &str| {
        let output = out(name);
        let mut args = vec!["render", scene, "-o", output.as_str()];
        args.extend_from_slice(extra);
        let (ok, text) = penumbra(&args);
        assert!(ok, "{text}");
        text
    };
    let summary = render(&["--mode", "spectral", "--spp", "4"], "whole.exr");
    assert!(summary.contains("integrator path, mode spectral"), "{summary}");
    render(&["--mode", "spectral", "--samples", "0..2", "-q"], "a.exr");
    render(&["--mode", "spectral", "--samples", "2..4", "-q"], "b.exr");
    render(&["--samples", "2..4", "-q"], "rgb.exr");
    let (ok, text) = penumbra(&["merge", &out("a.exr"), &out("b.exr"), "-o", &out("merged.exr")]);
    assert!(ok, "{text}");
    let (ok, text) = penumbra(&["compare", &out("merged.exr"), &out("whole.exr"), "--expect-identical"]);
    assert!(ok, "merged spectral parts differ from the whole render: {text}");
    let (ok, text) = penumbra(&["merge", &out("a.exr"), &out("rgb.exr"), "-o", &out("mixed.exr")]);
    assert!(!ok && text.contains("integrator path, but") && text.contains("path --mode spectral"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------------------
// Dispersion: a `dielectric` whose index is a spectrum (penumbra extension).

/// scenes/spectra/ior/SF11.spd (Schott SF11's n(λ), compare/prism.py).
fn sf11_spd() -> std::path::PathBuf {
    project_scene("spectra/ior/SF11.spd")
}

/// n_SF11(λ) read from the committed table.
fn sf11(wavelength: f64) -> f64 {
    let text = std::fs::read_to_string(sf11_spd()).unwrap();
    SampledSpectrum::parse_spd(&text).unwrap().eval_in_range(wavelength).unwrap()
}

/// A glass sphere of dispersive SF11 in the white furnace (a constant
/// environment of RGB radiance 1, D65 in spectral mode): every wavelength's
/// expected throughput is 1, so spectral mode's image mean equals RGB
/// mode's (the same sphere at n_d) within 4.5 combined standard errors per
/// channel (false-failure rate 2e-5), and no pixel is NaN or infinite. The
/// render is not trivially the furnace: its variance is far above the
/// constant-η glass's (the terminations).
#[test]
fn dispersive_glass_in_a_furnace_is_the_environment() {
    const SPP: u32 = 64;
    let glass = |int_ior: &str| {
        lit_scene(
            r#"<integrator type="path"/>"#,
            "30",
            r#"<rgb name="radiance" value="1"/>"#,
            &format!(r#"<shape type="sphere"><bsdf type="dielectric">{int_ior}</bsdf></shape>"#),
        )
    };
    let dispersive = format!(r#"<spectrum name="int_ior" filename="{}"/>"#, sf11_spd().display());
    let rgb = glass(&dispersive);
    let (rgb_film, _) = render(&rgb.scene, &rgb.integrator, 6, SPP);
    let spectral_scene = spectral(glass(&dispersive));
    let (spectral_film, _) = render(&spectral_scene.scene, &spectral_scene.integrator, 6, SPP);
    for p in spectral_film.image().pixels.iter().chain(&spectral_film.variance_image().pixels) {
        assert!(p.is_finite(), "{p}");
    }
    assert_means_agree("dispersive glass", &rgb_film, &spectral_film, SPP);
    let constant = spectral(glass(r#"<float name="int_ior" value="1.78472"/>"#));
    let (constant_film, _) = render(&constant.scene, &constant.integrator, 6, SPP);
    let variance = |f: &Film| f.variance_image().pixels.iter().map(|p| f64::from(p.y)).sum::<f64>();
    assert!(variance(&spectral_film) > 1.5 * variance(&constant_film), "dispersion terminates no wavelength?");
}

/// A spectrum file of radiance 30 in the 2 nm band centred at `center`
/// (a triangle 0 → 30 → 0 over [c − 1, c + 1] nm): a file of its own in
/// the temp directory (tests run in parallel), removed when dropped.
fn narrow_band_file(center: f64) -> tempfile::TempPath {
    let file = tempfile::Builder::new().prefix("penumbra-band-").suffix(".spd").tempfile().unwrap();
    std::fs::write(file.path(), format!("{} 0\n{center} 30\n{} 0\n", center - 1.0, center + 1.0)).unwrap();
    file.into_temp_path()
}

/// The prism scene (scenes/prism.xml) in spectral mode with `pairs`.
fn prism(pairs: &[(&str, &str)]) -> LoadedScene {
    spectral(load(&project_scene("prism.xml"), pairs))
}

/// Under a narrow-band light (550 ± 1 nm), the dispersive SF11 prism
/// matches the same prism of constant η = n_SF11(550 nm): the block
/// z-test (8×8 blocks, Šidák critical value for an overall false-failure
/// rate of 1e-3) and the image z per channel (|z| < 4.5) between the two
/// spectral renders (256 spp, seeds 1 and 2). Within the band the
/// dispersion moves the bars by 0.07 pixel, far below the noise.
#[test]
fn a_narrow_band_sees_the_dispersive_prism_as_the_constant_index_at_its_centre() {
    const SPP: u32 = 256;
    let band = narrow_band_file(550.0);
    let light = band.display().to_string();
    let ior = format!("{:.9}", sf11(550.0));
    let spp = SPP.to_string();
    let render_prism = |glass: &str, seed: u64| {
        let loaded = prism(&[("glass", glass), ("ior", &ior), ("light", &light), ("spp", &spp)]);
        let (film, _) = render(&loaded.scene, &loaded.integrator, seed, SPP);
        (film.image(), film.variance_image())
    };
    let (dispersive, constant) = (render_prism("dispersive", 1), render_prism("constant", 2));
    let a = Estimate { mean: &dispersive.0, variance: &dispersive.1, spp: f64::from(SPP) };
    let b = Estimate { mean: &constant.0, variance: &constant.1, spp: f64::from(SPP) };
    let blocks = block_z_test(a, b, 8).unwrap();
    let critical = sidak_z(1e-3, blocks.tests);
    let image = image_z(a, b).unwrap();
    eprintln!(
        "narrow band: max |z| {:.2} (critical {critical:.2}) over {} tests, mean(z) {:.3}, image z {image:.2?}",
        blocks.max_abs_z, blocks.tests, blocks.z_mean
    );
    assert!(blocks.tests > 20, "the bars are seen: {} blocks", blocks.tests);
    assert!(blocks.max_abs_z < critical, "a block differs: |z| = {}", blocks.max_abs_z);
    assert!(image.iter().all(|z| z.abs() < 4.5), "whole-image difference: {image:?}");
}

/// The prism's geometry (compare/prism.py): apex angle 45°, turned so that
/// the central ray passes at minimum deviation at 550 nm, the middle bar far
/// away along that deviation D₀.
const PRISM_APEX: f64 = std::f64::consts::FRAC_PI_4;

/// The analytic prism: a thin bar seen through the prism in a narrow band
/// (450, 550, 650 nm, ±1 nm; spectral mode, the centre row, 4096 spp)
/// appears where the textbook prism formulas put it, within a pixel (the
/// centroid of the middle bar's luminance). With i₁ the angle of
/// incidence, sin r₁ = sin i₁ / n, r₂ = A − r₁, sin i₂ = n sin r₂, the
/// deviation is D = i₁ + i₂ − A, minimal at i₁ = i₂: D_min = 2·asin(n·sin
/// A/2) − A. The camera ray at angle θ (from +z towards −x) meets the entry
/// face at i₁ = i₀ + θ, i₀ = (D₀ + A)/2 the design's minimum-deviation
/// incidence at 550 nm, and leaves at θ + D; the bar is at D₀, so it is seen
/// at the θ with θ + D(θ) = D₀, at column 48 + 48·tan θ / tan 12° (the
/// 24° field of view over 96 pixels). At 450 nm (n 1.819) and 650 nm
/// (n 1.777) the bar moves −7.1 and +3.4 pixels from 550 nm's column 48
/// (measured, seed 5: 41.38, 48.06, 51.50 against 40.90, 48.00, 51.35).
/// The centroid's noise is a few hundredths of a pixel (deterministic seed).
#[test]
fn a_bar_seen_through_the_prism_is_where_the_prism_formula_puts_it() {
    const SPP: u32 = 4096;
    let a = PRISM_APEX;
    let min_deviation = |n: f64| 2.0 * (n * (a / 2.0).sin()).asin() - a;
    let deviation = |i1: f64, n: f64| {
        let r1 = (i1.sin() / n).asin();
        i1 + (n * (a - r1).sin()).asin() - a
    };
    let d0 = min_deviation(sf11(550.0));
    let i0 = (d0 + a) / 2.0;
    let mut columns = Vec::new();
    for center in [450.0, 550.0, 650.0] {
        let n = sf11(center);
        // The textbook formula is minimal at the symmetric incidence.
        let symmetric = (min_deviation(n) + a) / 2.0;
        assert!((deviation(symmetric, n) - min_deviation(n)).abs() < 1e-12);
        assert!(deviation(symmetric + 0.01, n) > min_deviation(n) && deviation(symmetric - 0.01, n) > min_deviation(n));
        // θ + D(i₀ + θ) = D₀ by bisection (the left side increases with θ).
        let (mut lo, mut hi) = (-0.2f64, 0.2f64);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if mid + deviation(i0 + mid, n) < d0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let theta = 0.5 * (lo + hi);
        let predicted = 48.0 + 48.0 * theta.tan() / 12f64.to_radians().tan();

        let band = narrow_band_file(center);
        let light = band.display().to_string();
        let loaded = prism(&[("light", light.as_str()), ("height", "1")]);
        let (film, _) = render(&loaded.scene, &loaded.integrator, 5, SPP);
        let image = film.image();
        let (mut weight, mut moment) = (0.0, 0.0);
        for x in 30..66u32 {
            let y = f64::from(penumbra::math::luminance(image.get(x, 0)));
            weight += y;
            moment += y * (f64::from(x) + 0.5);
        }
        let measured = moment / weight;
        eprintln!(
            "{center} nm: n {n:.5}, θ {:.3}°, column predicted {predicted:.2}, measured {measured:.2}",
            theta.to_degrees()
        );
        assert!(weight > 0.0, "{center} nm: the bar is not seen");
        assert!(
            (measured - predicted).abs() < 1.0,
            "{center} nm: bar at {measured}, the prism formula says {predicted}"
        );
        columns.push(measured);
    }
    assert!(columns[0] < columns[1] - 3.0 && columns[2] > columns[1] + 1.0, "no dispersion: {columns:?}");
}

/// A terminated path (lane 0 carrying 4·L, the others 0) gives the film
/// exactly the one-wavelength estimate Y_n·L(λ₀)·c̄(λ₀)/p(λ₀) (the film
/// weights each lane by 1/(4 p(λ_i))), to f32 rounding.
#[test]
fn a_terminated_path_is_the_one_wavelength_estimate() {
    use penumbra::spectrum::tristimulus::{xyz_to_linear_srgb, Y_NORMALIZATION};
    for u in [0.05, 0.4, 0.77] {
        let hero = HeroWavelengths::sample(u);
        let radiance = 0.7f32;
        let film = Spectral4::new(4.0 * radiance, 0.0, 0.0, 0.0).to_film(&hero);
        let (lambda, pdf) = (hero.wavelengths[0], hero.pdfs[0]);
        let xyz = cie1931_xyz(lambda).map(|c| Y_NORMALIZATION * f64::from(radiance) * c / pdf);
        let expected = xyz_to_linear_srgb(xyz);
        for c in 0..3 {
            assert!(
                (f64::from(film[c]) - expected[c]).abs() <= 1e-6 * expected[c].abs().max(1e-3),
                "{lambda} nm: {film}"
            );
        }
    }
}

/// A dispersive spectral render does not depend on the thread count (the
/// CLI with --threads 1 and 2: bit-identical images).
#[test]
fn dispersive_renders_do_not_depend_on_the_thread_count() {
    let dir = std::env::temp_dir().join(format!("penumbra-dispersion-threads-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = project_scene("prism.xml");
    let out = |threads: &str| dir.join(format!("t{threads}.exr")).display().to_string();
    for threads in ["1", "2"] {
        let output = out(threads);
        let args = [
            "render",
            scene.to_str().unwrap(),
            "--mode",
            "spectral",
            "--spp",
            "4",
            "--threads",
            threads,
            "-q",
            "-o",
            &output,
        ];
        let (ok, text) = penumbra(&args);
        assert!(ok, "{text}");
    }
    let (ok, text) = penumbra(&["compare", &out("1"), &out("2"), "--expect-identical"]);
    assert!(ok, "1 and 2 threads differ: {text}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Smooth and rough plastics (scenes/plastic-spheres.xml).
#[test]
fn plastics_match_mitsuba_spectral() {
    check_spectral_reference("plastic-spheres-spectral");
}

/// Smooth, rough and thin dielectrics (scenes/glass.xml).
#[test]
fn dielectrics_match_mitsuba_spectral() {
    check_spectral_reference("glass-spectral");
}

/// Masks (textured opacity), a blend and null (scenes/mask-blend.xml).
#[test]
fn mask_and_blend_match_mitsuba_spectral() {
    check_spectral_reference("mask-blend-spectral");
}

/// Normal and bump maps over rough plastic, conductor and diffuse
/// (scenes/bump-normal-maps.xml).
#[test]
fn bump_and_normal_maps_match_mitsuba_spectral() {
    check_spectral_reference("bump-normal-maps-spectral");
}

/// The RGB and the spectral material of a sphere wearing `bsdf` (XML),
/// at the hit of the ray from (0.2, 0.1, 4) to the sphere's (0.2, 0.1)
/// (RGB mode's material first, then the spectral scene).
fn sphere_hit(bsdf: &str) -> (LoadedScene, LoadedScene, penumbra::geometry::SurfaceInteraction) {
    let scene = || {
        lit_scene(
            r#"<integrator type="path"/>"#,
            "30",
            r#"<rgb name="radiance" value="1"/>"#,
            &format!(r#"<shape type="sphere">{bsdf}</shape>"#),
        )
    };
    let rgb = scene();
    let origin = Vec3::new(0.2, 0.1, 4.0);
    let si = rgb.scene.intersect(&Ray::new(origin, (Vec3::new(0.2, 0.1, 0.0) - origin).normalize())).unwrap();
    (rgb, spectral(scene()), si)
}

/// Local directions (θ, φ in degrees).
fn local(theta: f32, phi: f32) -> Vec3 {
    let (t, p) = (theta.to_radians(), phi.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

/// Every BSDF spectral mode renders through the RGB model per lane (and
/// the mixes and perturbed frames), with grey colours: at every wavelength
/// the value, pdf and sample weight are RGB mode's, bit for bit (the same
/// formulas on the same floats), for `eval_pdf` at 3 direction pairs and
/// `sample` at 4 random-number pairs, with the mix number 0.25 and 0.75.
#[test]
fn grey_bsdfs_give_rgb_modes_values_at_every_wavelength() {
    use penumbra::scene::GeneralKernel;
    let grey = |name: &str, v: f32| format!(r#"<float name="{name}" value="{v}"/>"#);
    let textures = shared_dir().map(|s| s.join("mitsuba-gallery/common/textures"));
    let mut cases = vec![
        format!(
            r#"<bsdf type="plastic">{}{}</bsdf>"#,
            grey("diffuse_reflectance", 0.4),
            grey("specular_reflectance", 0.7)
        ),
        format!(
            r#"<bsdf type="plastic"><boolean name="nonlinear" value="true"/>{}</bsdf>"#,
            grey("diffuse_reflectance", 0.8)
        ),
        format!(
            r#"<bsdf type="roughplastic"><float name="alpha" value="0.3"/><boolean name="nonlinear" value="true"/>{}{}</bsdf>"#,
            grey("diffuse_reflectance", 0.6),
            grey("specular_reflectance", 0.9)
        ),
        format!(
            r#"<bsdf type="roughdielectric"><float name="alpha" value="0.2"/>{}{}</bsdf>"#,
            grey("specular_reflectance", 0.8),
            grey("specular_transmittance", 0.5)
        ),
        format!(
            r#"<bsdf type="thindielectric">{}{}</bsdf>"#,
            grey("specular_reflectance", 0.8),
            grey("specular_transmittance", 0.5)
        ),
        r#"<bsdf type="null"/>"#.to_string(),
        r#"<bsdf type="mask"><float name="opacity" value="0.5"/><bsdf type="plastic"/></bsdf>"#.to_string(),
        format!(
            r#"<bsdf type="blendbsdf"><float name="weight" value="0.5"/><bsdf type="diffuse">{}</bsdf>
                <bsdf type="roughplastic">{}</bsdf></bsdf>"#,
            grey("reflectance", 0.2),
            grey("diffuse_reflectance", 0.7)
        ),
    ];
    if let Some(textures) = &textures {
        let t = textures.display();
        cases.push(format!(
            r#"<bsdf type="normalmap"><texture name="normalmap" type="bitmap"><boolean name="raw" value="true"/>
                <string name="filename" value="{t}/floor_tiles_normalmap.jpg"/></texture>
                <bsdf type="roughplastic">{}</bsdf></bsdf>"#,
            grey("diffuse_reflectance", 0.3)
        ));
        cases.push(format!(
            r#"<bsdf type="bumpmap"><texture name="height" type="bitmap"><boolean name="raw" value="true"/>
                <string name="filename" value="{t}/floor_tiles_bumpmap.png"/></texture>
                <float name="scale" value="0.5"/><bsdf type="twosided"><bsdf type="plastic"/></bsdf></bsdf>"#
        ));
    } else {
        eprintln!("note: ../shared is missing; skipping the normalmap and bumpmap cases");
    }
    let hero = HeroWavelengths::sample(0.61);
    let mut rng = penumbra::sampling::Pcg32::new(5, 6);
    for case in &cases {
        let (rgb, spectral, si) = sphere_hit(case);
        let mut checked = 0;
        for u_mix in [0.25, 0.75] {
            let (mut resolved, mut spectral_resolved) = (None, None);
            let material = rgb.scene.material_at(&si, u_mix, &mut resolved);
            let spectral_material = spectral.scene.material_at(&si, u_mix, &mut spectral_resolved);
            let bsdf = Spectral4::hit_bsdf(&spectral.scene, &si, spectral_material, u_mix, &hero);
            let wi = si.shading.to_local(si.wi);
            for wo in [local(20.0, 100.0), local(60.0, 250.0), local(130.0, 10.0)] {
                let (f, pdf) = <Rgb as RenderColor>::eval_pdf::<GeneralKernel>(material, &(), wi, wo);
                let (g, spectral_pdf) = Spectral4::eval_pdf::<GeneralKernel>(spectral_material, &bsdf, wi, wo);
                assert_eq!((g, spectral_pdf), (Spectral4::splat(f.x), pdf), "{case}: eval at {wo}");
                checked += usize::from(f.x > 0.0);
            }
            for _ in 0..4 {
                let (u_lobe, u) = (rng.next_f32(), glam::Vec2::new(rng.next_f32(), rng.next_f32()));
                let s = <Rgb as RenderColor>::sample::<GeneralKernel>(material, &(), wi, u_lobe, u, &mut ());
                let t = Spectral4::sample::<GeneralKernel>(spectral_material, &bsdf, wi, u_lobe, u, &mut { hero });
                match (s, t) {
                    (Some(s), Some(t)) => {
                        assert_eq!((s.wo, s.pdf, s.delta, s.eta), (t.wo, t.pdf, t.delta, t.eta), "{case}");
                        assert_eq!(t.weight, Spectral4::splat(s.weight.x), "{case}: sample weight");
                        assert_eq!(s.weight, Rgb::splat(s.weight.x), "{case}: grey");
                        checked += 1;
                    }
                    (None, None) => {}
                    (s, t) => panic!("{case}: RGB sample {s:?}, spectral {t:?}"),
                }
            }
        }
        assert!(checked >= 4, "{case}: only {checked} nonzero checks");
    }
}

/// Per wavelength as Mitsuba 3.9.1's `scalar_spectral` `bsdf.eval`
/// (mi.load_dict, wi at θ 30° φ 0°, the wavelengths 420, 515, 610,
/// 690 nm): a nonlinear plastic's ρ/(1 − F_dr·ρ) and a rough plastic's
/// are taken per wavelength of a `<spectrum>` ρ (and ks), a rough
/// dielectric's transmission carries T(λ) (wo at θ 155° φ 200°); to 1e-4
/// relative (f32 rounding of two implementations).
#[test]
fn spectral_bsdfs_match_mitsuba_per_wavelength() {
    use penumbra::scene::GeneralKernel;
    let rho = r#"<spectrum name="diffuse_reflectance" value="400:0.2, 500:0.8, 600:0.4, 700:0.9"/>"#;
    let cases = [
        (
            format!(
                r#"<bsdf type="plastic"><boolean name="nonlinear" value="true"/><float name="int_ior" value="1.7"/>{rho}</bsdf>"#
            ),
            local(50.0, 140.0),
            [0.024783726781606674, 0.09179549664258957, 0.03943765163421631, 0.12516412138938904],
        ),
        (
            format!(
                r#"<bsdf type="roughplastic"><boolean name="nonlinear" value="true"/><float name="alpha" value="0.3"/>
                <string name="distribution" value="ggx"/>{rho}
                <spectrum name="specular_reflectance" value="400:0.5, 700:1.0"/></bsdf>"#
            ),
            local(50.0, 140.0),
            [0.03514032065868378, 0.0923849418759346, 0.053171269595623016, 0.11483839899301529],
        ),
        (
            r#"<bsdf type="roughdielectric"><float name="alpha" value="0.3"/><float name="int_ior" value="1.5"/>
                <spectrum name="specular_transmittance" value="400:0.3, 700:0.9"/></bsdf>"#
                .to_string(),
            local(155.0, 200.0),
            [0.42472004890441895, 0.6620636582374573, 0.8994072079658508, 1.0992754697799683],
        ),
    ];
    let hero =
        HeroWavelengths { wavelengths: [420.0, 515.0, 610.0, 690.0], pdfs: [1.0; 4], secondary_terminated: false };
    for (bsdf, wo, mitsuba) in &cases {
        let (_, spectral, si) = sphere_hit(bsdf);
        let mut resolved = None;
        let material = spectral.scene.material_at(&si, 0.0, &mut resolved);
        let hit = Spectral4::hit_bsdf(&spectral.scene, &si, material, 0.0, &hero);
        let (f, _) = Spectral4::eval_pdf::<GeneralKernel>(material, &hit, local(30.0, 0.0), *wo);
        for (lane, expected) in f.to_array().iter().zip(mitsuba) {
            assert!((f64::from(*lane) / expected - 1.0).abs() < 1e-4, "{bsdf}: {f} vs Mitsuba {mitsuba:?}");
        }
    }
}

/// `moment` and `aov` run per wavelength: `moment` of `path` gives the
/// spectral `path` image bit for bit (the same sampler stream), and its
/// X, Y, Z means are the samples' CIE XYZ (their image in linear sRGB is
/// the RGB image, to f32 rounding: 1e-4 relative); `aov` of `path` and
/// `depth` gives the same image, its nested R, G, B equal to it and its
/// depth the RGB mode's depth.
#[test]
fn moment_and_aov_run_per_wavelength() {
    use penumbra::spectrum::tristimulus::xyz_to_linear_srgb;
    let shape = r#"<shape type="sphere"><bsdf type="roughplastic"><rgb name="diffuse_reflectance" value="0.8, 0.3, 0.1"/></bsdf></shape>"#;
    let light = r#"<rgb name="radiance" value="0.9, 1.0, 0.6"/>"#;
    let scene = |integrator: &str| lit_scene(integrator, "30", light, shape);
    let path = spectral(scene(r#"<integrator type="path"/>"#));
    let (plain, _) = render(&path.scene, &path.integrator, 7, 16);
    let moment = spectral(scene(r#"<integrator type="moment"><integrator type="path" name="a"/></integrator>"#));
    let (film, _) = render(&moment.scene, &moment.integrator, 7, 16);
    assert_eq!(film.image().pixels, plain.image().pixels, "moment's R, G, B are path's");
    let means = film.aov_means();
    let channel = |name: &str| &means.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("{name}")).1;
    let (x, y, z) = (channel("a.X"), channel("a.Y"), channel("a.Z"));
    let mut compared = 0;
    for (i, p) in plain.image().pixels.iter().enumerate() {
        let rgb = xyz_to_linear_srgb([x[i], y[i], z[i]].map(f64::from));
        for c in 0..3 {
            let expected = f64::from(p[c]);
            if expected.abs() > 1e-3 {
                assert!((rgb[c] / expected - 1.0).abs() < 1e-4, "pixel {i}: {rgb:?} vs {p}");
                compared += 1;
            }
        }
    }
    assert!(compared > 300, "{compared}");
    let aov_xml = r#"<integrator type="aov"><string name="aovs" value="dd:depth"/><integrator type="path" name="p"/></integrator>"#;
    let aov = spectral(scene(aov_xml));
    let (film, _) = render(&aov.scene, &aov.integrator, 7, 16);
    assert_eq!(film.image().pixels, plain.image().pixels, "aov's R, G, B are path's");
    let means = film.aov_means();
    let channel = |name: &str| means.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("{name}")).1.clone();
    for (i, p) in plain.image().pixels.iter().enumerate() {
        let nested = [channel("p.R")[i], channel("p.G")[i], channel("p.B")[i]];
        for c in 0..3 {
            assert!((nested[c] - p[c]).abs() <= 1e-6 * p[c].abs().max(1.0), "pixel {i}: {nested:?} vs {p}");
        }
    }
    let rgb_aov = scene(aov_xml);
    let (rgb_film, _) = render(&rgb_aov.scene, &rgb_aov.integrator, 7, 16);
    let rgb_means = rgb_film.aov_means();
    let rgb_depth = &rgb_means.iter().find(|(n, _)| n == "dd.T").unwrap().1;
    assert_eq!(&channel("dd.T"), rgb_depth, "depth does not depend on the mode");
}
