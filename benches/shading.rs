//! BSDF sample/eval throughput and whole-render paths per second.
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

criterion_group!(benches, bsdfs, render);
criterion_main!(benches);
