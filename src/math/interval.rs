//! Interval arithmetic over f64 with outward rounding: every operation
//! returns an interval that contains f(x) for every x in its arguments
//! (the inclusion property, Moore 1966), the basis of the guaranteed root
//! search of the `implicit` shape.
//!
//! **Rounding.** The hardware rounds to nearest, so a computed endpoint is
//! within ½ ulp of the exact one; widening it by one ulp outward
//! ([`f64::next_down`] / [`f64::next_up`]) encloses the exact result. The
//! libm functions (`sin cos tan exp ln`) are within 1 ulp on glibc, so their
//! endpoints are widened by two ulps, and `powi` (⌈log₂ n⌉ multiplications,
//! each ½ ulp) by a relative 2|n|·ε.
//!
//! **Functions.** Monotone ones (`exp`, `ln`, `sqrt`, odd powers, `tan`
//! between its poles) map endpoints; `sin`, `cos` add ±1 when the interval
//! contains an extremum (tested with a safety margin, so a near miss only
//! widens the result); even powers and `abs` are [0, …] when the interval
//! contains 0. Division by an interval containing 0 is the whole line
//! (−∞, ∞): a correct, if coarse, enclosure of the extended quotient.
//!
//! **Undefined values.** `ln` and `sqrt` of an interval wholly below their
//! domain are the empty interval (NaN endpoints), which propagates and
//! contains nothing: a region where f is undefined has no zero. Partly
//! below, they are taken over the defined part (ln [−1, 2] = [−∞, ln 2]).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The closed interval [lo, hi] (empty when the endpoints are NaN).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower endpoint.
    pub lo: f64,
    /// Upper endpoint.
    pub hi: f64,
}

/// Relative widening of `powi`'s endpoints per unit of the exponent.
const POWI_ULPS: f64 = 2.0 * f64::EPSILON;

impl Interval {
    /// The empty interval.
    pub const EMPTY: Self = Self { lo: f64::NAN, hi: f64::NAN };
    /// The whole line (−∞, ∞).
    pub const ENTIRE: Self = Self { lo: f64::NEG_INFINITY, hi: f64::INFINITY };

    /// [lo, hi] (lo ≤ hi).
    #[inline]
    pub fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// The degenerate interval [x, x].
    #[inline]
    pub fn point(x: f64) -> Self {
        Self { lo: x, hi: x }
    }

    /// True when the interval holds no number.
    #[inline]
    pub fn is_empty(self) -> bool {
        self.lo.is_nan() || self.hi.is_nan()
    }

    /// True when `x` lies in the interval.
    #[inline]
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// hi − lo.
    #[inline]
    pub fn width(self) -> f64 {
        self.hi - self.lo
    }

    /// The midpoint (finite for finite endpoints).
    #[inline]
    pub fn mid(self) -> f64 {
        0.5 * self.lo + 0.5 * self.hi
    }

    /// max |x| over the interval (∞ when empty: nothing is proved there).
    #[inline]
    pub fn magnitude(self) -> f64 {
        if self.is_empty() {
            f64::INFINITY
        } else {
            self.lo.abs().max(self.hi.abs())
        }
    }

    /// The smallest interval holding both.
    #[inline]
    pub fn hull(self, o: Self) -> Self {
        if self.is_empty() {
            return o;
        }
        if o.is_empty() {
            return self;
        }
        Self::new(self.lo.min(o.lo), self.hi.max(o.hi))
    }

    /// The intersection (empty when disjoint).
    #[inline]
    pub fn intersect(self, o: Self) -> Self {
        let (lo, hi) = (self.lo.max(o.lo), self.hi.min(o.hi));
        if self.is_empty() || o.is_empty() || lo > hi {
            Self::EMPTY
        } else {
            Self::new(lo, hi)
        }
    }

    /// Rounded-to-nearest endpoints widened by one ulp each.
    #[inline]
    fn outward(lo: f64, hi: f64) -> Self {
        Self::new(lo.next_down(), hi.next_up())
    }

    /// Endpoints of a libm function widened by two ulps each.
    #[inline]
    fn outward2(lo: f64, hi: f64) -> Self {
        Self::new(lo.next_down().next_down(), hi.next_up().next_up())
    }

    /// x² (≥ 0, tight when the interval straddles 0).
    #[inline]
    pub fn sqr(self) -> Self {
        self.powi(2)
    }

