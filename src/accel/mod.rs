//! Ray queries over the whole scene: one `obvhs` BVH over every triangle of
//! every mesh, and one over the analytic shapes (spheres, disks). Each is built
//! only when the scene has such primitives.
//!
//! Primitives are stored in BVH order, so the traversal closure indexes them
//! directly with the id obvhs passes in.

use std::time::Duration;

use glam::{Vec3, Vec3A};

mod coincident;
mod packet;
mod wide;
use obvhs::{aabb::Aabb, bvh2::Bvh2, ray::Ray as BvhRay, triangle::Triangle, Boundable, BvhBuildParams};

use std::sync::Arc;

use crate::geometry::{
    Cylinder, Disk, ImplicitSurface, ParametricSurface, Shape, ShapeGeometry, Sphere, SurfaceOfRevolution, TriangleRay,
};
use crate::math::{gamma, Ray};

/// Runs `$body` with `$stack` bound to a traversal stack of at least
/// `$size` entries: inline for the usual depths, on the heap for
/// pathological BVHs.
macro_rules! with_traversal_stack {
    ($size:expr, $stack:ident, $body:block) => {
        match $size {
            s if s <= 64 => {
                let mut $stack = wide::InlineStack::<64>::new();
                $body
            }
            s if s <= 256 => {
                let mut $stack = wide::InlineStack::<256>::new();
                $body
            }
            s => {
                let mut $stack = obvhs::faststack::HeapStack::<u64>::new_with_capacity(s);
                $body
            }
        }
    };
}

/// A triangle's owner: shape index and triangle index within its mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TriangleId {
    /// Shape index.
    pub shape: u32,
    /// Triangle index inside the shape's mesh.
    pub triangle: u32,
}

/// What a closest-hit query found.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Ray parameter.
    pub t: f32,
    /// Shape index.
    pub shape: u32,
    /// Triangle index within the mesh (0 for analytic shapes).
    pub triangle: u32,
    /// Barycentrics of vertices 1 and 2 (triangles only).
    pub b1: f32,
    /// See `b1`.
    pub b2: f32,
}

#[derive(Clone, Debug)]
enum Analytic {
    Sphere(Sphere),
    Disk(Disk),
    Cylinder(Cylinder),
    Implicit(Arc<ImplicitSurface>),
    Parametric(Arc<ParametricSurface>),
    Revolved(SurfaceOfRevolution),
}

#[derive(Clone, Debug)]
struct AnalyticPrimitive {
    shape: u32,
    geometry: Analytic,
}

impl Boundable for AnalyticPrimitive {
    fn aabb(&self) -> Aabb {
        let (lo, hi) = match &self.geometry {
            Analytic::Sphere(s) => (s.center - Vec3::splat(s.radius), s.center + Vec3::splat(s.radius)),
            Analytic::Disk(d) => d.bounds(),
            Analytic::Cylinder(c) => c.bounds(),
            Analytic::Implicit(s) => s.bounds(),
            Analytic::Parametric(s) => s.bounds(),
            Analytic::Revolved(s) => s.bounds(),
        };
        // Pad by a few ulps so flat or rounded boxes still contain the surface.
        let pad = (hi - lo).abs().max(lo.abs().max(hi.abs())) * 1e-6;
        Aabb::new(Vec3A::from(lo - pad), Vec3A::from(hi + pad))
    }
}

impl AnalyticPrimitive {
    #[inline]
    fn intersect(&self, ray: &Ray) -> Option<f32> {
        match &self.geometry {
            Analytic::Sphere(s) => s.intersect(ray),
            Analytic::Disk(d) => d.intersect(ray),
            Analytic::Cylinder(c) => c.intersect(ray),
            Analytic::Implicit(s) => s.intersect(ray),
            Analytic::Parametric(s) => s.intersect(ray),
            Analytic::Revolved(s) => s.intersect(ray),
        }
    }
}

struct TriangleAccel {
    /// obvhs' binary SAH BVH collapsed to nodes of `wide::WIDTH` children.
    bvh: wide::WideBvh,
    /// Triangle vertices in BVH order, structure of arrays for 4-wide tests.
    soa: packet::TriangleSoa,
    ids: Vec<TriangleId>,
}

struct AnalyticAccel {
    bvh: Bvh2,
    primitives: Vec<AnalyticPrimitive>,
}

