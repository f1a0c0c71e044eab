//! Scenes whose every pixel is known in closed form: the white furnace and the
//! white sphere (../shared/TESTING.md). These need ../shared/scenes.

mod common;

use common::{render_scene, shared_scene};
use penumbra::film::Film;
use penumbra::math::Vec2;

/// Pixels whose four corner rays all hit the sphere (`true`) or all miss it.
fn coverage(loaded: &penumbra::loader::LoadedScene) -> Vec<Option<bool>> {
    let cam = &loaded.scene.camera.as_perspective().expect("a perspective camera");
    let mut out = Vec::new();
    for y in 0..cam.height {
        for x in 0..cam.width {
            let hits: Vec<bool> = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                .iter()
                .map(|&(dx, dy)| {
                    let r = cam.generate_ray(Vec2::new(x as f32 + dx, y as f32 + dy));
                    loaded.scene.intersect(&r).is_some()
                })
                .collect();
            out.push(if hits.iter().all(|&h| h) {
                Some(true)
            } else if hits.iter().all(|&h| !h) {
                Some(false)
            } else {
                None
            });
        }
    }
    out
}

/// Checks the furnace at one albedo: background pixels are exactly 1; the
/// mean over fully covered sphere pixels equals the albedo within 5 standard
/// errors (false-failure rate 6e-7 under the CLT), and the test is sensitive:
/// 5 standard errors are below 0.5% of the albedo, so a 0.5% bias fails. Each
/// fully covered 8×8 block passes |z| < 5.5 (≈100 blocks: false-failure rate
/// below 4e-6).
fn furnace(albedo: f64) {
    let Some(path) = shared_scene("furnace.xml") else { return };
    let a = albedo.to_string();
    let (loaded, film) = render_scene(&path, &[("albedo", &a), ("spp", "64")]);
    let cover = coverage(&loaded);
    let (mut sum, mut var, mut n) = (0.0f64, 0.0f64, 0usize);
    for (i, px) in film.pixels.iter().enumerate() {
        match cover[i] {
            Some(false) => {
                assert_eq!(px.value(), penumbra::math::Rgb::ONE, "background pixel {i}");
            }
            Some(true) => {
                for c in 0..3 {
                    sum += px.mean()[c];
                    var += film.sample_variance(i)[c] as f64 / px.count as f64;
                    n += 1;
                }
            }
            None => {}
        }
    }
    assert!(n > 3 * 4000, "the sphere covers {n} pixel channels");
    let mean = sum / n as f64;
    let se = var.sqrt() / n as f64;
    eprintln!(
        "furnace albedo {albedo}: mean {mean:.6}, standard error {se:.2e}, relative error {:.2e}",
        mean / albedo - 1.0
    );
    assert!(5.0 * se < 0.005 * albedo, "not sensitive to a 0.5% bias: se = {se}");
    assert!((mean - albedo).abs() < 5.0 * se, "mean {mean} vs albedo {albedo}, se {se}");
    block_z(&film, &cover, albedo);
}

fn block_z(film: &Film, cover: &[Option<bool>], expected: f64) {
    let (w, h) = (film.width as usize, film.height as usize);
    let mut worst = 0.0f64;
    for by in (0..h).step_by(8) {
        for bx in (0..w).step_by(8) {
            let idx: Vec<usize> =
                (by..(by + 8).min(h)).flat_map(|y| (bx..(bx + 8).min(w)).map(move |x| y * w + x)).collect();
            if !idx.iter().all(|&i| cover[i] == Some(true)) {
                continue;
            }
            let (mut s, mut v) = (0.0, 0.0);
            for &i in &idx {
                let p = &film.pixels[i];
                s += (p.mean()[0] + p.mean()[1] + p.mean()[2]) / 3.0;
                v += film.sample_variance(i).to_array().iter().map(|&x| x as f64).sum::<f64>() / 3.0 / p.count as f64;
            }
            let k = idx.len() as f64;
            let z = (s / k - expected) / (v.sqrt() / k);
            worst = worst.max(z.abs());
        }
    }
    assert!(worst < 5.5, "worst block |z| = {worst}");
}

#[test]
fn furnace_albedo_0_8() {
    furnace(0.8);
}

#[test]
fn furnace_albedo_1_0() {
    // A white convex object in a white furnace disappears (in expectation).
    furnace(1.0);
}

