//! Textures, environment maps and uvs against Mitsuba 3.9.1, point by point,
//! and the loader's errors for bad image files.
//!
//! `tests/data/mitsuba-probes.txt` holds Mitsuba's own answers
//! (`compare/probe_textures.py`): bitmap lookups for every filter and wrap
//! mode, 8- and 16-bit sRGB decoding, `raw`, `to_uv`; the checkerboard;
//! envmap radiance along 150 directions (identity, rotated and scaled, and
//! museum.exr); the uvs of rays hitting a sphere (plain, and with a rotated
//! `to_world`), a disk, a rectangle, a cube and an OBJ quad (with and
//! without `flip_tex_coords`). Each object is rebuilt from the same XML by
//! penumbra's loader and must give the same numbers.

mod common;

use std::path::PathBuf;

use penumbra::loader::{load_str, LoadedScene};
use penumbra::math::{Ray, Rgb, Vec2, Vec3};

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests").join("data")
}

fn load_xml(body: &str) -> LoadedScene {
    let text = format!(r#"<scene version="3.0.0">{body}</scene>"#);
    load_str(&text, &data_dir().join("probe.xml"), &[]).unwrap_or_else(|e| panic!("{e}\n{body}"))
}

fn numbers(rest: &str) -> Vec<f64> {
    rest.split_whitespace().map(|x| x.parse().unwrap()).collect()
}

fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() <= tolerance * (1.0 + b.abs())
}

#[test]
fn textures_envmaps_and_uvs_match_mitsuba_point_by_point() {
    let needs_shared = common::shared_dir().is_none();
    let text = std::fs::read_to_string(data_dir().join("mitsuba-probes.txt")).unwrap();
    let mut scene: Option<LoadedScene> = None;
    let mut xml = String::new();
    let (mut checked, mut objects, mut skipped) = (0usize, 0usize, 0usize);
    for line in text.lines() {
        let Some((kind, rest)) = line.split_once(' ') else { continue };
        match kind {
            "#" => {}
            "object" => {
                xml = rest.to_string();
                if needs_shared && xml.contains("shared/") {
                    scene = None;
                    skipped += 1;
                    continue;
                }
                scene = Some(load_xml(rest));
                objects += 1;
            }
            "eval" => {
                let Some(s) = &scene else { continue };
                let v = numbers(rest);
                let got = s.scene.textures[0].eval(Vec2::new(v[0] as f32, v[1] as f32));
                for c in 0..3 {
                    assert!(
                        close(got[c] as f64, v[2 + c], 2e-6),
                        "{xml}\nuv ({}, {}): penumbra {got}, Mitsuba {:?}",
                        v[0],
                        v[1],
                        &v[2..]
                    );
                }
                checked += 1;
            }
            "env" => {
                let Some(s) = &scene else { continue };
                let v = numbers(rest);
                let d = Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32);
                let got = s.scene.environment_radiance(d);
                for c in 0..3 {
                    assert!(
                        close(got[c] as f64, v[3 + c], 2e-5),
                        "{xml}\nd {d}: penumbra {got}, Mitsuba {:?}",
                        &v[3..]
                    );
                }
                checked += 1;
            }
            "hit" => {
                let Some(s) = &scene else { continue };
                let v = numbers(rest);
                let o = Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32);
                let d = Vec3::new(v[3] as f32, v[4] as f32, v[5] as f32);
                let si = s.scene.intersect(&Ray::new(o, d)).unwrap_or_else(|| panic!("{xml}: ray {o} {d} misses"));
                let uv = s.scene.uv(&si);
                // u is periodic for the sphere (φ/2π) and v for the disk.
                let periodic = |a: f64, b: f64| {
                    let x = (a - b).rem_euclid(1.0);
                    x.min(1.0 - x)
                };
                let (du, dv) = if xml.contains("\"disk\"") {
                    ((uv.x as f64 - v[6]).abs(), periodic(uv.y as f64, v[7]))
                } else if xml.contains("\"sphere\"") {
                    (periodic(uv.x as f64, v[6]), (uv.y as f64 - v[7]).abs())
                } else {
                    ((uv.x as f64 - v[6]).abs(), (uv.y as f64 - v[7]).abs())
                };
                assert!(du < 2e-5 && dv < 2e-5, "{xml}\nray {o} {d}: penumbra uv {uv}, Mitsuba ({}, {})", v[6], v[7]);
                checked += 1;
            }
            other => panic!("unknown record '{other}'"),
        }
    }
    eprintln!("{checked} Mitsuba values checked on {objects} objects ({skipped} skipped: ../shared missing)");
    assert!(checked > 500 || needs_shared, "only {checked} values checked");
}

