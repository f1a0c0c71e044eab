//! BVH build time and ray throughput against triangle count (10k … 4M), on
//! a generated bumpy torus: closest-hit and shadow (any-hit) queries, for
//! camera-coherent and diffuse-bounce rays, and the same queries on the
//! Cornell box (scenes/cornell-box.xml, its own camera). Throughput is
//! reported as elements (rays) per second by criterion; the memory per
//! triangle of the acceleration structure is printed once per size.
//!
//!     cargo bench --bench rays

mod common;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use penumbra::accel::Accel;
use penumbra::math::Ray;

fn sizes() -> Vec<usize> {
    match std::env::var("PENUMBRA_BENCH_QUICK") {
        Ok(_) => vec![10_000, 100_000],
        Err(_) => vec![10_000, 100_000, 1_000_000, 4_000_000],
    }
}

fn bvh_build(c: &mut Criterion) {
    let mut group = c.benchmark_group("bvh_build");
    group.sample_size(10);
    for n in sizes() {
        let shapes = common::shapes(common::torus(n));
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &shapes, |b, shapes| b.iter(|| Accel::build(shapes)));
        let accel = Accel::build(&shapes);
        eprintln!(
            "bvh {n} triangles: {:.1} bytes per triangle in the acceleration structure",
            accel.stats.memory_bytes as f64 / accel.stats.triangles as f64
        );
    }
    group.finish();
}

const RAYS: usize = 65_536;

fn ray_queries(c: &mut Criterion) {
    for n in sizes() {
        let shapes = common::shapes(common::torus(n));
        let accel = Accel::build(&shapes);
        let (camera, bounce) = common::rays(&accel, &shapes, RAYS);
        bench_queries(c, &format!("rays_{n}"), &accel, [&camera, &bounce]);
    }
}

fn cornell_queries(c: &mut Criterion) {
    let scene = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.xml");
    let loaded = penumbra::loader::load_file(&scene, &[]).unwrap();
    let (camera, bounce) = common::scene_rays(&loaded.scene, RAYS);
    bench_queries(c, "rays_cornell_box", &loaded.scene.accel, [&camera, &bounce]);
}

/// Closest-hit and shadow queries of camera and bounce rays, in group `group`.
fn bench_queries(c: &mut Criterion, group: &str, accel: &Accel, [camera, bounce]: [&Vec<Ray>; 2]) {
    let mut group = c.benchmark_group(group);
    group.sample_size(10);
    for (name, rays) in [("camera", camera), ("bounce", bounce)] {
        group.throughput(Throughput::Elements(rays.len() as u64));
        group.bench_function(format!("closest_{name}"), |b| {
            b.iter(|| rays.iter().filter(|r| accel.intersect(r).is_some()).count())
        });
        group
            .bench_function(format!("shadow_{name}"), |b| b.iter(|| rays.iter().filter(|r| accel.occluded(r)).count()));
    }
    group.finish();
}

criterion_group!(benches, bvh_build, ray_queries, cornell_queries);
criterion_main!(benches);
