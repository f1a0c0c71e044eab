//! Real roots of a quartic a₄x⁴ + a₃x³ + a₂x² + a₁x + a₀ (a₄ ≠ 0) in an
//! interval, isolated by the roots of its derivative and polished on an
//! accurate evaluation of the function (the torus's intersection, issue 19).
//!
//! **Isolation.** The derivative's real roots (a cubic, solved in closed
//! form, Cardano or the trigonometric form, then polished by Newton on the
//! cubic) split [lo, hi] into intervals on which the quartic is monotone, so
//! each holds at most one simple root, found where the function changes sign
//! between the interval's ends. No naive closed form (Ferrari) is used: its
//! resolvent cubic and nested square roots lose every digit at double roots
//! and for coefficients of very different sizes.
//!
//! **Polishing.** Each bracket is narrowed by Newton's method safeguarded by
//! bisection (a Newton step that leaves the bracket, or does not halve it,
//! is replaced by bisection) until the bracket is two ulps wide or the
//! function is exactly 0. The function, its slope and an error bound of the
//! value are the caller's [`Evaluation`]: the polynomial itself by Horner's
//! rule ([`horner`]), or, for the torus, a factor of it evaluated without
//! cancellation. A root found in a bracket whose function changes sign is
//! then a root of the *evaluated* function to within 2 ulps, so its error is
//! at most (evaluation error)/|slope| + 2 ulp: the forward error of a
//! backward-stable solver, with no loss from the isolation.
//!
//! **Double roots** (a tangent ray) are where the function does not change
//! sign: a breakpoint (a root of the derivative) where the evaluated |value|
//! is at most its error bound is reported as a root. Errors of the breakpoints
//! only matter there, where two roots within the breakpoints' error of each
//! other can be reported as one or (if the value is above the bound) none.

/// One evaluation of the function whose roots are sought.
#[derive(Clone, Copy, Debug)]
pub struct Evaluation {
    /// f(x).
    pub value: f64,
    /// f′(x) (only its use in Newton steps needs it accurate).
    pub slope: f64,
    /// A bound on the absolute error of `value` (0: only exact zeros count
    /// as double roots).
    pub error: f64,
}

/// Horner's rule for the quartic `a` (a[i] is the coefficient of xⁱ): value,
/// slope, and the running error bound γ₈·Σ|aᵢ||x|ⁱ (Higham 2002, §5.1).
#[inline]
pub fn horner(a: &[f64; 5], x: f64) -> Evaluation {
    let (mut value, mut slope, mut size) = (a[4], 0.0, a[4].abs());
    for &c in a[..4].iter().rev() {
        slope = slope * x + value;
        value = value * x + c;
        size = size * x.abs() + c.abs();
    }
    let u = f64::EPSILON * 0.5;
    Evaluation { value, slope, error: 8.0 * u / (1.0 - 8.0 * u) * size }
}

/// The real roots of b₃y³ + b₂y² + b₁y + b₀ (b₃ ≠ 0), ascending: the
/// largest-magnitude root in closed form (Cardano without cancellation, or
/// the trigonometric form), polished by Newton, then the other two from the
/// deflated quadratic y² + (p₂ + y₁)y − p₀/y₁ by the stable formula (the
/// closed form alone loses the small roots of a cubic whose roots differ by
/// orders of magnitude, and can misjudge how many are real), each polished
/// by two Newton steps on the cubic (kept only where they reduce |value|).
/// A double root whose deflated discriminant rounds negative is dropped (a
/// quartic is monotone across its derivative's double root).
pub fn cubic_real_roots(b: [f64; 4]) -> ([f64; 3], usize) {
    let [b0, b1, b2, b3] = b;
    let (p2, p1, p0) = (b2 / b3, b1 / b3, b0 / b3);
    let cubic = |y: f64| (((y + p2) * y + p1) * y + p0, (3.0 * y + 2.0 * p2) * y + p1);
    let newton = |mut y: f64, steps: usize| {
        for _ in 0..steps {
            let (value, slope) = cubic(y);
            if slope == 0.0 || !value.is_finite() || value == 0.0 {
                break;
            }
            let next = y - value / slope;
            if !(next.is_finite() && cubic(next).0.abs() < value.abs()) {
                break;
            }
            y = next;
        }
        y
    };
    // y = z − p2/3: z³ + p z + q = 0.
    let shift = p2 / 3.0;
    let p = p1 - p2 * shift;
    let q = (2.0 * shift * shift - p1) * shift + p0;
    let (half_q, third_p) = (0.5 * q, p / 3.0);
    let disc = half_q * half_q + third_p * third_p * third_p;
    let largest = if disc > 0.0 || p >= 0.0 {
        let a = -half_q.signum() * (half_q.abs() + disc.max(0.0).sqrt()).cbrt();
        (if a != 0.0 { a - third_p / a } else { 0.0 }) - shift
    } else {
        let m = 2.0 * (-third_p).sqrt();
        let theta = (3.0 * q / (p * m)).clamp(-1.0, 1.0).acos() / 3.0;
        let tau = 2.0 * std::f64::consts::PI / 3.0;
        (0..3)
            .map(|k| m * (theta - tau * k as f64).cos() - shift)
            .fold(0.0, |a: f64, y| if y.abs() > a.abs() { y } else { a })
    };
    let y1 = newton(largest, 8);
    let mut roots = [y1, 0.0, 0.0];
    let mut count = 1;
    if y1 != 0.0 {
        // The other two roots: sum −(p2 + y1), product −p0/y1.
        let (bq, cq) = (p2 + y1, -p0 / y1);
        let d = bq * bq - 4.0 * cq;
        if d >= 0.0 {
            let qq = -0.5 * (bq + bq.signum() * d.sqrt());
            let (ya, yb) = (qq, if qq != 0.0 { cq / qq } else { 0.0 });
            roots[1] = newton(ya, 2);
            roots[2] = newton(yb, 2);
            count = 3;
        }
    } else {
        // y1 = 0 means p0 = 0: y² + p2 y + p1 = 0.
        let d = p2 * p2 - 4.0 * p1;
        if d >= 0.0 {
            let qq = -0.5 * (p2 + p2.signum() * d.sqrt());
            roots[1] = newton(qq, 2);
            roots[2] = newton(if qq != 0.0 { p1 / qq } else { 0.0 }, 2);
            count = 3;
        }
    }
    roots[..count].sort_by(f64::total_cmp);
    (roots, count)
}

