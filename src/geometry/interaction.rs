//! What an integrator knows about a ray's hit point.

use glam::{Vec2, Vec3};

use crate::math::{offset_ray_origin, Frame, Ray};

/// Relative shortening of shadow rays so they stop just before their target
/// (scale invariant: a fraction of the segment, not a distance).
pub const SHADOW_EPSILON: f32 = 1e-4;

/// A surface point hit by a ray.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    /// Ray parameter of the hit.
    pub t: f32,
    /// The point.
    pub p: Vec3,
    /// Absolute error bound of `p` per axis.
    pub p_error: Vec3,
    /// Unit geometric normal (the shape's orientation, not flipped toward the ray).
    pub n: Vec3,
    /// Shading frame (z = shading normal).
    pub shading: Frame,
    /// Direction toward the ray's origin, world space, unit.
    pub wi: Vec3,
    /// Index of the shape hit.
    pub shape: u32,
    /// Triangle index within the shape's mesh (0 for analytic shapes).
    pub triangle: u32,
    /// Barycentrics (b1, b2) of the hit in that triangle. Texture coordinates
    /// are not computed here but on demand ([`crate::scene::Scene::uv`]), so
    /// scenes without textures never pay for them.
    pub barycentric: Vec2,
}

impl SurfaceInteraction {
    /// A hit at ray parameter `t` on the analytic shape `shape` at the
    /// surface point (p, its error bound, geometric normal n): shading frame
    /// about n, no triangle.
    #[inline]
    pub fn analytic(t: f32, (p, p_error, n): (Vec3, Vec3, Vec3), wi: Vec3, shape: u32) -> Self {
        let shading = Frame::from_normal(n);
        Self { t, p, p_error, n, shading, wi, shape, triangle: 0, barycentric: Vec2::ZERO }
    }

    /// A ray leaving the surface in direction `d`, starting outside the
    /// point's error box.
    #[inline]
    pub fn spawn_ray(&self, d: Vec3) -> Ray {
        Ray::new(offset_ray_origin(self.p, self.p_error, self.n, d), d)
    }

    /// A shadow ray toward `target` (with its own error bound and normal), unit
    /// direction, stopping short of the target by [`SHADOW_EPSILON`].
    #[inline]
    pub fn spawn_ray_to(&self, target: Vec3, target_error: Vec3, target_n: Vec3) -> Ray {
        let d0 = target - self.p;
        let from = offset_ray_origin(self.p, self.p_error, self.n, d0);
        let to = offset_ray_origin(target, target_error, target_n, from - target);
        let d = to - from;
        let dist = d.length();
        let mut ray = Ray::new(from, d / dist);
        ray.tmax = dist * (1.0 - SHADOW_EPSILON);
        ray
    }

    /// A shadow ray toward infinity in direction `d` (directional and
    /// environment emitters).
    #[inline]
    pub fn spawn_ray_infinite(&self, d: Vec3) -> Ray {
        self.spawn_ray(d)
    }
}
