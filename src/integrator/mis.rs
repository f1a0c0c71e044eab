//! Multiple importance sampling weights (Veach 1997).

/// Power heuristic with β = 2: w_a = p_a² / (p_a² + p_b²), written as
/// 1 / (1 + (p_b/p_a)²) so that huge densities (sharp Phong lobes, tiny
/// lights) neither overflow nor produce NaN. w = 0 when p_a = 0.
#[inline]
pub fn power_heuristic(pdf_a: f32, pdf_b: f32) -> f32 {
    if !(pdf_a > 0.0) {
        return 0.0;
    }
    let r = pdf_b / pdf_a;
    let w = 1.0 / (1.0 + r * r);
    if w.is_finite() {
        w
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_one_and_survive_extremes() {
        for (a, b) in [(1.0, 1.0), (0.3, 7.0), (1e30, 1e-30), (1e-30, 1e30), (3e38, 3e38)] {
            let s = power_heuristic(a, b) + power_heuristic(b, a);
            assert!((s - 1.0).abs() < 1e-6, "{a} {b} {s}");
        }
        assert_eq!(power_heuristic(0.0, 1.0), 0.0);
        assert_eq!(power_heuristic(f32::INFINITY, 1.0), 1.0);
        assert_eq!(power_heuristic(1.0, f32::INFINITY), 0.0);
        assert_eq!(power_heuristic(1.0, 0.0), 1.0);
    }
}