/// Every pixel of the white sphere equals (1 − ρ^D)/(1 − ρ) to a relative
/// 1e-4, and every sample is exact up to rounding, so the per-pixel variance
/// is ~0: the relative standard deviation of a sample must stay below 1e-3
/// (measured: ≤ 2e-4 after 16 bounces; one wrong MIS weight or pdf gives 0.1).
#[test]
fn white_sphere_is_exact_at_every_depth() {
    let Some(path) = shared_scene("white-sphere.xml") else { return };
    for rho in [0.5f64, 0.9, 0.99] {
        for depth in [1u32, 2, 3, 16] {
            let (r, d) = (rho.to_string(), depth.to_string());
            let (_, film) = render_scene(&path, &[("rho", &r), ("max_depth", &d)]);
            let expected = (1.0 - rho.powi(depth as i32)) / (1.0 - rho);
            let mut worst = 0.0f64;
            let mut worst_var = 0.0f64;
            for (i, p) in film.pixels.iter().enumerate() {
                for c in 0..3 {
                    worst = worst.max((p.mean()[c] / expected - 1.0).abs());
                    worst_var = worst_var.max(film.sample_variance(i)[c] as f64 / (expected * expected));
                }
            }
            eprintln!("white sphere rho {rho} depth {depth}: max relative error {worst:.2e}, max relative variance {worst_var:.2e}");
            assert!(worst < 1e-4, "rho {rho}, depth {depth}: max relative error {worst}");
            assert!(worst_var < 1e-6, "rho {rho}, depth {depth}: relative variance {worst_var}");
        }
    }
}

/// Unlimited depth with Russian roulette from depth 5: the image mean equals
/// 1/(1 − ρ) within 5 standard errors (false-failure rate 6e-7).
#[test]
fn white_sphere_unlimited_depth_with_russian_roulette() {
    let Some(path) = shared_scene("white-sphere.xml") else { return };
    for rho in [0.5f64, 0.9] {
        let r = rho.to_string();
        let (_, film) = render_scene(&path, &[("rho", &r), ("max_depth", "-1"), ("rr_depth", "5"), ("spp", "64")]);
        let n = film.pixels.len() as f64;
        let mean: f64 = film.pixels.iter().map(|p| p.mean()[0]).sum::<f64>() / n;
        let var: f64 =
            film.pixels.iter().enumerate().map(|(i, p)| film.sample_variance(i).x as f64 / p.count as f64).sum::<f64>();
        let se = var.sqrt() / n;
        let expected = 1.0 / (1.0 - rho);
        eprintln!("white sphere rho {rho} unlimited: mean {mean:.5} (expected {expected}), se {se:.2e}");
        assert!((mean - expected).abs() < 5.0 * se, "mean {mean}, expected {expected}, se {se}");
        assert!(se < 0.01 * expected);
    }
}

/// Irradiance at `p` (normal `n`) from a polygon of constant radiance 1,
/// by Lambert's formula E = ½ Σ_i Θ_i (n·Γ̂_i), Θ_i the angle the edge
/// v_i v_{i+1} subtends at p and Γ̂_i the unit normal of the plane through p
/// and that edge (absolute value: the orientation of the loop).
fn polygon_irradiance(p: glam::DVec3, n: glam::DVec3, vertices: &[glam::DVec3]) -> f64 {
    let mut sum = 0.0;
    for i in 0..vertices.len() {
        let (a, b) = ((vertices[i] - p).normalize(), (vertices[(i + 1) % vertices.len()] - p).normalize());
        sum += a.dot(b).clamp(-1.0, 1.0).acos() * n.dot(a.cross(b).normalize());
    }
    0.5 * sum.abs()
}

