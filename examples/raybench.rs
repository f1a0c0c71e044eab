//! Ray throughput on a scene: camera rays and diffuse bounce rays, closest
//! hit and shadow (occlusion) queries, on one thread.
//!     cargo run --release --example raybench -- SCENE.xml [-D k=v]
use std::time::Instant;

use penumbra::math::{Frame, Ray, Vec2};
use penumbra::sampling::{warp, Pcg32};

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
    let cam = &scene.camera;
    let mut rng = Pcg32::new(1, 1);
    let n: usize = std::env::var("RAYS").ok().and_then(|v| v.parse().ok()).unwrap_or(400_000);
    let camera_rays: Vec<Ray> = (0..n)
        .map(|_| cam.generate_ray(Vec2::new(rng.next_f32() * cam.width as f32, rng.next_f32() * cam.height as f32)))
        .collect();
    let mut bounce_rays = Vec::with_capacity(n);
    for r in &camera_rays {
        if let Some(si) = scene.intersect(r) {
            let f = Frame::from_normal(if si.n.dot(si.wi) > 0.0 { si.n } else { -si.n });
            let d = f.to_world(warp::sample_cosine_hemisphere(Vec2::new(rng.next_f32(), rng.next_f32())));
            bounce_rays.push(si.spawn_ray(d));
        }
    }
    for (name, rays) in [("camera", &camera_rays), ("bounce", &bounce_rays)] {
        let start = Instant::now();
        let mut hits = 0usize;
        for _ in 0..3 {
            for r in rays.iter() {
                hits += scene.accel.intersect(r).is_some() as usize;
            }
        }
        let closest = 3.0 * rays.len() as f64 / start.elapsed().as_secs_f64() / 1e6;
        let start = Instant::now();
        let mut blocked = 0usize;
        for _ in 0..3 {
            for r in rays.iter() {
                blocked += scene.accel.occluded(r) as usize;
            }
        }
        let shadow = 3.0 * rays.len() as f64 / start.elapsed().as_secs_f64() / 1e6;
        println!("{name:7} rays: closest hit {closest:6.2} Mrays/s, occlusion {shadow:6.2} Mrays/s ({hits} {blocked})");
    }
}
