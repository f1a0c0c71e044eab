//! Scene generators and query rays shared by the benchmarks (and by
//! examples/raybench.rs, which includes this file).
#![allow(dead_code)]

use penumbra::accel::Accel;
use penumbra::bsdf::{Bsdf, Diffuse, Material};
use penumbra::geometry::{Shape, ShapeGeometry, TriangleMesh};
use penumbra::math::{Frame, Ray, Rgb, Vec2, Vec3};
use penumbra::sampling::{warp, Pcg32};
use penumbra::scene::Scene;

/// A bumpy torus tessellated into about `triangles` triangles: a closed,
/// curved mesh with a realistic spread of triangle sizes.
pub fn torus(triangles: usize) -> TriangleMesh {
    let side = ((triangles / 2) as f64).sqrt().round().max(3.0) as usize;
    let (n, m) = (side, side);
    let mut rng = Pcg32::new(4, 4);
    let mut positions = Vec::with_capacity(n * m);
    for i in 0..n {
        for j in 0..m {
            let (u, v) = (i as f32 / n as f32 * std::f32::consts::TAU, j as f32 / m as f32 * std::f32::consts::TAU);
            let r = 0.35 * (1.0 + 0.05 * (rng.next_f32() - 0.5));
            let center = Vec3::new(u.cos(), 0.0, u.sin());
            let p = center * (1.0 + r * v.cos()) + Vec3::new(0.0, r * v.sin(), 0.0);
            positions.push(p);
        }
    }
    let mut tris = Vec::with_capacity(2 * n * m);
    for i in 0..n {
        for j in 0..m {
            let a = (i * m + j) as u32;
            let b = (((i + 1) % n) * m + j) as u32;
            let c = (i * m + (j + 1) % m) as u32;
            let d = (((i + 1) % n) * m + (j + 1) % m) as u32;
            tris.push([a, b, d]);
            tris.push([a, d, c]);
        }
    }
    TriangleMesh::new(positions, None, None, tris, false)
}

/// Shapes for one mesh.
pub fn shapes(mesh: TriangleMesh) -> Vec<Shape> {
    vec![Shape { geometry: ShapeGeometry::Mesh(mesh), material: 0, emitter: None }]
}

/// A white diffuse material.
pub fn white() -> Material {
    Material::new(Bsdf::Diffuse(Diffuse { reflectance: Rgb::splat(0.8) }), false)
}

/// `count` camera rays from (0, 2.5, 2.5) toward the torus (coherent), and
/// `count` diffuse bounce rays from where they hit (incoherent).
pub fn rays(accel: &Accel, shapes: &[Shape], count: usize) -> (Vec<Ray>, Vec<Ray>) {
    let eye = Vec3::new(0.0, 2.5, 2.5);
    let forward = (-eye).normalize();
    let frame = penumbra::math::Frame::from_normal(forward);
    let mut rng = Pcg32::new(9, 9);
    let camera: Vec<Ray> = (0..count)
        .map(|k| {
            let (x, y) = ((k % 256) as f32 / 256.0 - 0.5, (k / 256 % 256) as f32 / 256.0 - 0.5);
            Ray::new(eye, frame.to_world(Vec3::new(x * 1.2, y * 1.2, 1.0)).normalize())
        })
        .collect();
    let mut bounce = Vec::with_capacity(count);
    let ShapeGeometry::Mesh(mesh) = &shapes[0].geometry else { unreachable!() };
    for r in camera.iter().cycle().take(count * 4) {
        if bounce.len() == count {
            break;
        }
        if let Some(hit) = accel.intersect(r) {
            let n = mesh.face_normal(hit.triangle as usize);
            let n = if n.dot(r.d) < 0.0 { n } else { -n };
            let p = r.at(hit.t) + n * 1e-4;
            let d = Frame::from_normal(n)
                .to_world(warp::sample_cosine_hemisphere(Vec2::new(rng.next_f32(), rng.next_f32())));
            bounce.push(Ray::new(p, d));
        }
    }
    (camera, bounce)
}

/// `count` camera rays of `scene` (uniform over its film: coherent) and a
/// diffuse bounce ray from each one's hit (cosine-distributed about the
/// normal facing the camera ray: incoherent).
pub fn scene_rays(scene: &Scene, count: usize) -> (Vec<Ray>, Vec<Ray>) {
    let cam = &scene.camera.as_perspective().expect("a perspective camera");
    let mut rng = Pcg32::new(1, 1);
    let camera: Vec<Ray> = (0..count)
        .map(|_| cam.generate_ray(Vec2::new(rng.next_f32() * cam.width as f32, rng.next_f32() * cam.height as f32)))
        .collect();
    let mut bounce = Vec::with_capacity(count);
    for r in &camera {
        if let Some(si) = scene.intersect(r) {
            let f = Frame::from_normal(if si.n.dot(si.wi) > 0.0 { si.n } else { -si.n });
            let d = f.to_world(warp::sample_cosine_hemisphere(Vec2::new(rng.next_f32(), rng.next_f32())));
            bounce.push(si.spawn_ray(d));
        }
    }
    (camera, bounce)
}
