//! Exact sums of f32 terms in little memory: a block-floating window per
//! channel, widened to the exact wide integer of [`super::exact`] only for
//! the rare term that does not fit.
//!
//! [`super::exact`] keeps a sum of f32 values as one integer S = Σ Xᵢ in
//! units of 2⁻¹⁴⁹ (every finite f32 is x = X·2⁻¹⁴⁹ with |X| < 2²⁷⁷), in a
//! 320-bit [`WideInt`]: 40 bytes per channel, most of them zero, since the
//! samples of one pixel span a few binades of the 277. Here a channel holds
//!
//! ```text
//! S = W·2ᵉ + V      W: 96-bit two's complement integer (|W| < 2⁹⁵),  e ∈ [0, 254],
//!                   V: a WideInt<5> (the overflow), absent (0) unless needed
//! ```
//!
//! in 13 bytes (W as a u64 and an i32, e + 1 as a u8 whose 0 means "no term
//! yet", then W = 0) and a shared 8-byte pointer to V. A term t = ±M·2ˢ (an
//! f32's mantissa M < 2²⁴ times a repeat count, so M < 2⁸⁸, and its shift
//! s ∈ [0, 254], from [`exact::decompose`]) is added as follows:
//!
//! 1. no term yet: W = ±M, e = s (|W| < 2⁸⁸ < 2⁹⁵);
//! 2. s ≥ e: if |M| < 2^(95 − (s − e)), then T = ±M·2^(s−e) is an integer
//!    with |T| < 2⁹⁵, W + T is formed exactly in i128 (|W + T| < 2⁹⁶ < 2¹²⁷)
//!    and kept if |W + T| fits the window (−2⁹⁵ ≤ W + T < 2⁹⁵); then
//!    (W + T)·2ᵉ = W·2ᵉ + t exactly;
//! 3. s < e: if |W| < 2^(95 − (e − s)), the window moves down to e' = s:
//!    W' = W·2^(e−s) is exact (the same value W'·2ˢ = W·2ᵉ) and below 2⁹⁵, and
//!    t is added to it as in 2 with s = e';
//! 4. otherwise (a term more than ~2⁷⁰ times larger or smaller than the
//!    window's, or a window full after about 2⁷¹ unit-sized terms) t is added
//!    to V instead, exactly ([`WideInt::add_shifted`]).
//!
//! Every step keeps S = W·2ᵉ + V equal to the exact sum of the terms added,
//! so the sum is exact whatever the terms are; the window only decides how
//! fast, and how much memory: a term lands in V (allocated then, 120 bytes
//! for three channels) only when it lies outside the window's range, which
//! for the samples of one pixel is 95 − 24 − log₂ n binades (2⁵⁵ ≈ 3.6·10¹⁶
//! between the largest and smallest sample at n = 65536 samples). Merging
//! another sum adds its window W₂·2^e₂ as one term (|W₂| < 2⁹⁵: steps 1–4
//! with M = |W₂|) and its V to V: exact too. W·2ᵉ and V are both partial
//! sums of the terms, so they are bounded as S is: by n·2²⁷⁸, within
//! WideInt<5>'s 320 bits for the film's 2⁴² samples per pixel
//! ([`exact::MAX_SAMPLES_PER_PIXEL`]).
//!
//! The window's high part is an `i32` by default (W of 96 bits, the
//! numbers above); `BlockSums<N, i16>` keeps it in an `i16` (W of 80 bits,
//! |W| < 2⁷⁹: 16 binades less room before a term goes to V), so that four
//! channels and a pixel's sample count fit 64 bytes ([`super::SplatSums`]).
//! Every step above holds with 95 replaced by [`WindowHigh::BITS`] − 1 + 64.
//!
//! S itself is unique, so everything read from it — the rounded value
//! [`BlockSums::to_f64`], the wide integer [`BlockSums::wide`], equality —
//! does not depend on the order or grouping of the terms, although W, e and
//! V do (a sum that overflowed in one order may not in another): equality
//! compares S. Without V, S·2⁻¹⁴⁹ = W·2^(e−149) rounds to f64 as `W as f64`
//! (Rust's integer-to-float conversions round to nearest, ties to even, from
//! i128 as from i64) times
//! 2^(e−149), an exact scaling (|W|·2^(e−149) lies in [2⁻¹⁴⁹, 2²⁰⁰], normal
//! in f64): the same bits as [`WideInt::to_f64`] of S.

