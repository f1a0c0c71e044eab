//! Spectra in RGB mode against Mitsuba 3.9.1: every record of
//! tests/data/mitsuba-spectra.txt (written by `python3 -m
//! compare.probe_spectra`; see its docstring) is a `<spectrum>` element, the
//! role it was read in (a `diffuse` reflectance, an `area` radiance, a
//! `conductor` eta) and the RGB Mitsuba's scalar_rgb variant made of it
//! (read back with `mi.traverse`). penumbra parses the same element through
//! its loader, reads it in the same role and must give the same RGB within
//! 1e-5 relative (the conversion is the same sum in double precision, stored
//! as f32: the differences are f32 rounding).
//!
//! Blackbody records hold a scalar_spectral render instead (Mitsuba's RGB
//! variants cannot evaluate a blackbody): a constant emitter's image,
//! averaged over its pixels, and the standard error of that mean.

mod common;

use std::path::{Path, PathBuf};

use penumbra::loader::xml::parse_str;
use penumbra::math::Rgb;
use penumbra::properties::Props;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// Reads the `<spectrum>` element `element` in `role` as penumbra's plugins
/// do (a diffuse BSDF's reflectance, an area emitter's radiance, an
/// unbounded value), resolving files against tests/data.
fn penumbra_rgb(role: &str, element: &str) -> Rgb {
    let (tag, name) = match role {
        "reflectance" => ("bsdf", "reflectance"),
        "emission" => ("emitter", "radiance"),
        "unbounded" => ("bsdf", "eta"),
        other => panic!("unknown role {other}"),
    };
    let text = format!("<scene version=\"3.0.0\"><{tag} type=\"probe\">{element}</{tag}></scene>");
    let tree = parse_str(&text, &data_dir().join("probe.xml"), &[]).unwrap_or_else(|e| panic!("{element}: {e}"));
    let props = Props::new(&tree.root.children[0].object);
    let rgb = match role {
        "reflectance" => props.color_opt(name),
        "emission" => props.emission(name, Rgb::ZERO).map(Some),
        _ => props.unbounded_color_opt(name),
    };
    let rgb = rgb.unwrap_or_else(|e| panic!("{element}: {e}")).expect("given");
    props.finish().unwrap();
    rgb
}

struct Record {
    role: String,
    element: String,
    /// The answer's numbers (`rgb`: 3; `spectral`: mean and standard error).
    kind: String,
    numbers: Vec<f64>,
}

fn records() -> Vec<Record> {
    let text = std::fs::read_to_string(data_dir().join("mitsuba-spectra.txt")).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    lines
        .chunks(2)
        .map(|pair| {
            let (head, answer) = (pair[0], pair[1]);
            let rest = head.strip_prefix("spectrum ").expect("a spectrum line");
            let (role, element) = rest.split_once(' ').unwrap();
            let mut fields = answer.split_whitespace();
            let kind = fields.next().unwrap().to_string();
            let numbers = fields.map(|x| x.parse().unwrap()).collect();
            Record { role: role.to_string(), element: element.to_string(), kind, numbers }
        })
        .collect()
}

#[test]
fn spectra_convert_to_mitsubas_rgb() {
    let records = records();
    let exact: Vec<&Record> = records.iter().filter(|r| r.kind == "rgb").collect();
    assert!(exact.len() >= 20, "expected at least 20 Mitsuba answers, found {}", exact.len());
    let mut worst = 0.0f64;
    for r in exact {
        let ours = penumbra_rgb(&r.role, &r.element).to_array();
        for (c, (&o, &m)) in ours.iter().zip(&r.numbers).enumerate() {
            let err = (f64::from(o) - m).abs() / m.abs().max(1e-6);
            worst = worst.max(err);
            assert!(err <= 1e-5, "{} {} channel {c}: penumbra {o}, Mitsuba {m}", r.role, r.element);
        }
    }
    eprintln!("worst relative difference from Mitsuba: {worst:.2e}");
}

#[test]
fn uniform_spectra_are_exactly_their_constant() {
    for v in ["0.5", "0.123456", "1", "0"] {
        let element = format!("<spectrum name=\"reflectance\" value=\"{v}\"/>");
        let c: f32 = v.parse().unwrap();
        assert_eq!(penumbra_rgb("reflectance", &element), Rgb::splat(c));
        let eta = format!("<spectrum name=\"eta\" value=\"{v}\"/>");
        assert_eq!(penumbra_rgb("unbounded", &eta), Rgb::splat(c));
    }
}

