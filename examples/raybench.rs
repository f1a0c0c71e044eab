//! Ray throughput on a scene: camera rays and diffuse bounce rays, closest
//! hit and shadow (occlusion) queries, on one thread (best of 7 passes).
//!     cargo run --release --example raybench -- SCENE.xml [-D k=v]
//! With RAYS_OUT=PREFIX it also writes the rays to PREFIX.camera.f32 and
//! PREFIX.bounce.f32 (per ray: origin xyz, direction xyz, little-endian f32)
//! and prints its hit counts, for tracing the same rays with Mitsuba
//! (compare/ray_throughput.py).
use std::time::Instant;

use penumbra::math::Ray;

#[path = "../benches/common.rs"]
mod common;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = std::path::PathBuf::from(&args[0]);
    let defines: Vec<(String, String)> = args[1..]
        .chunks(2)
        .filter(|c| c[0] == "-D")
        .filter_map(|c| c[1].split_once('=').map(|(a, b)| (a.to_string(), b.to_string())))
        .collect();
    let loaded = penumbra::loader::load_file(&path, &defines).unwrap();
    let scene = &loaded.scene;
    let n: usize = std::env::var("RAYS").ok().and_then(|v| v.parse().ok()).unwrap_or(400_000);
    let (camera_rays, bounce_rays) = common::scene_rays(scene, n);
    for (name, rays) in [("camera", &camera_rays), ("bounce", &bounce_rays)] {
        if let Ok(prefix) = std::env::var("RAYS_OUT") {
            let bytes: Vec<u8> = rays
                .iter()
                .flat_map(|r| [r.o.x, r.o.y, r.o.z, r.d.x, r.d.y, r.d.z])
                .flat_map(f32::to_le_bytes)
                .collect();
            std::fs::write(format!("{prefix}.{name}.f32"), bytes).unwrap();
        }
        let (closest, hits) = best_rate(rays, |r| scene.accel.intersect(r).is_some());
        let (shadow, blocked) = best_rate(rays, |r| scene.accel.occluded(r));
        println!("{name:7} rays: closest hit {closest:6.2} Mrays/s, occlusion {shadow:6.2} Mrays/s ({hits} {blocked})");
    }
}

/// Mrays/s of `query` over `rays`, best of 7 passes (this machine's speed
/// varies between runs), and how many rays it was true for.
fn best_rate(rays: &[Ray], query: impl Fn(&Ray) -> bool) -> (f64, usize) {
    const PASSES: usize = 7;
    let mut best = 0.0f64;
    let mut count = 0usize;
    for _ in 0..PASSES {
        let start = Instant::now();
        count = rays.iter().filter(|r| query(r)).count();
        best = best.max(rays.len() as f64 / start.elapsed().as_secs_f64() / 1e6);
    }
    (best, count)
}
