//! Rays.

use glam::Vec3;

/// A ray o + t·d for t in [tmin, tmax]. `d` need not be unit length; the
/// path tracer keeps it unit so that t is a distance.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    /// Origin.
    pub o: Vec3,
    /// Direction.
    pub d: Vec3,
    /// Start of the valid segment.
    pub tmin: f32,
    /// End of the valid segment (∞ for an unbounded ray).
    pub tmax: f32,
}

impl Ray {
    /// An unbounded ray from `o` along `d`.
    #[inline]
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Self { o, d, tmin: 0.0, tmax: f32::INFINITY }
    }

    /// The point at parameter t.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}