use super::exact::{self, WideInt, SUM_LIMBS, SUM_UNIT_EXPONENT};

/// The high part of a window W (above its low 64 bits, with the sign):
/// `i32` (W of 96 bits) or `i16` (80 bits).
pub trait WindowHigh: Copy + Default + std::fmt::Debug + Send + Sync + 'static {
    /// Bits of the high part.
    const BITS: u32;
    /// The high part of a window that fits ([`BlockSums`] checks it fits first).
    fn from_window(w: i128) -> Self;
    /// Sign-extended.
    fn to_i128(self) -> i128;
}

/// [`WindowHigh`] for signed integer types.
macro_rules! window_high {
    ($($t:ty),*) => {$(
        impl WindowHigh for $t {
            const BITS: u32 = <$t>::BITS;
            #[inline(always)]
            fn from_window(w: i128) -> Self {
                (w >> 64) as $t
            }
            #[inline(always)]
            fn to_i128(self) -> i128 {
                self as i128
            }
        }
    )*};
}

window_high!(i32, i16);

/// `N` exact sums of f32 terms (a pixel's channels), see the module
/// documentation, with windows whose high part is `H`. All-zero bytes are
/// the empty sums (no term yet, no overflow), so films of them can come
/// zeroed from the allocator.
#[derive(Clone, Debug)]
pub struct BlockSums<const N: usize, H: WindowHigh = i32> {
    /// The low 64 bits of each window W.
    low: [u64; N],
    /// The high bits of each window W (with its sign).
    high: [H; N],
    /// e + 1 of each window (0: no term yet, W = 0).
    exponent: [u8; N],
    /// The overflow V of every channel, once a term did not fit its window.
    overflow: Option<Box<[WideInt<SUM_LIMBS>; N]>>,
}

impl<const N: usize, H: WindowHigh> Default for BlockSums<N, H> {
    fn default() -> Self {
        Self { low: [0; N], high: [H::default(); N], exponent: [0; N], overflow: None }
    }
}

/// A zero overflow for `N` channels.
fn zero_overflow<const N: usize>() -> Box<[WideInt<SUM_LIMBS>; N]> {
    Box::new([WideInt::default(); N])
}

/// v·2^d if |v·2^d| < 2^bits (then also exact in i128).
#[inline(always)]
fn shifted(v: i128, d: u32, bits: u32) -> Option<i128> {
    (d < bits && v.unsigned_abs() >> (bits - d) == 0).then(|| v << d)
}

impl<const N: usize, H: WindowHigh> BlockSums<N, H> {
    /// Magnitude bits of a window: |W| < 2^WINDOW_BITS (95 with an `i32` high part).
    const WINDOW_BITS: u32 = 63 + H::BITS;

    /// True when −2^WINDOW_BITS ≤ v < 2^WINDOW_BITS (v fits the window's two's complement).
    #[inline(always)]
    fn fits_window(v: i128) -> bool {
        (v << (64 - H::BITS)) >> (64 - H::BITS) == v
    }

    /// Channel `c`'s window W.
    #[inline(always)]
    fn window(&self, c: usize) -> i128 {
        (self.high[c].to_i128() << 64) | self.low[c] as i128
    }

    /// Adds f32 `x` to channel `c` `times` times (exactly; infinities and NaN
    /// add nothing, as [`exact::decompose`] gives them).
    #[inline(always)]
    pub fn add_f32(&mut self, c: usize, x: f32, times: u64) {
        let (mantissa, shift, negative) = exact::decompose(x);
        if mantissa != 0 {
            let magnitude = (mantissa as u128 * times as u128) as i128;
            self.add_term(c, if negative { -magnitude } else { magnitude }, shift);
        }
    }

