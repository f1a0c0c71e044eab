//! A padded, Owen-scrambled (0,2)-sequence sampler: Mitsuba's `ldsampler`
//! idea (Kollig & Keller 2002) with pbrt-v4's fast Owen scrambling.
//!
//! Each pair of dimensions gets the first two dimensions of the Sobol
//! sequence — van der Corput (bit reversal) and Sobol's second dimension,
//! together a (0,2)-sequence, so the pixel's first 2^k samples are
//! stratified in every elementary interval of the pair — Owen-scrambled with
//! a seed hashed from (scene seed, pixel, dimension). Different dimension
//! pairs are decorrelated by their independent scrambles ("padding"), and
//! different pixels by theirs. Owen scrambling keeps the stratification and
//! makes every point uniformly distributed, so estimates stay unbiased.

use glam::{UVec2, Vec2};

use super::rng::hash_combine;
use super::sampler::Sampler;

/// Columns of the generator matrix of Sobol's second dimension (the
/// "Pascal matrix" mod 2): c₀ = 2³¹, c_k = c_{k−1} ⊕ (c_{k−1} >> 1).
const SOBOL_DIMENSION_1: [u32; 32] = {
    let mut m = [0u32; 32];
    m[0] = 1 << 31;
    let mut k = 1;
    while k < 32 {
        m[k] = m[k - 1] ^ (m[k - 1] >> 1);
        k += 1;
    }
    m
};

/// The i-th point of Sobol's second dimension as 32 fixed-point bits.
#[inline]
fn sobol_dimension_1(mut i: u32) -> u32 {
    let mut v = 0;
    let mut k = 0;
    while i != 0 {
        if i & 1 != 0 {
            v ^= SOBOL_DIMENSION_1[k];
        }
        i >>= 1;
        k += 1;
    }
    v
}

/// pbrt-v4's FastOwenScrambler: a hash-based approximation of nested
/// uniform (Owen) scrambling of the bits of `v` (Laine & Karras 2011 style).
#[inline]
fn owen_scramble(v: u32, seed: u32) -> u32 {
    let mut v = v.reverse_bits();
    v ^= v.wrapping_mul(0x3d20adea);
    v = v.wrapping_add(seed);
    v = v.wrapping_mul((seed >> 16) | 1);
    v ^= v.wrapping_mul(0x05526c56);
    v ^= v.wrapping_mul(0x53a22864);
    v.reverse_bits()
}

#[inline]
fn to_unit(bits: u32) -> f32 {
    // 24 bits so the value is exactly representable and < 1.
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Padded Owen-scrambled (0,2)-sequence sampler (Mitsuba's `ldsampler`).
#[derive(Clone, Debug)]
pub struct SobolSampler {
    seed: u64,
    pixel_hash: u64,
    index: u32,
    dimension: u32,
}

impl SobolSampler {
    /// A sampler for the scene seed `seed`.
    pub fn new(seed: u64) -> Self {
        Self { seed, pixel_hash: 0, index: 0, dimension: 0 }
    }

    #[inline]
    fn scramble_seed(&self, dimension: u32) -> u32 {
        let h = hash_combine(self.pixel_hash, dimension as u64);
        (h ^ (h >> 32)) as u32
    }
}

impl Sampler for SobolSampler {
    #[inline]
    fn start_sample(&mut self, pixel: UVec2, index: u64) {
        let pixel_key = ((pixel.y as u64) << 32) | pixel.x as u64;
        self.pixel_hash = hash_combine(hash_combine(self.seed, 0x1d5a_3b1e), pixel_key);
        // Beyond 2³² samples per pixel the sequence repeats with a new scramble.
        let epoch = index >> 32;
        if epoch != 0 {
            self.pixel_hash = hash_combine(self.pixel_hash, epoch);
        }
        self.index = index as u32;
        self.dimension = 0;
    }

    #[inline]
    fn next_1d(&mut self) -> f32 {
        let d = self.dimension;
        self.dimension += 1;
        to_unit(owen_scramble(self.index.reverse_bits(), self.scramble_seed(d)))
    }

    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        let d = self.dimension;
        self.dimension += 2;
        let x = owen_scramble(self.index.reverse_bits(), self.scramble_seed(d));
        let y = owen_scramble(sobol_dimension_1(self.index), self.scramble_seed(d + 1));
        Vec2::new(to_unit(x), to_unit(y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first 2^k points of every dimension pair are stratified: each of
    /// the 2^k elementary intervals of shape 2^-a × 2^-(k−a) holds exactly
    /// one point (a (0,2)-sequence survives Owen scrambling).
    #[test]
    fn pairs_are_0_2_nets_after_scrambling() {
        let mut s = SobolSampler::new(42);
        for k in [4u32, 6, 8] {
            let n = 1u32 << k;
            let mut points = vec![Vec::new(); 3];
            for i in 0..n {
                s.start_sample(UVec2::new(3, 7), i as u64);
                for p in points.iter_mut() {
                    p.push(s.next_2d());
                }
            }
            for pts in &points {
                for a in 0..=k {
                    let (nx, ny) = (1u32 << a, 1u32 << (k - a));
                    let mut seen = vec![false; n as usize];
                    for p in pts {
                        let cell = ((p.x * nx as f32) as u32).min(nx - 1) * ny + ((p.y * ny as f32) as u32).min(ny - 1);
                        assert!(!seen[cell as usize], "k {k}, a {a}: two points in one interval");
                        seen[cell as usize] = true;
                    }
                }
            }
        }
    }

    /// Scrambles differ between pixels and dimensions, and the mean of any
    /// dimension over many pixels is 1/2 (uniform marginals).
    #[test]
    fn decorrelated_and_uniform() {
        let mut s = SobolSampler::new(1);
        let mut sum = [0.0f64; 4];
        let n = 4096;
        for p in 0..n {
            s.start_sample(UVec2::new(p % 64, p / 64), 0);
            let a = s.next_2d();
            let b = s.next_2d();
            for (k, v) in [a.x, a.y, b.x, b.y].iter().enumerate() {
                sum[k] += *v as f64;
            }
        }
        // σ of a mean of n uniforms is 1/sqrt(12 n) ≈ 0.0045; 5σ bound.
        for m in sum {
            assert!((m / n as f64 - 0.5).abs() < 0.023, "{m}");
        }
        s.start_sample(UVec2::new(0, 0), 0);
        let first = s.next_2d();
        s.start_sample(UVec2::new(1, 0), 0);
        assert_ne!(first, s.next_2d());
    }
}