/// Writes `bytes` to a fresh file in a temporary folder and loads a scene
/// whose diffuse reflectance is a bitmap of that file (or, with `envmap`,
/// an envmap of it); returns the loader's error message.
fn load_error(name: &str, bytes: Option<&[u8]>, envmap: bool) -> String {
    let dir = std::env::temp_dir().join(format!("penumbra-bad-textures-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    if let Some(bytes) = bytes {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let body = if envmap {
        format!(r#"<emitter type="envmap"><string name="filename" value="{name}"/></emitter>"#)
    } else {
        format!(
            r#"<shape type="sphere"><bsdf type="diffuse">
                 <texture type="bitmap" name="reflectance"><string name="filename" value="{name}"/></texture>
               </bsdf></shape>"#
        )
    };
    let text = format!("<scene version=\"3.0.0\">\n{body}\n</scene>");
    match load_str(&text, &dir.join("bad.xml"), &[]) {
        Ok(_) => panic!("{name}: loading must fail"),
        Err(e) => {
            eprintln!("{e}");
            e.to_string()
        }
    }
}

/// A PNG of `width` × `height` with a valid signature and header CRC but no
/// image data (enough for the header to be read).
fn png_header(width: u32, height: u32) -> Vec<u8> {
    fn crc32(data: &[u8]) -> u32 {
        let mut crc = 0xffff_ffffu32;
        for &b in data {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = if crc & 1 != 0 { (crc >> 1) ^ 0xedb8_8320 } else { crc >> 1 };
            }
        }
        !crc
    }
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = b"IHDR".to_vec();
    chunk.extend_from_slice(&width.to_be_bytes());
    chunk.extend_from_slice(&height.to_be_bytes());
    chunk.extend_from_slice(&[8, 2, 0, 0, 0]);
    out.extend_from_slice(&13u32.to_be_bytes());
    out.extend_from_slice(&chunk);
    out.extend_from_slice(&crc32(&chunk).to_be_bytes());
    out
}

#[test]
fn bad_texture_files_give_clear_errors() {
    // Missing file: names the file, the element and the line.
    let e = load_error("missing.png", None, false);
    assert!(e.contains("bad.xml:3") && e.contains("missing.png") && e.contains("not found"), "{e}");
    assert!(e.contains("<texture type=\"bitmap\">"), "{e}");
    // Unsupported format (a BMP header).
    let e = load_error("image.bmp", Some(b"BM\x3a\x00\x00\x00\x00\x00\x00\x00\x36\x00"), false);
    assert!(e.contains("bad.xml:3") && e.contains("image.bmp") && e.contains("unsupported image format"), "{e}");
    assert!(e.contains("PNG") && e.contains("OpenEXR"), "{e}");
    // Empty file.
    let e = load_error("empty.png", Some(b""), false);
    assert!(e.contains("empty.png") && e.contains("empty"), "{e}");
    // Zero size (a PNG header declaring 0 × 4 pixels).
    let e = load_error("zero.png", Some(&png_header(0, 4)), false);
    assert!(e.contains("zero.png") && e.contains("bad.xml:3"), "{e}");
    assert!(e.contains("zero size (0×4 pixels)"), "{e}");
    // Truncated PNG (valid header, no data).
    let e = load_error("truncated.png", Some(&png_header(4, 4)), false);
    assert!(e.contains("truncated.png") && e.contains("cannot decode"), "{e}");
    // The same for environment maps, plus Mitsuba's minimum size.
    let e = load_error("missing.exr", None, true);
    assert!(e.contains("bad.xml:2") && e.contains("missing.exr") && e.contains("<emitter type=\"envmap\">"), "{e}");
    let e = load_error("tiny.exr", Some(&std::fs::read(tiny_exr()).unwrap()), true);
    assert!(e.contains("at least 2×3"), "{e}");
}

/// A 2 × 2 EXR (too small for an envmap).
fn tiny_exr() -> PathBuf {
    let path = std::env::temp_dir().join(format!("penumbra-tiny-{}.exr", std::process::id()));
    let image = penumbra::film::RgbImage { width: 2, height: 2, pixels: vec![Rgb::ONE; 4] };
    penumbra::film::write_exr(&path, &image, &[]).unwrap();
    path
}

#[test]
fn bad_texture_parameters_give_clear_errors() {
    let dir = data_dir();
    let load =
        |body: &str| match load_str(&format!("<scene version=\"3.0.0\">\n{body}\n</scene>"), &dir.join("x.xml"), &[]) {
            Ok(_) => panic!("must fail: {body}"),
            Err(e) => e.to_string(),
        };
    let e = load(
        r#"<shape type="sphere"><bsdf type="diffuse"><texture type="bitmap" name="reflectance">
           <string name="filename" value="envmap-7x5.exr"/><string name="filter_type" value="cubic"/></texture></bsdf></shape>"#,
    );
    assert!(e.contains("filter_type") && e.contains("bilinear, nearest"), "{e}");
    let e =
        load(r#"<shape type="sphere"><bsdf type="diffuse"><texture type="marble" name="reflectance"/></bsdf></shape>"#);
    assert!(e.contains("unsupported texture type") && e.contains("bitmap, checkerboard"), "{e}");
    let e = load(
        r#"<emitter type="envmap"><string name="filename" value="envmap-7x5.exr"/><transform name="to_world"><scale value="2"/></transform></emitter>"#,
    );
    assert!(e.contains("to_world") && e.contains("rotation"), "{e}");
    let e = load(
        r#"<bsdf type="diffuse" id="b"/><shape type="sphere"><bsdf type="diffuse"><ref name="reflectance" id="b"/></bsdf></shape>"#,
    );
    assert!(e.contains("'reflectance' must be") && e.contains("<texture>"), "{e}");
}

#[test]
fn textures_by_reference_and_nested_in_twosided() {
    let loaded = load_xml(
        r#"<texture type="checkerboard" id="checks"><rgb name="color0" value="0.8"/><rgb name="color1" value="0.1"/></texture>
           <shape type="rectangle"><bsdf type="twosided"><bsdf type="phong">
             <ref name="diffuse_reflectance" id="checks"/><float name="specular_reflectance" value="0.1"/>
           </bsdf></bsdf></shape>
           <shape type="rectangle"><transform name="to_world"><translate z="-3"/></transform>
             <bsdf type="diffuse"><ref name="reflectance" id="checks"/></bsdf></shape>"#,
    );
    let scene = &loaded.scene;
    assert_eq!(scene.textures.len(), 1, "a referenced texture is built once");
    // Radiosity gives each patch one reflectance: the texture's mean, said once per material.
    let warnings = penumbra::radiosity::texture_warnings(scene);
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].contains("material 0 is textured") && warnings[0].contains("mean reflectance"), "{warnings:?}");
    assert_eq!(scene.material_textures.len(), scene.materials.len());
    // Hit the first rectangle at x = y = −0.5 (uv (0.25, 0.25): color0) and
    // x = 0.5, y = −0.5 (uv (0.75, 0.25): color1).
    for (x, expect) in [(-0.5f32, 0.8f32), (0.5, 0.1)] {
        let si = scene.intersect(&Ray::new(Vec3::new(x, -0.5, 1.0), -Vec3::Z)).unwrap();
        let m = *scene.material_at(&si, 0.0, &mut None);
        assert!(m.two_sided);
        assert!((m.bsdf.diffuse_reflectance() - Rgb::splat(expect)).abs().max_element() < 1e-6, "{x}");
        assert!((m.ambient - Rgb::splat(expect)).abs().max_element() < 1e-6, "ambient follows the diffuse texture");
    }
}