    /// Adds t = v·2^shift (|v| < 2⁹⁵, shift ≤ 254) to channel `c`: steps 1–4
    /// of the module documentation.
    #[inline(always)]
    fn add_term(&mut self, c: usize, v: i128, shift: u32) {
        let e = self.exponent[c];
        let sum = if e == 0 {
            // |v| < 2⁸⁸ fits a 96-bit window; a narrower one checks.
            Some((v, shift)).filter(|&(v, _)| H::BITS >= 32 || Self::fits_window(v))
        } else {
            let e = (e - 1) as u32;
            let bits = Self::WINDOW_BITS;
            let (window, term, base) = match shift >= e {
                true => (Some(self.window(c)), shifted(v, shift - e, bits), e),
                false => (shifted(self.window(c), e - shift, bits), Some(v), shift),
            };
            match (window, term) {
                (Some(w), Some(t)) => Some((w + t, base)).filter(|&(s, _)| Self::fits_window(s)),
                _ => None,
            }
        };
        match sum {
            Some((w, e)) => {
                self.low[c] = w as u64;
                self.high[c] = H::from_window(w);
                self.exponent[c] = (e + 1) as u8;
            }
            None => self.add_overflow(c, v, shift),
        }
    }

    /// Step 4: t = v·2^shift goes to the overflow V.
    #[cold]
    #[inline(never)]
    fn add_overflow(&mut self, c: usize, v: i128, shift: u32) {
        let overflow = self.overflow.get_or_insert_with(zero_overflow);
        overflow[c].add_shifted(v.unsigned_abs(), shift, v < 0);
    }

    /// Adds another's sums (exact: the same S as adding its terms one by one).
    pub fn merge(&mut self, other: &Self) {
        for c in 0..N {
            if other.exponent[c] != 0 {
                self.add_term(c, other.window(c), (other.exponent[c] - 1) as u32);
            }
        }
        if let Some(theirs) = &other.overflow {
            let ours = self.overflow.get_or_insert_with(zero_overflow);
            for c in 0..N {
                ours[c].add(&theirs[c]);
            }
        }
    }

    /// Channel `c`'s exact sum S as a wide integer (units of 2⁻¹⁴⁹).
    pub fn wide(&self, c: usize) -> WideInt<SUM_LIMBS> {
        let mut sum = self.overflow.as_ref().map_or_else(WideInt::default, |o| o[c]);
        if self.exponent[c] != 0 {
            let w = self.window(c);
            sum.add_shifted(w.unsigned_abs(), (self.exponent[c] - 1) as u32, w < 0);
        }
        sum
    }

    /// Sets channel `c` to the exact sum `sum` (units of 2⁻¹⁴⁹), as read
    /// from a state or a part: into the window when it fits, else the
    /// overflow.
    pub fn set_wide(&mut self, c: usize, sum: &WideInt<SUM_LIMBS>) {
        self.low[c] = 0;
        self.high[c] = H::default();
        self.exponent[c] = 0;
        if let Some(o) = &mut self.overflow {
            o[c] = WideInt::default();
        }
        let magnitude = sum.magnitude();
        let Some(lowest) = magnitude.iter().position(|&w| w != 0) else { return };
        // The 64-bit words from the lowest nonzero one: a window at that
        // word's exponent when the rest is below 2⁹⁵, else the overflow.
        let (shift, rest) = (64 * lowest as u32, &magnitude[lowest..]);
        let window = rest.len() < 3 || rest[2..].iter().all(|&w| w == 0);
        let value = rest[0] as u128 | (rest.get(1).copied().unwrap_or(0) as u128) << 64;
        match window && value >> Self::WINDOW_BITS == 0 && shift <= 254 {
            true => self.add_term(c, if sum.is_negative() { -(value as i128) } else { value as i128 }, shift),
            false => self.overflow.get_or_insert_with(zero_overflow)[c] = *sum,
        }
    }

