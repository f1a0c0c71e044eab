//! Every shared scene that uses supported features renders without error and
//! without NaN/Inf pixels; unsupported ones fail with a clear error.

mod common;

use common::{load, project_scene, shared_scene};
use penumbra::film::Film;
use penumbra::render::render_pass;

fn renders_finite(path: &std::path::Path, pairs: &[(&str, &str)]) {
    let loaded = load(path, pairs);
    let mut film = Film::new(loaded.scene.camera.width, loaded.scene.camera.height);
    render_pass(&loaded.scene, &loaded.integrator, loaded.sampler, 0, &mut film, 2, Default::default());
    let image = film.image();
    assert!(image.all_finite(), "{}", path.display());
    assert_eq!(film.rejected_samples, 0, "{}: NaN/Inf samples", path.display());
    let mean = image.mean();
    assert!(mean.iter().all(|&m| m > 0.0), "{}: black image {mean:?}", path.display());
}

#[test]
fn shared_scenes_render_finite() {
    for name in ["cornell-box.xml", "cornell-lights.xml", "furnace.xml", "white-sphere.xml", "bunny.xml"] {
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
    let Some(path) = shared_scene("teapot-museum.xml") else { return };
    let err = match penumbra::loader::load_file(&path, &[]) {
        Ok(_) => return, // supported now: covered by the reference tests
        Err(e) => e.to_string(),
    };
    assert!(err.contains("teapot-museum.xml:"), "{err}");
    assert!(err.contains("envmap") || err.contains("phong"), "{err}");
}