#[test]
fn scenes_without_textures_carry_no_texture_tables() {
    let loaded = load_xml(r#"<shape type="sphere"><bsdf type="diffuse"/></shape>"#);
    assert!(loaded.scene.material_textures.is_empty() && loaded.scene.textures.is_empty());
    assert!(penumbra::radiosity::texture_warnings(&loaded.scene).is_empty());
}

/// `mesh_attribute` through the loader (scenes/meshes/attribute-grid.ply, a
/// 5×5 grid over [−1, 1]²): each mesh keeps only the attributes its
/// textures read; a vertex colour is the file's value at the vertex; a face
/// colour (scaled) is the same anywhere on a triangle; a scene without the
/// texture keeps none.
#[test]
fn mesh_attributes_through_the_loader() {
    let grid = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes/attribute-grid.ply");
    let shape = |name: &str, scale: f32| {
        format!(
            r#"<shape type="ply"><string name="filename" value="{}"/><bsdf type="diffuse">
            <texture type="mesh_attribute" name="reflectance"><string name="name" value="{name}"/>
            <float name="scale" value="{scale}"/></texture></bsdf></shape>"#,
            grid.display()
        )
    };
    let loaded = load_xml(&format!("{}{}", shape("vertex_color", 1.0), shape("face_color", 0.5)));
    let scene = &loaded.scene;
    let kept = |s: usize| match &scene.shapes[s].geometry {
        penumbra::geometry::ShapeGeometry::Mesh(m) => m.attributes.iter().map(|(_, a)| a.name.clone()).collect(),
        _ => Vec::new(),
    };
    assert_eq!(kept(0), ["vertex_color"]);
    assert_eq!(kept(1), ["face_color"]);
    let reflectance = |x: f32, y: f32| -> Vec<Rgb> {
        let ray = Ray::new(Vec3::new(x, y, 5.0) - loaded.world_offset.as_vec3(), Vec3::NEG_Z);
        let hit = scene.intersect(&ray).unwrap();
        // Both shapes are the same grid: the hit is on either; look up both materials there.
        (0..2)
            .map(|m| {
                let si = penumbra::geometry::SurfaceInteraction { shape: m, ..hit };
                scene.material_at(&si, 0.5, &mut None).bsdf.diffuse_reflectance()
            })
            .collect()
    };
    // Vertex 12 (the centre, (0, 0)): the file's red green blue there.
    let text = std::fs::read_to_string(&grid).unwrap();
    let rows: Vec<&str> = text.lines().skip_while(|l| *l != "end_header").skip(1).collect();
    let centre: Vec<f32> = rows[12].split_whitespace().skip(3).map(|v| v.parse().unwrap()).collect();
    let at_centre = reflectance(1e-4, 5e-5)[0];
    assert!((at_centre - Rgb::new(centre[0], centre[1], centre[2])).abs().max_element() < 1e-3, "{at_centre}");
    // Two points inside one triangle (the first of the cell [0, 0.5]²):
    // the same face colour, half the file's.
    let (a, b) = (reflectance(0.3, 0.1)[1], reflectance(0.4, 0.2)[1]);
    assert_eq!(a, b);
    let face = |f: usize| -> Rgb {
        let v: Vec<f32> = rows[25 + f].split_whitespace().skip(4).take(3).map(|v| v.parse().unwrap()).collect();
        Rgb::new(v[0], v[1], v[2]) * 0.5
    };
    assert!((0..32).any(|f| face(f) == a), "{a} is no face's colour × 0.5");

    let plain = load_xml(&format!(r#"<shape type="ply"><string name="filename" value="{}"/></shape>"#, grid.display()));
    assert!(matches!(&plain.scene.shapes[0].geometry,
        penumbra::geometry::ShapeGeometry::Mesh(m) if m.attributes.is_empty()));
}
