//! Gauss–Legendre quadrature, as Mitsuba 3 computes its nodes and weights
//! (include/mitsuba/core/quad.h: Newton's method on P_n from Chebyshev
//! initial guesses, in f64, rounded to f32).
//!
//! ∫₋₁¹ f(x) dx ≈ Σ wᵢ f(xᵢ), exact for polynomials of degree ≤ 2n − 1.

/// (P_l(x), P_l′(x)) by the recurrences Mitsuba's `math::legendre_pd` uses:
/// l·P_l = (2l − 1)·x·P_{l−1} − (l − 1)·P_{l−2} and
/// P_l′ = P_{l−2}′ + (2l − 1)·P_{l−1}.
fn legendre_pd(l: usize, x: f64) -> (f64, f64) {
    match l {
        0 => (1.0, 0.0),
        1 => (x, 1.0),
        _ => {
            let (mut l_p_pred, mut l_pred, mut d_p_pred, mut d_pred) = (1.0, x, 0.0, 1.0);
            let (mut k0, mut k1, mut k2) = (3.0, 2.0, 1.0);
            let (mut l_cur, mut d_cur) = (0.0, 0.0);
            for _ in 2..=l {
                l_cur = (k0 * x * l_pred - k2 * l_p_pred) / k1;
                d_cur = d_p_pred + k0 * l_pred;
                (l_p_pred, l_pred) = (l_pred, l_cur);
                (d_p_pred, d_pred) = (d_pred, d_cur);
                k2 = k1;
                k0 += 2.0;
                k1 += 1.0;
            }
            (l_cur, d_cur)
        }
    }
}

/// The `n` ≥ 1 nodes (ascending) and weights of the Gauss–Legendre rule on
/// [−1, 1], Mitsuba's `quad::gauss_legendre(n)`.
pub fn gauss_legendre(n: usize) -> (Vec<f32>, Vec<f32>) {
    let n = n.max(1);
    let mut nodes = vec![0.0f32; n];
    let mut weights = vec![0.0f32; n];
    let last = n - 1;
    if last == 0 {
        weights[0] = 2.0;
        return (nodes, weights);
    }
    for i in 0..n / 2 {
        // Chebyshev guess, then Newton on P_n (converges in a few steps).
        let mut x = -((2 * i + 1) as f64 / (2 * last + 2) as f64 * std::f64::consts::PI).cos();
        for _ in 0..20 {
            let (p, dp) = legendre_pd(n, x);
            let step = p / dp;
            x -= step;
            if step.abs() <= 4.0 * x.abs() * f64::EPSILON / 2.0 {
                break;
            }
        }
        let (_, dp) = legendre_pd(n, x);
        let w = (2.0 / ((1.0 - x * x) * (dp * dp))) as f32;
        (weights[i], weights[last - i]) = (w, w);
        (nodes[i], nodes[last - i]) = (x as f32, -x as f32);
    }
    if last.is_multiple_of(2) {
        let (_, dp) = legendre_pd(n, 0.0);
        weights[last / 2] = (2.0 / (dp * dp)) as f32;
        nodes[last / 2] = 0.0;
    }
    (nodes, weights)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mitsuba 3.9.1's `mi.quad.gauss_legendre(4)`, and exactness for
    /// polynomials up to degree 2n − 1 (∫₋₁¹ x^k dx = 2/(k+1) for even k).
    #[test]
    fn nodes_weights_and_exactness() {
        let (x, w) = gauss_legendre(4);
        let mitsuba_x = [-0.861136, -0.339981, 0.339981, 0.861136];
        let mitsuba_w = [0.347855, 0.652145, 0.652145, 0.347855];
        for i in 0..4 {
            assert!((x[i] - mitsuba_x[i]).abs() < 1e-6 && (w[i] - mitsuba_w[i]).abs() < 1e-6, "{x:?} {w:?}");
        }
        for n in [1usize, 2, 5, 32, 128] {
            let (x, w) = gauss_legendre(n);
            assert!(x.windows(2).all(|p| p[0] < p[1]), "n = {n}: {x:?}");
            for k in 0..(2 * n).min(40) {
                let sum: f64 = x.iter().zip(&w).map(|(&x, &w)| w as f64 * (x as f64).powi(k as i32)).sum();
                let exact = if k % 2 == 0 { 2.0 / (k + 1) as f64 } else { 0.0 };
                assert!((sum - exact).abs() < 2e-6, "n = {n}, x^{k}: {sum} vs {exact}");
            }
        }
    }
}