    /// xⁿ for an integer n: odd n monotone, even n through |x|, negative n
    /// as 1/x^|n|.
    pub fn powi(self, n: i32) -> Self {
        if self.is_empty() {
            return self;
        }
        if n == 0 {
            return Self::point(1.0);
        }
        if n < 0 {
            return Self::point(1.0) / self.powi(n.saturating_neg());
        }
        // x¹ is exact and x² one rounding (covered by next_up/next_down).
        let widen = if n <= 2 { 0.0 } else { POWI_ULPS * n as f64 };
        let up = |x: f64| {
            let p = x.powi(n);
            (p + p.abs() * widen).next_up()
        };
        let down = |x: f64| {
            let p = x.powi(n);
            (p - p.abs() * widen).next_down()
        };
        if n % 2 == 1 {
            return Self::new(down(self.lo), up(self.hi));
        }
        let (a, b) = (self.lo.abs(), self.hi.abs());
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Self::new(0.0, up(a.max(b)))
        } else {
            Self::new(down(a.min(b)).max(0.0), up(a.max(b)))
        }
    }

    /// |x|.
    pub fn abs(self) -> Self {
        if self.lo >= 0.0 || self.is_empty() {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Self::new(0.0, (-self.lo).max(self.hi))
        }
    }

    /// min(x, y) (exact: no rounding).
    pub fn min(self, o: Self) -> Self {
        if self.is_empty() || o.is_empty() {
            return Self::EMPTY;
        }
        Self::new(self.lo.min(o.lo), self.hi.min(o.hi))
    }

    /// max(x, y) (exact).
    pub fn max(self, o: Self) -> Self {
        if self.is_empty() || o.is_empty() {
            return Self::EMPTY;
        }
        Self::new(self.lo.max(o.lo), self.hi.max(o.hi))
    }

    /// eˣ.
    pub fn exp(self) -> Self {
        let r = Self::outward2(self.lo.exp(), self.hi.exp());
        Self::new(r.lo.max(0.0), r.hi)
    }

    /// ln x over the part of the interval where x > 0.
    pub fn ln(self) -> Self {
        if self.is_empty() || self.hi <= 0.0 {
            return Self::EMPTY;
        }
        let lo = if self.lo <= 0.0 { f64::NEG_INFINITY } else { self.lo.ln() };
        Self::outward2(lo, self.hi.ln())
    }

    /// √x over the part of the interval where x ≥ 0.
    pub fn sqrt(self) -> Self {
        if self.is_empty() || self.hi < 0.0 {
            return Self::EMPTY;
        }
        let lo = if self.lo <= 0.0 { 0.0 } else { self.lo.sqrt().next_down().max(0.0) };
        Self::new(lo, self.hi.sqrt().next_up())
    }

    /// True when some x₀ + k·period (k an integer) may lie in the interval;
    /// decided with a margin, so a near miss answers true.
    fn may_contain_periodic(self, x0: f64, period: f64) -> bool {
        let margin = 1e-9 * (1.0 + self.lo.abs().max(self.hi.abs()));
        let first = ((self.lo - margin - x0) / period).ceil();
        let last = ((self.hi + margin - x0) / period).floor();
        first <= last
    }

    /// sin x.
    pub fn sin(self) -> Self {
        use std::f64::consts::{FRAC_PI_2, TAU};
        if self.is_empty() {
            return self;
        }
        if !(self.width() < TAU) {
            return Self::new(-1.0, 1.0);
        }
        let (a, b) = (self.lo.sin(), self.hi.sin());
        let mut r = Self::outward2(a.min(b), a.max(b));
        if self.may_contain_periodic(FRAC_PI_2, TAU) {
            r.hi = 1.0;
        }
        if self.may_contain_periodic(-FRAC_PI_2, TAU) {
            r.lo = -1.0;
        }
        Self::new(r.lo.max(-1.0), r.hi.min(1.0))
    }

    /// cos x = sin(x + π/2), evaluated directly at the endpoints.
    pub fn cos(self) -> Self {
        use std::f64::consts::{PI, TAU};
        if self.is_empty() {
            return self;
        }
        if !(self.width() < TAU) {
            return Self::new(-1.0, 1.0);
        }
        let (a, b) = (self.lo.cos(), self.hi.cos());
        let mut r = Self::outward2(a.min(b), a.max(b));
        if self.may_contain_periodic(0.0, TAU) {
            r.hi = 1.0;
        }
        if self.may_contain_periodic(PI, TAU) {
            r.lo = -1.0;
        }
        Self::new(r.lo.max(-1.0), r.hi.min(1.0))
    }

    /// tan x: increasing between its poles π/2 + kπ; the whole line when
    /// the interval may hold a pole.
    pub fn tan(self) -> Self {
        use std::f64::consts::{FRAC_PI_2, PI};
        if self.is_empty() {
            return self;
        }
        if !(self.width() < PI) || self.may_contain_periodic(FRAC_PI_2, PI) {
            return Self::ENTIRE;
        }
        Self::outward2(self.lo.tan(), self.hi.tan())
    }
}

impl Neg for Interval {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self::new(-self.hi, -self.lo)
    }
}

