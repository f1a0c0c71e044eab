//! Samplers: the source of every random number an integrator uses.
//!
//! A sampler is positioned on a (pixel, sample index) pair by
//! [`Sampler::start_sample`] and then hands out dimensions in order. Its state
//! depends only on the scene seed, the pixel and the sample index, never on
//! the thread or tile that renders it, so images are reproducible bit for bit.

use glam::{UVec2, Vec2};

use super::rng::{hash_combine, Pcg32};

/// A stream of sample values in [0, 1) for one (pixel, sample index).
pub trait Sampler {
    /// Positions the sampler on sample `index` of `pixel`.
    fn start_sample(&mut self, pixel: UVec2, index: u64);
    /// The next dimension.
    fn next_1d(&mut self) -> f32;
    /// The next two dimensions.
    fn next_2d(&mut self) -> Vec2;

    /// The next dimension, set aside for a number the caller may not need
    /// (Phong's lobe choice, needless on a diffuse hit): [`Self::resolve_1d`]
    /// gives the value [`Self::next_1d`] would have given here, and the
    /// dimensions after it are the same either way, so deferring never
    /// changes an image. Resolve before the next `start_sample`.
    type Deferred: Copy;
    /// Sets the next dimension aside.
    fn defer_1d(&mut self) -> Self::Deferred;
    /// The value of a set-aside dimension.
    fn resolve_1d(&self, deferred: Self::Deferred) -> f32;
}

/// Mitsuba's `independent` sampler: uncorrelated uniform numbers, one PCG32
/// stream per (seed, pixel, sample index).
#[derive(Clone, Debug)]
pub struct IndependentSampler {
    seed: u64,
    rng: Pcg32,
}

impl IndependentSampler {
    /// A sampler for the scene seed `seed`.
    pub fn new(seed: u64) -> Self {
        Self { seed, rng: Pcg32::new(seed, 0) }
    }
}

impl Sampler for IndependentSampler {
    #[inline]
    fn start_sample(&mut self, pixel: UVec2, index: u64) {
        let pixel_key = ((pixel.y as u64) << 32) | pixel.x as u64;
        let state = hash_combine(hash_combine(self.seed, pixel_key), index);
        self.rng = Pcg32::new(state, hash_combine(state, 0x5eed));
    }

    #[inline]
    fn next_1d(&mut self) -> f32 {
        self.rng.next_f32()
    }

    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        let x = self.rng.next_f32();
        Vec2::new(x, self.rng.next_f32())
    }

    /// A stream must be drawn in order: the number is drawn now (cheap).
    type Deferred = f32;
    #[inline]
    fn defer_1d(&mut self) -> f32 {
        self.rng.next_f32()
    }
    #[inline]
    fn resolve_1d(&self, deferred: f32) -> f32 {
        deferred
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_pixel_and_index_give_the_same_numbers() {
        let mut a = IndependentSampler::new(3);
        let mut b = IndependentSampler::new(3);
        b.start_sample(UVec2::new(9, 9), 5);
        b.next_2d();
        a.start_sample(UVec2::new(4, 2), 17);
        b.start_sample(UVec2::new(4, 2), 17);
        for _ in 0..10 {
            assert_eq!(a.next_1d(), b.next_1d());
        }
        a.start_sample(UVec2::new(4, 2), 18);
        b.start_sample(UVec2::new(2, 4), 17);
        assert_ne!(a.next_1d(), b.next_1d());
    }
}