/// A floor (ρ = 0.5) beside a 2×2 rectangular light standing on it: every
/// floor pixel equals ρ/π·E(p), E by Lambert's polygon formula, averaged
/// over the pixel with 8×8 camera rays; pixels on the light equal its
/// radiance. Floor points up to ~0 from the light see it over nearly 2π sr,
/// where the light is sampled by solid angle (spherical rectangles) and
/// area sampling's d²/cos θ would explode; max_depth 2 exercises the MIS
/// weights of both strategies, so an inconsistent pdf biases the image.
/// Per 4×4-pixel block |z| < 5 (≈100 blocks: false-failure rate < 6e-5);
/// the whole floor's mean within 5 standard errors, and 5 standard errors
/// are below 1% of it (a 1% brighter light fails).
#[test]
fn floor_beside_a_rectangular_light_matches_the_polygon_formula() {
    use glam::DVec3;
    let xml = format!(
        r#"<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="2"/></integrator>
        {sensor}
        <shape type="rectangle">
            <transform name="to_world"><scale x="10" y="10"/></transform>
            <bsdf type="diffuse"><float name="reflectance" value="0.5"/></bsdf>
        </shape>
        <shape type="rectangle">
            <transform name="to_world"><matrix value="0 0 -1 1  0 1 0 0  1 0 0 1  0 0 0 1"/></transform>
            <bsdf type="diffuse"><float name="reflectance" value="0"/></bsdf>
            <emitter type="area"><float name="radiance" value="1"/></emitter>
        </shape>
    </scene>"#,
        sensor = common::sensor_xml("60", r#"origin="-2, 0, 1.5" target="0.8, 0, 0" up="0, 0, 1""#, "64", 40, 40)
    );
    let loaded = penumbra::loader::load_str(&xml, std::path::Path::new("inline.xml"), &[]).unwrap();
    let (film, _) = penumbra::render::render(&loaded.scene, &loaded.integrator, loaded.seed, loaded.spp);
    let cam = &loaded.scene.camera.as_perspective().expect("a perspective camera");
    let eye = DVec3::new(-2.0, 0.0, 1.5); // render space = world − eye
    let light: Vec<DVec3> = [(1.0, -1.0, 0.0), (1.0, 1.0, 0.0), (1.0, 1.0, 2.0), (1.0, -1.0, 2.0)]
        .iter()
        .map(|&(x, y, z)| DVec3::new(x, y, z) - eye)
        .collect();
    let (w, h) = (cam.width as usize, cam.height as usize);
    // Expected value per pixel, None where the pixel straddles two shapes.
    let expected: Vec<Option<f64>> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32, (i / w) as f32);
            let mut values = Vec::with_capacity(64);
            let mut shapes = Vec::with_capacity(64);
            for sy in 0..8 {
                for sx in 0..8 {
                    let ray = cam.generate_ray(Vec2::new(x + (sx as f32 + 0.5) / 8.0, y + (sy as f32 + 0.5) / 8.0));
                    let si = loaded.scene.intersect(&ray)?;
                    shapes.push(si.shape);
                    let p = si.p.as_dvec3();
                    values.push(if si.shape == 1 {
                        1.0
                    } else if p.x + eye.x >= 1.0 {
                        0.0 // behind the one-sided light
                    } else {
                        0.5 / std::f64::consts::PI * polygon_irradiance(p, DVec3::Z, &light)
                    });
                }
            }
            shapes.iter().all(|&s| s == shapes[0]).then(|| values.iter().sum::<f64>() / 64.0)
        })
        .collect();
    let mut worst = 0.0f64;
    let (mut floor_sum, mut floor_expected, mut floor_var) = (0.0, 0.0, 0.0);
    for by in (0..h).step_by(4) {
        for bx in (0..w).step_by(4) {
            let idx: Vec<usize> = (by..by + 4).flat_map(|y| (bx..bx + 4).map(move |x| y * w + x)).collect();
            if !idx.iter().all(|&i| expected[i].is_some()) {
                continue;
            }
            let (mut s, mut e, mut v) = (0.0, 0.0, 0.0);
            for &i in &idx {
                let px = &film.pixels[i];
                s += px.mean()[1];
                e += expected[i].unwrap();
                v += film.sample_variance(i).y as f64 / px.count as f64;
            }
            if v == 0.0 {
                assert!((s - e).abs() <= 1e-5 * e.max(1e-3), "noise-free block ({bx}, {by}): {s} vs {e}");
                continue;
            }
            let z = (s - e) / v.sqrt();
            worst = worst.max(z.abs());
            floor_sum += s;
            floor_expected += e;
            floor_var += v;
        }
    }
    let se = floor_var.sqrt();
    eprintln!(
        "rectangular light: worst block |z| {worst:.2}, floor mean relative error {:.2e} (standard error {:.2e})",
        floor_sum / floor_expected - 1.0,
        se / floor_expected
    );
    assert!(floor_expected > 0.0 && 5.0 * se < 0.01 * floor_expected, "not sensitive: se {se}");
    assert!((floor_sum - floor_expected).abs() < 5.0 * se, "{floor_sum} vs {floor_expected} (se {se})");
    assert!(worst < 5.0, "worst block |z| = {worst}");
}