    /// Channel `c`'s sum S·2⁻¹⁴⁹ rounded once to the nearest f64.
    #[inline]
    pub fn to_f64(&self, c: usize) -> f64 {
        match (&self.overflow, self.exponent[c]) {
            (None, 0) => 0.0,
            // 2^(e − 149) for e ∈ [0, 254] is a normal f64: an exact scaling.
            (None, e) => {
                // The same rounding either way; from i64 it is one instruction,
                // from i128 a library call (~45 instructions). LLVM proves
                // the two equal and folds the branch into the call, unless
                // `black_box` hides that the i64 came from the i128.
                let w = self.window(c);
                let rounded = match i64::try_from(w) {
                    Ok(small) => std::hint::black_box(small) as f64,
                    Err(_) => w as f64,
                };
                rounded * f64::from_bits(((e as i32 - 1 + SUM_UNIT_EXPONENT + 1023) as u64) << 52)
            }
            (Some(_), _) => self.wide(c).to_f64(SUM_UNIT_EXPONENT),
        }
    }

    /// True when some term went to the overflow (for tests and statistics).
    pub fn overflowed(&self) -> bool {
        self.overflow.is_some()
    }
}

impl<const N: usize, H: WindowHigh> PartialEq for BlockSums<N, H> {
    /// Equal sums S, however they are held.
    fn eq(&self, other: &Self) -> bool {
        (0..N).all(|c| self.wide(c) == other.wide(c))
    }
}

impl<const N: usize, H: WindowHigh> Eq for BlockSums<N, H> {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Pcg32;

    /// The reference: the WideInt sum of the same terms.
    fn reference(values: &[f32]) -> WideInt<SUM_LIMBS> {
        let mut s = WideInt::default();
        for &v in values {
            let (m, shift, negative) = exact::decompose(v);
            s.add_shifted(m as u128, shift, negative);
        }
        s
    }

    fn block<H: WindowHigh>(values: &[f32]) -> BlockSums<1, H> {
        let mut s = BlockSums::default();
        values.iter().for_each(|&v| s.add_f32(0, v, 1));
        s
    }

    /// Sets of samples chosen to break a window: huge and tiny together,
    /// mixed signs cancelling, subnormals, f32::MAX many times, zeros, one
    /// binade, and random exponents over the whole range.
    fn adversarial_sets() -> Vec<Vec<f32>> {
        let mut rng = Pcg32::new(18, 3);
        let mut sets = vec![
            vec![f32::MAX, f32::from_bits(1), -f32::MAX, f32::from_bits(1)],
            vec![1.0, 1e-40, -1.0, 3e38, -3e38, 1e-45],
            vec![f32::MAX; 1000],
            vec![f32::from_bits(1); 1000],
            vec![0.0, -0.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY],
            (0..1000).map(|i| if i % 2 == 0 { 1e30 } else { -1e30 }).collect(),
            (0..500).map(|i| 1.0 + i as f32 * f32::EPSILON).collect(),
            (1..300).map(|i| f32::from_bits(i * 7919)).collect(),
        ];
        for scale_bits in [4u32, 30, 60, 254] {
            sets.push(
                (0..2000)
                    .map(|_| {
                        let exponent = rng.next_u32() % scale_bits.min(254) + 1;
                        let bits = (rng.next_u32() & 0x807f_ffff) | exponent << 23;
                        f32::from_bits(bits)
                    })
                    .collect(),
            );
        }
        sets.push((0..3000).map(|i| (rng.next_f32() - 0.5) * [1e-40, 1e-20, 1.0, 1e20, 3e38][i % 5]).collect());
        sets
    }

    #[test]
    fn sums_equal_the_wide_reference_in_any_order_and_grouping() {
        check_order_and_grouping::<i32>();
    }

    #[test]
    fn narrow_windows_sum_exactly_too() {
        check_order_and_grouping::<i16>();
        // An 80-bit window overflows where a 96-bit one does not, exactly.
        let values = [1.0, 2f32.powi(-60), 1.0];
        let (narrow, wide) = (block::<i16>(&values), block::<i32>(&values));
        assert!(narrow.overflowed() && !wide.overflowed());
        assert_eq!(narrow.wide(0), wide.wide(0));
        assert_eq!(narrow.to_f64(0).to_bits(), wide.to_f64(0).to_bits());
        // A repeated term beyond 2⁷⁹ goes straight to the overflow.
        let mut repeated = BlockSums::<1, i16>::default();
        repeated.add_f32(0, 3e38, 1 << 60);
        let mut reference = WideInt::default();
        let (m, shift, _) = exact::decompose(3e38);
        reference.add_shifted(m as u128 * (1u128 << 60), shift, false);
        assert!(repeated.overflowed());
        assert_eq!(repeated.wide(0), reference);
    }

