//! The `envmap` emitter: importance sampling against its density on a
//! measured map (museum.exr, needs ../shared), and a constant envmap against
//! the `constant` emitter in the white furnace.

mod common;

use penumbra::light::{Emitter, EnvMap};
use penumbra::loader::{load_str, LoadedScene};
use penumbra::math::{Rgb, Vec2, Vec3};
use penumbra::render::render;
use penumbra::stats::chi2::{chi2_test_directions, chi2_test_mapped, sidak, SphereMap};
use penumbra::stats::compare::{block_z_test, image_z, sidak_z, Estimate};

fn env_map(loaded: &LoadedScene) -> &EnvMap {
    match &loaded.scene.emitters[loaded.scene.environment.expect("an environment") as usize] {
        Emitter::EnvMap(l) => &l.map,
        other => panic!("not an envmap: {other:?}"),
    }
}

fn museum() -> Option<LoadedScene> {
    let dir = common::shared_dir().or_else(|| {
        eprintln!("note: ../shared is missing; skipping the museum.exr tests");
        None
    })?;
    let text = r#"<scene version="3.0.0"><emitter type="envmap">
        <string name="filename" value="textures/museum.exr"/></emitter></scene>"#;
    Some(load_str(text, &dir.join("museum.xml"), &[]).unwrap_or_else(|e| panic!("{e}")))
}

/// The map's own grid: x = φ-fraction from −z, y = θ/π, so each histogram
/// cell of a (k·W) × (k·(H − 1)) grid lies inside one sampling cell.
struct MapGrid {
    half_texel: f64,
}

impl SphereMap for MapGrid {
    fn square_at(&self, w: Vec3) -> Vec2 {
        let mut x = (w.x as f64).atan2(-(w.z as f64)) / (2.0 * std::f64::consts::PI) - self.half_texel;
        x -= x.floor();
        let y = (w.y as f64).clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
        Vec2::new(x.min(1.0 - 1e-9) as f32, y.min(1.0 - 1e-9) as f32)
    }
    fn direction_at(&self, p: Vec2) -> Vec3 {
        let phi = 2.0 * std::f64::consts::PI * (p.x as f64 + self.half_texel);
        let theta = std::f64::consts::PI * p.y as f64;
        Vec3::new((phi.sin() * theta.sin()) as f32, theta.cos() as f32, (-phi.cos() * theta.sin()) as f32)
    }
    fn jacobian(&self, p: Vec2) -> f64 {
        2.0 * std::f64::consts::PI * std::f64::consts::PI * (std::f64::consts::PI * p.y as f64).sin()
    }
}

/// museum.exr (512 × 256, a few small bright windows): samples follow the
/// pdf on two grids — the standard (cos θ, φ) grid around +z, which cuts
/// across the sampling cells, and the map's own grid at 2× the cell
/// resolution — and the pdf integrates to 1. Šidák over both tests, α = 1e-3.
#[test]
fn museum_sampling_matches_its_density() {
    let Some(loaded) = museum() else { return };
    let map = env_map(&loaded);
    assert_eq!((map.width(), map.height()), (512, 256));
    let alpha = sidak(1e-3, 2);
    let sample = |u: Vec2| map.sample(u).map(|s| s.0);
    let pdf = |d: Vec3| map.pdf(d) as f64;
    let standard = chi2_test_directions(sample, pdf, 2_000_000, (101, 201), 16, 11);
    eprintln!("museum, (cos θ, φ) grid 101×201: {standard:?}");
    let grid = MapGrid { half_texel: 0.5 / 512.0 };
    let aligned = chi2_test_mapped(sample, pdf, &grid, 2_000_000, (1024, 510), 2, 12);
    eprintln!("museum, map grid 1024×510: {aligned:?}");
    for r in [&standard, &aligned] {
        assert!(r.p_value > alpha, "{r:?}");
        assert_eq!(r.invalid_fraction, 0.0);
    }
    assert!((aligned.pdf_integral - 1.0).abs() < 1e-4, "∫ pdf dω = {}", aligned.pdf_integral);
    assert!((standard.pdf_integral - 1.0).abs() < 2e-3, "∫ pdf dω = {}", standard.pdf_integral);
}

