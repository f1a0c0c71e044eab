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
//! 64 bytes by [`BlockSums`]): every
//! term is an f32 fixed by the sample alone, so the sums, and the image, do
//! not depend on the order in which tiles, threads or parts add them. A
//! sample adds at most 1 to W (|f| ≤ 1 on every filter here), so the room of
//! S₁ (2⁴² samples of any size) holds here too.

use crate::math::Rgb;

use super::exact::{WideInt, SUM_LIMBS};
use super::BlockSums;

/// A pixel's filtered sums: W = Σ w (channel 0) and A = Σ w·L per channel
/// (channels 1–3), exact, in units of 2⁻¹⁴⁹.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SplatSums(BlockSums<4>);

/// 64-bit words of a pixel's splat sums: W, then A of three channels.
pub(crate) const SPLAT_WORDS: usize = 4 * SUM_LIMBS;

impl SplatSums {
    /// Adds a sample of (finite) value `value` with filter weight `weight`.
    #[inline]
    pub fn add(&mut self, value: Rgb, weight: f32) {
        self.0.add_f32(0, weight, 1);
        for c in 0..3 {
            self.0.add_f32(c + 1, value[c] * weight, 1);
        }
    }

    /// Adds another pixel's sums (exact: associative and commutative).
    pub fn merge(&mut self, other: &SplatSums) {
        self.0.merge(&other.0);
    }

    /// The filtered value A / W (each rounded once to f64, then divided);
    /// 0 where W = 0, as Mitsuba's `develop`.
    pub fn value(&self) -> Rgb {
        let w = self.0.to_f64(0);
        if w == 0.0 {
            return Rgb::ZERO;
        }
        let c = |k: usize| (self.0.to_f64(k + 1) / w) as f32;
        Rgb::new(c(0), c(1), c(2))
    }

    /// The sums as 64-bit words: W's limbs, then A's (the order of state
    /// files and parts), each a 320-bit two's complement integer.
    pub(crate) fn words(&self) -> [u64; SPLAT_WORDS] {
        let mut words = [0u64; SPLAT_WORDS];
        for (c, chunk) in words.chunks_exact_mut(SUM_LIMBS).enumerate() {
            chunk.copy_from_slice(&self.0.wide(c).0);
        }
        words
    }

    /// The inverse of [`words`](Self::words).
    pub(crate) fn from_words(words: &[u64; SPLAT_WORDS]) -> Self {
        let mut s = SplatSums::default();
        for (c, chunk) in words.chunks_exact(SUM_LIMBS).enumerate() {
            let mut wide = WideInt::default();
            wide.0.copy_from_slice(chunk);
            s.0.set_wide(c, &wide);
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
}
