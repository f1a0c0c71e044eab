//! The sums a reconstruction filter accumulates per pixel, exactly.
//!
//! With a filter other than `box` (see [`super::rfilter`]) a sample of
//! radiance L at film position s adds to each pixel p it reaches
//!
//! ```text
//! w = f(pₓ + ½ − sₓ)·f(p_y + ½ − s_y)   (f32),   W += w,   A += fl(w·L)   (per channel)
//! ```
//!
//! and the pixel's value is A / W. Both sums are kept as exact integers in
//! units of 2⁻¹⁴⁹, like a pixel's sample sums ([`super::exact`], held in
//! 56 bytes by a [`BlockSums`] with 80-bit windows, beside the count of the
//! samples taken in the pixel: 64 bytes, a plain filtered film's whole
//! pixel, see [`super::Film::filtered`]): every
//! term is an f32 fixed by the sample alone, so the sums, and the image, do
//! not depend on the order in which tiles, threads or parts add them. A
//! sample adds at most 1 to W (|f| ≤ 1 on every filter here), so the room of
//! S₁ (2⁴² samples of any size) holds here too.

use crate::math::Rgb;

use super::exact::{WideInt, SUM_LIMBS};
use super::BlockSums;

/// A pixel's filtered sums: W = Σ w (channel 0) and A = Σ w·L per channel
/// (channels 1–3), exact, in units of 2⁻¹⁴⁹; and, in a film that keeps no
/// [`super::PixelStats`] (a filtered film without sums of squares), the
/// number of samples taken in the pixel.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SplatSums {
    sums: BlockSums<4, i16>,
    /// Samples taken in the pixel, where the film has no `PixelStats` for
    /// it (else 0: the count is the `PixelStats`'). Merging adds it.
    pub count: u64,
}

/// 64-bit words of a pixel's splat sums: W, then A of three channels.
pub(crate) const SPLAT_WORDS: usize = 4 * SUM_LIMBS;

impl SplatSums {
    /// Adds a sample of (finite) value `value` with filter weight `weight`.
    #[inline]
    pub fn add(&mut self, value: Rgb, weight: f32) {
        self.sums.add_f32(0, weight, 1);
        for c in 0..3 {
            self.sums.add_f32(c + 1, value[c] * weight, 1);
        }
    }

    /// Adds another pixel's sums and count (exact: associative and commutative).
    pub fn merge(&mut self, other: &SplatSums) {
        self.sums.merge(&other.sums);
        self.count += other.count;
    }

    /// The filtered value A / W (each rounded once to f64, then divided);
    /// 0 where W = 0, as Mitsuba's `develop`.
    pub fn value(&self) -> Rgb {
        let w = self.sums.to_f64(0);
        if w == 0.0 {
            return Rgb::ZERO;
        }
        let c = |k: usize| (self.sums.to_f64(k + 1) / w) as f32;
        Rgb::new(c(0), c(1), c(2))
    }

    /// The sums (not the count) as 64-bit words: W's limbs, then A's (the
    /// order of state files and parts), each a 320-bit two's complement integer.
    pub(crate) fn words(&self) -> [u64; SPLAT_WORDS] {
        let mut words = [0u64; SPLAT_WORDS];
        for (c, chunk) in words.chunks_exact_mut(SUM_LIMBS).enumerate() {
            chunk.copy_from_slice(&self.sums.wide(c).0);
        }
        words
    }

    /// The inverse of [`words`](Self::words) (count 0).
    pub(crate) fn from_words(words: &[u64; SPLAT_WORDS]) -> Self {
        let mut s = SplatSums::default();
        for (c, chunk) in words.chunks_exact(SUM_LIMBS).enumerate() {
            let mut wide = WideInt::default();
            wide.0.copy_from_slice(chunk);
            s.sums.set_wide(c, &wide);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_are_exact_in_any_order_and_round_trip() {
        let samples: Vec<(Rgb, f32)> =
            (0..50).map(|i| (Rgb::new(i as f32 * 0.37, 1e20, -3.5), ((i * 7) % 11) as f32 * 0.09 - 0.2)).collect();
        let mut forward = SplatSums::default();
        samples.iter().for_each(|&(v, w)| forward.add(v, w));
        let (mut a, mut b) = (SplatSums::default(), SplatSums::default());
        samples[..20].iter().rev().for_each(|&(v, w)| a.add(v, w));
        samples[20..].iter().for_each(|&(v, w)| b.add(v, w));
        b.merge(&a);
        assert_eq!(b, forward);
        assert_eq!(SplatSums::from_words(&forward.words()), forward);
        // A / W against a float64 evaluation of the same f32 terms.
        let w: f64 = samples.iter().map(|&(_, w)| w as f64).sum();
        let a0: f64 = samples.iter().map(|&(v, w)| (v.x * w) as f64).sum();
        assert!((forward.value().x as f64 - a0 / w).abs() <= 1e-6 * (a0 / w).abs());
        assert_eq!(SplatSums::default().value(), Rgb::ZERO);
    }

    #[test]
    fn a_plain_filtered_pixel_is_64_bytes_and_merges_exactly_in_any_order() {
        assert_eq!(std::mem::size_of::<SplatSums>(), 64);
        // Gaussian-like weights down to 1e-9 and radiance over 12 binades
        // with zeros: the terms of a filtered pixel. Every grouping and
        // order of merging gives the same sums (and A / W bits) as adding
        // the terms one by one into the 320-bit reference.
        let mut rng = crate::sampling::Pcg32::new(18, 64);
        let samples: Vec<(Rgb, f32)> = (0..4000)
            .map(|i| {
                let l = |rng: &mut crate::sampling::Pcg32| match i % 7 {
                    0 => 0.0,
                    _ => rng.next_f32() * 2f32.powi((rng.next_u32() % 12) as i32 - 6),
                };
                // Negative lobes too (Lanczos, Mitchell).
                let weight = rng.next_f32().powi(1 + i % 9).max(1e-9);
                (Rgb::new(l(&mut rng), l(&mut rng), l(&mut rng)), if i % 13 == 0 { -0.01 * weight } else { weight })
            })
            .collect();
        let mut reference = [WideInt::<SUM_LIMBS>::default(); 4];
        for &(v, w) in &samples {
            for (c, term) in [w, v.x * w, v.y * w, v.z * w].into_iter().enumerate() {
                let (m, shift, negative) = super::super::exact::decompose(term);
                reference[c].add_shifted(m as u128, shift, negative);
            }
        }
        let mut forward = SplatSums::default();
        samples.iter().for_each(|&(v, w)| forward.add(v, w));
        for (c, chunk) in forward.words().chunks_exact(SUM_LIMBS).enumerate() {
            assert_eq!(chunk, reference[c].0, "channel {c}");
        }
        for size in [1, 7, 64, 999] {
            let mut merged = SplatSums { count: 5, ..Default::default() };
            for chunk in samples.chunks(size).rev() {
                let mut tile = SplatSums { count: 1, ..Default::default() };
                chunk.iter().rev().for_each(|&(v, w)| tile.add(v, w));
                merged.merge(&tile);
            }
            assert_eq!(merged.count, 5 + samples.len().div_ceil(size) as u64);
            assert_eq!(merged.sums, forward.sums, "groups of {size}");
            assert_eq!(merged.value(), forward.value(), "groups of {size}");
        }
    }
}