/// Statistics of what was built.
#[derive(Clone, Copy, Debug, Default)]
pub struct AccelStats {
    /// Triangles in the triangle BVH (0 = none built).
    pub triangles: usize,
    /// Analytic shapes in their BVH (0 = none built).
    pub analytic: usize,
    /// Wall time of the builds.
    pub build_time: Duration,
    /// Bytes held by the acceleration structures (nodes, BVH-ordered
    /// primitive copies and ids), not counting the meshes themselves.
    pub memory_bytes: usize,
    /// Levels of the triangle BVH (0 = none built): O(log n), also for
    /// duplicated triangles.
    pub triangle_depth: usize,
    /// Most triangles in one leaf of the triangle BVH.
    pub largest_leaf: usize,
}

/// The scene's ray-query structure.
#[derive(Default)]
pub struct Accel {
    triangles: Option<TriangleAccel>,
    analytic: Option<AnalyticAccel>,
    /// What was built and how long it took.
    pub stats: AccelStats,
}

impl Accel {
    /// Builds the BVHs the shapes need.
    pub fn build(shapes: &[Shape]) -> Self {
        let start = std::time::Instant::now();
        let mut tris = Vec::new();
        let mut ids = Vec::new();
        let mut analytic = Vec::new();
        for (shape_index, shape) in shapes.iter().enumerate() {
            let shape_index = shape_index as u32;
            match &shape.geometry {
                ShapeGeometry::Mesh(mesh) => {
                    for i in 0..mesh.triangles.len() {
                        let [a, b, c] = mesh.vertices(i);
                        tris.push(Triangle { v0: a.into(), v1: b.into(), v2: c.into() });
                        ids.push(TriangleId { shape: shape_index, triangle: i as u32 });
                    }
                }
                ShapeGeometry::Sphere(s) => {
                    analytic.push(AnalyticPrimitive { shape: shape_index, geometry: Analytic::Sphere(*s) })
                }
                ShapeGeometry::Disk(d) => {
                    analytic.push(AnalyticPrimitive { shape: shape_index, geometry: Analytic::Disk(*d) })
                }
                ShapeGeometry::Cylinder(c) => {
                    analytic.push(AnalyticPrimitive { shape: shape_index, geometry: Analytic::Cylinder(*c) })
                }
                ShapeGeometry::Implicit(s) => {
                    analytic.push(AnalyticPrimitive { shape: shape_index, geometry: Analytic::Implicit(Arc::clone(s)) })
                }
                ShapeGeometry::Parametric(s) => analytic
                    .push(AnalyticPrimitive { shape: shape_index, geometry: Analytic::Parametric(Arc::clone(s)) }),
                ShapeGeometry::Revolved(s) => {
                    analytic.push(AnalyticPrimitive { shape: shape_index, geometry: Analytic::Revolved(*s) })
                }
            }
        }
        let mut stats = AccelStats { triangles: tris.len(), analytic: analytic.len(), ..Default::default() };
        let triangles = (!tris.is_empty()).then(|| {
            // obvhs's slab test is not conservative: a ray through a vertex
            // that sits on its box's boundary can miss the box by a rounding
            // error and leak through a closed mesh. Pad every box by more than
            // the slab test's error, ~3ε·distance, with distances bounded by
            // twice the largest coordinate (render space puts the camera at
            // the origin).
            let extent =
                tris.iter().fold(0.0f32, |m, t| m.max(t.v0.abs().max(t.v1.abs()).max(t.v2.abs()).max_element()));
            let pad = Vec3A::splat(extent * 2.0 * gamma(8));
            let boxes: Vec<Aabb> = tris
                .iter()
                .map(|t| Aabb::new(t.v0.min(t.v1).min(t.v2) - pad, t.v0.max(t.v1).max(t.v2) + pad))
                .collect();
            // Leaves merged by obvhs's SAH collapse at a traversal cost of
            // 2 triangle tests per node, not its default 3: smaller leaves
            // suit the 8-wide nodes (callgrind, render only: Cornell box
            // 32²×16 spp −7.2%, bunny 2 spp −1.6%; 1, 1.5, 4 and leaves
            // of 4 were no better; images bit-identical).
            let params = BvhBuildParams { collapse_traversal_cost: 2.0, ..BvhBuildParams::medium_build() };
            // Bvh2, not CwBvh: obvhs 0.4's CwBvh node test clamps t to an
            // absolute 1e-4 (cwbvh/node.rs EPSILON), which misses whole scenes
            // at small scales (tests/stiff.rs fails with it), although it
            // needed 30% fewer instructions on the Cornell box.
            let binary = coincident::build_binary(&boxes, params);
            let bvh = wide::WideBvh::from_binary(&binary);
            let order = &binary.primitive_indices;
            let vertices: Vec<[Vec3; 3]> = order
                .iter()
                .map(|&i| {
                    let t = &tris[i as usize];
                    [Vec3::from(t.v0), Vec3::from(t.v1), Vec3::from(t.v2)]
                })
                .collect();
            let soa = packet::TriangleSoa::new(&vertices);
            let ids = order.iter().map(|&i| ids[i as usize]).collect();
            TriangleAccel { bvh, soa, ids }
        });
        let analytic = (!analytic.is_empty()).then(|| {
            let bvh =
                obvhs::bvh2::builder::build_bvh2(&analytic, BvhBuildParams::medium_build(), &mut Duration::default());
            let primitives = bvh.primitive_indices.iter().map(|&i| analytic[i as usize].clone()).collect();
            AnalyticAccel { bvh, primitives }
        });
        if let Some(t) = &triangles {
            (stats.triangle_depth, stats.largest_leaf) = (t.bvh.depth(), t.bvh.largest_leaf());
        }
        stats.build_time = start.elapsed();
        stats.memory_bytes = triangles.as_ref().map_or(0, |t| {
            t.bvh.memory_bytes() + t.soa.memory_bytes() + t.ids.len() * std::mem::size_of::<TriangleId>()
        }) + analytic.as_ref().map_or(0, |a| {
            a.bvh.nodes.len() * std::mem::size_of::<obvhs::bvh2::node::Bvh2Node>()
                + a.primitives.len() * std::mem::size_of::<AnalyticPrimitive>()
        });
        Self { triangles, analytic, stats }
    }

