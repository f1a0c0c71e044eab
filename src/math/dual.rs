//! Forward-mode automatic differentiation: a dual number v + Σᵢ dᵢ εᵢ with
//! εᵢ εⱼ = 0 carries a value and its N partial derivatives through every
//! operation by the chain rule, exact up to the rounding of the scalar type
//! (f64, or [`Interval`] for enclosures of derivatives).
//!
//! Rules (a' the derivative vector of a): (a ± b)' = a' ± b',
//! (ab)' = a'b + ab', (a/b)' = (a' − (a/b) b')/b, (aⁿ)' = n aⁿ⁻¹ a',
//! sin' = cos, cos' = −sin, tan' = 1 + tan², exp' = exp, ln' = 1/a,
//! √' = 1/(2√a). `abs`, `min`, `max` take the derivative of the branch
//! their value selects; over intervals where the branch is undecided the
//! hull of both branches' derivatives (an enclosure of the one-sided
//! derivatives).
//!
//! Uses: the gradient ∇f of an implicit surface (N = 3, the normal),
//! ∂x/∂u and ∂x/∂v of a parametric one (N = 2), and the enclosure of
//! df/dt along a ray over an interval of t (N = 1, interval Newton).

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::expression::Number;
use super::interval::Interval;

/// A value and its N partial derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<T, const N: usize> {
    /// The value.
    pub v: T,
    /// ∂/∂xᵢ of the value.
    pub d: [T; N],
}

impl<T: Number, const N: usize> Dual<T, N> {
    /// A constant (zero derivatives).
    #[inline]
    pub fn constant(v: T) -> Self {
        Self { v, d: [T::from_f64(0.0); N] }
    }

    /// The i-th independent variable with value v (∂/∂xᵢ = 1).
    #[inline]
    pub fn variable(v: T, i: usize) -> Self {
        let mut d = [T::from_f64(0.0); N];
        d[i] = T::from_f64(1.0);
        Self { v, d }
    }

    /// The chain rule for a unary function: value f, derivative f'(v).
    #[inline]
    fn chain(self, f: T, df: T) -> Self {
        Self { v: f, d: self.d.map(|x| x * df) }
    }

    /// `self` where it is definitely below `o` (`pick_first`), else `o`
    /// where definitely above, else the value `v` with the hull of both
    /// derivatives.
    #[inline]
    fn select(self, o: Self, v: T, pick_first: Option<bool>) -> Self {
        match pick_first {
            Some(true) => self,
            Some(false) => o,
            None => {
                let mut d = self.d;
                for (x, y) in d.iter_mut().zip(o.d) {
                    *x = x.hull(y);
                }
                Self { v, d }
            }
        }
    }
}

impl<T: Number, const N: usize> Neg for Dual<T, N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self { v: -self.v, d: self.d.map(|x| -x) }
    }
}

impl<T: Number, const N: usize> Add for Dual<T, N> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(o.d) {
            *x = *x + y;
        }
        Self { v: self.v + o.v, d }
    }
}

impl<T: Number, const N: usize> Sub for Dual<T, N> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(o.d) {
            *x = *x - y;
        }
        Self { v: self.v - o.v, d }
    }
}

impl<T: Number, const N: usize> Mul for Dual<T, N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(o.d) {
            *x = *x * o.v + self.v * y;
        }
        Self { v: self.v * o.v, d }
    }
}

impl<T: Number, const N: usize> Div for Dual<T, N> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(o.d) {
            *x = (*x - q * y) / o.v;
        }
        Self { v: q, d }
    }
}

