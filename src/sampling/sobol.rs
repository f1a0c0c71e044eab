//! A padded, Owen-scrambled (0,2)-sequence sampler: Mitsuba's `ldsampler`
//! idea (Kollig & Keller 2002) with pbrt-v4's fast Owen scrambling.
//!
//! Each pair of dimensions gets the first two dimensions of the Sobol
//! sequence — van der Corput (bit reversal) and Sobol's second dimension,
//! together a (0,2)-sequence, so the pixel's first 2^k samples are
//! stratified in every elementary interval of the pair — Owen-scrambled with
//! a seed hashed from (scene seed, pixel, dimension). Different pixels are
//! decorrelated by their scrambles. Owen scrambling keeps the stratification
//! and makes every point uniformly distributed, so estimates stay unbiased.
//!
//! **Padding**: scrambles alone do not decorrelate the dimension pairs of
//! one pixel — sample i would use the same (0,2) point index in every pair,
//! and the scrambles preserve the net structure, so the leading digits of
//! pair A determine those of pair B (for 256 samples the 2-D projection
//! (A.x, B.x) fills only 8 of the 64 cells of an 8×8 grid), and the
//! per-pixel error stops falling as 1/N (measured: relMSE flattening at
//! 2.7e-3 on the Cornell box at 256 spp, worse than independent sampling).
//! So each pair also permutes the sample index, as Mitsuba's `ldsampler`
//! does — but within aligned power-of-two blocks, i ∈ [2^k, 2^{k+1}) ↦
//! 2^k + π_{d,k}(i − 2^k) with π a seeded nested-uniform permutation: every
//! prefix [0, 2^k) of the sample indices is still mapped onto itself, so the
//! first 2^k samples of each pair remain a complete net, and the values
//! depend on (pixel, sample index, dimension) only, never on the sample
//! count: progressive passes, resumed renders and sample ranges stay exact
//! parts of one render.

use glam::{UVec2, Vec2};

use super::rng::{hash_combine, mix64};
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

/// The generator matrix with its columns bit-reversed, applied byte by
/// byte: `REVERSED_SOBOL_DIMENSION_1_BYTES[b][x]` is the XOR of the reversed
/// columns 8b + j over the set bits j of x. The matrix is linear over GF(2),
/// so reverse(v(i)) is the XOR of four lookups (4 KiB, in L1) — no loop
/// whose trip count, and branch misses, grow with the sample index — and it
/// comes already reversed, as the Owen scramble wants it.
const REVERSED_SOBOL_DIMENSION_1_BYTES: [[u32; 256]; 4] = {
    let mut table = [[0u32; 256]; 4];
    let mut b = 0;
    while b < 4 {
        let mut x = 0;
        while x < 256 {
            let mut v = 0;
            let mut j = 0;
            while j < 8 {
                if x & (1 << j) != 0 {
                    v ^= SOBOL_DIMENSION_1[8 * b + j].reverse_bits();
                }
                j += 1;
            }
            table[b][x] = v;
            x += 1;
        }
        b += 1;
    }
    table
};

/// The i-th point of Sobol's second dimension as 32 fixed-point bits,
/// bit-reversed: reverse(v), v = ⊕_k i_k c_k.
#[inline]
fn reversed_sobol_dimension_1(i: u32) -> u32 {
    let t = &REVERSED_SOBOL_DIMENSION_1_BYTES;
    t[0][(i & 0xff) as usize]
        ^ t[1][((i >> 8) & 0xff) as usize]
        ^ t[2][((i >> 16) & 0xff) as usize]
        ^ t[3][(i >> 24) as usize]
}

/// Laine & Karras' hash on bit-reversed fixed point (pbrt-v4's
/// FastOwenScrambler without its two reversals): bit j of the result is bit
/// j of `reversed` flipped by a function of the bits below j only, i.e. of
/// the binary digits *above* it in the unreversed fraction. That is the
/// nested (Owen) structure.
#[inline]
fn laine_karras_permutation(mut reversed: u32, seed: u32) -> u32 {
    reversed ^= reversed.wrapping_mul(0x3d20adea);
    reversed = reversed.wrapping_add(seed);
    reversed = reversed.wrapping_mul((seed >> 16) | 1);
    reversed ^= reversed.wrapping_mul(0x05526c56);
    reversed ^= reversed.wrapping_mul(0x53a22864);
    reversed
}

/// pbrt-v4's FastOwenScrambler: a hash-based approximation of nested
/// uniform (Owen) scrambling of the bits of `v` (Laine & Karras 2011 style).
#[inline]
fn owen_scramble(v: u32, seed: u32) -> u32 {
    laine_karras_permutation(v.reverse_bits(), seed).reverse_bits()
}

/// The padding permutation of sample index `i` for one dimension pair:
/// a bijection of each aligned block [2^k, 2^{k+1}) (and 0 ↦ 0). The k
/// offset bits, as the leading digits of a binary fraction, are Owen-
/// scrambled: each digit's flip depends only on the digits above it, so the
/// leading k digits stay a bijection of [0, 2^k).
#[inline]
fn permute_in_block(i: u32, seed: u32) -> u32 {
    if i < 2 {
        return i;
    }
    let k = 31 - i.leading_zeros();
    let offset = i - (1 << k);
    let scrambled = owen_scramble(offset << (32 - k), seed);
    (1 << k) + (scrambled >> (32 - k))
}

