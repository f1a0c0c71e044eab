//! Exact sums of f32 samples, so that a pixel's statistics do not depend on
//! the order or grouping in which its samples were added: one machine adding
//! them one by one and many machines each adding a range, merged in any
//! order, end with the same bits.
//!
//! Every finite f32 is an integer multiple of 2⁻¹⁴⁹ (its smallest subnormal)
//! and smaller than 2¹²⁸ in magnitude, so a sample is x = X·2⁻¹⁴⁹ with an
//! integer |X| < 2²⁷⁷, and its square is x² = X²·2⁻²⁹⁸ with X² < 2⁵⁵⁴, exactly.
//! A pixel keeps, per channel, the integers
//!
//! ```text
//! S₁ = Σᵢ Xᵢ     in WideInt<5>:  320-bit two's complement, room for 2⁴² samples of any size
//! S₂ = Σᵢ Xᵢ²    in WideInt<10>: 640 bits, room for 2⁸⁵ samples
//! ```
//!
//! Integer addition is associative and commutative, so merging parts is
//! adding their integers: bit-exact by construction. (The film holds S₁ in
//! 48 bytes per pixel, [`super::BlockSums`], and S₂ only when asked for,
//! [`super::Film::with_variance`]; states and parts store these integers.) From n samples,
//!
//! ```text
//! mean = S₁·2⁻¹⁴⁹ / n
//! M₂   = Σᵢ (xᵢ − mean)² = (n·S₂ − S₁²)·2⁻²⁹⁸ / n
//! s²   = M₂ / (n − 1)
//! ```
//!
//! where n·S₂ − S₁² is computed in integers (so there is none of the
//! cancellation that makes the one-pass formula fail in floating point) and
//! rounded once, to f64. This is Chan et al.'s parallel update of two parts
//! a and b, M₂ = M₂ₐ + M₂ᵦ + δ²·nₐ·nᵦ/n with δ = meanᵦ − meanₐ, carried out
//! in exact arithmetic: expanding it gives the same n·S₂ − S₁².

/// Limbs of S₁ (sum of samples, unit 2⁻¹⁴⁹).
pub const SUM_LIMBS: usize = 5;
/// Limbs of S₂ (sum of squared samples, unit 2⁻²⁹⁸).
pub const SQUARE_SUM_LIMBS: usize = 10;
/// Binary exponent of the unit of S₁.
pub const SUM_UNIT_EXPONENT: i32 = -149;
/// Binary exponent of the unit of S₂.
pub const SQUARE_SUM_UNIT_EXPONENT: i32 = -298;
/// Samples a pixel can hold without overflowing S₁ (2⁴²: 277 bits per
/// sample + 42 + a sign bit = 320).
pub const MAX_SAMPLES_PER_PIXEL: u64 = 1 << 42;

/// A signed integer of `LIMBS` 64-bit words, little endian, two's complement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct WideInt<const LIMBS: usize>(pub [u64; LIMBS]);

impl<const LIMBS: usize> Default for WideInt<LIMBS> {
    fn default() -> Self {
        Self([0; LIMBS])
    }
}

/// A finite f32 as ±mantissa·2^shift in units of 2⁻¹⁴⁹ (mantissa < 2²⁴).
/// Infinities and NaN give 0: callers record them as 0.
#[inline]
pub fn decompose(x: f32) -> (u64, u32, bool) {
    let bits = x.to_bits();
    let negative = bits >> 31 != 0;
    let biased_exponent = (bits >> 23) & 0xff;
    let fraction = (bits & 0x7f_ffff) as u64;
    match biased_exponent {
        0 => (fraction, 0, negative),
        0xff => (0, 0, false),
        e => (fraction | 1 << 23, e - 1, negative),
    }
}

impl<const LIMBS: usize> WideInt<LIMBS> {
    /// Adds (or subtracts, if `negative`) magnitude·2^shift. The result must
    /// fit; the film's uses are bounded by [`MAX_SAMPLES_PER_PIXEL`].
    #[inline]
    pub fn add_shifted(&mut self, magnitude: u128, shift: u32, negative: bool) {
        let (at, offset) = ((shift / 64) as usize, shift % 64);
        let shifted = magnitude << offset;
        let spill = if offset == 0 { 0 } else { (magnitude >> (128 - offset)) as u64 };
        let words = [shifted as u64, (shifted >> 64) as u64, spill];
        if negative {
            self.apply_words(at, words, u64::overflowing_sub);
        } else {
            self.apply_words(at, words, u64::overflowing_add);
        }
    }

