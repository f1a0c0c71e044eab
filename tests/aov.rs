//! The `aov` and `moment` integrators against exact values and Mitsuba
//! 3.9.1.
//!
//! - `aov`: at pixel centres, the channels of the first hit on an analytic
//!   sphere equal the closed forms; over the film, penumbra's pixel means
//!   equal Mitsuba's (reference/aov-shapes.exr, scalar_rgb, 1024 spp, by
//!   compare/aov_reference.py) on pixels away from shape edges, within the
//!   noise of a smooth quantity averaged over a pixel (below); the channel
//!   names are Mitsuba's and the CLI writes them.
//! - `moment`: its R, G, B are the nested integrator's image bit for bit, its
//!   XYZ means match Mitsuba's furnace reference (block z-test) and its
//!   second moments give the sample variance the film measures.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DVec3, UVec2, Vec2};
use penumbra::film::Film;
use penumbra::integrator::{srgb_to_xyz, AovEstimator, Integrator};
use penumbra::loader::LoadedScene;
use penumbra::render::render;
use penumbra::sampling::{IndependentSampler, Sampler};
use penumbra::stats::compare::{block_z_test, sidak_z, Estimate, Reference};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Every channel of an EXR by name, with its size.
fn read_channels(path: &Path) -> (usize, usize, HashMap<String, Vec<f32>>) {
    let image =
        exr::prelude::read_all_flat_layers_from_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let layer = &image.layer_data[0];
    let channels = layer.channel_data.list.iter();
    let channels = channels.map(|c| (c.name.to_string(), c.sample_data.values_as_f32().collect())).collect();
    (layer.size.0, layer.size.1, channels)
}

/// The film's channels: R, G, B and the AOV means, by name.
fn film_channels(film: &Film) -> HashMap<String, Vec<f32>> {
    let image = film.image();
    let mut channels: HashMap<String, Vec<f32>> = film.aov_means().into_iter().collect();
    for (c, name) in ["R", "G", "B"].iter().enumerate() {
        channels.insert(name.to_string(), image.pixels.iter().map(|p| p[c]).collect());
    }
    channels
}

/// The channel names Mitsuba's film had (from the reference's JSON).
fn mitsuba_channels(json: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(json).unwrap();
    let list = &text[text.find("\"channels\"").unwrap()..];
    let list = &list[list.find('[').unwrap() + 1..list.find(']').unwrap()];
    list.split(',').map(|s| s.trim().trim_matches('"').to_string()).collect()
}

const AOV_SCENE: &str = "scenes/aov-shapes.xml";
const AOV_SPP: u32 = 1024;