/// A blackbody emission against Mitsuba's spectral render of it: within 5
/// standard errors of the render's mean (false-failure rate below 1e-6 per
/// channel for a normal mean), plus 1e-4 relative for the quadrature
/// (trapezoid rule on 1000 wavelengths against the exact integral the
/// spectral render estimates).
#[test]
fn blackbody_matches_mitsubas_spectral_render() {
    let records = records();
    let spectral: Vec<&Record> = records.iter().filter(|r| r.kind == "spectral").collect();
    assert_eq!(spectral.len(), 2);
    for r in spectral {
        let ours = penumbra_rgb(&r.role, &r.element).to_array();
        for (c, &o) in ours.iter().enumerate() {
            let (mean, stderr) = (r.numbers[c], r.numbers[3 + c]);
            let diff = (f64::from(o) - mean).abs();
            eprintln!("{} channel {c}: penumbra {o}, Mitsuba {mean} ± {stderr}", r.element);
            assert!(diff <= 5.0 * stderr + 1e-4 * mean, "{} channel {c}: {o} vs {mean} ± {stderr}", r.element);
        }
    }
}

/// `<spectrum type="d65">` as an emitter's radiance: Mitsuba 3.9.1
/// (scalar_rgb, `mi.traverse` of an `area` emitter) expands it into a
/// uniform spectrum of value `scale` (10, and 1 without `scale`) or, with a
/// `color`, into the colour times `scale` ((0.6, 1.2, 2.4)); not the
/// equal-energy colour of `<spectrum value="10"/>`.
#[test]
fn d65_emission_is_mitsubas_rgb_expansion() {
    let scaled = r#"<spectrum name="radiance" type="d65"><float name="scale" value="10"/></spectrum>"#;
    assert_eq!(penumbra_rgb("emission", scaled), Rgb::splat(10.0));
    assert_eq!(penumbra_rgb("emission", r#"<spectrum name="radiance" type="d65"/>"#), Rgb::ONE);
    let colored = r#"<spectrum name="radiance" type="d65"><rgb name="color" value="0.2, 0.4, 0.8"/>
        <float name="scale" value="3"/></spectrum>"#;
    let c = penumbra_rgb("emission", colored);
    assert!((c - Rgb::new(0.6, 1.2, 2.4)).abs().max_element() < 1e-6, "{c:?}");
}

#[test]
fn spectrum_file_errors_name_the_file_and_line() {
    let dir = std::env::temp_dir().join(format!("penumbra-spd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("bad.spd"), "# wavelength value\n400 0.5\n500 oops\n").unwrap();
    let text = "<scene version=\"3.0.0\">\n<bsdf type=\"diffuse\">\n\
                <spectrum name=\"reflectance\" filename=\"bad.spd\"/></bsdf></scene>";
    let err = parse_str(text, &dir.join("scene.xml"), &[]).unwrap_err().to_string();
    assert!(err.contains(&format!("{}:3", Path::new(&dir).join("bad.spd").display())), "{err}");
    assert!(err.contains("'500 oops'") && err.contains("scene.xml:3"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A `conductor`'s `eta` and `k` given as spectra (the gallery's
/// bsdf_blendbsdf.xml gold) go through the plugin as unbounded values:
/// Mitsuba 3.9.1 (scalar_rgb, `mi.traverse` of the loaded conductor) gives
/// eta = (0.0452341, 0.585709, 1.33692), k = (3.38869, 2.34904, 1.87516).
/// (Read as reflectances they would be clamped to [0, 1]: k would be 1.)
#[test]
fn conductor_spectra_are_unbounded_as_in_mitsuba() {
    let xml = r#"<scene version="3.0.0"><shape type="sphere"><bsdf type="conductor">
        <spectrum name="eta" value="300:1.8, 400:1.65, 500:0.9, 600:0.2, 700:0.16, 800:0.18"/>
        <spectrum name="k" value="300:1.92, 400:1.95, 500:1.95, 600:2.97, 700:3.8, 800:5.12"/>
        </bsdf></shape></scene>"#;
    let loaded = penumbra::loader::load_str(xml, Path::new("gold.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    let penumbra::bsdf::Bsdf::Conductor(c) = loaded.scene.materials[0].bsdf else { panic!("not a conductor") };
    let close = |a: Rgb, b: [f32; 3]| (a - Rgb::from(b)).abs().max_element() <= 1e-5 * a.max_element();
    assert!(close(c.eta, [0.0452341, 0.585709, 1.33692]), "eta {}", c.eta);
    assert!(close(c.k, [3.38869, 2.34904, 1.87516]), "k {}", c.k);
}

// ---------------------------------------------------------------------------
// The spectral scenes of issue 20 in RGB mode (their spectral-mode tests come
// with `--mode spectral`): scenes/cornell-box-narrowband.xml and
// scenes/metamerism.xml (written by `python3 -m compare.metamerism`).

/// The gallery's meshes (`-D meshes=`), or None with a note when ../shared is missing.
fn gallery_meshes() -> Option<String> {
    match common::shared_dir() {
        Some(shared) => Some(shared.join("mitsuba-gallery/common/meshes").display().to_string()),
        None => {
            eprintln!("note: ../shared is missing; skipping the test that needs the gallery's meshes");
            None
        }
    }
}

/// Renders a project scene at `spp` and seed 1.
fn render_project(name: &str, pairs: &[(&str, &str)], spp: u32) -> penumbra::film::RgbImage {
    let loaded = common::load(&common::project_scene(name), pairs);
    penumbra::render::render(&loaded.scene, &loaded.integrator, 1, spp).0.image()
}

#[test]
fn narrowband_cornell_box_renders_in_rgb_mode() {
    let Some(meshes) = gallery_meshes() else { return };
    let image = render_project("cornell-box-narrowband.xml", &[("meshes", &meshes)], 4);
    assert_eq!((image.width, image.height), (96, 96));
    assert!(image.all_finite());
    let mean = image.mean();
    // RGB mode multiplies by the band's RGB, (0.397, 0.081, 0) × 80: no blue
    // anywhere, red well above green.
    eprintln!("cornell-box-narrowband, RGB mode, 4 spp: mean {mean:?}");
    assert!(mean[0] > 2.0 * mean[1] && mean[1] > 0.0 && mean[2] == 0.0, "{mean:?}");
}

/// The narrow-band Cornell box in RGB mode against Mitsuba 3.9.1's
/// `llvm_ad_rgb` reference of it (reference/cornell-box-narrowband-rgb,
/// 16384 spp): 8×8-pixel block means (144 blocks; the blue channel is 0 on
/// both sides and compared exactly), max |z| below Šidák's critical value
/// for a false-failure rate of 1e-3, var(z) in [0.6, 1.4], whole-image
/// |z| < 4.5, as tests/reference.rs checks its scenes. Calibration
/// (`cargo test --profile ci --test spectra -- --ignored calibrate_narrowband
/// --nocapture`, seeds 1–20 at 128 spp, 2026-12-18): max |z| 2.02–3.86
/// (critical 4.72), var(z) 0.655–1.137, image |z| ≤ 2.28, 0 / 20 failures.
/// (Red and green have nearly the same z everywhere: the light has one
/// colour, so the two channels are one estimate scaled.)
fn narrowband_rgb_check(seed: u64) -> Option<(f64, f64, f64, [f64; 3])> {
    use penumbra::stats::compare::{block_z_test, image_z, sidak_z, Estimate, Reference};
    let meshes = gallery_meshes()?;
    let mut loaded = common::load(&common::project_scene("cornell-box-narrowband.xml"), &[("meshes", &meshes)]);
    // Path reuse off: the expected var(z) sums per-pixel variances, which
    // needs independent pixels (as in tests/reference.rs).
    if let penumbra::integrator::Integrator::Path(path) = &mut loaded.integrator {
        path.reuse = 1;
    }
    let (film, _) = penumbra::render::render(&loaded.scene, &loaded.integrator, seed, 128);
    let (mean, variance) = (film.image(), film.variance_image());
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reference/cornell-box-narrowband-rgb.exr");
    let reference = Reference::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let ours = Estimate { mean: &mean, variance: &variance, spp: 128.0 };
    let blocks = block_z_test(ours, reference.estimate(), 8).unwrap();
    let critical = sidak_z(1e-3, blocks.tests);
    let z_variance = blocks.z_variance / blocks.z_variance_expected;
    Some((blocks.max_abs_z, critical, z_variance, image_z(ours, reference.estimate()).unwrap()))
}

#[test]
fn narrowband_cornell_box_rgb_matches_mitsubas_rgb_variant() {
    let Some((max_abs_z, critical, z_variance, image)) = narrowband_rgb_check(1) else { return };
    eprintln!("max |z| {max_abs_z:.2} (critical {critical:.2}), var(z) {z_variance:.3}, image z {image:?}");
    assert!(max_abs_z < critical, "a block differs from Mitsuba's RGB render: |z| = {max_abs_z}");
    assert!((0.6..=1.4).contains(&z_variance), "var(z) = {z_variance}");
    assert!(image.iter().all(|z| z.abs() < 4.5), "whole-image bias: {image:?}");
}

#[test]
#[ignore]
fn calibrate_narrowband() {
    for seed in 1..=20 {
        let Some((max_abs_z, critical, z_variance, image)) = narrowband_rgb_check(seed) else { return };
        eprintln!(
            "seed {seed}: max |z| {max_abs_z:.2} (critical {critical:.2}), var(z) {z_variance:.3}, image z {image:.2?}"
        );
    }
}

/// The metamerism scene's two reflectance elements, as the file gives them.
fn metamerism_reflectances() -> Vec<String> {
    let text = std::fs::read_to_string(common::project_scene("metamerism.xml")).unwrap();
    let elements: Vec<String> = text
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("<spectrum name=\"reflectance\""))
        .map(str::to_string)
        .collect();
    assert_eq!(elements.len(), 2, "patch A and patch B");
    elements
}

/// penumbra's RGB of patch A (flat grey 0.5) and patch B (A plus a metameric
/// black) is the same within 1e-6, and Mitsuba 3.9.1's (`spectrum_list_to_srgb`,
/// reflectance with D65, as compare/metamerism.py prints it and the scene's
/// comment records: 0.499492, 0.499436, 0.499401 for both) within 1e-5.
#[test]
fn metamerism_patches_have_the_same_rgb() {
    let [a, b]: [Rgb; 2] = metamerism_reflectances()
        .iter()
        .map(|e| penumbra_rgb("reflectance", e))
        .collect::<Vec<_>>()
        .try_into()
        .unwrap();
    eprintln!("patch A {a}, patch B {b}");
    assert!((a - b).abs().max_element() <= 1e-6, "A {a} vs B {b}");
    let mitsuba = Rgb::new(0.499492, 0.499436, 0.499401);
    for c in [a, b] {
        assert!((c - mitsuba).abs().max_element() <= 1e-5, "{c} vs Mitsuba {mitsuba}");
    }
    // B really is another spectrum (its values span 0.086 to 0.938).
    assert_ne!(metamerism_reflectances()[0], metamerism_reflectances()[1]);
}

/// In RGB mode the two patches render the same colour under both lights:
/// the light is directional and the patches are coplanar and placed
/// symmetrically about x = 0, so every interior pixel of A equals its mirror
/// pixel of B up to the 1e-7 difference of their RGB (asserted within 1e-5
/// relative). The pixels inside a patch see one constant radiance, so there
/// is no noise to allow for.
#[test]
fn metamerism_patches_render_the_same_in_rgb_mode() {
    for light in ["d65", "lines"] {
        let image = render_project("metamerism.xml", &[("light", light)], 4);
        assert_eq!((image.width, image.height), (128, 64));
        assert!(image.all_finite());
        let (mut compared, mut worst) = (0, 0.0f32);
        // patch A covers columns 6..=59 and rows 5..=58; B is its mirror image
        for y in 8..56 {
            for x in 9..57 {
                let (pa, pb) = (image.get(x, y), image.get(image.width - 1 - x, y));
                assert!(pa.max_element() > 0.1, "{light}: pixel ({x}, {y}) of patch A is dark: {pa}");
                let relative = (pa - pb).abs().max_element() / pa.max_element();
                assert!(relative <= 1e-5, "{light}: ({x}, {y}) A {pa} vs B {pb}");
                worst = worst.max(relative);
                compared += 1;
            }
        }
        eprintln!("{light}: {compared} pixel pairs, worst relative difference {worst:.2e}, A {}", image.get(30, 32));
        // The background is black.
        assert_eq!(image.get(0, 0), Rgb::ZERO);
        assert_eq!(image.get(64, 32), Rgb::ZERO);
    }
}