impl<T: Number, const N: usize> Number for Dual<T, N> {
    #[inline]
    fn from_f64(x: f64) -> Self {
        Self::constant(T::from_f64(x))
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Self::from_f64(1.0);
        }
        let df = T::from_f64(n as f64) * self.v.powi(n - 1);
        self.chain(self.v.powi(n), df)
    }
    #[inline]
    fn sin(self) -> Self {
        self.chain(self.v.sin(), self.v.cos())
    }
    #[inline]
    fn cos(self) -> Self {
        self.chain(self.v.cos(), -self.v.sin())
    }
    #[inline]
    fn tan(self) -> Self {
        let t = self.v.tan();
        self.chain(t, T::from_f64(1.0) + t * t)
    }
    #[inline]
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }
    #[inline]
    fn ln(self) -> Self {
        self.chain(self.v.ln(), T::from_f64(1.0) / self.v)
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, T::from_f64(0.5) / s)
    }
    #[inline]
    fn abs(self) -> Self {
        match self.v.sign() {
            Some(true) => self,
            Some(false) => -self,
            None => {
                let (a, n) = (self.v.abs(), -self);
                self.select(n, a, None)
            }
        }
    }
    #[inline]
    fn min(self, o: Self) -> Self {
        let first = (self.v - o.v).sign().map(|nonneg| !nonneg);
        self.select(o, self.v.min(o.v), first)
    }
    #[inline]
    fn max(self, o: Self) -> Self {
        let first = (self.v - o.v).sign();
        self.select(o, self.v.max(o.v), first)
    }
    #[inline]
    fn sign(self) -> Option<bool> {
        self.v.sign()
    }
    #[inline]
    fn hull(self, o: Self) -> Self {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(o.d) {
            *x = x.hull(y);
        }
        Self { v: self.v.hull(o.v), d }
    }
}

/// The enclosure of df/dt along a ray over an interval of t.
pub type IntervalDual = Dual<Interval, 1>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::interval::tests::TestRng;

    type D2 = Dual<f64, 2>;

    /// Each rule against central finite differences at random points.
    #[test]
    fn derivatives_match_finite_differences() {
        let mut rng = TestRng(3);
        let f = |x: D2, y: D2| {
            (x * y).sin() + (x / (y.powi(2) + D2::from_f64(1.0))).exp() - (x.powi(2) + y.powi(4)).sqrt()
                + x.cos() * y.tan().min(x.abs().max(y))
                + (y.powi(2) + D2::from_f64(0.5)).ln()
                + x.powi(-3)
        };
        for _ in 0..1000 {
            let (x, y) = (0.2 + rng.next_f64(), rng.next_f64() - 0.5);
            let r = f(D2::variable(x, 0), D2::variable(y, 1));
            let h = 1e-6;
            let at = |x: f64, y: f64| f(D2::constant(x), D2::constant(y)).v;
            let dx = (at(x + h, y) - at(x - h, y)) / (2.0 * h);
            let dy = (at(x, y + h) - at(x, y - h)) / (2.0 * h);
            assert!((r.d[0] - dx).abs() < 1e-5 * (1.0 + dx.abs()), "∂x at ({x}, {y}): {} vs {dx}", r.d[0]);
            assert!((r.d[1] - dy).abs() < 1e-5 * (1.0 + dy.abs()), "∂y at ({x}, {y}): {} vs {dy}", r.d[1]);
        }
    }

    /// Over intervals, the derivative enclosure holds the point derivative
    /// at every point (here of x³ − sin x · |x − 0.3|).
    #[test]
    fn interval_derivatives_enclose_point_derivatives() {
        let mut rng = TestRng(5);
        let f = |x: IntervalDual| x.powi(3) - x.sin() * (x - IntervalDual::from_f64(0.3)).abs();
        let g = |x: Dual<f64, 1>| x.powi(3) - x.sin() * (x - Dual::from_f64(0.3)).abs();
        for _ in 0..2000 {
            let a = 2.0 * rng.next_f64() - 1.0;
            let w = rng.next_f64() * 0.5;
            let x = Interval::new(a, a + w);
            let enclosure = f(IntervalDual::variable(x, 0));
            let p = a + w * rng.next_f64();
            let point = g(Dual::variable(p, 0));
            assert!(enclosure.v.contains(point.v), "value at {p}");
            assert!(
                enclosure.d[0].contains(point.d[0]),
                "derivative at {p}: {} not in {:?}",
                point.d[0],
                enclosure.d[0]
            );
        }
    }
}
