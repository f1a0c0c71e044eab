//! The `opengl` integrator (the OpenGL local lighting model) and the path
//! tracer's ambient approximation.

mod common;

use common::{project_scene, render_scene};
use penumbra::integrator::{gl_light_model, GlMaterial, Integrator, OpenGlIntegrator, Shading};
use penumbra::light::{GlLight, GlPosition, GlSpot};
use penumbra::loader::load_str;
use penumbra::math::{Rgb, Vec3};
use penumbra::render::render;

fn material() -> GlMaterial {
    GlMaterial {
        emission: Rgb::ZERO,
        ambient: Rgb::new(0.1, 0.2, 0.3),
        diffuse: Rgb::new(0.5, 0.25, 0.125),
        specular: Rgb::ZERO,
        shininess: 0.0,
    }
}

fn point_light(position: Vec3) -> GlLight {
    GlLight {
        position: GlPosition::Point(position),
        ambient: Rgb::ZERO,
        diffuse: Rgb::splat(2.0),
        specular: Rgb::splat(2.0),
        attenuation: [0.0, 0.0, 1.0],
        spot: GlSpot::None,
    }
}

fn close(a: Rgb, b: Rgb) {
    assert!((a - b).abs().max_element() <= 1e-6 * b.abs().max_element().max(1.0), "{a} vs {b}");
}

const P: Vec3 = Vec3::ZERO;
const N: Vec3 = Vec3::Z;
const V: Vec3 = Vec3::Z;

#[test]
fn emission_and_global_ambient() {
    let mut m = material();
    m.emission = Rgb::new(1.0, 2.0, 3.0);
    let c = gl_light_model(P, N, V, &m, &[], Rgb::splat(0.5), |_, _, _| true);
    close(c, Rgb::new(1.0, 2.0, 3.0) + Rgb::new(0.05, 0.1, 0.15));
}

#[test]
fn diffuse_and_each_attenuation_coefficient() {
    // Light at distance 2, 60° off the normal: l·n = 0.5.
    let at = Vec3::new(3f32.sqrt(), 0.0, 1.0);
    for (k, expected_att) in
        [([1.0, 0.0, 0.0], 1.0), ([0.0, 1.0, 0.0], 0.5), ([0.0, 0.0, 1.0], 0.25), ([1.0, 2.0, 3.0], 1.0 / 17.0)]
    {
        let mut light = point_light(at);
        light.attenuation = k;
        let c = gl_light_model(P, N, V, &material(), &[light], Rgb::ZERO, |_, _, _| true);
        close(c, Rgb::new(0.5, 0.25, 0.125) * (2.0 * 0.5 * expected_att));
    }
    // Directional lights are not attenuated.
    let mut light = point_light(Vec3::ZERO);
    light.position = GlPosition::Direction(at.normalize());
    light.attenuation = [0.0, 0.0, 7.0];
    close(gl_light_model(P, N, V, &material(), &[light], Rgb::ZERO, |_, _, _| true), Rgb::new(0.5, 0.25, 0.125));
}

#[test]
fn light_ambient_and_specular_with_shininess() {
    let mut light = point_light(Vec3::new(0.0, 0.0, 1.0));
    light.ambient = Rgb::splat(0.4);
    let mut m = material();
    m.specular = Rgb::splat(0.3);
    m.shininess = 8.0;
    // Eye at 45° in the xz-plane: h = normalize(l + v), h·n = cos 22.5°.
    let v = Vec3::new(1.0, 0.0, 1.0).normalize();
    let c = gl_light_model(P, N, v, &m, &[light], Rgb::ZERO, |_, _, _| true);
    let h_n = (22.5f32).to_radians().cos();
    let expected = Rgb::splat(0.4) * m.ambient + Rgb::splat(2.0) * m.diffuse + Rgb::splat(2.0 * 0.3 * h_n.powf(8.0));
    close(c, expected);
    // A light below the surface gives only its ambient term.
    let below = GlLight { position: GlPosition::Point(Vec3::new(0.0, 0.0, -1.0)), ..light };
    close(gl_light_model(P, N, v, &m, &[below], Rgb::ZERO, |_, _, _| true), Rgb::splat(0.4) * m.ambient);
}

