//! Every shared scene that uses supported features renders without error and
//! without NaN/Inf pixels; unsupported ones fail with a clear error.

mod common;

use common::{load, project_scene, shared_scene};
use penumbra::film::Film;
use penumbra::render::render_pass;

fn renders_finite(path: &std::path::Path, pairs: &[(&str, &str)]) {
    let loaded = load(path, pairs);
    let mut film = Film::new(loaded.scene.camera.width(), loaded.scene.camera.height());
    render_pass(&loaded.scene, &loaded.integrator, loaded.sampler, 0, &mut film, 2, Default::default());
    let image = film.image();
    assert!(image.all_finite(), "{}", path.display());
    assert_eq!(film.rejected_samples, 0, "{}: NaN/Inf samples", path.display());
    let mean = image.mean();
    assert!(mean.iter().all(|&m| m > 0.0), "{}: black image {mean:?}", path.display());
}

#[test]
fn shared_scenes_render_finite() {
    for name in
        ["cornell-box.xml", "cornell-lights.xml", "furnace.xml", "white-sphere.xml", "bunny.xml", "teapot-museum.xml"]
    {
        let Some(path) = shared_scene(name) else { return };
        renders_finite(&path, &[]);
    }
}

#[test]
fn project_cornell_box_renders_finite() {
    renders_finite(&project_scene("cornell-box.xml"), &[("res", "64")]);
}

#[test]
fn reproducible_for_any_thread_count() {
    let loaded = load(&project_scene("cornell-box.xml"), &[("res", "48")]);
    let render_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| penumbra::render::render(&loaded.scene, &loaded.integrator, 7, 4).0)
    };
    let one = render_with(1);
    let two = render_with(2);
    assert_eq!(one.pixels, two.pixels, "images differ between 1 and 2 threads");
    let other_seed = penumbra::render::render(&loaded.scene, &loaded.integrator, 8, 4).0;
    assert_ne!(one.pixels, other_seed.pixels, "the seed must matter");
}

/// A scene with a feature penumbra does not have yet fails with an error
/// naming the file, the line and the plugin, never a panic.
#[test]
fn unsupported_features_fail_clearly() {
    let dir = std::env::temp_dir().join(format!("penumbra-unsupported-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("unsupported.xml");
    std::fs::write(
        &path,
        "<scene version=\"3.0.0\">\n  <shape type=\"sphere\">\n    <bsdf type=\"measured\"/>\n  </shape>\n</scene>\n",
    )
    .unwrap();
    let err = match penumbra::loader::load_file(&path, &[]) {
        Ok(_) => panic!("measured is not supported"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("unsupported.xml:3"), "{err}");
    assert!(err.contains("measured") && err.contains("supported: diffuse, phong, plastic, roughplastic"), "{err}");
}

/// A scene of a floor and a rectangle light above it, with `light_bsdf` and
/// `floor_bsdf` inserted into the two shapes (empty: no BSDF).
fn floor_and_light(light_bsdf: &str, floor_bsdf: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="4"/></integrator>
    {sensor}
    <shape type="rectangle">
        <transform name="to_world"><scale value="2"/></transform>
        {floor_bsdf}
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.8"/><rotate x="1" angle="180"/><translate z="0.5"/></transform>
        {light_bsdf}
        <emitter type="area"><rgb name="radiance" value="4"/></emitter>
    </shape>
</scene>"#,
        sensor = common::sensor_xml("90", r#"origin="0, 0, 0.45" target="0, 0, 0" up="0, 1, 0""#, "4", 16, 16)
    )
}

fn render_text(text: &str) -> Vec<penumbra::math::Rgb> {
    let loaded =
        penumbra::loader::load_str(text, std::path::Path::new("defaults.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    let (film, _) = penumbra::render::render(&loaded.scene, &loaded.integrator, 3, 4);
    film.image().pixels
}

/// Mitsuba's `Shape` constructor (src/render/shape.cpp; checked in 3.9.1 with
/// `mi.load_dict`): a shape without a BSDF gets `diffuse` with reflectance
/// 0.5, or 0 when it carries an emitter (issue 23).
#[test]
fn default_bsdfs_are_mitsubas() {
    let diffuse = |r: &str| format!(r#"<bsdf type="diffuse"><rgb name="reflectance" value="{r}"/></bsdf>"#);
    let implicit = render_text(&floor_and_light("", ""));
    let explicit = render_text(&floor_and_light(&diffuse("0"), &diffuse("0.5")));
    assert_eq!(implicit, explicit, "the implicit BSDFs are not black (light) and 0.5 (floor)");
    let grey_light = render_text(&floor_and_light(&diffuse("0.5"), &diffuse("0.5")));
    assert_ne!(implicit, grey_light, "the light's BSDF must matter at max_depth 4");
}

/// Mitsuba 3.9.1's `perspective` without `<film>` or `<sampler>` (checked with
/// `mi.load_dict`): an `hdrfilm` of 768 × 576 and an `independent` sampler
/// with 4 samples and seed 0.
#[test]
fn default_film_and_sampler_are_mitsubas() {
    let text = r#"<scene version="3.0.0"><sensor type="perspective"/><emitter type="constant"/></scene>"#;
    let loaded =
        penumbra::loader::load_str(text, std::path::Path::new("defaults.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((loaded.scene.camera.width(), loaded.scene.camera.height()), (768, 576));
    assert_eq!((loaded.sampler, loaded.spp, loaded.seed), (penumbra::sampling::SamplerKind::Independent, 4, 0));
}
