//! BSDF sample/eval throughput, environment map sample/pdf/eval, and
//! whole-render paths per second.
//!
//!     cargo bench --bench shading

mod common;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use penumbra::bsdf::{BsdfModel, Phong};
use penumbra::math::{Rgb, Vec2, Vec3};
use penumbra::sampling::Pcg32;

fn bsdfs(c: &mut Criterion) {
    const N: usize = 100_000;
    let mut rng = Pcg32::new(3, 3);
    let inputs: Vec<(Vec3, f32, Vec2)> = (0..N)
        .map(|_| {
            let wi = penumbra::sampling::warp::sample_cosine_hemisphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            (wi, rng.next_f32(), Vec2::new(rng.next_f32(), rng.next_f32()))
        })
        .collect();
    let diffuse = common::white();
    let phong = penumbra::bsdf::Material::new(
        penumbra::bsdf::Bsdf::Phong(Phong::new(Rgb::splat(0.3), Rgb::splat(0.5), 200.0)),
        false,
    );
    let mut group = c.benchmark_group("bsdf");
    group.throughput(Throughput::Elements(N as u64));
    for (name, m) in [("diffuse", diffuse), ("phong", phong)] {
        group.bench_function(format!("{name}_sample"), |b| {
            b.iter(|| inputs.iter().filter_map(|(wi, ul, u)| m.sample(*wi, *ul, *u)).map(|s| s.pdf).sum::<f32>())
        });
        group.bench_function(format!("{name}_eval_pdf"), |b| {
            b.iter(|| {
                inputs
                    .iter()
                    .map(|(wi, _, u)| m.eval_pdf(*wi, Vec3::new(u.x - 0.5, u.y - 0.5, 0.7).normalize()).1)
                    .sum::<f32>()
            })
        });
    }
    group.finish();
}

/// museum.exr (512 × 256) from ../shared, or a synthetic map of that size
/// with one bright spot when ../shared is missing.
fn museum_map() -> (&'static str, penumbra::light::EnvMap) {
    use penumbra::light::EnvMap;
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/textures/museum.exr");
    if let Ok(image) = penumbra::io::image::read_image(&path, false) {
        let map = EnvMap::new(image.width, image.height, &image.to_rgb(), glam::Mat3::IDENTITY, false).unwrap();
        return ("museum", map);
    }
    eprintln!("note: ../shared is missing; benchmarking a synthetic 512x256 map");
    let (w, h) = (512, 256);
    let pixels: Vec<Rgb> = (0..w * h)
        .map(|k| {
            let (x, y) = ((k % w) as f32 - 100.0, (k / w) as f32 - 60.0);
            Rgb::splat(0.2 + 500.0 * (-(x * x + y * y) / 20.0).exp())
        })
        .collect();
    ("synthetic", EnvMap::new(w, h, &pixels, glam::Mat3::IDENTITY, false).unwrap())
}

fn envmap(c: &mut Criterion) {
    const N: usize = 100_000;
    let (name, map) = museum_map();
    let mut rng = Pcg32::new(5, 5);
    let us: Vec<Vec2> = (0..N).map(|_| Vec2::new(rng.next_f32(), rng.next_f32())).collect();
    let dirs: Vec<Vec3> = us.iter().map(|u| penumbra::sampling::warp::sample_uniform_sphere(*u)).collect();
    let mut group = c.benchmark_group("envmap");
    group.throughput(Throughput::Elements(N as u64));
    // The `constant` emitter's sampling, for scale.
    group.bench_function("uniform_sphere_sample", |b| {
        b.iter(|| us.iter().map(|u| penumbra::sampling::warp::sample_uniform_sphere(*u).y).sum::<f32>())
    });
    group.bench_function(format!("{name}_sample"), |b| {
        b.iter(|| us.iter().filter_map(|u| map.sample(*u)).map(|s| s.2).sum::<f32>())
    });
    group.bench_function(format!("{name}_pdf"), |b| b.iter(|| dirs.iter().map(|d| map.pdf(*d)).sum::<f32>()));
    group.bench_function(format!("{name}_eval"), |b| b.iter(|| dirs.iter().map(|d| map.eval(*d).x).sum::<f32>()));
    group.finish();
}

fn render(c: &mut Criterion) {
    let scene = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.xml");
    let defines = vec![("res".to_string(), "64".to_string()), ("max_depth".to_string(), "8".to_string())];
    let loaded = penumbra::loader::load_file(&scene, &defines).unwrap();
    let mut group = c.benchmark_group("render");
    group.sample_size(10);
    let spp = 4;
    group.throughput(Throughput::Elements(64 * 64 * spp as u64));
    for (name, sampler) in [
        ("cornell_independent", penumbra::sampling::SamplerKind::Independent),
        ("cornell_ldsampler", penumbra::sampling::SamplerKind::LowDiscrepancy),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| penumbra::render::render_with(&loaded.scene, &loaded.integrator, sampler, 0, spp).1.paths)
        });
    }
    group.finish();
}

criterion_group!(benches, bsdfs, envmap, render);
criterion_main!(benches);
