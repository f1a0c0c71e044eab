//! Shapes and their intersection, surface points and area sampling.

pub mod builtin_mesh;
mod cone;
mod cylinder;
mod disk;
mod hyperboloid;
mod implicit;
mod interaction;
mod mesh;
mod paraboloid;
mod parametric;
mod revolved;
mod sphere;
mod spherical_rectangle;
mod torus;
mod triangle;

pub use cone::Cone;
pub use cylinder::Cylinder;
pub use disk::Disk;
pub use hyperboloid::Hyperboloid;
pub use implicit::ImplicitSurface;
pub use interaction::{SurfaceInteraction, SHADOW_EPSILON};
pub use mesh::{AttributeRequest, TriangleMesh};
pub use paraboloid::Paraboloid;
pub use parametric::ParametricSurface;
pub use revolved::{Profile, SurfaceOfRevolution};
pub use sphere::{PositionSample, Sphere};
pub use spherical_rectangle::{RectangleSample, SphericalRectangle};
pub use torus::Torus;
pub use triangle::{barycentric_point_error, ShearParts, TriangleHit, TriangleRay};

use std::sync::Arc;

use glam::{Vec2, Vec3};

/// The geometry of one scene shape.
#[derive(Clone, Debug)]
pub enum ShapeGeometry {
    /// Triangles (obj, ply, rectangle, cube).
    Mesh(TriangleMesh),
    /// Analytic sphere.
    Sphere(Sphere),
    /// Analytic disk.
    Disk(Disk),
    /// Analytic open cylinder.
    Cylinder(Cylinder),
    /// The zero set of an expression in a box.
    Implicit(Arc<ImplicitSurface>),
    /// x(u, v) through a polished tessellation.
    Parametric(Arc<ParametricSurface>),
    /// Analytic surface of revolution (torus, cone, paraboloid, hyperboloid).
    Revolved(SurfaceOfRevolution),
}

/// A shape of the scene: geometry, material, and the area emitter on it.
#[derive(Clone, Debug)]
pub struct Shape {
    /// Geometry.
    pub geometry: ShapeGeometry,
    /// Index into the scene's materials.
    pub material: u32,
    /// Index into the scene's emitters when the shape emits.
    pub emitter: Option<u32>,
}

impl Shape {
    /// Surface area.
    pub fn area(&self) -> f32 {
        match &self.geometry {
            ShapeGeometry::Mesh(m) => m.area(),
            ShapeGeometry::Sphere(s) => s.area(),
            ShapeGeometry::Disk(d) => d.area,
            ShapeGeometry::Cylinder(c) => c.area(),
            ShapeGeometry::Implicit(s) => s.area(),
            ShapeGeometry::Parametric(s) => s.area(),
            ShapeGeometry::Revolved(s) => s.area(),
        }
    }

    /// Axis-aligned bounding box (min, max); a mesh's skips non-finite
    /// positions, and an empty mesh gives the inverted box (+∞, −∞).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        match &self.geometry {
            ShapeGeometry::Mesh(m) => m
                .positions
                .iter()
                .filter(|p| p.is_finite())
                .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(a, b), p| (a.min(*p), b.max(*p))),
            ShapeGeometry::Sphere(s) => (s.center - Vec3::splat(s.radius), s.center + Vec3::splat(s.radius)),
            ShapeGeometry::Disk(d) => d.bounds(),
            ShapeGeometry::Cylinder(c) => c.bounds(),
            ShapeGeometry::Parametric(s) => s.bounds(),
            ShapeGeometry::Implicit(s) => s.bounds(),
            ShapeGeometry::Revolved(s) => s.bounds(),
        }
    }

    /// Samples a point on the shape as seen from `reference`, density per
    /// steradian.
    #[inline]
    pub fn sample_direction(&self, reference: Vec3, u: Vec2) -> Option<PositionSample> {
        match &self.geometry {
            ShapeGeometry::Mesh(m) => m.sample_direction(reference, u),
            ShapeGeometry::Sphere(s) => s.sample_direction(reference, u),
            ShapeGeometry::Disk(d) => d.sample_direction(reference, u),
            ShapeGeometry::Cylinder(c) => c.sample_direction(reference, u),
            ShapeGeometry::Implicit(s) => s.sample_direction(reference, u),
            ShapeGeometry::Parametric(s) => s.sample_direction(reference, u),
            ShapeGeometry::Revolved(s) => s.sample_direction(reference, u),
        }
    }

    /// Mitsuba's texture coordinates of the surface point `p`, on triangle
    /// `triangle` at barycentrics `b` = (b1, b2) for a mesh (interpolated
    /// vertex uvs, or b itself without them), the sphere's (φ/2π, θ/π) and
    /// the disk's (r, φ/2π) in their object frames.
    #[inline]
    pub fn uv(&self, p: Vec3, triangle: u32, b: Vec2) -> Vec2 {
        match &self.geometry {
            ShapeGeometry::Mesh(m) => m.uv(triangle as usize, b),
            ShapeGeometry::Sphere(s) => s.uv(p),
            ShapeGeometry::Disk(d) => d.uv(p),
            ShapeGeometry::Cylinder(c) => c.uv(p),
            ShapeGeometry::Implicit(s) => s.uv(p),
            ShapeGeometry::Parametric(_) => b,
            ShapeGeometry::Revolved(s) => s.uv(p),
        }
    }

    /// [`Self::uv`] of a point that [`Self::sample_direction`] chose (a
    /// mesh's triangle and barycentrics found from the point).
    pub fn uv_of_sample(&self, sample: &PositionSample) -> Vec2 {
        match &self.geometry {
            ShapeGeometry::Mesh(m) => {
                let (i, b) = m.locate(sample.p, sample.triangle as usize);
                m.uv(i, b)
            }
            ShapeGeometry::Parametric(s) => s.uv_of_sample(sample),
            _ => self.uv(sample.p, 0, Vec2::ZERO),
        }
    }

    /// Density per steradian at `reference` of [`Self::sample_direction`]
    /// choosing `point`.
    #[inline]
    pub fn pdf_direction(&self, reference: Vec3, point: &EmitterPoint) -> f32 {
        match &self.geometry {
            ShapeGeometry::Mesh(m) => m.pdf_direction(reference, point),
            ShapeGeometry::Sphere(s) => s.pdf_direction(reference, point),
            ShapeGeometry::Disk(d) => d.pdf_direction(point),
            ShapeGeometry::Cylinder(c) => c.pdf_direction(point),
            ShapeGeometry::Implicit(s) => s.pdf_direction(reference, point),
            ShapeGeometry::Parametric(s) => s.pdf_direction(point),
            ShapeGeometry::Revolved(s) => s.pdf_direction(point),
        }
    }
}