/// A closed can seen from inside: an open `cylinder` (radius 1, length 2)
/// closed by two `disk`s, all facing inward, diffuse ρ and emitting 1,
/// scaled by `scale` and moved by `offset` (camera included).
fn closed_can(rho: f64, depth: i32, spp: u32, scale: f64, offset: f64) -> Film {
    let place = format!(r#"<scale value="{scale}"/><translate x="{offset}" y="{}" z="{}"/>"#, -offset, 0.5 * offset);
    let at = |x: f64, y: f64, z: f64| {
        format!("{}, {}, {}", x * scale + offset, y * scale - offset, z * scale + 0.5 * offset)
    };
    let lookat = format!(r#"origin="{}" target="{}" up="0, 0, 1""#, at(0.1, -0.2, 1.0), at(1.0, 0.3, 1.4));
    let surface = format!(
        r#"<bsdf type="diffuse"><rgb name="reflectance" value="{rho}"/></bsdf>
           <emitter type="area"><rgb name="radiance" value="1"/></emitter>"#
    );
    let xml = format!(
        r#"<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="{depth}"/></integrator>
        {sensor}
        <shape type="cylinder"><point name="p1" x="0" y="0" z="2"/><boolean name="flip_normals" value="true"/>
            <transform name="to_world">{place}</transform>{surface}</shape>
        <shape type="disk"><transform name="to_world">{place}</transform>{surface}</shape>
        <shape type="disk"><boolean name="flip_normals" value="true"/>
            <transform name="to_world"><translate z="2"/>{place}</transform>{surface}</shape>
        </scene>"#,
        sensor = enclosure_sensor(&lookat, spp, 1e-3 * scale, 1e2 * scale)
    );
    render_enclosure(&xml, "can.xml", spp)
}

/// The mean of all pixels and channels, and its standard error.
fn image_mean_and_standard_error(film: &Film) -> (f64, f64) {
    let n = (film.pixels.len() * 3) as f64;
    let mean: f64 = film.pixels.iter().map(|p| p.mean().iter().sum::<f64>()).sum::<f64>() / n;
    let var: f64 = film
        .pixels
        .iter()
        .enumerate()
        .map(|(i, p)| film.sample_variance(i).element_sum() as f64 / p.count as f64)
        .sum::<f64>();
    (mean, var.sqrt() / n)
}

/// A 24 × 24 sensor of fov 100° for an enclosure's inside, with its clip
/// distances.
fn enclosure_sensor(lookat: &str, spp: u32, near: f64, far: f64) -> String {
    common::sensor_xml("100", lookat, &spp.to_string(), 24, 24).replacen(
        "<float",
        &format!(r#"<float name="near_clip" value="{near}"/><float name="far_clip" value="{far}"/><float"#),
        1,
    )
}

fn render_enclosure(xml: &str, name: &str, spp: u32) -> Film {
    let loaded = penumbra::loader::load_str(xml, std::path::Path::new(name), &[]).unwrap_or_else(|e| panic!("{e}"));
    penumbra::render::render(&loaded.scene, &loaded.integrator, 1, spp).0
}

/// The closed can (issue 19) at scales 1e−4 … 1e4 and 1e4 from the origin:
/// with max_depth 1 every pixel is exactly the emitted 1, with no variance
/// (a ray that leaks through the seams between the cylinder and its caps
/// reads 0); with max_depth 3 the image mean is 1 + ρ + ρ² within 5
/// standard errors (false-failure rate 6e-7 per case under the CLT), and 5
/// standard errors are below 1% of it.
#[test]
fn closed_cylinder_can_is_exact_and_does_not_leak() {
    for (scale, offset) in [(1.0, 0.0), (1e-4, 0.0), (1e4, 0.0), (1.0, 1e4)] {
        let film = closed_can(0.5, 1, 16, scale, offset);
        for (i, p) in film.pixels.iter().enumerate() {
            let (mean, var) = (p.mean(), film.sample_variance(i));
            assert!(mean.iter().all(|m| (m - 1.0).abs() < 1e-6), "scale {scale} offset {offset} pixel {i}: {mean:?}");
            assert!(var.max_element() < 1e-10, "scale {scale} offset {offset} pixel {i}: variance {var}");
        }
        let rho = 0.5;
        let film = closed_can(rho, 3, 64, scale, offset);
        let (mean, se) = image_mean_and_standard_error(&film);
        let expected = 1.0 + rho + rho * rho;
        eprintln!("closed can scale {scale} offset {offset}: mean {mean:.5} (expected {expected}), se {se:.2e}");
        assert!((mean - expected).abs() < 5.0 * se, "scale {scale} offset {offset}: mean {mean}, se {se}");
        assert!(5.0 * se < 0.01 * expected);
    }
}

/// A closed torus seen from inside its tube: a `torus` (R = 1, r = `ratio`)
/// facing inward, diffuse ρ and emitting 1, scaled by `scale` and moved by
/// `offset` (camera included), the camera on the tube's centre circle
/// looking along it; `integrator` holds the path tracer's extra parameters.
fn closed_torus(rho: f64, depth: i32, spp: u32, ratio: f64, scale: f64, offset: f64, integrator: &str) -> Film {
    let place = format!(r#"<scale value="{scale}"/><translate x="{offset}" y="{}" z="{}"/>"#, -offset, 0.5 * offset);
    let at = |x: f64, y: f64, z: f64| {
        format!("{}, {}, {}", x * scale + offset, y * scale - offset, z * scale + 0.5 * offset)
    };
    let lookat = format!(
        r#"origin="{}" target="{}" up="0, 0, 1""#,
        at(1.0 + 0.2 * ratio, 0.0, 0.1 * ratio),
        at(1.0 + 0.3 * ratio, 3.0 * ratio, 0.5 * ratio)
    );
    let xml = format!(
        r#"<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="{depth}"/>{integrator}</integrator>
        {sensor}
        <shape type="torus"><float name="minor_radius" value="{ratio}"/><boolean name="flip_normals" value="true"/>
            <transform name="to_world">{place}</transform>
            <bsdf type="diffuse"><rgb name="reflectance" value="{rho}"/></bsdf>
            <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
        </scene>"#,
        sensor = enclosure_sensor(&lookat, spp, 1e-3 * ratio * scale, 1e2 * scale)
    );
    render_enclosure(&xml, "torus.xml", spp)
}

/// The closed torus (issue 19) at r/R = 0.3 and 1e−3, scales 1e−4 … 1e4 and
/// 1e4 from the origin. By BSDF sampling alone (`sample_emitters` false, no
/// Russian roulette) every path gives exactly Σ_{k<D} ρᵏ where no ray leaks
/// (cosine sampling has the weight ρ exactly), so at max depth D = 1, 2, 5
/// and 12, ρ = 0.5 and 0.9, every pixel is (1 − ρ^D)/(1 − ρ) to a relative
/// 1e−5 (f32 sums of ≤ 12 terms) with a relative variance below 1e−10: a
/// ray that leaks reads a shorter sum, a wrong normal 0. With next-event
/// estimation and MIS (not zero-variance on a torus, unlike a sphere: light
/// and BSDF densities differ), at max depth 3 the image mean is 1 + ρ + ρ²
/// within 5 standard errors (false-failure rate 6e−7 per case under the
/// CLT), and 5 standard errors are below 1% of it.
#[test]
fn closed_torus_is_exact_and_does_not_leak() {
    // Path reuse off: reuse is unbiased, not exact per sample, off the
    // sphere (its partners' densities differ), and this tests the rays.
    const BSDF_ONLY: &str = r#"<boolean name="sample_emitters" value="false"/><integer name="rr_depth" value="1000"/>
        <integer name="reuse" value="1"/>"#;
    for (ratio, scale, offset) in
        [(0.3, 1.0, 0.0), (1e-3, 1.0, 0.0), (0.3, 1e-4, 0.0), (0.3, 1e4, 0.0), (0.3, 1.0, 1e4), (1e-3, 1e4, 1e4)]
    {
        for rho in [0.5f64, 0.9] {
            for depth in [1, 2, 5, 12] {
                let film = closed_torus(rho, depth, 8, ratio, scale, offset, BSDF_ONLY);
                let expected = (1.0 - rho.powi(depth)) / (1.0 - rho);
                for (i, p) in film.pixels.iter().enumerate() {
                    let (mean, var) = (p.mean(), film.sample_variance(i));
                    assert!(
                        mean.iter().all(|&m| (m / expected - 1.0).abs() < 1e-5),
                        "r/R {ratio} scale {scale} offset {offset} rho {rho} depth {depth} pixel {i}: {mean:?} vs {expected}"
                    );
                    assert!(
                        (var.max_element() as f64) < 1e-10 * expected * expected,
                        "r/R {ratio} scale {scale} offset {offset} rho {rho} depth {depth} pixel {i}: variance {var}"
                    );
                }
            }
        }
        let rho = 0.5;
        // Path reuse off: the standard error comes from per-pixel samples.
        let film = closed_torus(rho, 3, 64, ratio, scale, offset, r#"<integer name="reuse" value="1"/>"#);
        let (mean, se) = image_mean_and_standard_error(&film);
        let expected = 1.0 + rho + rho * rho;
        eprintln!(
            "closed torus r/R {ratio} scale {scale} offset {offset}: mean {mean:.5} (expected {expected}), se {se:.2e}"
        );
        assert!((mean - expected).abs() < 5.0 * se, "r/R {ratio} scale {scale} offset {offset}: mean {mean}, se {se}");
        assert!(5.0 * se < 0.01 * expected);
    }
}