fn aov_scene() -> LoadedScene {
    penumbra::loader::load_file(&repo(AOV_SCENE), &[]).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn aov_channels_are_named_and_ordered_as_mitsubas_film() {
    let loaded = aov_scene();
    let mut ours = vec!["R".to_string(), "G".into(), "B".into()];
    ours.extend(loaded.integrator.aov_names());
    assert_eq!(ours, mitsuba_channels(&repo("reference/aov-shapes.json")));
}

/// At the centre of every pixel whose ray hits the sphere (radius 1 at
/// (10, 20, 30), world space), the AOVs are the closed forms: depth from
/// the near plane, the world position on the sphere, its outward normal as
/// both normals, Mitsuba's sphere uv (φ/2π, θ/π in the object frame, z up),
/// the albedo, indices.
#[test]
fn aov_at_pixel_centres_is_exact_on_a_sphere() {
    let loaded = aov_scene();
    let names = loaded.integrator.aov_names();
    let channel = |name: &str| names.iter().position(|n| n == name).unwrap();
    let camera = loaded.scene.camera.as_perspective().expect("a perspective camera");
    let eye = loaded.world_offset; // the camera sits at the render-space origin
    let center = DVec3::new(10.0, 20.0, 30.0);
    let mut sampler = IndependentSampler::new(1);
    let mut aovs = vec![0.0f32; names.len()];
    let mut checked = 0;
    for y in 0..camera.height {
        for x in 0..camera.width {
            let ray = camera.generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            sampler.start_sample(UVec2::new(x, y), 0);
            loaded.integrator.sample(&loaded.scene, ray, &mut sampler, &mut 0, &mut aovs);
            if aovs[channel("si.I")] != 1.0 {
                continue;
            }
            // Ray–sphere intersection in f64, world space.
            let d = ray.d.as_dvec3().normalize();
            let oc = eye - center;
            let b = oc.dot(d);
            let t = -b - (b * b - (oc.length_squared() - 1.0)).sqrt();
            let p = eye + d * t;
            let n = (p - center).normalize();
            let depth = t - ray.tmin as f64;
            let phi = n.y.atan2(n.x);
            let u = if phi < 0.0 { phi + std::f64::consts::TAU } else { phi } / std::f64::consts::TAU;
            let v = n.z.clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
            let expected = [
                ("dd.T", depth),
                ("pos.X", p.x),
                ("pos.Y", p.y),
                ("pos.Z", p.z),
                ("gn.X", n.x),
                ("gn.Y", n.y),
                ("gn.Z", n.z),
                ("nn.X", n.x),
                ("nn.Y", n.y),
                ("nn.Z", n.z),
                ("uv.U", u),
                ("uv.V", v),
                ("alb.R", 0.2),
                ("alb.G", 0.4),
                ("alb.B", 0.6),
                ("pi.I", 0.0),
                ("image.A", 1.0),
            ];
            for (name, value) in expected {
                let got = aovs[channel(name)] as f64;
                // f32 rounding of coordinates near 30 (2e-6) and of the hit.
                assert!((got - value).abs() < 2e-5 * value.abs().max(1.0), "pixel ({x}, {y}) {name}: {got} vs {value}");
            }
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} pixels see the sphere");
}

/// Penumbra's pixel means against Mitsuba's on the pixels whose 3×3
/// neighbourhood shows one shape at every pixel (in Mitsuba's `si.I`, whole
/// numbers only): there each AOV is a smooth function of the sample's place
/// in the pixel, and both films hold its mean over n = 1024 uniform
/// positions. A quantity varying by at most Δ across a pixel (Δ: the largest
/// difference to the 8 neighbours' means, an upper bound for a smooth
/// function) has a per-sample standard deviation ≤ Δ/√12 per axis, so the
/// difference of the two means has σ ≤ Δ·√(2/(12·n))·√2 (two axes);
/// allowed: 6σ (Gaussian false-failure rate 2e-9 per pixel, < 1e-4 over
/// the ~17 000 pixel-channels) plus 2e-5 relative for f32 rounding.
/// Integer channels must agree exactly, except `pi.I` on the floor (a
/// `rectangle`, split along the other diagonal than Mitsuba's). R, G, B
/// (noisy radiance) are the nested path image: checked to be `image.R/G/B`.
#[test]
fn aov_matches_mitsuba_away_from_edges() {
    let loaded = aov_scene();
    let (film, _) = render(&loaded.scene, &loaded.integrator, 7, AOV_SPP);
    let ours = film_channels(&film);
    let (w, h, mitsuba) = read_channels(&repo("reference/aov-shapes.exr"));
    assert_eq!((w, h), (film.width as usize, film.height as usize));
    for c in ["R", "G", "B"] {
        assert_eq!(ours[c], ours[&format!("image.{c}")], "{c} is the nested image");
    }
    let shape = &mitsuba["si.I"];
    let at = |x: usize, y: usize| y * w + x;
    let smooth = |x: usize, y: usize| {
        let s = shape[at(x, y)];
        s.fract() == 0.0
            && (y.saturating_sub(1)..(y + 2).min(h))
                .all(|yy| (x.saturating_sub(1)..(x + 2).min(w)).all(|xx| shape[at(xx, yy)] == s))
    };
    let (mut compared, mut worst) = (0usize, (0.0f64, String::new()));
    for (name, theirs) in &mitsuba {
        if ["R", "G", "B"].contains(&name.as_str()) || name.starts_with("image.") {
            continue;
        }
        let mine = &ours[name];
        for y in 0..h {
            for x in 0..w {
                if !smooth(x, y) || (name == "pi.I" && shape[at(x, y)] == 3.0) {
                    continue;
                }
                let value = theirs[at(x, y)] as f64;
                let mut delta = 0.0f64;
                for yy in y.saturating_sub(1)..(y + 2).min(h) {
                    for xx in x.saturating_sub(1)..(x + 2).min(w) {
                        delta = delta.max((theirs[at(xx, yy)] as f64 - value).abs());
                    }
                }
                let sigma = delta * (2.0 * 2.0 / (12.0 * AOV_SPP as f64)).sqrt();
                let allowed = 6.0 * sigma + 2e-5 * value.abs().max(1.0);
                let diff = (mine[at(x, y)] as f64 - value).abs();
                if name.ends_with(".I") {
                    assert_eq!(mine[at(x, y)], theirs[at(x, y)], "{name} at ({x}, {y})");
                }
                assert!(
                    diff <= allowed,
                    "{name} at ({x}, {y}): penumbra {} vs Mitsuba {value} (allowed {allowed})",
                    mine[at(x, y)]
                );
                if diff / allowed > worst.0 {
                    worst = (diff / allowed, format!("{name} ({x}, {y})"));
                }
                compared += 1;
            }
        }
    }
    eprintln!("aov vs Mitsuba: {compared} pixel-channels, worst {:.2} of the allowance at {}", worst.0, worst.1);
    assert!(compared > 15_000, "{compared}");
}

/// The CLI writes R, G, B and the AOV channels, by Mitsuba's names, into the
/// one EXR.
#[test]
fn the_cli_writes_the_aov_channels_into_the_exr() {
    let out = std::env::temp_dir().join(format!("penumbra-aov-{}.exr", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_penumbra"))
        .args(["render", repo(AOV_SCENE).to_str().unwrap(), "-o", out.to_str().unwrap(), "--quiet", "--spp", "4"])
        .status()
        .unwrap();
    assert!(status.success());
    let (_, _, written) = read_channels(&out);
    let _ = std::fs::remove_file(&out);
    let _ = std::fs::remove_file(out.with_extension("png"));
    let mut names: Vec<String> = written.keys().cloned().collect();
    names.sort();
    let mut expected = mitsuba_channels(&repo("reference/aov-shapes.json"));
    expected.sort();
    assert_eq!(names, expected);
    let loaded = aov_scene();
    let (film, _) = render(&loaded.scene, &loaded.integrator, loaded.seed, 4);
    assert_eq!(written, film_channels(&film), "the file holds the film's means");
}

/// A scene file with its `<integrator>…</integrator>` wrapped in an
/// (unnamed: `_arg_0`) `moment`.
fn with_moment(scene: &Path) -> LoadedScene {
    let text = std::fs::read_to_string(scene).unwrap();
    let (start, end) = (text.find("<integrator").unwrap(), text.find("</integrator>").unwrap());
    let end = end + "</integrator>".len();
    let wrapped =
        format!(r#"{}<integrator type="moment">{}</integrator>{}"#, &text[..start], &text[start..end], &text[end..]);
    penumbra::loader::load_str(&wrapped, scene, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The furnace (albedo-0.8 sphere in a uniform white environment) through
/// `moment`: R, G, B are the plain render's bit for bit; the XYZ means match
/// Mitsuba's reference in XYZ (block z-test, 16×16 blocks, Šidák at
/// α = 1e-3, with the variances below); m2 − mean² ≥ 0, and since every
/// sample is grey (R = G = B, so X = 0.950456·R exactly as M's rows sum),
/// n/(n − 1)·(m2 − mean²) of Y is the film's sample variance of R.
#[test]
fn moment_of_the_furnace_matches_mitsuba_and_the_films_variance() {
    let Some(scene) = common::shared_scene("furnace.xml") else { return };
    let spp = 64;
    let loaded = with_moment(&scene);
    let names = loaded.integrator.aov_names();
    assert_eq!(names, ["_arg_0.X", "_arg_0.Y", "_arg_0.Z", "m2__arg_0.X", "m2__arg_0.Y", "m2__arg_0.Z"]);
    let (film, _) = render(&loaded.scene, &loaded.integrator, 3, spp);
    let plain = common::load(&scene, &[]);
    let (plain_film, _) = render(&plain.scene, &plain.integrator, 3, spp);
    assert_eq!(film.pixels, plain_film.pixels, "R, G, B are the nested integrator's image");
    let channels = film_channels(&film);
    let (width, height) = (film.width, film.height);
    let image = |f: &dyn Fn(usize) -> [f32; 3]| penumbra::film::RgbImage {
        width,
        height,
        pixels: (0..film.pixels.len()).map(|i| glam::Vec3::from_array(f(i))).collect(),
    };
    let xyz = ["X", "Y", "Z"];
    let mean = image(&|i| xyz.map(|c| channels[&format!("_arg_0.{c}")][i]));
    let n = spp as f32;
    let variance = image(&|i| {
        xyz.map(|c| {
            let (m, m2) = (channels[&format!("_arg_0.{c}")][i], channels[&format!("m2__arg_0.{c}")][i]);
            (m2 - m * m) * n / (n - 1.0)
        })
    });
    for (i, sample_variance) in film.variance_image().pixels.iter().enumerate() {
        let (m, m2) = (channels["_arg_0.Y"][i], channels["m2__arg_0.Y"][i]);
        assert!(m2 - m * m >= -1e-6 * m2, "pixel {i}: m2 {m2} < mean² {}", m * m);
        let s2 = sample_variance.x;
        assert!((variance.pixels[i].y - s2).abs() <= 1e-3 * s2 + 1e-6, "pixel {i}: {} vs {s2}", variance.pixels[i].y);
    }
    // Mitsuba's reference in XYZ; for grey samples the per-sample variance
    // of X = a·(R, G, B) is (Σ aᵢ)²·Var R (in general (Σ aᵢσᵢ)² bounds it).
    let reference = Reference::load(&repo("reference/furnace.exr")).unwrap();
    let ref_mean = image(&|i| srgb_to_xyz(reference.mean.pixels[i]).to_array());
    let ref_variance = image(&|i| {
        let s = reference.variance.pixels[i].map(f32::sqrt);
        srgb_to_xyz(s).to_array().map(|v| v * v)
    });
    let ours = Estimate { mean: &mean, variance: &variance, spp: spp as f64 };
    let theirs = Estimate { mean: &ref_mean, variance: &ref_variance, spp: reference.spp };
    let blocks = block_z_test(ours, theirs, 16).unwrap();
    let critical = sidak_z(1e-3, blocks.tests);
    eprintln!(
        "moment furnace XYZ: max |z| {:.2} (critical {critical:.2}), var(z) {:.3}",
        blocks.max_abs_z, blocks.z_variance
    );
    assert!(blocks.max_abs_z < critical, "{blocks:?}");
}

#[test]
fn moment_channels_follow_a_nested_aov() {
    let xml = r#"<scene version="3.0.0"><integrator type="moment"><integrator type="aov" name="a">
        <string name="aovs" value="d:depth"/><integrator type="direct" name="img"/></integrator></integrator>
        <emitter type="constant"/><shape type="sphere"/></scene>"#;
    let loaded = penumbra::loader::load_str(xml, Path::new("m.xml"), &[]).unwrap();
    let names = loaded.integrator.aov_names();
    let expected = ["a.img.R", "a.img.G", "a.img.B", "a.img.A", "a.d.T", "a.X", "a.Y", "a.Z"];
    assert_eq!(names[..8], expected);
    assert_eq!(names[8..], expected.map(|n| format!("m2_{n}")));
    assert!(matches!(loaded.integrator, Integrator::Moment(_)));
}

/// Parts and render states keep RGB statistics only: a session of an
/// integrator with AOVs refuses to render a part or resume, naming why.
#[test]
fn aov_integrators_render_whole_images_only() {
    use penumbra::render::session::{RenderSession, SessionOptions};
    let options = SessionOptions { scene_file: repo(AOV_SCENE), samples: Some(0..2), ..Default::default() };
    let error = RenderSession::new(aov_scene(), options).err().expect("a part is refused");
    assert!(error.to_string().contains("'aov' integrator's extra channels are not kept in parts"), "{error}");
    let whole = SessionOptions { scene_file: repo(AOV_SCENE), spp: Some(2), ..Default::default() };
    let session = RenderSession::new(aov_scene(), whole).unwrap();
    let outcome = session.run(None, &(), &std::sync::atomic::AtomicBool::new(false)).unwrap();
    assert_eq!(outcome.film.aovs.names, aov_scene().integrator.aov_names());
}
