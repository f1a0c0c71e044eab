//! Stiff and extreme cases: every case asserts that no NaN/Inf reaches a
//! pixel plus its own identity. All scenes are generated here, so these run
//! without ../shared. Statistical checks state their false-failure rate and
//! use fixed seeds.

mod common;

use std::path::{Path, PathBuf};

use penumbra::film::{Film, PixelStats, RgbImage};
use penumbra::loader::{load_str, LoadedScene};
use penumbra::math::{Ray, Rgb, Vec2, Vec3};
use penumbra::render::{render, render_pass, Control};
use penumbra::sampling::{IndependentSampler, Sampler};
use penumbra::stats::compare::{block_z_test, image_z, sidak_z, Estimate};

fn load(xml: &str) -> LoadedScene {
    load_str(xml, Path::new("stiff.xml"), &[]).unwrap_or_else(|e| panic!("{e}\n{xml}"))
}

fn load_in(dir: &Path, xml: &str) -> LoadedScene {
    load_str(xml, &dir.join("stiff.xml"), &[]).unwrap_or_else(|e| panic!("{e}\n{xml}"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("penumbra-stiff-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn assert_finite(film: &Film, what: &str) {
    assert!(film.image().all_finite(), "{what}: non-finite pixel");
    assert_eq!(film.rejected_samples, 0, "{what}: NaN/Inf samples were produced");
}

fn v(x: Vec3) -> String {
    format!("{:e}, {:e}, {:e}", x.x, x.y, x.z)
}

/// The white sphere of ../shared/scenes/white-sphere.xml, scaled by `s` and
/// moved by `t` (camera included).
fn white_sphere(s: f64, t: Vec3, rho: f64, max_depth: i32, rr_depth: i32, res: u32, spp: u32) -> String {
    let s32 = s as f32;
    let origin = Vec3::new(0.3, -0.2, 0.1) * s32 + t;
    let target = Vec3::new(1.0, 0.5, 0.0) * s32 + t;
    format!(
        r#"<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="{max_depth}"/><integer name="rr_depth" value="{rr_depth}"/></integrator>
        <sensor type="perspective"><float name="fov" value="90"/><float name="near_clip" value="{near:e}"/><float name="far_clip" value="{far:e}"/>
            <transform name="to_world"><lookat origin="{o}" target="{tg}" up="0, 0, 1"/></transform>
            <sampler type="independent"><integer name="sample_count" value="{spp}"/></sampler>
            <film type="hdrfilm"><integer name="width" value="{res}"/><integer name="height" value="{res}"/></film></sensor>
        <shape type="sphere"><point name="center" value="{c}"/><float name="radius" value="{s:e}"/>
            <boolean name="flip_normals" value="true"/>
            <bsdf type="diffuse"><float name="reflectance" value="{rho}"/></bsdf>
            <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
        </scene>"#,
        near = 1e-3 * s,
        far = 1e3 * s,
        o = v(origin),
        tg = v(target),
        c = v(t),
    )
}

/// Case 1 and 2: the white sphere at scales 1e-6 … 1e6 and 1e4 … 1e6 from the
/// origin: every pixel still equals (1 − ρ^D)/(1 − ρ) to 1e-4, every sample
/// exact.
#[test]
fn white_sphere_at_every_scale_and_far_from_the_origin() {
    let cases = [
        (1e-6, Vec3::ZERO),
        (1e-3, Vec3::ZERO),
        (1e3, Vec3::ZERO),
        (1e6, Vec3::ZERO),
        (1.0, Vec3::new(1e4, -2e4, 3e4)),
        (1.0, Vec3::new(1e6, 1e6, -1e6)),
        (1e-3, Vec3::new(1e5, 0.0, 0.0)),
    ];
    let (rho, depth) = (0.9f64, 8);
    let expected = (1.0 - rho.powi(depth)) / (1.0 - rho);
    for (s, t) in cases {
        let loaded = load(&white_sphere(s, t, rho, depth, 1000, 24, 8));
        let (film, _) = render(&loaded.scene, &loaded.integrator, 1, 8);
        assert_finite(&film, "white sphere");
        let worst = film.pixels.iter().map(|p| (p.mean()[0] / expected - 1.0).abs()).fold(0.0, f64::max);
        eprintln!("white sphere scale {s:e} at {t}: max relative error {worst:.2e}");
        assert!(worst < 1e-4, "scale {s:e}, offset {t}: relative error {worst}");
    }
}

/// The Cornell box (the project's scene) scaled by `s` and moved by `t`.
fn cornell(s: f64, t: Vec3, res: u32) -> String {
    let text = std::fs::read_to_string(common::project_scene("cornell-box.xml")).unwrap();
    let origin = Vec3::new(0.0, 0.0, 3.9) * s as f32 + t;
    let text = text
        .replace(
            r#"<lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/>"#,
            &format!(r#"<lookat origin="{}" target="{}" up="0, 1, 0"/>"#, v(origin), v(t)),
        )
        .replace(
            r#"<float name="near_clip" value="0.001"/>"#,
            &format!(r#"<float name="near_clip" value="{:e}"/>"#, 1e-3 * s),
        )
        .replace(
            r#"<float name="far_clip" value="100.0"/>"#,
            &format!(r#"<float name="far_clip" value="{:e}"/>"#, 100.0 * s),
        )
        .replace("$res", &res.to_string());
    // Every shape: append the scale and translation to its to_world.
    let mut out = String::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find("<shape") {
        let (head, tail) = rest.split_at(i);
        out += head;
        let end = tail.find("</transform>").unwrap();
        out += &tail[..end];
        out += &format!(r#"<scale value="{s:e}"/><translate value="{}"/>"#, v(t));
        rest = &tail[end..];
    }
    out + rest
}

/// Case 1 and 2: the Cornell box at scales 1e-6 … 1e6 and 1e4 … 1e6 from the
/// origin matches the unit scene: block z-test (8×8 blocks, Šidák at 1e-3)
/// and whole-image z < 4.5 per channel against an independent unit render.
#[test]
fn cornell_box_at_every_scale_and_far_from_the_origin() {
    let unit = load(&cornell(1.0, Vec3::ZERO, 48));
    let (base, _) = render(&unit.scene, &unit.integrator, 11, 64);
    let (bm, bv) = (base.image(), base.variance_image());
    for (s, t) in [
        (1e-6, Vec3::ZERO),
        (1e-3, Vec3::ZERO),
        (1e3, Vec3::ZERO),
        (1e6, Vec3::ZERO),
        (1.0, Vec3::splat(1e4)),
        (1.0, Vec3::new(-1e6, 1e6, 1e6)),
    ] {
        let loaded = load(&cornell(s, t, 48));
        let (film, _) = render(&loaded.scene, &loaded.integrator, 12, 64);
        assert_finite(&film, "cornell");
        let (m, var) = (film.image(), film.variance_image());
        let a = Estimate { mean: &m, variance: &var, spp: 64.0 };
        let b = Estimate { mean: &bm, variance: &bv, spp: 64.0 };
        let blocks = block_z_test(a, b, 8).unwrap();
        let z = image_z(a, b).unwrap();
        let critical = sidak_z(1e-3, blocks.tests);
        eprintln!(
            "cornell scale {s:e} at {t}: max |z| {:.2} (critical {critical:.2}), image z {z:?}",
            blocks.max_abs_z
        );
        assert!(blocks.max_abs_z < critical, "scale {s:e}, offset {t}: max |z| = {}", blocks.max_abs_z);
        assert!(z.iter().all(|z| z.abs() < 4.5), "scale {s:e}, offset {t}: {z:?}");
    }
}

/// A closed, subdivided icosahedron (outward winding) as OBJ text.
fn icosphere(subdivisions: u32) -> (Vec<Vec3>, Vec<[usize; 3]>) {
    let p = (1.0 + 5f32.sqrt()) / 2.0;
    let mut verts: Vec<Vec3> = [
        (-1.0, p, 0.0),
        (1.0, p, 0.0),
        (-1.0, -p, 0.0),
        (1.0, -p, 0.0),
        (0.0, -1.0, p),
        (0.0, 1.0, p),
        (0.0, -1.0, -p),
        (0.0, 1.0, -p),
        (p, 0.0, -1.0),
        (p, 0.0, 1.0),
        (-p, 0.0, -1.0),
        (-p, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut cache = std::collections::HashMap::new();
        let mut mid = |a: usize, b: usize, verts: &mut Vec<Vec3>| {
            *cache.entry((a.min(b), a.max(b))).or_insert_with(|| {
                verts.push(((verts[a] + verts[b]) * 0.5).normalize());
                verts.len() - 1
            })
        };
        let mut next = Vec::new();
        for [a, b, c] in faces {
            let (ab, bc, ca) = (mid(a, b, &mut verts), mid(b, c, &mut verts), mid(c, a, &mut verts));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    (verts, faces)
}

fn obj_text(verts: &[Vec3], faces: &[[usize; 3]]) -> String {
    let mut s = String::new();
    for p in verts {
        s += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for f in faces {
        s += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    s
}

/// Case 3: watertightness. Rays aimed exactly at every vertex and every edge
/// midpoint of a closed mesh, from inside and from outside, all hit it; an
/// emissive mesh enclosure keeps the white-sphere value (no light leaks
/// out): the image mean equals (1 − ρ^D)/(1 − ρ) within 5 standard errors
/// (false-failure rate 6e-7).
#[test]
fn closed_meshes_are_watertight() {
    let dir = temp_dir("watertight");
    let (verts, faces) = icosphere(3);
    std::fs::write(dir.join("ico.obj"), obj_text(&verts, &faces)).unwrap();
    let xml = |inside: bool, rho: f64| {
        format!(
            r#"<scene version="3.0.0">
            <integrator type="path"><integer name="max_depth" value="6"/><integer name="rr_depth" value="100"/></integrator>
            <sensor type="perspective"><float name="fov" value="90"/>
                <transform name="to_world"><lookat origin="{}" target="0.9, 0.3, 0.2" up="0, 0, 1"/></transform>
                <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/></film></sensor>
            <shape type="obj"><string name="filename" value="ico.obj"/><boolean name="face_normals" value="true"/>
                <boolean name="flip_normals" value="{inside}"/>
                <bsdf type="diffuse"><float name="reflectance" value="{rho}"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
        </scene>"#,
            if inside { "0.1, -0.2, 0.05" } else { "0, 0, 5" }
        )
    };
    let loaded = load_in(&dir, &xml(true, 0.5));
    let scene = &loaded.scene;
    let mut targets: Vec<Vec3> = verts.clone();
    for f in &faces {
        for k in 0..3 {
            targets.push((verts[f[k]] + verts[f[(k + 1) % 3]]) * 0.5);
        }
    }
    let origins = [Vec3::new(0.1, -0.2, 0.05), Vec3::ZERO, Vec3::new(0.0, 0.0, 5.0), Vec3::new(3.0, -4.0, 2.0)];
    let offset = scene.camera.as_perspective().expect("a perspective camera").origin - Vec3::new(0.1, -0.2, 0.05); // render space: camera at 0
    let (mut missed, mut aimed) = (0, 0);
    for o in origins {
        for &t in &targets {
            // From outside, only points where the ray crosses the surface: all
            // faces around the target must face the origin. They tilt from the
            // sphere's normal by at most one edge angle (≈ 8° here), so keep
            // targets seen within 75° of their normal; elsewhere a ray may
            // merely touch a silhouette vertex, which is not a leak.
            if o.length() > 1.0 && t.normalize().dot((o - t).normalize()) < 0.25 {
                continue;
            }
            aimed += 1;
            let (o, t) = (o + offset, t + offset);
            let ray = Ray::new(o, (t - o).normalize());
            missed += scene.intersect(&ray).is_none() as usize;
        }
    }
    assert_eq!(missed, 0, "{missed} of {aimed} rays through vertices and edges leaked");
    assert!(aimed > 2 * targets.len());

    let (film, _) = render(scene, &loaded.integrator, 2, 64);
    assert_finite(&film, "mesh enclosure");
    let n = film.pixels.len() as f64;
    let mean = film.pixels.iter().map(|p| p.mean()[0]).sum::<f64>() / n;
    let se = film.variance_of_pixel_sum()[0].sqrt() / n;
    let expected = (1.0 - 0.5f64.powi(6)) / 0.5;
    eprintln!("mesh enclosure: mean {mean:.5} expected {expected:.5} ± {se:.1e}");
    assert!((mean - expected).abs() < 5.0 * se + 1e-6, "mean {mean}, expected {expected}, se {se}");
}

/// Case 4: a plane under a directional light at 89.9° from its normal, seen
/// at 89.9° too: every plane pixel has the analytic radiance ρ·E·cos θ/π
/// (direct lighting is deterministic here), so no pixel may show acne.
#[test]
fn grazing_light_and_view() {
    let grazing = 89.9f32.to_radians();
    let light = Vec3::new(grazing.sin(), 0.0, -grazing.cos()); // travel direction, 89.9° from −z
    let (rho, e) = (0.6f32, 3.0f32);
    let eye = Vec3::new(-50.0 * grazing.sin(), 0.3, 50.0 * grazing.cos());
    let xml = format!(
        r#"<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="2"/></integrator>
        <sensor type="perspective"><float name="fov" value="0.2"/><float name="near_clip" value="1e-3"/>
            <transform name="to_world"><lookat origin="{}" target="0, 0.3, 0" up="0, 0, 1"/></transform>
            <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/></film></sensor>
        <emitter type="directional"><vector name="direction" value="{}"/><float name="irradiance" value="{e}"/></emitter>
        <shape type="rectangle"><transform name="to_world"><scale value="1000"/></transform>
            <bsdf type="diffuse"><float name="reflectance" value="{rho}"/></bsdf></shape>
        </scene>"#,
        v(eye),
        v(light)
    );
    let loaded = load(&xml);
    let (film, _) = render(&loaded.scene, &loaded.integrator, 0, 4);
    assert_finite(&film, "grazing");
    let expected = rho * e * grazing.cos() / std::f32::consts::PI;
    let cam = &loaded.scene.camera.as_perspective().expect("a perspective camera");
    let mut plane = 0;
    for y in 0..cam.height {
        for x in 0..cam.width {
            let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
            let on_plane = corners.iter().all(|&(dx, dy)| {
                loaded.scene.intersect(&cam.generate_ray(Vec2::new(x as f32 + dx, y as f32 + dy))).is_some()
            });
            if !on_plane {
                continue;
            }
            plane += 1;
            let value = film.pixels[(y * cam.width + x) as usize].value().x;
            assert!(
                (value / expected - 1.0).abs() < 1e-3,
                "pixel ({x}, {y}) {value} vs {expected}: acne or light leak"
            );
        }
    }
    // The plane fills the lower half of the view at least (the horizon is in the middle).
    assert!(plane > film.pixels.len() / 3, "only {plane} plane pixels");
    eprintln!("grazing: {plane} plane pixels, all within 1e-3 of {expected:.4e}");
}

/// Case 5: a Phong sphere in a white furnace, exponents 0 to 1e9. A convex
/// object in uniform light Le shows albedo(ω_i)·Le, which the BSDF computes
/// exactly; the mean over fully covered pixels matches the mean albedo
/// within 5 standard errors (false-failure rate 6e-7 per exponent), and no
/// pixel exceeds kd + ks.
#[test]
fn phong_exponents_up_to_1e9_in_a_furnace() {
    use penumbra::bsdf::BsdfModel;
    for exponent in ["0", "1000", "1e6", "1e9"] {
        let xml = format!(
            r#"<scene version="3.0.0">
            <integrator type="path"/>
            <sensor type="perspective"><float name="fov" value="30"/>
                <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="32"/></film></sensor>
            <emitter type="constant"/>
            <shape type="sphere"><bsdf type="phong"><float name="exponent" value="{exponent}"/>
                <float name="diffuse_reflectance" value="0.3"/><float name="specular_reflectance" value="0.6"/></bsdf></shape>
            </scene>"#
        );
        let loaded = load(&xml);
        let (film, _) = render(&loaded.scene, &loaded.integrator, 4, 64);
        assert_finite(&film, "phong furnace");
        let scene = &loaded.scene;
        let cam = &scene.camera.as_perspective().expect("a perspective camera");
        let (mut sum, mut var, mut albedo_sum, mut n) = (0.0, 0.0, 0.0, 0.0);
        for y in 0..cam.height {
            for x in 0..cam.width {
                let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)];
                if !corners.iter().all(|&(dx, dy)| {
                    scene.intersect(&cam.generate_ray(Vec2::new(x as f32 + dx, y as f32 + dy))).is_some()
                }) {
                    continue;
                }
                let i = (y * cam.width + x) as usize;
                let p = &film.pixels[i];
                assert!(
                    p.value().max_element()
                        <= 0.9 + 1e-3 * 0.9 + 5.0 * (film.sample_variance(i).x / p.count as f32).sqrt()
                );
                let si = scene.intersect(&cam.generate_ray(Vec2::new(x as f32 + 0.5, y as f32 + 0.5))).unwrap();
                let albedo = scene.material_at(&si, 0.0, &mut None).albedo(si.shading.to_local(si.wi));
                sum += p.mean()[1];
                var += film.sample_variance(i).y as f64 / p.count as f64;
                albedo_sum += albedo.y as f64;
                n += 1.0;
            }
        }
        let (mean, expected, se) = (sum / n, albedo_sum / n, var.sqrt() / n);
        eprintln!("phong n = {exponent}: mean {mean:.5}, mean albedo {expected:.5}, se {se:.1e}");
        assert!((mean - expected).abs() < 5.0 * se + 2e-3 * expected, "n = {exponent}: {mean} vs {expected} ± {se}");
    }
}

/// Case 6: enclosures with albedo 0.99 and 0.999 under Russian roulette: the
/// mean converges to Le/(1 − ρ) = 100 and 1000 for rr_depth 1 and 10 alike
/// (5 standard errors, false-failure rate 6e-7 each), and paths terminate.
#[test]
fn high_albedo_enclosures_converge_with_russian_roulette() {
    for rho in [0.99f64, 0.999] {
        for rr_depth in [1, 10] {
            let loaded = load(&white_sphere(1.0, Vec3::ZERO, rho, -1, rr_depth, 8, 32));
            let (film, stats) = render(&loaded.scene, &loaded.integrator, 6, 32);
            assert_finite(&film, "enclosure");
            let n = film.pixels.len() as f64;
            let mean = film.pixels.iter().map(|p| p.mean()[0]).sum::<f64>() / n;
            let se = film.variance_of_pixel_sum()[0].sqrt() / n;
            let expected = 1.0 / (1.0 - rho);
            eprintln!(
                "enclosure ρ {rho}, rr_depth {rr_depth}: mean {mean:.2} (expected {expected}) ± {se:.2}, {:.0} rays per path",
                stats.rays as f64 / stats.paths as f64
            );
            assert!((mean - expected).abs() < 5.0 * se, "ρ {rho}, rr_depth {rr_depth}: {mean} ± {se}");
            assert!(se < 0.1 * expected);
        }
    }
}

/// A diffuse plane (albedo 0.5) at `offset` seen by a camera of 0.01°
/// field of view looking at `offset` from (d, 0, d) away, under `light`
/// (XML) at `offset` + (0, 0, d); `direct` integrator, 16² pixels × 256
/// spp. Over the patch seen, the irradiance varies by < 1e-8 (relative).
fn tiny_light_scene(light: &str, offset: Vec3, d: f32) -> String {
    format!(
        r#"<scene version="3.0.0">
        <integrator type="direct"/>
        <sensor type="perspective"><float name="fov" value="0.01"/>
            <transform name="to_world"><lookat origin="{o}" target="{t}" up="0, 0, 1"/></transform>
            <sampler type="independent"><integer name="sample_count" value="256"/></sampler>
            <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/>
                <rfilter type="box"/></film></sensor>
        {light}
        <shape type="rectangle"><transform name="to_world"><scale value="{plane:e}"/><translate value="{t}"/></transform>
            <bsdf type="diffuse"><float name="reflectance" value="0.5"/></bsdf></shape>
        </scene>"#,
        o = v(offset + Vec3::new(d, 0.0, d)),
        t = v(offset),
        plane = 10.0 * d,
    )
}

/// (mean, standard error) over the pixels of a render of [`tiny_light_scene`]
/// (each pixel the mean of 256 samples: the pixel means are independent and
/// close to normal), relative to `expected`.
fn relative_mean_and_error(xml: &str, expected: f64) -> (f64, f64) {
    let loaded = load(xml);
    let (film, _) = render(&loaded.scene, &loaded.integrator, 11, 256);
    assert_finite(&film, "tiny light");
    let values: Vec<f64> = film.pixels.iter().map(|p| p.mean()[0] / expected).collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let variance = values.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean - 1.0, (variance / n).sqrt())
}

/// The stiff case "tiny bright lights" against exact answers, r/d (or
/// half-side/d) from 1e-1 to 1e-5, at the origin and 1e4 away:
/// - a sphere of radius r and radiance L at distance d above the plane
///   (wholly above its horizon, normal toward its centre) gives
///   E = π L sin²θmax = π L (r/d)² exactly;
/// - a square of half-side h at height d facing the plane gives, at the
///   point below its centre, E = π L F with the form factor (four corner
///   rectangles of sides X = Y = h/d) F = (4/π)·X/√(1+X²)·atan(X/√(1+X²));
/// - a point light of intensity I at height d gives E = I/d².
///
/// L (or I) is chosen so that E = 1, and the pixel is ρE/π. The mean over
/// the 256 pixels must be within 4.5 standard errors plus 5e-7 (f32
/// rounding of the sampled points and pixel sums, measured ≤ 1.4e-7) of
/// the exact value: the false-failure rate is below 7e-6 per case (3e-4 for
/// the 30 cases; fixed seed). The sphere's small-angle approximation this
/// replaced read 2.5e-5 low at r/d = 1e-2 (440 standard errors); Mitsuba
/// 3.9.1 (f32 cos θmax) reads +1.4e-4 there, +0.67 % at 3e-3, +7.3 % at
/// 1e-3 and black from 1e-4 (README, stiff cases).
#[test]
fn tiny_lights_give_exact_irradiance() {
    let pi = std::f64::consts::PI;
    let expected = 0.5 / pi;
    let placements = [(Vec3::ZERO, 1.0f32), (Vec3::new(1e4, 1e4, 1e4), 100.0)];
    for (offset, d) in placements {
        let above = v(offset + Vec3::new(0.0, 0.0, d));
        for q in [1e-1f64, 3e-2, 1e-2, 3e-3, 1e-3, 1e-4, 1e-5] {
            let r = q * d as f64;
            let sphere = format!(
                r#"<shape type="sphere"><point name="center" value="{above}"/><float name="radius" value="{r:e}"/>
                <emitter type="area"><rgb name="radiance" value="{:e}"/></emitter></shape>"#,
                1.0 / (pi * q * q)
            );
            let x = q / (1.0 + q * q).sqrt();
            let form_factor = 4.0 / pi * x * x.atan();
            let square = format!(
                r#"<shape type="rectangle"><transform name="to_world"><scale value="{r:e}"/>
                    <rotate x="1" angle="180"/><translate value="{above}"/></transform>
                <emitter type="area"><rgb name="radiance" value="{:e}"/></emitter></shape>"#,
                1.0 / (pi * form_factor)
            );
            // The square's spherical-rectangle sampler works on f32 corners
            // relative to the shading point: its solid angle is off by
            // about 2e-8/(h/d) (measured +1.7e-5, +1.7e-4, +1.4e-3 at h/d =
            // 1e-3, 1e-4, 1e-5; −1.5e-5, +2.1e-4, −5.5e-4 moved 1e4), a
            // known limit allowed for here, not yet fixed.
            for (name, light, limit) in [("sphere", sphere, 0.0), ("square", square, 3e-8 / q)] {
                let (error, se) = relative_mean_and_error(&tiny_light_scene(&light, offset, d), expected);
                eprintln!("{name} r/d {q:e}, d {d}, offset {offset}: relative error {error:+.2e} ± {se:.1e}");
                assert!(error.abs() < 4.5 * se + 5e-7 + limit, "{name} r/d {q:e} at {offset}: {error:e} ± {se:e}");
            }
        }
        let point = format!(
            r#"<emitter type="point"><point name="position" value="{above}"/><float name="intensity" value="{:e}"/></emitter>"#,
            d * d
        );
        let (error, se) = relative_mean_and_error(&tiny_light_scene(&point, offset, d), expected);
        eprintln!("point, d {d}, offset {offset}: relative error {error:+.2e} ± {se:.1e}");
        assert!(error.abs() < 4.5 * se + 5e-7, "point light at {offset}: {error:e} ± {se:e}");
    }
}

/// For a sphere light's samples from a plane point, a ray along the
/// sampled direction hits the light, and the density the MIS code uses for
/// that BSDF-sampled hit (`Scene::emitter_pdf`) is the sampled one, which
/// is 1/(cone solid angle 4π sin²(θmax/2)), for r/d from 1e-1 to 1e-5.
#[test]
fn tiny_sphere_light_pdf_is_the_mis_pdf_and_normalized() {
    let pi = std::f64::consts::PI;
    for q in [1e-1f64, 1e-2, 1e-3, 1e-4, 1e-5] {
        let light = format!(
            r#"<shape type="sphere"><point name="center" value="0, 0, 1"/><float name="radius" value="{q:e}"/>
            <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>"#
        );
        let loaded = load(&tiny_light_scene(&light, Vec3::ZERO, 1.0));
        let scene = &loaded.scene;
        let cam = loaded.scene.camera.as_perspective().expect("a perspective camera");
        let si = scene.intersect(&cam.generate_ray(Vec2::new(8.0, 8.0))).expect("the plane");
        // In render space (the camera at the origin).
        let penumbra::geometry::ShapeGeometry::Sphere(sphere) = &scene.shapes[0].geometry else { unreachable!() };
        let dist = (sphere.center - si.p).as_dvec3().length();
        let half = (sphere.radius as f64 / dist).asin() / 2.0;
        let solid_angle = 4.0 * pi * half.sin() * half.sin();
        let mut hits = 0;
        let selection = scene.emitter_selection_at(si.p, |_| 1.0);
        for i in 0..256 {
            let u = Vec2::new((i % 16) as f32 / 16.0 + 0.03, (i / 16) as f32 / 16.0 + 0.03);
            let sample = scene.sample_emitter(&si, &selection, u).expect("a light sample").sample;
            assert!(
                (sample.pdf as f64 * solid_angle - 1.0).abs() < 2e-7,
                "r/d {q:e}: ∫pdf dω = {}",
                sample.pdf as f64 * solid_angle
            );
            let Some(hit) = scene.intersect(&si.spawn_ray(sample.wi)).filter(|h| h.shape == 0) else { continue };
            hits += 1;
            let pdf = scene.emitter_pdf(0, si.p, &hit, &selection);
            assert!((pdf / sample.pdf - 1.0).abs() < 1e-6, "r/d {q:e}: MIS pdf {pdf} vs sampled {}", sample.pdf);
        }
        assert!(hits >= 250, "r/d {q:e}: only {hits} of 256 sampled directions hit the light");
    }
}

/// Case 7: a sphere light of constant power shrinking to radius 1e-6 over a
/// diffuse plane: the plane's radiance converges to ρ·I·cos θ/(π d²) (exact
/// for a sphere fully above the horizon), with no Inf; and point lights on a
/// surface or 1e-7 above it give finite images.
#[test]
fn tiny_bright_lights() {
    let (rho, intensity, height) = (0.5f32, 2.0f32, 1.0f32);
    for radius in [0.1f32, 1e-3, 1e-6] {
        let radiance = intensity / (std::f32::consts::PI * radius * radius);
        let xml = format!(
            r#"<scene version="3.0.0">
            <integrator type="path"><integer name="max_depth" value="2"/></integrator>
            <sensor type="perspective"><float name="fov" value="40"/>
                <transform name="to_world"><lookat origin="0, 0, 3" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/></film></sensor>
            <shape type="sphere"><point name="center" value="0, 0, {height}"/><float name="radius" value="{radius:e}"/>
                <bsdf type="diffuse"><float name="reflectance" value="0"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="{radiance:e}"/></emitter></shape>
            <shape type="rectangle"><transform name="to_world"><scale value="10"/></transform>
                <bsdf type="diffuse"><float name="reflectance" value="{rho}"/></bsdf></shape>
            </scene>"#
        );
        let loaded = load(&xml);
        let (film, _) = render(&loaded.scene, &loaded.integrator, 7, 64);
        assert_finite(&film, "tiny light");
        let cam = &loaded.scene.camera.as_perspective().expect("a perspective camera");
        let mut worst = 0.0f32;
        for y in 0..cam.height {
            for x in 0..cam.width {
                // Only pixels that see the plane alone (no part of the light).
                let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)];
                let hits: Vec<_> = corners
                    .iter()
                    .map(|&(dx, dy)| loaded.scene.intersect(&cam.generate_ray(Vec2::new(x as f32 + dx, y as f32 + dy))))
                    .collect();
                if hits.iter().any(|h| h.map(|h| h.shape == 0).unwrap_or(true)) {
                    continue;
                }
                let center = match &loaded.scene.shapes[0].geometry {
                    penumbra::geometry::ShapeGeometry::Sphere(s) => s.center,
                    _ => unreachable!(),
                };
                // The pixel's expected value: the analytic radiance averaged
                // over the very sub-pixel positions the render used (the
                // sampler is deterministic), so only light sampling is noise.
                let mut expected = 0.0f64;
                let mut sampler = IndependentSampler::new(7);
                for k in 0..64 {
                    sampler.start_sample(glam::UVec2::new(x, y), k);
                    let f = Vec2::new(x as f32, y as f32) + sampler.next_2d();
                    let si = loaded.scene.intersect(&cam.generate_ray(f)).unwrap();
                    let d = center - si.p;
                    expected += (rho * intensity * (d.z / d.length()) / (std::f32::consts::PI * d.length_squared()))
                        as f64
                        / 64.0;
                }
                let value = film.pixels[(y * cam.width + x) as usize].mean()[0];
                worst = worst.max((value / expected - 1.0).abs() as f32);
            }
        }
        eprintln!("sphere light radius {radius:e}: worst relative pixel deviation {worst:.2e}");
        // What remains is light-sampling noise: cos θ varies over the light's
        // cone, whose half-angle shrinks as r (measured 1.2e-2 at r = 0.1,
        // 1.2e-4 at 1e-3); at 1e-6 only rounding is left.
        let bound = (3e-2 * radius / 0.1).max(1e-5);
        assert!(worst < bound, "radius {radius}: {worst} (bound {bound})");
    }
    for z in ["0", "1e-7"] {
        let xml = format!(
            r#"<scene version="3.0.0">
            <sensor type="perspective"><float name="fov" value="40"/>
                <transform name="to_world"><lookat origin="0, 0, 3" target="0, 0, 0" up="0, 1, 0"/></transform>
                <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/></film></sensor>
            <emitter type="point"><point name="position" value="0.01, 0.02, {z}"/><float name="intensity" value="5"/></emitter>
            <shape type="rectangle"><bsdf type="diffuse"/></shape>
            </scene>"#
        );
        let loaded = load(&xml);
        let (film, _) = render(&loaded.scene, &loaded.integrator, 8, 16);
        assert_finite(&film, "point light on a surface");
    }
}

/// Case 8: degenerate input geometry is skipped with a warning that counts
/// it, and the image stays finite.
#[test]
fn degenerate_geometry_is_skipped_and_counted() {
    let dir = temp_dir("degenerate");
    let ply = "ply\nformat ascii 1.0\nelement vertex 9\nproperty float x\nproperty float y\nproperty float z\n\
               property float nx\nproperty float ny\nproperty float nz\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n\
               -1 -1 0 0 0 1\n1 -1 0 0 0 0\n1 1 0 0 0 -1\n-1 1 0 0 0 1\n-1 1 0 0 0 1\n2 2 0 nan 0 1\nnan 0 0 0 0 1\n0 0 0 0 0 1\n0 0 0 0 0 1\n\
               3 0 1 2\n3 0 2 3\n3 3 4 0\n3 0 1 5\n3 6 1 2\n3 7 8 7\n";
    std::fs::write(dir.join("bad.ply"), ply).unwrap();
    let xml = r#"<scene version="3.0.0">
        <sensor type="perspective"><float name="fov" value="60"/>
            <transform name="to_world"><lookat origin="0, 0, 3" target="0, 0, 0" up="0, 1, 0"/></transform>
            <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/></film></sensor>
        <emitter type="constant"/>
        <shape type="ply"><string name="filename" value="bad.ply"/><bsdf type="twosided"><bsdf type="diffuse"/></bsdf></shape>
    </scene>"#;
    let loaded = load_in(&dir, xml);
    let warnings: Vec<String> = loaded.warnings.iter().map(|w| w.to_string()).collect();
    eprintln!("{warnings:#?}");
    // Triangles: (3 4 0) zero area (duplicate vertex), (7 8 7) zero area,
    // (6 1 2) NaN vertex; (0 1 5) has a finite position but a NaN normal.
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("skipped 3 degenerate triangles (2 with zero area, 1 with non-finite vertices)")),
        "{warnings:?}"
    );
    assert!(warnings.iter().any(|w| w.contains("zero or non-finite vertex normals")), "{warnings:?}");
    let (film, _) = render(&loaded.scene, &loaded.integrator, 0, 16);
    assert_finite(&film, "degenerate mesh");
}

/// Case 9: scaling every emitter by 1e20 or 1e-20 scales the image by the
/// same factor (same seed) to float precision.
#[test]
fn emitters_scale_the_image_linearly() {
    for scene in [common::project_scene("cornell-box.xml")] {
        let base = common::load(&scene, &[("res", "32")]);
        let (reference, _) = render(&base.scene, &base.integrator, 9, 8);
        for k in [1e20f32, 1e-20] {
            let mut scaled = common::load(&scene, &[("res", "32")]);
            for e in &mut scaled.scene.emitters {
                e.scale(k);
            }
            let (film, _) = render(&scaled.scene, &scaled.integrator, 9, 8);
            assert_finite(&film, "scaled emitters");
            for (a, b) in film.pixels.iter().zip(&reference.pixels) {
                for c in 0..3 {
                    let expected = b.mean()[c] * k as f64;
                    assert!(
                        (a.mean()[c] - expected).abs() <= 1e-5 * expected.abs() + 1e-45,
                        "{} vs {expected}",
                        a.mean()[c]
                    );
                }
            }
        }
    }
}

/// Case 10: axis-aligned rays starting on the planes of the bounding box
/// slabs, rays in the plane of a triangle, and a camera inside a closed mesh.
#[test]
fn axis_aligned_parallel_and_inside_rays() {
    let xml = r#"<scene version="3.0.0">
        <sensor type="perspective"><float name="fov" value="90"/>
            <transform name="to_world"><lookat origin="0.2, 0.1, 0.3" target="1, 0, 0" up="0, 0, 1"/></transform>
            <film type="hdrfilm"><integer name="width" value="24"/><integer name="height" value="24"/></film></sensor>
        <shape type="cube"><boolean name="flip_normals" value="true"/><bsdf type="diffuse"/>
            <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
    </scene>"#;
    let loaded = load(xml);
    let scene = &loaded.scene;
    let shift = scene.camera.as_perspective().expect("a perspective camera").origin - Vec3::new(0.2, 0.1, 0.3);
    let at = |x: f32, y: f32, z: f32| Vec3::new(x, y, z) + shift;
    // Origins exactly on the slab planes x = ±1, y = ±1, travelling along an axis:
    for (o, d) in [
        (at(-1.0, 0.3, 5.0), -Vec3::Z),
        (at(1.0, -0.4, -5.0), Vec3::Z),
        (at(0.2, 1.0, 5.0), -Vec3::Z),
        (at(0.0, 0.0, 5.0), -Vec3::Z),
        (at(-5.0, 0.5, 1.0), Vec3::X),
    ] {
        let hit = scene.intersect(&Ray::new(o, d));
        assert!(hit.map(|h| h.t.is_finite()).unwrap_or(true));
    }
    // Through the middle of a face, axis-aligned: must hit at distance 4.
    let h = scene.intersect(&Ray::new(at(0.0, 0.0, 5.0), -Vec3::Z)).expect("axis-aligned hit");
    assert!((h.t - 4.0).abs() < 1e-5);
    // In the plane of the top face (z = 1), parallel to it: no NaN, no panic.
    for d in [Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0).normalize()] {
        let _ = scene.intersect(&Ray::new(at(-3.0, 0.1, 1.0), d));
        assert!(!scene.occluded(&Ray { o: at(-3.0, 0.1, 1.0), d, tmin: 0.0, tmax: 0.5 }));
    }
    // The camera inside the closed, emitting cube: a white-box enclosure.
    let (film, _) = render(scene, &loaded.integrator, 0, 4);
    assert_finite(&film, "inside a cube");
    assert!(film.pixels.iter().all(|p| p.value().x >= 1.0 - 1e-6), "every view from inside sees the emitter");
}

/// Case 11: sample indices beyond 2³² and very bright samples.
#[test]
fn sample_counts_beyond_2_pow_32_and_huge_values() {
    let loaded = load(&white_sphere(1.0, Vec3::ZERO, 0.5, 3, 1000, 2, 1));
    let mut film = Film::new(2, 2);
    let start = (1u64 << 32) - 2;
    for p in &mut film.pixels {
        // Pretend 2³² − 2 samples are already in (each exactly the value).
        *p = PixelStats::default();
        p.add_repeated(Rgb::splat(1.75), start);
    }
    render_pass(&loaded.scene, &loaded.integrator, loaded.sampler, 0, &mut film, start + 4, Control::default());
    for p in &film.pixels {
        assert_eq!(p.count, start + 4);
        assert!((p.mean()[0] - 1.75).abs() < 1e-9, "{p:?}");
    }
    // Accumulating 1e38-sized samples overflows nothing (exact wide sums).
    let mut p = PixelStats::default();
    for _ in 0..1000 {
        p.add(Rgb::splat(3e38));
    }
    assert!(p.value().is_finite() && (p.mean()[0] - 3e38f32 as f64).abs() < 1e24);
    let image = RgbImage { width: 1, height: 1, pixels: vec![p.value()] };
    assert!(image.all_finite());
}
