//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use penumbra::film::Film;
use penumbra::loader::{load_file, LoadedScene};
use penumbra::render::render;

/// `../shared` beside the checkout, if present (developers and CI have it; a
/// user's clone does not, and tests that need it skip with a note).
pub fn shared_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared");
    dir.join("scenes").is_dir().then_some(dir)
}

/// A shared scene's path, or None (with a note on stderr) when ../shared is missing.
pub fn shared_scene(name: &str) -> Option<PathBuf> {
    match shared_dir() {
        Some(d) => Some(d.join("scenes").join(name)),
        None => {
            eprintln!("note: ../shared is missing; skipping the test that needs {name}");
            None
        }
    }
}

/// A scene of the project's own `scenes/` folder.
pub fn project_scene(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)
}

/// `-D` overrides from pairs.
pub fn defines(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

/// Loads a scene, panicking with the loader's message on error.
pub fn load(path: &std::path::Path, pairs: &[(&str, &str)]) -> LoadedScene {
    load_file(path, &defines(pairs)).unwrap_or_else(|e| panic!("{e}"))
}

/// Loads and renders at the scene's spp and seed.
pub fn render_scene(path: &std::path::Path, pairs: &[(&str, &str)]) -> (LoadedScene, Film) {
    let loaded = load(path, pairs);
    let (film, _) = render(&loaded.scene, &loaded.integrator, loaded.seed, loaded.spp);
    (loaded, film)
}

/// The `<sensor>` block of the small test scenes: a `perspective` camera with
/// `fov` degrees looking as `lookat` says (`origin="…" target="…" up="…"`),
/// an `independent` sampler of `spp` samples (a number or `$name`) and a
/// `width` × `height` film.
pub fn sensor_xml(fov: &str, lookat: &str, spp: &str, width: u32, height: u32) -> String {
    format!(
        r#"<sensor type="perspective">
        <float name="fov" value="{fov}"/>
        <transform name="to_world"><lookat {lookat}/></transform>
        <sampler type="independent"><integer name="sample_count" value="{spp}"/></sampler>
        <film type="hdrfilm"><integer name="width" value="{width}"/><integer name="height" value="{height}"/></film>
    </sensor>"#
    )
}