#[test]
fn spot_cutoff_and_exponent() {
    let axis = Vec3::new(0.0, 0.0, -1.0);
    let mut light = point_light(Vec3::new(0.0, 0.0, 1.0));
    light.spot = GlSpot::Cone { axis, cos_cutoff: (30f32).to_radians().cos(), exponent: 4.0 };
    // On the axis: spot = 1.
    close(gl_light_model(P, N, V, &material(), &[light], Rgb::ZERO, |_, _, _| true), Rgb::new(1.0, 0.5, 0.25));
    // 20° off axis (inside): spot = cos^4 20°; a point at x = tan 20° sees l at 20°.
    let p = Vec3::new((20f32).to_radians().tan(), 0.0, 0.0);
    let d2 = 1.0 + p.x * p.x;
    let cos20 = (20f32).to_radians().cos();
    let c = gl_light_model(p, N, V, &material(), &[light], Rgb::ZERO, |_, _, _| true);
    close(c, Rgb::new(0.5, 0.25, 0.125) * (2.0 * cos20 / d2 * cos20.powf(4.0)));
    // 40° off axis (outside the 30° cutoff): nothing, not even ambient.
    light.ambient = Rgb::ONE;
    let p = Vec3::new((40f32).to_radians().tan(), 0.0, 0.0);
    close(gl_light_model(p, N, V, &material(), &[light], Rgb::ZERO, |_, _, _| true), Rgb::ZERO);
}

fn one_light_box_text() -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="$integrator">$params</integrator>
    {sensor}
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8, 0.7, 0.6"/></bsdf>
    <emitter type="point">
        <point name="position" x="0.3" y="0.6" z="0.4"/>
        <rgb name="intensity" value="1.5, 1.2, 1.0"/>
    </emitter>
    <shape type="rectangle"><transform name="to_world"><matrix value="1 0 0 0  0 0 1 -1  0 -1 0 0  0 0 0 1"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><matrix value="1 0 0 0  0 0 -1 1  0 1 0 0  0 0 0 1"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><matrix value="1 0 0 0  0 1 0 0  0 0 1 -1  0 0 0 1"/></transform><ref id="white"/></shape>
    <shape type="cube">
        <transform name="to_world"><scale value="0.3"/><rotate y="1" angle="20"/><translate x="-0.2" y="-0.7"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="sphere"><point name="center" x="0.4" y="-0.6" z="0.2"/><float name="radius" value="0.3"/><ref id="white"/></shape>
</scene>"#,
        sensor = common::sensor_xml("40", r#"origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0""#, "4", 48, 48)
    )
}

