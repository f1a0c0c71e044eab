//! Objects declared at scene level with an `id` and used through `<ref>`,
//! wherever Mitsuba 3.9.1 allows it: samplers and films in the sensor, area
//! emitters in shapes, BSDFs in shapes and in `twosided`, textures in BSDFs.
//! A referenced object is built once and behaves as if it were nested where
//! the `<ref>` is: each case renders bit for bit as its nested twin.
//! (Errors: tests/bad_input, `ref*` and `area_emitter*`.)

use std::path::Path;

use penumbra::loader::{load_str, LoadedScene};
use penumbra::render::render;

/// A scene with `body` (and a camera unless `body` has one).
fn load(body: &str) -> LoadedScene {
    let sensor = r#"<sensor type="perspective"><float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="3"/></sampler>
        <film type="hdrfilm"><integer name="width" value="12"/><integer name="height" value="10"/></film></sensor>"#;
    let sensor = if body.contains("<sensor") { "" } else { sensor };
    let xml = format!(r#"<scene version="3.0.0">{sensor}{body}</scene>"#);
    load_str(&xml, Path::new("references-test.xml"), &[]).unwrap_or_else(|e| panic!("{e}\n{xml}"))
}

/// The image's bits at 3 spp, seed 5.
fn image_bits(loaded: &LoadedScene) -> Vec<[u32; 3]> {
    let (film, _) = render(&loaded.scene, &loaded.integrator, 5, 3);
    film.image().pixels.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
}

/// Both scenes load, and render the same image bit for bit.
fn same_render(referenced: &str, nested: &str) {
    let (a, b) = (load(referenced), load(nested));
    assert!(a.warnings.iter().all(|w| !w.to_string().contains("never referenced")), "{:?}", a.warnings);
    assert_eq!(image_bits(&a), image_bits(&b), "{referenced}\nvs\n{nested}");
}

const LIGHT: &str =
    r#"<emitter type="point"><point name="position" x="1" y="2" z="3"/><float name="intensity" value="9"/></emitter>"#;

/// `<sensor>` using the scene-level sampler `s` and film `f` (declared after it).
const SENSOR_WITH_REFS: &str = r#"<sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform>
    <ref id="s"/><ref name="film" id="f"/></sensor>"#;

#[test]
fn a_scene_level_sampler_and_film_are_used_where_referenced() {
    let body = format!(
        r#"{SENSOR_WITH_REFS}
        <sampler type="independent" id="s"><integer name="sample_count" value="7"/><integer name="seed" value="4"/></sampler>
        <film type="hdrfilm" id="f"><integer name="width" value="9"/><integer name="height" value="5"/></film>
        {LIGHT}<shape type="sphere"/>"#
    );
    let loaded = load(&body);
    assert_eq!((loaded.spp, loaded.seed), (7, 4));
    assert_eq!((loaded.scene.camera.width(), loaded.scene.camera.height()), (9, 5));
    assert!(loaded.warnings.iter().all(|w| !w.to_string().contains("never referenced")), "{:?}", loaded.warnings);
}

#[test]
fn an_unreferenced_sampler_or_film_is_ignored_with_a_warning() {
    let loaded = load(&format!(
        r#"<sampler type="independent" id="s"><integer name="sample_count" value="7"/></sampler>
        <film type="hdrfilm"><integer name="width" value="9"/></film><rfilter type="box"/>{LIGHT}<shape type="sphere"/>"#
    ));
    assert_eq!((loaded.spp, loaded.scene.camera.width()), (3, 12), "the sensor's own sampler and film");
    let ignored: Vec<String> =
        loaded.warnings.iter().map(|w| w.to_string()).filter(|w| w.contains("never referenced")).collect();
    assert_eq!(ignored.len(), 3, "{ignored:?}");
    assert!(ignored[0].contains("references-test.xml:") && ignored[0].contains("<sampler"), "{ignored:?}");
    // Mitsuba instantiates it all the same, so its parameters are checked.
    let xml = r#"<scene version="3.0.0"><sampler type="independent" id="s"><integer name="sample_countt" value="7"/></sampler></scene>"#;
    let error = load_str(xml, Path::new("t.xml"), &[]).err().expect("a misspelled parameter is an error");
    assert!(error.to_string().contains("unknown parameter 'sample_countt'"), "{error}");
}

#[test]
fn an_area_emitter_referenced_from_a_shape_is_that_shapes_light() {
    let shape = |emitter: &str| {
        format!(
            r#"<shape type="rectangle"><transform name="to_world"><translate z="-1"/></transform><bsdf type="diffuse"/></shape>
            <shape type="sphere"><transform name="to_world"><scale value="0.3"/></transform>{emitter}</shape>"#
        )
    };
    let area = r#"<emitter type="area" id="bulb"><rgb name="radiance" value="2, 3, 4"/></emitter>"#;
    let referenced = format!("{area}{}", shape(r#"<ref id="bulb"/>"#));
    let after = format!("{}{area}", shape(r#"<ref name="light" id="bulb"/>"#));
    let nested = shape(&area.replace(r#" id="bulb""#, ""));
    for scene in [&referenced, &after] {
        let loaded = load(scene);
        assert_eq!(loaded.scene.emitters.len(), 1, "built once, for the shape");
        same_render(scene, &nested);
    }
}

#[test]
fn bsdfs_and_textures_referenced_with_or_without_a_name() {
    let texture = r#"<texture type="checkerboard" id="check"><rgb name="color0" value="0.1"/><rgb name="color1" value="0.7"/></texture>"#;
    let textured = r#"<bsdf type="diffuse" id="mat"><ref name="reflectance" id="check"/></bsdf>"#;
    let nested = format!(
        r#"{LIGHT}<shape type="sphere"><bsdf type="twosided"><bsdf type="diffuse">{}</bsdf></bsdf></shape>
        <shape type="rectangle"><bsdf type="diffuse"><rgb name="reflectance" value="0.3"/></bsdf></shape>"#,
        texture.replace(r#" id="check""#, r#" name="reflectance""#)
    );
    let plain = r#"<bsdf type="diffuse" id="gray"><rgb name="reflectance" value="0.3"/></bsdf>"#;
    for (sphere_ref, rectangle_ref) in [
        (r#"<ref id="two"/>"#, r#"<ref id="gray"/>"#),
        (r#"<ref name="bsdf" id="two"/>"#, r#"<ref name="anything" id="gray"/>"#),
    ] {
        let referenced = format!(
            r#"{texture}{textured}<bsdf type="twosided" id="two"><ref id="mat"/></bsdf>{plain}{LIGHT}
            <shape type="sphere">{sphere_ref}</shape><shape type="rectangle">{rectangle_ref}</shape>"#
        );
        let loaded = load(&referenced);
        assert_eq!(loaded.scene.textures.len(), 1);
        same_render(&referenced, &nested);
    }
}

#[test]
fn an_object_referenced_twice_is_built_once() {
    let scene = format!(
        r#"<bsdf type="diffuse" id="m"><rgb name="reflectance" value="0.2"/></bsdf>{LIGHT}
        <shape type="sphere"><ref id="m"/></shape><shape type="rectangle"><ref id="m"/></shape>"#
    );
    let loaded = load(&scene);
    assert_eq!(loaded.scene.materials.len(), 1);
    assert_eq!(loaded.scene.shapes[0].material, loaded.scene.shapes[1].material);
}