    /// Adds (or subtracts: `op` is `overflowing_add` or `overflowing_sub`)
    /// the three words at limb `at`, then carries (or borrows) on up.
    #[inline(always)]
    fn apply_words(&mut self, at: usize, words: [u64; 3], op: fn(u64, u64) -> (u64, bool)) {
        let mut carry = false;
        let mut i = at;
        for word in words {
            if let Some(limb) = self.0.get_mut(i) {
                let (value, c1) = op(*limb, word);
                let (value, c2) = op(value, carry as u64);
                *limb = value;
                carry = c1 || c2;
            }
            i += 1;
        }
        while carry && i < LIMBS {
            (self.0[i], carry) = op(self.0[i], 1);
            i += 1;
        }
    }

    /// Adds another integer (two's complement: signs take care of themselves).
    #[inline]
    pub fn add(&mut self, other: &Self) {
        let mut carry = false;
        for (limb, &word) in self.0.iter_mut().zip(&other.0) {
            let (value, c1) = limb.overflowing_add(word);
            let (value, c2) = value.overflowing_add(carry as u64);
            *limb = value;
            carry = c1 || c2;
        }
    }

    /// True for a negative value.
    #[inline]
    pub fn is_negative(&self) -> bool {
        self.0[LIMBS - 1] >> 63 != 0
    }

    /// |self| as an unsigned integer.
    pub fn magnitude(&self) -> [u64; LIMBS] {
        if !self.is_negative() {
            return self.0;
        }
        let mut out = self.0.map(|w| !w);
        for limb in out.iter_mut() {
            let (value, carry) = limb.overflowing_add(1);
            *limb = value;
            if !carry {
                break;
            }
        }
        out
    }

    /// self·2^unit_exponent rounded to the nearest f64 (ties to even).
    pub fn to_f64(&self, unit_exponent: i32) -> f64 {
        let value = unsigned_to_f64(&self.magnitude(), unit_exponent);
        if self.is_negative() {
            -value
        } else {
            value
        }
    }
}

/// 2^e as an f64, for e in the normal range [−1022, 1023].
#[inline]
fn pow2(e: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&e));
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// An unsigned little-endian integer times 2^unit_exponent, rounded to the
/// nearest f64: the top 64 bits are converted (one rounding) with the bits
/// below folded into their lowest bit as a sticky bit — it lies 11 bits below
/// f64's precision, so it decides exactly the ties it has to — and then
/// scaled by a power of two, which is exact.
pub fn unsigned_to_f64(limbs: &[u64], unit_exponent: i32) -> f64 {
    let Some(top) = limbs.iter().rposition(|&w| w != 0) else { return 0.0 };
    let highest_bit = top * 64 + 63 - limbs[top].leading_zeros() as usize;
    if highest_bit < 64 {
        return limbs[0] as f64 * pow2(unit_exponent);
    }
    let low = highest_bit - 63;
    let (word, offset) = (low / 64, low % 64);
    let mut window = limbs[word] >> offset;
    if offset > 0 {
        window |= limbs[word + 1] << (64 - offset);
    }
    let below_window = (offset > 0 && limbs[word] << (64 - offset) != 0) || limbs[..word].iter().any(|&w| w != 0);
    (window | below_window as u64) as f64 * pow2(low as i32 + unit_exponent)
}

/// out = a·m (unsigned; `out` has at least a.len() + 1 limbs, zeroed).
pub fn mul_small(a: &[u64], m: u64, out: &mut [u64]) {
    let mut carry = 0u128;
    for (i, &w) in a.iter().enumerate() {
        let product = w as u128 * m as u128 + carry;
        out[i] = product as u64;
        carry = product >> 64;
    }
    out[a.len()] = carry as u64;
}

/// out = a² (unsigned; `out` has at least 2·a.len() limbs, zeroed).
pub fn square(a: &[u64], out: &mut [u64]) {
    for (i, &x) in a.iter().enumerate() {
        let mut carry = 0u128;
        for (j, &y) in a.iter().enumerate() {
            let sum = x as u128 * y as u128 + out[i + j] as u128 + carry;
            out[i + j] = sum as u64;
            carry = sum >> 64;
        }
        out[i + a.len()] = carry as u64;
    }
}