    /// The closest hit along the ray within (tmin, tmax).
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut tmax = ray.tmax;
        if let Some(acc) = &self.triangles {
            let tri_ray = TriangleRay::new(ray.o, ray.d);
            let tmin = ray.tmin;
            let mut found: Option<(usize, crate::geometry::TriangleHit)> = None;
            let slab_ray = wide::SlabRay::new(ray.o, ray.d);
            with_traversal_stack!(acc.bvh.stack_size(), stack, {
                acc.bvh.closest(&mut stack, &slab_ray, tmax, |first, count, t_max| {
                    let h = packet::closest(&acc.soa, &tri_ray, first as usize, count as usize, tmin, t_max)?;
                    found = Some(h);
                    Some(h.1.t)
                })
            });
            if let Some((i, h)) = found {
                let id = acc.ids[i];
                tmax = h.t;
                best = Some(Hit { t: h.t, shape: id.shape, triangle: id.triangle, b1: h.b1, b2: h.b2 });
            }
        }
        if let Some(acc) = &self.analytic {
            let mut hit = obvhs::ray::RayHit::none();
            let mut query = *ray;
            query.tmax = tmax;
            if acc.bvh.ray_traverse(to_bvh_ray(ray, tmax), &mut hit, |r, id| {
                query.tmax = r.tmax;
                acc.primitives[id].intersect(&query).unwrap_or(f32::INFINITY)
            }) {
                let prim = &acc.primitives[hit.primitive_id as usize];
                best = Some(Hit { t: hit.t, shape: prim.shape, triangle: 0, b1: 0.0, b2: 0.0 });
            }
        }
        best
    }

    /// True when something blocks the ray within (tmin, tmax).
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        if let Some(acc) = &self.triangles {
            let tri_ray = TriangleRay::new(ray.o, ray.d);
            let tmin = ray.tmin;
            let slab_ray = wide::SlabRay::new(ray.o, ray.d);
            let blocked = with_traversal_stack!(acc.bvh.stack_size(), stack, {
                acc.bvh.any(&mut stack, &slab_ray, ray.tmax, |first, count, t_max| {
                    packet::any(&acc.soa, &tri_ray, first as usize, count as usize, tmin, t_max)
                })
            });
            if blocked {
                return true;
            }
        }
        if let Some(acc) = &self.analytic {
            let missed = acc.bvh.ray_traverse_miss(to_bvh_ray(ray, ray.tmax), |_, id| {
                acc.primitives[id].intersect(ray).unwrap_or(f32::INFINITY)
            });
            if !missed {
                return true;
            }
        }
        false
    }
}

#[inline]
fn to_bvh_ray(ray: &Ray, tmax: f32) -> BvhRay {
    BvhRay::new(Vec3A::from(ray.o), Vec3A::from(ray.d), ray.tmin, tmax)
}