/// The root of `f` in [lo, hi], where f(lo) and f(hi) have opposite signs
/// (`lo_negative` says which): safeguarded Newton (bisection whenever a
/// Newton step leaves the bracket or fails to halve it), to 2 ulps.
pub fn bracketed_root(f: &impl Fn(f64) -> Evaluation, mut lo: f64, mut hi: f64, lo_negative: bool) -> f64 {
    let mut x = 0.5 * (lo + hi);
    let mut width = hi - lo;
    for _ in 0..400 {
        let e = f(x);
        if e.value == 0.0 {
            return x;
        }
        if (e.value < 0.0) == lo_negative {
            lo = x;
        } else {
            hi = x;
        }
        let new_width = hi - lo;
        if new_width <= 2.0 * f64::EPSILON * lo.abs().max(hi.abs()) || new_width <= f64::MIN_POSITIVE {
            return 0.5 * (lo + hi);
        }
        let newton = x - e.value / e.slope;
        x = if newton > lo && newton < hi && new_width <= 0.5 * width { newton } else { 0.5 * (lo + hi) };
        width = new_width;
    }
    x
}

/// Calls `visit` with each root of the quartic `a` (a[i] the coefficient of
/// xⁱ, a[4] ≠ 0) in the open interval (lo, hi), ascending, until it returns
/// false. `f` evaluates the function whose roots are reported: the quartic
/// itself or any function with its zeros and signs (see the module
/// comment). Roots exactly at lo or hi are not reported.
pub fn for_each_root(
    a: &[f64; 5],
    lo: f64,
    hi: f64,
    f: impl Fn(f64) -> Evaluation,
    mut visit: impl FnMut(f64) -> bool,
) {
    if !(lo < hi) {
        return;
    }
    let (breaks, count) = cubic_real_roots([a[1], 2.0 * a[2], 3.0 * a[3], 4.0 * a[4]]);
    // A point's sign: 0 where the value is exactly 0, or (at a breakpoint)
    // within its error bound: a double root, which no sign change brackets.
    let sign = |e: Evaluation, breakpoint: bool| {
        if e.value == 0.0 || breakpoint && e.value.abs() <= e.error {
            0
        } else if e.value < 0.0 {
            -1
        } else {
            1
        }
    };
    let mut left = (lo, sign(f(lo), false));
    for point in breaks[..count].iter().copied().filter(|&b| b > lo && b < hi).chain([hi]) {
        let right = (point, sign(f(point), point < hi));
        if left.1 * right.1 < 0 && !visit(bracketed_root(&f, left.0, point, left.1 < 0)) {
            return;
        }
        // A multiple root of the derivative gives equal breakpoints: report once.
        if point < hi && right.1 == 0 && left.1 != 0 && !visit(point) {
            return;
        }
        left = right;
    }
}