/// Every sample's pdf and radiance agree with `pdf(d)` and `eval(d)` of the
/// direction it returned (the pair MIS relies on).
#[test]
fn museum_sample_agrees_with_pdf_and_eval() {
    let Some(loaded) = museum() else { return };
    let map = env_map(&loaded);
    let mut rng = penumbra::sampling::Pcg32::new(5, 1);
    let mut on_edges = 0;
    for _ in 0..100_000 {
        let u = Vec2::new(rng.next_f32(), rng.next_f32());
        let (d, radiance, pdf) = map.sample(u).unwrap();
        let e = map.eval(d);
        assert!((e - radiance).abs().max_element() <= 1e-3 * radiance.max_element().max(1e-3), "{e} vs {radiance}");
        // A direction on a cell edge may legitimately read the neighbour's pdf.
        if (map.pdf(d) / pdf - 1.0).abs() > 1e-3 {
            on_edges += 1;
        }
    }
    assert!(on_edges <= 10, "{on_edges} of 100000 samples disagree with pdf()");
}

fn furnace_text(emitter: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <integrator type="path"/>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm"><integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/></film>
    </sensor>
    {emitter}
    <shape type="sphere"><bsdf type="diffuse"><rgb name="reflectance" value="0.8"/></bsdf></shape>
</scene>"#
    )
}

/// A constant envmap of value 1 is the `constant` emitter: the same radiance
/// and (to float rounding) the same density 1/(4π) in every direction, and
/// furnace renders whose expected values agree block by block.
#[test]
fn constant_envmap_is_the_constant_emitter() {
    let dir = std::env::temp_dir().join(format!("penumbra-envmap-furnace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ones = penumbra::film::RgbImage { width: 16, height: 9, pixels: vec![Rgb::ONE; 16 * 9] };
    penumbra::film::write_exr(&dir.join("ones.exr"), &ones, &[]).unwrap();
    let path = dir.join("furnace.xml");
    let envmap = load_str(
        &furnace_text(r#"<emitter type="envmap"><string name="filename" value="ones.exr"/></emitter>"#),
        &path,
        &[],
    )
    .unwrap();
    let constant = load_str(&furnace_text(r#"<emitter type="constant"/>"#), &path, &[]).unwrap();

    let mut rng = penumbra::sampling::Pcg32::new(3, 9);
    for _ in 0..10_000 {
        let d = penumbra::sampling::warp::sample_uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
        let (a, b) = (envmap.scene.environment_radiance(d), constant.scene.environment_radiance(d));
        assert!((a - b).abs().max_element() <= 2.0 * f32::EPSILON, "{d}: {a} vs {b}");
        let pdf = |scene: &penumbra::scene::Scene| {
            scene.environment_pdf(Vec3::ZERO, d, &scene.emitter_selection_at(Vec3::ZERO, |_| 1.0))
        };
        let (pa, pb) = (pdf(&envmap.scene), pdf(&constant.scene));
        assert!((pa / pb - 1.0).abs() < 1e-4, "{d}: pdf {pa} vs {pb}");
    }

    let (film_a, _) = render(&envmap.scene, &envmap.integrator, 1, 64);
    let (film_b, _) = render(&constant.scene, &constant.integrator, 2, 64);
    let (ma, va, mb, vb) = (film_a.image(), film_a.variance_image(), film_b.image(), film_b.variance_image());
    let a = Estimate { mean: &ma, variance: &va, spp: 64.0 };
    let b = Estimate { mean: &mb, variance: &vb, spp: 64.0 };
    let blocks = block_z_test(a, b, 8).unwrap();
    let image = image_z(a, b).unwrap();
    let critical = sidak_z(1e-3, blocks.tests);
    eprintln!(
        "furnace, envmap vs constant: max |z| {:.2} (critical {critical:.2}), var(z) {:.3}, image z {image:?}",
        blocks.max_abs_z, blocks.z_variance
    );
    assert!(blocks.max_abs_z < critical, "{blocks:?}");
    assert!(image.iter().all(|z| z.abs() < 4.5), "{image:?}");
    // The background is the map's value, 1.
    for (x, y) in [(0, 0), (63, 0), (0, 63), (63, 63)] {
        assert!((ma.get(x, y) - Rgb::ONE).abs().max_element() <= 2.0 * f32::EPSILON);
    }
}