/// The Owen-scrambled van der Corput point of `index`: owen(reverse(i)) =
/// reverse(LK(reverse(reverse(i)))) = reverse(LK(i)), one reversal.
#[inline]
fn scrambled_van_der_corput(index: u32, seed: u32) -> u32 {
    laine_karras_permutation(index, seed).reverse_bits()
}

#[inline]
fn to_unit(bits: u32) -> f32 {
    // 24 bits so the value is exactly representable and < 1.
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The scramble seeds of one dimension pair: the x and y scrambles and the
/// padding permutation, three 32-bit words of one 64-bit SplitMix hash of
/// (pixel, sample epoch, pair).
#[derive(Clone, Copy)]
struct PairSeeds {
    x: u32,
    y: u32,
    padding: u32,
}

impl PairSeeds {
    #[inline]
    fn new(pixel_hash: u64, dimension: u32) -> Self {
        let h = mix64(pixel_hash.wrapping_add((dimension as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15)));
        // The third word: a second multiply of the same hash; its high bits
        // are a different function of all 64 bits of h.
        let padding = (h.wrapping_mul(0xd6e8_feb8_6659_fd93) >> 32) as u32;
        Self { x: h as u32, y: (h >> 32) as u32, padding }
    }
}

/// Padded Owen-scrambled (0,2)-sequence sampler (Mitsuba's `ldsampler`).
#[derive(Clone, Debug)]
pub struct SobolSampler {
    /// hash(scene seed, a constant): the part of every pixel's hash that
    /// does not depend on the pixel.
    seed_hash: u64,
    pixel_hash: u64,
    index: u32,
    dimension: u32,
}

impl SobolSampler {
    /// A sampler for the scene seed `seed`.
    pub fn new(seed: u64) -> Self {
        Self { seed_hash: hash_combine(seed, 0x1d5a_3b1e), pixel_hash: 0, index: 0, dimension: 0 }
    }
}

impl Sampler for SobolSampler {
    #[inline]
    fn start_sample(&mut self, pixel: UVec2, index: u64) {
        let pixel_key = ((pixel.y as u64) << 32) | pixel.x as u64;
        self.pixel_hash = hash_combine(self.seed_hash, pixel_key);
        // Beyond 2³² samples per pixel the sequence repeats with a new scramble.
        let epoch = index >> 32;
        if epoch != 0 {
            self.pixel_hash = hash_combine(self.pixel_hash, epoch);
        }
        self.index = index as u32;
        self.dimension = 0;
    }

    /// One dimension: the x of a pair of its own (the next dimension
    /// starts a new pair).
    #[inline]
    fn next_1d(&mut self) -> f32 {
        let dimension = self.defer_1d();
        self.resolve_1d(dimension)
    }

    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        let seeds = PairSeeds::new(self.pixel_hash, self.dimension);
        self.dimension += 2;
        let index = permute_in_block(self.index, seeds.padding);
        let x = scrambled_van_der_corput(index, seeds.x);
        // owen(v) = reverse(LK(reverse(v))), with reverse(v) from the table.
        let y = laine_karras_permutation(reversed_sobol_dimension_1(index), seeds.y).reverse_bits();
        Vec2::new(to_unit(x), to_unit(y))
    }

    /// Every dimension is a function of (pixel, index, dimension): only the
    /// dimension is kept, and the value computed if it is asked for.
    type Deferred = u32;
    #[inline]
    fn defer_1d(&mut self) -> u32 {
        self.dimension += 1;
        self.dimension - 1
    }
    #[inline]
    fn resolve_1d(&self, dimension: u32) -> f32 {
        let seeds = PairSeeds::new(self.pixel_hash, dimension);
        let index = permute_in_block(self.index, seeds.padding);
        to_unit(scrambled_van_der_corput(index, seeds.x))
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

    /// Padding: within one pixel, different dimension pairs are not
    /// functions of each other. 256 samples of (pair A.x, pair B.x) on an
    /// 8×8 grid: without padding they fill only 8 cells (the leading digits
    /// of one determine the other's); independent points fill 62.8 on
    /// average (σ ≈ 1.1), so ≥ 56 fails with probability < 1e-6 for points
    /// at least as spread as independent ones. Also: each block
    /// [2^k, 2^{k+1}) of indices is permuted onto itself.
    #[test]
    fn dimension_pairs_are_padded() {
        let mut s = SobolSampler::new(9);
        for pixel in [UVec2::new(0, 0), UVec2::new(5, 11)] {
            let mut occupied = [false; 64];
            for i in 0..256u32 {
                s.start_sample(pixel, i as u64);
                let a = s.next_2d();
                let _ = s.next_1d();
                let b = s.next_2d();
                occupied[((a.x * 8.0) as usize).min(7) * 8 + ((b.x * 8.0) as usize).min(7)] = true;
            }
            let cells = occupied.iter().filter(|&&o| o).count();
            assert!(cells >= 56, "pixel {pixel}: (A.x, B.x) fills {cells} of 64 cells");
        }
        for seed in [0u32, 1, 0xdead_beef] {
            for k in 0..12 {
                let block: Vec<u32> = ((1u32 << k)..(2u32 << k)).map(|i| permute_in_block(i, seed)).collect();
                let mut sorted = block.clone();
                sorted.sort_unstable();
                assert_eq!(sorted, ((1u32 << k)..(2u32 << k)).collect::<Vec<_>>(), "block {k}");
            }
        }
        assert_eq!(permute_in_block(0, 7), 0);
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
