//! The lecture's blackboard examples (issue 19): the unit sphere as an
//! `implicit` surface (x² + y² + z² − 1 = 0) and as a `parametric` one
//! (x = cos u cos v, y = cos u sin v, z = sin u) against the analytic
//! `sphere`: the white sphere's exact values, and a lit scene statistically
//! the same (block z-test).

mod common;

use penumbra::film::Film;

const IMPLICIT_SPHERE: &str = r#"<shape type="implicit">
    <string name="function" value="x^2 + y^2 + z^2 - 1"/>
    <point name="bbox_min" x="-1.2" y="-1.2" z="-1.2"/><point name="bbox_max" x="1.2" y="1.2" z="1.2"/>"#;

fn render(xml: &str, seed: u64, spp: u32) -> Film {
    let loaded =
        penumbra::loader::load_str(xml, std::path::Path::new("scene.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    penumbra::render::render(&loaded.scene, &loaded.integrator, seed, spp).0
}

/// The white sphere: the camera inside `shape` (an opening `<shape …>` tag
/// and its parameters, with normals inward; closed here), diffuse ρ,
/// emitting 1; `integrator` holds the path tracer's extra parameters.
fn white_sphere(shape: &str, rho: f64, depth: i32, spp: u32, integrator: &str) -> Film {
    let sensor = common::sensor_xml("90", r#"origin="0.3, -0.2, 0.1" target="1, 0.5, 0" up="0, 0, 1""#, "4", 16, 16);
    let xml = format!(
        r#"<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="{depth}"/><integer name="rr_depth" value="1000"/>{integrator}</integrator>
        {sensor}
        {shape}
            <bsdf type="diffuse"><rgb name="reflectance" value="{rho}"/></bsdf>
            <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
        </scene>"#
    );
    render(&xml, 1, spp)
}

/// By BSDF sampling alone (`sample_emitters` false) every pixel is
/// (1 − ρ^D)/(1 − ρ) to a relative 1e-4 with a relative sample variance
/// below 1e-6: every ray from inside hits the surface (a leak reads 0), the
/// normal faces the camera (a wrong one reads 0 too), and each sample is
/// exactly the sum of ρᵏ (cosine-weighted BSDF sampling of a diffuse
/// surface returns ρ). With light sampling and MIS (the default; not
/// zero-variance for these shapes' samplers) the image mean at depth 3 is
/// 1 + ρ + ρ² within 5 standard errors (false-failure rate 6e−7 under the
/// CLT), and 5 standard errors are below 1% of it.
fn assert_white_sphere_exact(shape: &str) {
    for rho in [0.5f64, 0.9] {
        for depth in [1, 2, 3, 16] {
            let film = white_sphere(shape, rho, depth, 4, r#"<boolean name="sample_emitters" value="false"/>"#);
            let expected = (1.0 - rho.powi(depth)) / (1.0 - rho);
            for (i, p) in film.pixels.iter().enumerate() {
                for c in 0..3 {
                    let error = (p.mean()[c] / expected - 1.0).abs();
                    assert!(error < 1e-4, "rho {rho} depth {depth} pixel {i}: {} vs {expected}", p.mean()[c]);
                    let variance = film.sample_variance(i)[c] as f64 / (expected * expected);
                    assert!(variance < 1e-6, "rho {rho} depth {depth} pixel {i}: relative variance {variance}");
                }
            }
        }
    }
    let rho = 0.5;
    let film = white_sphere(shape, rho, 3, 32, "");
    let n = film.pixels.len() as f64;
    let mean = film.pixels.iter().map(|p| p.mean()[0]).sum::<f64>() / n;
    let se = film.variance_of_pixel_sum()[0].sqrt() / n;
    let expected = 1.0 + rho + rho * rho;
    eprintln!("light sampling with MIS: mean {mean:.5} (expected {expected}), se {se:.2e}");
    assert!((mean - expected).abs() < 5.0 * se, "mean {mean}, se {se}");
    assert!(5.0 * se < 0.01 * expected, "se {se}");
}

const FLIP: &str = r#"<boolean name="flip_normals" value="true"/>"#;

/// The lecture's parametrization; ∂x/∂u × ∂x/∂v = −cos u · x points inward.
const PARAMETRIC_SPHERE: &str = r#"<shape type="parametric">
    <string name="x" value="cos(u) * cos(v)"/><string name="y" value="cos(u) * sin(v)"/>
    <string name="z" value="sin(u)"/>
    <float name="u_min" value="-1.5707963267948966"/><float name="u_max" value="1.5707963267948966"/>
    <float name="v_min" value="0"/><float name="v_max" value="6.283185307179586"/>"#;

#[test]
fn implicit_white_sphere_is_exact() {
    assert_white_sphere_exact(&format!("{IMPLICIT_SPHERE}{FLIP}"));
}

#[test]
fn parametric_white_sphere_is_exact() {
    assert_white_sphere_exact(PARAMETRIC_SPHERE);
}

/// A lit scene: `shape` (diffuse 0.7) on a diffuse floor under a uniform
/// sky (every estimate bounded, so block means are near normal), 24 × 24
/// pixels.
fn lit_scene(shape: &str) -> String {
    let sensor = common::sensor_xml("40", r#"origin="0.5, -4, 3.5" target="0, 0, -0.3" up="0, 0, 1""#, "1", 24, 24);
    format!(
        r#"<scene version="3.0.0">
        <integrator type="path"><integer name="max_depth" value="3"/></integrator>
        {sensor}
        {shape}<bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf></shape>
        <shape type="rectangle"><transform name="to_world"><scale value="20"/><translate z="-1"/></transform>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
        <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
        </scene>"#
    )
}

/// The largest |z| over the 9 blocks of 8 × 8 pixels of two independent
/// renders, z = (m₁ − m₂)/√(v₁/n₁ + v₂/n₂) on the blocks' red channel
/// (the scenes are grey: the channels are one estimate, not three).
fn worst_block_z(a: &Film, b: &Film) -> f64 {
    let w = a.width as usize;
    let mut worst = 0.0f64;
    for by in (0..a.height as usize).step_by(8) {
        for bx in (0..w).step_by(8) {
            let (mut sa, mut sb, mut va, mut vb) = (0.0, 0.0, 0.0, 0.0);
            for y in by..by + 8 {
                for x in bx..bx + 8 {
                    let (p, q) = (&a.pixels[y * w + x], &b.pixels[y * w + x]);
                    sa += p.mean()[0];
                    sb += q.mean()[0];
                    va += a.sample_variance(y * w + x).x as f64 / p.count as f64;
                    vb += b.sample_variance(y * w + x).x as f64 / q.count as f64;
                }
            }
            worst = worst.max(((sa - sb) / (va + vb).sqrt()).abs());
        }
    }
    worst
}

const ANALYTIC_SPHERE: &str = r#"<shape type="sphere">"#;

/// `shape` renders the analytic sphere's image: every block |z| < 4.3 (9
/// blocks, two-sided: false-failure rate 9 × 1.7e-5 = 1.5e-4 under the
/// CLT; six pairs of independent analytic renders gave 1.2 to 2.4 at 64
/// spp), and the test is sensitive: a sphere of radius 1.06 instead of 1
/// gives a block |z| above 5 (measured: 6.1).
fn assert_same_image_as_the_sphere(shape: &str, bigger: &str) {
    let spp = 256;
    let reference = render(&lit_scene(ANALYTIC_SPHERE), 1, spp);
    let film = render(&lit_scene(shape), 2, spp);
    let z = worst_block_z(&reference, &film);
    eprintln!("worst block |z| against the analytic sphere: {z:.2}");
    assert!(z < 4.3, "worst block |z| = {z}");
    let film = render(&lit_scene(bigger), 2, spp);
    let z = worst_block_z(&reference, &film);
    eprintln!("worst block |z| of radius 1.06: {z:.2}");
    assert!(z > 5.0, "not sensitive to a 6% larger radius: |z| = {z}");
}

#[test]
fn implicit_sphere_renders_the_analytic_sphere() {
    assert_same_image_as_the_sphere(IMPLICIT_SPHERE, &IMPLICIT_SPHERE.replace("- 1\"", "- 1.1236\""));
}

#[test]
fn parametric_sphere_renders_the_analytic_sphere() {
    let bigger = PARAMETRIC_SPHERE
        .replace("cos(u) * cos(v)", "1.06 * cos(u) * cos(v)")
        .replace("cos(u) * sin(v)", "1.06 * cos(u) * sin(v)")
        .replace("\"sin(u)\"", "\"1.06 * sin(u)\"");
    assert_same_image_as_the_sphere(&format!("{PARAMETRIC_SPHERE}{FLIP}"), &format!("{bigger}{FLIP}"));
}

/// The lecture's question, "given a unit sphere, where is the highlight?":
/// where the normal bisects the directions to the light and to the eye,
/// n = (l̂ + v̂)/|l̂ + v̂| with n = p on the unit sphere (found by the
/// fixed-point iteration p ← normalize(l̂(p) + v̂(p)), a contraction here).
/// The `opengl` integrator with a point light and a Phong sphere (specular
/// only, exponent 2000, so the 1/d² falloff moves the peak by far less than
/// a pixel) puts its brightest pixel within one pixel of that point's
/// projection, found by searching the film plane for the camera ray
/// through it.
#[test]
fn the_highlight_is_where_the_normal_bisects_light_and_eye() {
    use penumbra::math::Vec2;
    let (eye, light) = (glam::DVec3::new(0.4, 0.5, 4.0), glam::DVec3::new(3.0, 2.5, 1.5));
    let xml = format!(
        r#"<scene version="3.0.0">
        <integrator type="opengl"/>
        {sensor}
        <emitter type="point"><point name="position" x="{}" y="{}" z="{}"/><float name="intensity" value="10"/></emitter>
        <shape type="sphere"><bsdf type="phong"><rgb name="diffuse_reflectance" value="0"/>
            <rgb name="specular_reflectance" value="0.9"/><float name="exponent" value="2000"/></bsdf></shape>
        </scene>"#,
        light.x,
        light.y,
        light.z,
        sensor = common::sensor_xml(
            "30",
            &format!(r#"origin="{}, {}, {}" target="0, 0, 0" up="0, 1, 0""#, eye.x, eye.y, eye.z),
            "16",
            64,
            64
        )
    );
    let loaded =
        penumbra::loader::load_str(&xml, std::path::Path::new("highlight.xml"), &[]).unwrap_or_else(|e| panic!("{e}"));
    let film = penumbra::render::render(&loaded.scene, &loaded.integrator, 1, 16).0;
    // The analytic highlight.
    let mut p = (eye + light).normalize();
    for _ in 0..200 {
        p = ((light - p).normalize() + (eye - p).normalize()).normalize();
    }
    let bisector = ((light - p).normalize() + (eye - p).normalize()).normalize();
    assert!((bisector - p).length() < 1e-12, "the iteration converged");
    // Its position on the film: the continuous pixel coordinate whose camera
    // ray points at it (render space has the camera at the origin).
    let camera = loaded.scene.camera.as_perspective().expect("a perspective camera");
    let target = (p - loaded.world_offset).as_vec3();
    let origin = camera.generate_ray(Vec2::new(32.0, 32.0)).o;
    let toward = (target - origin).normalize();
    let misalignment = |x: Vec2| 1.0 - camera.generate_ray(x).d.normalize().dot(toward);
    let mut best = Vec2::new(32.0, 32.0);
    let mut step = 16.0;
    while step > 1e-3 {
        let mut improved = true;
        while improved {
            improved = false;
            for d in [Vec2::X, -Vec2::X, Vec2::Y, -Vec2::Y] {
                let c = best + d * step;
                if misalignment(c) < misalignment(best) {
                    best = c;
                    improved = true;
                }
            }
        }
        step *= 0.5;
    }
    assert!(misalignment(best) < 1e-6, "the highlight is in view: {best}");
    let w = film.width as usize;
    let (brightest, _) = film
        .pixels
        .iter()
        .enumerate()
        .map(|(i, px)| (i, px.mean()[0] + px.mean()[1] + px.mean()[2]))
        .fold((0, f64::NEG_INFINITY), |b, (i, v)| if v > b.1 { (i, v) } else { b });
    let centre = Vec2::new((brightest % w) as f32 + 0.5, (brightest / w) as f32 + 0.5);
    eprintln!("highlight at {p} projects to {best}; brightest pixel centre {centre}");
    assert!((centre - best).abs().max_element() <= 1.0, "brightest pixel {centre}, analytic highlight {best}");
}