impl Add for Interval {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::outward(self.lo + o.lo, self.hi + o.hi)
    }
}

impl Sub for Interval {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::outward(self.lo - o.hi, self.hi - o.lo)
    }
}

impl Mul for Interval {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        if self.is_empty() || o.is_empty() {
            return Self::EMPTY;
        }
        let p = [self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi];
        if p.iter().any(|x| x.is_nan()) {
            // 0·∞: an unbounded factor against one holding 0.
            return Self::ENTIRE;
        }
        Self::outward(p[0].min(p[1]).min(p[2]).min(p[3]), p[0].max(p[1]).max(p[2]).max(p[3]))
    }
}

impl Div for Interval {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        if self.is_empty() || o.is_empty() {
            return Self::EMPTY;
        }
        if o.contains(0.0) {
            return Self::ENTIRE;
        }
        let q = [self.lo / o.lo, self.lo / o.hi, self.hi / o.lo, self.hi / o.hi];
        if q.iter().any(|x| x.is_nan()) {
            return Self::ENTIRE;
        }
        Self::outward(q[0].min(q[1]).min(q[2]).min(q[3]), q[0].max(q[1]).max(q[2]).max(q[3]))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// SplitMix64: uniform numbers in [0, 1) for the math layer's tests
    /// (which sit below `crate::sampling`).
    pub(crate) struct TestRng(pub u64);

    impl TestRng {
        pub(crate) fn next_f64(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// A random interval in [−4, 4] and a random point in it.
    fn random(rng: &mut TestRng) -> (Interval, f64) {
        let a = 8.0 * rng.next_f64() - 4.0;
        let b = a + 3.0 * rng.next_f64().powi(3);
        let t = rng.next_f64();
        (Interval::new(a, b), a + (b - a) * t)
    }

    /// The inclusion property f(x) ∈ F(X) for each function on 20 000
    /// random intervals and points in them (the endpoints included).
    #[test]
    fn every_function_encloses_its_point_values() {
        let mut rng = TestRng(7);
        type Unary = (&'static str, fn(Interval) -> Interval, fn(f64) -> f64);
        let unary: [Unary; 10] = [
            ("sin", Interval::sin, f64::sin),
            ("cos", Interval::cos, f64::cos),
            ("tan", Interval::tan, f64::tan),
            ("exp", Interval::exp, f64::exp),
            ("ln", Interval::ln, f64::ln),
            ("sqrt", Interval::sqrt, f64::sqrt),
            ("abs", Interval::abs, f64::abs),
            ("sqr", Interval::sqr, |x| x * x),
            ("neg", |x| -x, |x| -x),
            ("recip", |x| Interval::point(1.0) / x, |x| 1.0 / x),
        ];
        for _ in 0..20_000 {
            let (x, px) = random(&mut rng);
            let (y, py) = random(&mut rng);
            for px in [px, x.lo, x.hi] {
                for (name, f, g) in &unary {
                    let v = g(px);
                    if v.is_finite() {
                        assert!(f(x).contains(v), "{name}({px}) = {v} not in {:?} of {x:?}", f(x));
                    }
                }
                for n in [-3, -2, -1, 0, 1, 2, 3, 4, 5, 7, 8] {
                    let v = px.powi(n);
                    if v.is_finite() {
                        assert!(x.powi(n).contains(v), "{px}^{n} = {v} not in {:?}", x.powi(n));
                    }
                }
                let binary = [
                    (x + y, px + py),
                    (x - y, px - py),
                    (x * y, px * py),
                    (x / y, px / py),
                    (x.min(y), px.min(py)),
                    (x.max(y), px.max(py)),
                ];
                for (i, (r, v)) in binary.into_iter().enumerate() {
                    if v.is_finite() {
                        assert!(r.contains(v), "op {i}: {px}, {py} gives {v}, not in {r:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn special_cases() {
        let x = Interval::new(-2.0, 3.0);
        assert_eq!(x.sqr(), Interval::new(0.0, 9.0f64.next_up()));
        assert!(x.powi(4).lo == 0.0 && x.powi(4).contains(81.0));
        assert_eq!(Interval::point(1.0) / x, Interval::ENTIRE);
        assert!(Interval::new(-3.0, -1.0).ln().is_empty() && !Interval::new(-3.0, -1.0).ln().contains(0.0));
        assert_eq!(Interval::new(-1.0, 4.0).sqrt().lo, 0.0);
        let s = Interval::new(1.0, 2.0).sin();
        assert_eq!(s.hi, 1.0, "sin holds its maximum at π/2");
        assert!(Interval::new(1.0, 2.0).tan() == Interval::ENTIRE);
        assert!((Interval::EMPTY + x).is_empty() && (Interval::EMPTY * x).is_empty());
        assert!(x.abs() == Interval::new(0.0, 3.0));
    }
}