/// All real roots of the quartic `a` (a[4] ≠ 0), ascending, evaluated by
/// Horner's rule, searched within Fujiwara's bound 2·max|aᵢ/a₄|^(1/(4−i)).
pub fn quartic_real_roots(a: &[f64; 5]) -> ([f64; 4], usize) {
    let bound = 2.0 * (0..4).map(|i| (a[i] / a[4]).abs().powf(1.0 / (4 - i) as f64)).fold(0.0, f64::max);
    let bound = bound * (1.0 + 1e-12) + f64::MIN_POSITIVE;
    let mut roots = [0.0; 4];
    let mut count = 0;
    for_each_root(
        a,
        -bound,
        bound,
        |x| horner(a, x),
        |x| {
            roots[count] = x;
            count += 1;
            count < 4
        },
    );
    (roots, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Double-double arithmetic (Dekker, Knuth): a value hi + lo with
    /// |lo| ≤ ulp(hi)/2, exact sums and products of f64 by TwoSum and
    /// TwoProduct (FMA), ~106 bits.
    #[derive(Clone, Copy, Debug)]
    struct DoubleDouble {
        hi: f64,
        lo: f64,
    }

    impl DoubleDouble {
        fn from(x: f64) -> Self {
            Self { hi: x, lo: 0.0 }
        }
        fn two_sum(a: f64, b: f64) -> Self {
            let s = a + b;
            let bb = s - a;
            Self { hi: s, lo: (a - (s - bb)) + (b - bb) }
        }
        fn add(self, o: Self) -> Self {
            let s = Self::two_sum(self.hi, o.hi);
            let t = Self::two_sum(self.lo, o.lo);
            let s = Self::two_sum(s.hi, s.lo + t.hi);
            Self::two_sum(s.hi, s.lo + t.lo)
        }
        fn mul(self, o: Self) -> Self {
            let p = self.hi * o.hi;
            let e = self.hi.mul_add(o.hi, -p);
            Self::two_sum(p, e + (self.hi * o.lo + self.lo * o.hi))
        }
        fn value(self) -> f64 {
            self.hi + self.lo
        }
    }

    /// The quartic evaluated at the f64 x in double-double (its sign is
    /// exact unless |f(x)| < ~1e−30·Σ|aᵢ||x|ⁱ).
    fn exact_value(a: &[f64; 5], x: f64) -> f64 {
        let x = DoubleDouble::from(x);
        a[..4].iter().rev().fold(DoubleDouble::from(a[4]), |v, &c| v.mul(x).add(DoubleDouble::from(c))).value()
    }

    /// The exact real root of the f64 polynomial `a` nearest `guess` within
    /// [lo, hi] (a sign change there): bisection with double-double signs down
    /// to adjacent f64s.
    fn reference_root(a: &[f64; 5], mut lo: f64, mut hi: f64) -> f64 {
        let lo_negative = exact_value(a, lo) < 0.0;
        assert_ne!(lo_negative, exact_value(a, hi) < 0.0, "no sign change in [{lo}, {hi}]");
        for _ in 0..3000 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let v = exact_value(a, mid);
            if v == 0.0 {
                return mid;
            }
            if (v < 0.0) == lo_negative {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Coefficients (a[i] of xⁱ) of scale·∏(x − rᵢ), rounded to f64.
    fn from_roots(r: [f64; 4], scale: f64) -> [f64; 5] {
        let mut a = [scale, 0.0, 0.0, 0.0, 0.0];
        for (k, &root) in r.iter().enumerate() {
            // Multiply the degree-k polynomial by (x − root).
            for i in (0..=k + 1).rev() {
                let shifted = if i > 0 { a[i - 1] } else { 0.0 };
                a[i] = shifted - root * if i <= k { a[i] } else { 0.0 };
            }
        }
        a
    }

    /// The error a backward-stable solver may make at root x: 2 ulp plus the
    /// Horner error bound over the slope, ×4 (the slope itself is computed).
    fn allowed_error(a: &[f64; 5], x: f64) -> f64 {
        let e = horner(a, x);
        4.0 * (e.error / e.slope.abs() + 2.0 * f64::EPSILON * x.abs())
    }

    fn check(a: &[f64; 5], expected_count: usize) -> Vec<f64> {
        let (roots, count) = quartic_real_roots(a);
        assert_eq!(count, expected_count, "{a:?}: roots {:?}", &roots[..count]);
        roots[..count].to_vec()
    }

    /// Simple roots of every size: against the exact roots of the rounded
    /// coefficients (double-double bisection), within the backward-stable
    /// bound; roots spread over 1e±20 and scale factors 1e±20.
    #[test]
    fn simple_roots_match_the_double_double_reference() {
        let cases: [([f64; 4], f64); 7] = [
            ([-2.0, 0.5, 1.0, 3.0], 1.0),
            ([-1.3, 0.1, 0.7, 2.9], 1e20),
            ([-1.3, 0.1, 0.7, 2.9], 1e-20),
            ([1e-20, 1e-10, 1.0, 1e10], 1.0),
            ([-3e19, -1e-3, 2e-19, 7e20], 1e-5),
            ([0.3, 0.3001, 0.3002, 5.0], 1.0),
            ([-1e5, -1e5 + 1.0, 1e-5, 2e-5], 3.0),
        ];
        for (r, scale) in cases {
            let a = from_roots(r, scale);
            let found = check(&a, 4);
            for (&x, &exact_guess) in found.iter().zip(&r) {
                // Bracket the exact root of the rounded polynomial around the solver's.
                let d = allowed_error(&a, x).max(1e-3 * (x - exact_guess).abs());
                let exact = reference_root(&a, x - d, x + d);
                assert!((x - exact).abs() <= allowed_error(&a, exact), "{r:?}×{scale}: {x} vs exact {exact}");
                assert!((x - exact_guess).abs() <= 1e-4 * exact_guess.abs(), "{r:?}: {x} vs {exact_guess}");
            }
        }
    }

    /// Exact double roots (integer coefficients): found at the derivative's
    /// root, to a few ulps; a double root beside two simple ones; a quadruple
    /// root; no real roots at all.
    #[test]
    fn double_roots_and_no_roots() {
        let found = check(&from_roots([1.0, 1.0, 3.0, -2.0], 1.0), 3);
        for (x, e) in found.iter().zip([-2.0, 1.0, 3.0]) {
            assert!((x - e).abs() <= 1e-12 * e.abs(), "{found:?}");
        }
        let found = check(&from_roots([2.0, 2.0, -5.0, -5.0], 1e-20), 2);
        assert!((found[0] + 5.0).abs() < 1e-7 && (found[1] - 2.0).abs() < 1e-7, "{found:?}");
        let found = check(&from_roots([0.5; 4], 1e20), 1);
        assert!((found[0] - 0.5).abs() < 1e-12, "{found:?}");
        // (x² + 1)(x² + 4) and (x² − 2x + 5)(x² + 1e-20): no real roots.
        check(&[4.0, 0.0, 5.0, 0.0, 1.0], 0);
        check(&[1e-20 * 5.0, -2e-20, 5.0 + 1e-20, -2.0, 1.0], 0);
    }

    /// Clustered simple roots 1e−7 apart (a ray through a thin tube): both
    /// found, each within the backward-stable bound of the exact root of the
    /// rounded coefficients.
    #[test]
    fn clustered_roots() {
        for gap in [1e-3, 1e-5, 1e-6] {
            let r = [-1.0, 1.0, 1.0 + gap, 4.0];
            let a = from_roots(r, 1.0);
            let found = check(&a, 4);
            for (x, e) in found.iter().zip(r) {
                let d = 4.0 * allowed_error(&a, *x);
                let exact = reference_root(&a, x - d, x + d);
                assert!((x - exact).abs() <= allowed_error(&a, exact), "gap {gap}: {x} vs {exact}");
                assert!((x - e).abs() <= 0.2 * gap, "gap {gap}: {x} vs {e}");
            }
        }
    }

    /// Below the Horner error bound the pair is a double root: at a gap of
    /// 1e−8 the minimum between them, ~6·(gap/2)², is under γ₈·Σ|aᵢ| ≈
    /// 1.4e−14, and one root is reported between them.
    #[test]
    fn roots_closer_than_the_evaluation_error_merge() {
        let found = check(&from_roots([-1.0, 1.0, 1.0 + 1e-8, 4.0], 1.0), 3);
        assert!(found[1] >= 1.0 - 1e-12 && found[1] <= 1.0 + 1e-8 + 1e-12, "{found:?}");
    }

    #[test]
    fn cubic_roots() {
        let (r, n) = cubic_real_roots([-6.0, 11.0, -6.0, 1.0]);
        assert_eq!(n, 3);
        for (x, e) in r.iter().zip([1.0, 2.0, 3.0]) {
            assert!((x - e).abs() < 1e-14);
        }
        let (r, n) = cubic_real_roots([-2e30, 0.0, 0.0, 2.0]);
        assert_eq!(n, 1);
        assert!((r[0] - 1e10).abs() < 1e-4, "{r:?}");
        let (r, n) = cubic_real_roots([0.0, 0.0, 0.0, 1.0]);
        assert_eq!(r[..n].iter().filter(|&&y| y != 0.0).count(), 0);
        // Roots 5e−11, 0.67 and 7.5e9 (the derivative of a quartic with roots 1e−20 … 1e10).
        let (r, n) = cubic_real_roots(from_roots([5e-11, 0.67, 7.5e9, 0.0], 1.0)[1..].try_into().unwrap());
        assert_eq!(n, 3, "{r:?}");
        for (x, e) in r.iter().zip([5e-11, 0.67, 7.5e9]) {
            assert!((x - e).abs() < 1e-9 * e, "{r:?}");
        }
    }
}