/// a −= b for unsigned a ≥ b of equal length.
pub fn sub_assign(a: &mut [u64], b: &[u64]) {
    let mut borrow = false;
    for (x, &y) in a.iter_mut().zip(b) {
        let (value, b1) = x.overflowing_sub(y);
        let (value, b2) = value.overflowing_sub(borrow as u64);
        *x = value;
        borrow = b1 || b2;
    }
    debug_assert!(!borrow, "sub_assign needs a ≥ b");
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sum_of(values: &[f32]) -> WideInt<SUM_LIMBS> {
        let mut s = WideInt::default();
        for &v in values {
            let (m, shift, negative) = decompose(v);
            s.add_shifted(m as u128, shift, negative);
        }
        s
    }

    #[test]
    fn decomposes_every_kind_of_float() {
        assert_eq!(decompose(1.0), (1 << 23, 126, false));
        assert_eq!(decompose(-2.0), (1 << 23, 127, true));
        assert_eq!(decompose(f32::from_bits(1)), (1, 0, false));
        assert_eq!(decompose(f32::MIN_POSITIVE), (1 << 23, 0, false));
        assert_eq!(decompose(f32::NAN), (0, 0, false));
        // Rebuilding from the parts in f64 gives the value back.
        for v in [1.0f32, 0.1, -3.3e38, 1e-40, 7.0e-45, f32::MAX] {
            let (m, shift, negative) = decompose(v);
            let back = m as f64 * 2f64.powi(shift as i32 - 149) * if negative { -1.0 } else { 1.0 };
            assert_eq!(back, v as f64, "{v}");
        }
    }

    #[test]
    fn sums_are_exact_and_correctly_rounded() {
        // 1 + 2⁻¹⁴⁹ − 1 is exactly the smallest subnormal: no bit is lost.
        let s = sum_of(&[1.0, f32::from_bits(1), -1.0]);
        assert_eq!(s.to_f64(SUM_UNIT_EXPONENT), 2f64.powi(-149));
        // f32::MAX + f32::MAX − f32::MAX, with the intermediate far beyond f32.
        assert_eq!(sum_of(&[f32::MAX, f32::MAX, -f32::MAX]).to_f64(SUM_UNIT_EXPONENT), f32::MAX as f64);
        // 2⁶⁰ + 1 + 2⁻¹⁴⁹: rounds to 2⁶⁰ (the sticky bit breaks no tie); 2⁵³ + 1 + tiny rounds up.
        let big = sum_of(&[2f32.powi(60), 1.0, f32::from_bits(1)]);
        assert_eq!(big.to_f64(SUM_UNIT_EXPONENT), 2f64.powi(60));
        let tie = sum_of(&[2f32.powi(53), 1.0, f32::from_bits(1)]);
        assert_eq!(tie.to_f64(SUM_UNIT_EXPONENT), 2f64.powi(53) + 2.0);
        let exact_tie = sum_of(&[2f32.powi(53), 1.0]);
        assert_eq!(exact_tie.to_f64(SUM_UNIT_EXPONENT), 2f64.powi(53), "ties go to even");
        assert_eq!(sum_of(&[-0.75, 0.25]).to_f64(SUM_UNIT_EXPONENT), -0.5);
        assert_eq!(sum_of(&[]).to_f64(SUM_UNIT_EXPONENT), 0.0);
    }

    #[test]
    fn any_grouping_and_order_gives_the_same_bits() {
        let mut rng = crate::sampling::Pcg32::new(7, 1);
        let values: Vec<f32> = (0..2000)
            .map(|i| {
                let scale = [1e-40, 1e-20, 1.0, 1e20, 3e38][i % 5];
                (rng.next_f32() - 0.3) * scale
            })
            .collect();
        let all = sum_of(&values);
        let mut merged = WideInt::default();
        for chunk in values.chunks(37).rev() {
            merged.add(&sum_of(chunk));
        }
        assert_eq!(merged, all);
        let reversed: Vec<f32> = values.iter().rev().copied().collect();
        assert_eq!(sum_of(&reversed), all);
    }

    #[test]
    fn big_integer_helpers() {
        let a = [u64::MAX, u64::MAX];
        let mut sq = [0u64; 4];
        square(&a, &mut sq);
        // (2¹²⁸ − 1)² = 2²⁵⁶ − 2¹²⁹ + 1
        assert_eq!(sq, [1, 0, u64::MAX - 1, u64::MAX]);
        let mut p = [0u64; 3];
        mul_small(&a, 3, &mut p);
        assert_eq!(p, [u64::MAX - 2, u64::MAX, 2]);
        let mut d = [0, 0, 1u64];
        sub_assign(&mut d, &[1, 0, 0]);
        assert_eq!(d, [u64::MAX, u64::MAX, 0]);
        let mut negative = WideInt::<3>::default();
        negative.add_shifted(5, 70, true);
        assert!(negative.is_negative());
        assert_eq!(negative.magnitude(), [0, 5 << 6, 0]);
        assert_eq!(negative.to_f64(0), -5.0 * 2f64.powi(70));
    }
}