    fn check_order_and_grouping<H: WindowHigh>() {
        let mut rng = Pcg32::new(5, 9);
        for (k, values) in adversarial_sets().into_iter().enumerate() {
            let expected = reference(&values);
            let forward = block::<H>(&values);
            assert_eq!(forward.wide(0), expected, "set {k}");
            assert_eq!(forward.to_f64(0), expected.to_f64(SUM_UNIT_EXPONENT), "set {k}");
            let reversed: Vec<f32> = values.iter().rev().copied().collect();
            assert_eq!(block(&reversed), forward, "set {k} reversed");
            // Random groupings merged in random order, nested.
            let mut shuffled = values.clone();
            for i in (1..shuffled.len()).rev() {
                shuffled.swap(i, rng.next_u32() as usize % (i + 1));
            }
            let size = 1 + rng.next_u32() as usize % 40;
            let mut merged = BlockSums::<1, H>::default();
            for chunk in shuffled.chunks(size) {
                let mut inner = BlockSums::default();
                for half in chunk.chunks(chunk.len().div_ceil(2)) {
                    inner.merge(&block(half));
                }
                merged.merge(&inner);
            }
            assert_eq!(merged.wide(0), expected, "set {k} merged in groups of {size}");
            assert_eq!(merged.to_f64(0).to_bits(), forward.to_f64(0).to_bits(), "set {k}");
            // Through the wide form and back (states and parts).
            let mut read = BlockSums::<1, H>::default();
            read.set_wide(0, &expected);
            assert_eq!(read.wide(0), expected, "set {k} read back");
            assert_eq!(read.to_f64(0).to_bits(), forward.to_f64(0).to_bits(), "set {k} read back");
        }
    }

    #[test]
    fn ordinary_samples_stay_in_the_window_and_extremes_overflow() {
        // Radiance-like samples over 40 binades: no overflow.
        let mut rng = Pcg32::new(1, 2);
        let ordinary: Vec<f32> =
            (0..65536).map(|_| rng.next_f32() * 2f32.powi((rng.next_u32() % 40) as i32 - 20)).collect();
        let sums = block::<i32>(&ordinary);
        assert!(!sums.overflowed());
        assert_eq!(sums.wide(0), reference(&ordinary));
        // The largest and smallest f32 together cannot share a window.
        let extremes = block::<i32>(&[f32::MAX, f32::from_bits(1)]);
        assert!(extremes.overflowed());
        assert_eq!(extremes.wide(0), reference(&[f32::MAX, f32::from_bits(1)]));
        // Repeated terms: the same as adding them one by one.
        let mut repeated = BlockSums::<1>::default();
        repeated.add_f32(0, 3e38, 1000);
        assert_eq!(repeated, block::<i32>(&[3e38; 1000]));
        assert_eq!(BlockSums::<1>::default().to_f64(0), 0.0);
        assert_eq!(block::<i32>(&[1.0, -1.0]).to_f64(0), 0.0);
        assert_eq!(block::<i32>(&[1.0, -1.0]), BlockSums::default());
    }

    #[test]
    fn sums_are_small_and_zero_bytes_are_empty() {
        assert_eq!(std::mem::size_of::<BlockSums<3>>(), 48);
        assert_eq!(std::mem::size_of::<BlockSums<4>>(), 64);
        assert_eq!(std::mem::size_of::<BlockSums<4, i16>>(), 56);
        // SAFETY: the test reads zeroed memory as the type the film's
        // allocator hands out zeroed (integers and an Option<Box>, whose
        // all-zero bytes are None).
        let zeroed: BlockSums<3> = unsafe { std::mem::zeroed() };
        assert_eq!((zeroed.exponent, zeroed.overflowed()), ([0; 3], false));
        assert_eq!(zeroed, BlockSums::default());
    }
}