fn one_light_box(integrator: &str, params: &str) -> penumbra::loader::LoadedScene {
    let text = one_light_box_text().replace("$integrator", integrator).replace("$params", params);
    load_str(&text, std::path::Path::new("one-light-box.xml"), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// With physical settings (attenuation (0,0,1), no ambient, no specular,
/// shadows on, a point light, Lambert) the OpenGL model is the direct
/// integrator: the same image, pixel by pixel (same camera samples).
#[test]
fn opengl_equals_direct_under_physical_settings() {
    let gl = one_light_box("opengl", r#"<boolean name="shadows" value="true"/>"#);
    let direct = one_light_box("direct", "");
    let (a, _) = render(&gl.scene, &gl.integrator, 3, 4);
    let (b, _) = render(&direct.scene, &direct.integrator, 3, 4);
    let (a, b) = (a.image(), b.image());
    let mut lit = 0;
    for (x, y) in a.pixels.iter().zip(&b.pixels) {
        assert!((*x - *y).abs().max_element() <= 1e-5 * y.max_element().max(1e-3), "{x} vs {y}");
        lit += (y.max_element() > 0.0) as usize;
    }
    assert!(lit > a.pixels.len() / 2, "the scene must actually be lit");
    // Without shadows the OpenGL image is brighter where the cube shadows the floor.
    let unshadowed = one_light_box("opengl", "");
    let (c, _) = render(&unshadowed.scene, &unshadowed.integrator, 3, 4);
    assert!(c.image().mean()[0] > a.mean()[0]);
}

/// Two-sided lighting: a surface seen and lit from behind is black unless
/// `two_sided`, which lights it with the flipped normal.
#[test]
fn two_sided_lights_back_faces() {
    let text = |two_sided: bool| {
        format!(
            r#"<scene version="3.0.0">
            <integrator type="opengl"><boolean name="two_sided" value="{two_sided}"/></integrator>
            <sensor type="perspective"><float name="fov" value="20"/>
                <transform name="to_world"><lookat origin="0, 0, -3" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
            <emitter type="point"><point name="position" x="0" y="0" z="-1"/></emitter>
            <shape type="rectangle"><bsdf type="diffuse"><float name="reflectance" value="0.5"/></bsdf></shape>
        </scene>"#
        )
    };
    let image = |two_sided| {
        let l = load_str(&text(two_sided), std::path::Path::new("two-sided.xml"), &[]).unwrap();
        render(&l.scene, &l.integrator, 0, 1).0.image()
    };
    assert_eq!(image(false).mean(), [0.0; 3]);
    let lit = image(true).get(4, 4);
    // Near the center: l·n ≈ 1, distance ≈ 1 (the pixel is 1% off axis),
    // diffuse_m = 0.5/π, I = 1.
    assert!((lit.x - 0.5 / std::f32::consts::PI).abs() < 1e-2 * lit.x, "{lit}");
}

/// Shading modes on a coarse tessellated sphere.
#[test]
fn flat_gouraud_and_phong_shading() {
    // An octahedron-like coarse sphere (12 × 6 grid) written as OBJ with normals.
    let dir = std::env::temp_dir().join(format!("penumbra-shading-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (nu, nv) = (12, 6);
    let mut obj = String::new();
    for j in 0..=nv {
        for i in 0..nu {
            let (t, p) =
                (std::f32::consts::PI * j as f32 / nv as f32, 2.0 * std::f32::consts::PI * i as f32 / nu as f32);
            let (x, y, z) = (t.sin() * p.cos(), t.cos(), t.sin() * p.sin());
            obj += &format!("v {x} {y} {z}\nvn {x} {y} {z}\n");
        }
    }
    for j in 0..nv {
        for i in 0..nu {
            let a = j * nu + i + 1;
            let b = j * nu + (i + 1) % nu + 1;
            let (c, d) = (a + nu, b + nu);
            obj += &format!("f {a}//{a} {b}//{b} {c}//{c}\nf {b}//{b} {d}//{d} {c}//{c}\n");
        }
    }
    std::fs::write(dir.join("sphere.obj"), obj).unwrap();
    let scene_text = |shading: &str| {
        format!(
            r#"<scene version="3.0.0">
            <integrator type="opengl"><string name="shading" value="{shading}"/></integrator>
            <sensor type="perspective"><float name="fov" value="30"/>
                <transform name="to_world"><lookat origin="0, 0.5, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/></film></sensor>
            <emitter type="point"><point name="position" x="2" y="3" z="3"/><float name="intensity" value="10"/></emitter>
            <shape type="obj"><string name="filename" value="sphere.obj"/><bsdf type="phong"/></shape>
        </scene>"#
        )
    };
    let load =
        |shading: &str| load_str(&scene_text(shading), &dir.join("s.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    let flat = load("flat");
    let gouraud = load("gouraud");
    let phong = load("phong");
    let Integrator::OpenGl(gl_flat) = flat.integrator else { panic!() };
    let Integrator::OpenGl(gl_gouraud) = gouraud.integrator else { panic!() };
    let Integrator::OpenGl(gl_phong) = phong.integrator else { panic!() };
    assert_eq!(
        (gl_flat.settings.shading, gl_gouraud.settings.shading, gl_phong.settings.shading),
        (Shading::Flat, Shading::Gouraud, Shading::Phong)
    );
    let scene = &flat.scene;
    let mesh = match &scene.shapes[0].geometry {
        penumbra::geometry::ShapeGeometry::Mesh(m) => m,
        _ => panic!("the sphere is a mesh"),
    };
    let eye = scene.camera.as_perspective().expect("a perspective camera").origin;
    let material = GlMaterial::from_material(&scene.materials[scene.shapes[0].material as usize]);
    let mut rays = 0;
    let mut checked = 0;
    for tri in 0..mesh.triangles.len() {
        let [p0, p1, p2] = mesh.vertices(tri);
        let mut colors = Vec::new();
        for b in [[0.6f32, 0.2, 0.2], [0.2, 0.6, 0.2], [0.25, 0.25, 0.5]] {
            let target = p0 * b[0] + p1 * b[1] + p2 * b[2];
            let ray = penumbra::math::Ray::new(eye, (target - eye).normalize());
            let Some(si) = scene.intersect(&ray) else { continue };
            if si.triangle as usize != tri || si.n.dot(si.wi) <= 0.0 {
                continue;
            }
            let f = gl_flat.shade_hit(scene, &si, eye, &mut rays);
            let g = gl_gouraud.shade_hit(scene, &si, eye, &mut rays);
            let p = gl_phong.shade_hit(scene, &si, eye, &mut rays);
            // Gouraud: the barycentric blend of the vertex colors.
            let [i0, i1, i2] = mesh.triangles[tri].map(|v| v as usize);
            let normals = mesh.normals.as_ref().unwrap();
            let at = |q: Vec3, n: Vec3| gl_gouraud.shade_point(scene, q, n, eye, &material, &mut 0);
            let (b1, b2) = (si.barycentric.x, si.barycentric.y);
            let blend = at(p0, normals[i0]) * (1.0 - b1 - b2) + at(p1, normals[i1]) * b1 + at(p2, normals[i2]) * b2;
            close(g, blend);
            // Phong: the model evaluated at the hit with the interpolated normal.
            close(p, at(si.p, si.shading.n));
            colors.push(f);
            checked += 1;
        }
        // Flat: one color per triangle.
        for c in &colors {
            close(*c, colors[0]);
        }
    }
    assert!(checked > 30, "checked {checked} hits");
}

/// The ambient approximation: with `ambient` 0 the path tracer is unchanged;
/// with `auto` at max_depth 2 the Cornell box is closer to the (unlimited
/// depth) Mitsuba reference than without.
#[test]
fn ambient_approximation_lowers_truncation_error() {
    let scene = project_scene("cornell-box.xml");
    let text = std::fs::read_to_string(&scene).unwrap();
    let with = |ambient: &str| {
        text.replace(
            r#"<integer name="max_depth" value="$max_depth"/>"#,
            &format!(r#"<integer name="max_depth" value="$max_depth"/>{ambient}"#),
        )
    };
    let render_text = |xml: String| {
        let l = load_str(&xml, &scene, &common::defines(&[("max_depth", "2"), ("res", "64"), ("spp", "16")])).unwrap();
        render(&l.scene, &l.integrator, 5, 16).0.image()
    };
    let plain = render_text(with(""));
    let zero = render_text(with(r#"<float name="ambient" value="0"/>"#));
    assert_eq!(plain, zero, "ambient = 0 must not change the image");
    let auto = render_text(with(r#"<string name="ambient" value="auto"/>"#));
    // Reference at 256² → compare at 64² by averaging 4×4 blocks.
    let reference = penumbra::film::read_exr(
        &std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reference/cornell-box-unlimited.exr"),
    )
    .unwrap();
    let mut small = penumbra::film::RgbImage::new(64, 64);
    for y in 0..64 {
        for x in 0..64 {
            let mut s = Rgb::ZERO;
            for dy in 0..4 {
                for dx in 0..4 {
                    s += reference.get(4 * x + dx, 4 * y + dy);
                }
            }
            small.pixels[(y * 64 + x) as usize] = s / 16.0;
        }
    }
    let e_plain = penumbra::stats::compare::metrics(&plain, &small).unwrap().rel_mse;
    let e_auto = penumbra::stats::compare::metrics(&auto, &small).unwrap().rel_mse;
    eprintln!("max_depth 2: relMSE without ambient {e_plain:.4e}, with ambient=auto {e_auto:.4e}");
    assert!(e_auto < 0.5 * e_plain, "{e_auto} vs {e_plain}");
}

#[test]
fn cornell_scenes_render_with_opengl() {
    let (loaded, film) = render_scene(&project_scene("cornell-box.xml"), &[("res", "32"), ("spp", "1")]);
    assert!(film.image().all_finite());
    let _ = loaded;
    let l = common::load(&project_scene("cornell-box.xml"), &[("res", "32")]);
    let gl = Integrator::OpenGl(OpenGlIntegrator::default().prepare(&l.scene, &l.gl_lights));
    let (f, _) = render(&l.scene, &gl, 0, 1);
    let image = f.image();
    assert!(image.all_finite() && image.mean()[0] > 0.0);
}