/// A point on an emitter as seen from a reference point.
#[derive(Clone, Copy, Debug)]
pub struct EmitterPoint {
    /// The point.
    pub p: Vec3,
    /// Geometric normal there.
    pub n: Vec3,
    /// Distance from the reference point.
    pub distance: f32,
    /// Unit direction from the reference point to `p`.
    pub direction: Vec3,
    /// The hit's [`SurfaceInteraction::barycentric`] (a `parametric`
    /// surface's normalized (u, v), which its density needs); zero for a
    /// point no ray found.
    pub barycentric: Vec2,
}

impl EmitterPoint {
    /// The point `p` (normal `n`) seen from `reference`.
    #[inline]
    pub fn between(reference: Vec3, p: Vec3, n: Vec3) -> Self {
        let d = p - reference;
        let distance = d.length();
        Self { p, n, distance, direction: d / distance, barycentric: Vec2::ZERO }
    }

    /// A direction to infinity (an environment emitter's point).
    #[inline]
    pub fn escaped(direction: Vec3) -> Self {
        Self { p: Vec3::ZERO, n: Vec3::ZERO, distance: f32::INFINITY, direction, barycentric: Vec2::ZERO }
    }

    /// The point `si` that a unit-direction ray found (at distance `si.t`,
    /// in direction −`si.wi`): distance and direction come from the ray
    /// itself, not from differences of rounded positions, which lose
    /// precision for nearby points.
    #[inline]
    pub fn hit(si: &SurfaceInteraction) -> Self {
        Self { p: si.p, n: si.n, distance: si.t, direction: -si.wi, barycentric: si.barycentric }
    }
}

impl PositionSample {
    /// The point (p, its error bound, normal n) chosen uniformly by area on
    /// a surface of area `area`, with its density per steradian at
    /// `reference`; None where that density is 0 or infinite.
    #[inline]
    pub fn uniform_by_area(reference: Vec3, (p, p_error, n): (Vec3, Vec3, Vec3), area: f32) -> Option<Self> {
        let pdf = area_to_solid_angle(1.0 / area, &EmitterPoint::between(reference, p, n));
        (pdf > 0.0 && pdf.is_finite()).then_some(Self { p, p_error, n, pdf_solid_angle: pdf, triangle: 0 })
    }
}

/// Converts a density per unit area at `point` to a density per steradian
/// at the reference point: pdf_A · d² / |cos θ|, with θ between the
/// emitter's normal and the direction. This is the one place where area
/// densities become solid-angle densities.
#[inline]
pub fn area_to_solid_angle(pdf_area: f32, point: &EmitterPoint) -> f32 {
    let cos = point.n.dot(point.direction).abs();
    if !(cos > 0.0 && point.distance > 0.0) {
        return 0.0;
    }
    pdf_area * point.distance * point.distance / cos
}
