//! Pearson's chi-square goodness-of-fit test of a direction sampler against
//! its density, after Mitsuba's `chi2.py`: histogram the samples on a
//! (cos θ, φ) grid, integrate the pdf over each cell, pool cells with
//! expected count < 5, and compare.

use glam::{Vec2, Vec3};

/// Result of a chi-square test.
#[derive(Clone, Debug)]
pub struct Chi2Result {
    /// The statistic Σ (O − E)² / E over pooled cells.
    pub statistic: f64,
    /// Degrees of freedom (pooled cells − 1).
    pub dof: usize,
    /// P(χ²_dof ≥ statistic).
    pub p_value: f64,
    /// Fraction of samples that were not valid directions (NaN, not unit).
    pub invalid_fraction: f64,
    /// Integral of the pdf over the sphere (should be ≈ 1, or the sampler's
    /// total probability of returning a direction).
    pub pdf_integral: f64,
}

/// A parameterization of the sphere by the unit square, so the histogram
/// grid can be laid where a sampler puts its mass.
pub trait SphereMap {
    /// Direction → [0,1]².
    fn square_at(&self, w: Vec3) -> Vec2;
    /// [0,1]² → direction.
    fn direction_at(&self, p: Vec2) -> Vec3;
    /// dω / (dx dy) at `p`.
    fn jacobian(&self, p: Vec2) -> f64;
}

/// The standard grid: x = (cos θ + 1)/2, y = φ/(2π) in the local frame.
pub struct CosThetaPhi;

fn phi_fraction(x: f64, y: f64) -> f64 {
    let mut phi = y.atan2(x);
    if phi < 0.0 {
        phi += 2.0 * std::f64::consts::PI;
    }
    phi / (2.0 * std::f64::consts::PI)
}

impl SphereMap for CosThetaPhi {
    fn square_at(&self, w: Vec3) -> Vec2 {
        let x = ((w.z.clamp(-1.0, 1.0) as f64 + 1.0) * 0.5).min(1.0 - 1e-9);
        Vec2::new(x as f32, phi_fraction(w.x as f64, w.y as f64) as f32)
    }
    fn direction_at(&self, p: Vec2) -> Vec3 {
        let z = 2.0 * p.x as f64 - 1.0;
        let phi = 2.0 * std::f64::consts::PI * p.y as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32)
    }
    fn jacobian(&self, _p: Vec2) -> f64 {
        4.0 * std::f64::consts::PI
    }
}

/// A grid centred on a cos^n lobe around `axis`, for sharp lobes: with
/// c = cos α to the axis, x = ½ + ¼(c^(n+1) + c) for c ≥ 0 and ½(1 + c)
/// below, y = φ/(2π) around the axis. The lobe fills x ∈ [¾, 1] and the
/// rest of the sphere stays resolved, with a bounded Jacobian for any n.
pub struct LobeMap {
    frame: crate::math::Frame,
    axis: glam::DVec3,
    exponent: f64,
}

impl LobeMap {
    /// A grid around the unit `axis` for exponent `exponent`.
    pub fn new(axis: Vec3, exponent: f64) -> Self {
        Self { frame: crate::math::Frame::from_normal(axis), axis: axis.as_dvec3(), exponent }
    }

    fn x_of(&self, c: f64, one_minus_c: f64) -> f64 {
        if c >= 0.0 {
            0.5 + 0.25 * ((self.exponent + 1.0) * (-one_minus_c).ln_1p()).exp() + 0.25 * c
        } else {
            0.5 * (1.0 + c)
        }
    }

    fn c_of(&self, x: f64) -> f64 {
        if x <= 0.5 {
            return 2.0 * x - 1.0;
        }
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if self.x_of(mid, 1.0 - mid) < x {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

impl SphereMap for LobeMap {
    fn square_at(&self, w: Vec3) -> Vec2 {
        let wd = w.as_dvec3();
        let one_minus_c = 0.5 * (wd - self.axis).length_squared();
        let local = self.frame.to_local(w);
        let x = self.x_of(1.0 - one_minus_c, one_minus_c).min(1.0 - 1e-9);
        Vec2::new(x as f32, phi_fraction(local.x as f64, local.y as f64) as f32)
    }
    fn direction_at(&self, p: Vec2) -> Vec3 {
        let c = self.c_of(p.x as f64);
        let s = (1.0 - c * c).max(0.0).sqrt();
        let phi = 2.0 * std::f64::consts::PI * p.y as f64;
        self.frame.to_world(Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, c as f32)).normalize()
    }
    fn jacobian(&self, p: Vec2) -> f64 {
        let c = self.c_of(p.x as f64);
        let dx_dc = if p.x as f64 > 0.5 {
            0.25 * (self.exponent + 1.0) * (self.exponent * c.max(1e-300).ln()).exp() + 0.25
        } else {
            0.5
        };
        2.0 * std::f64::consts::PI / dx_dc
    }
}

/// Runs the test on the standard (cos θ, φ) grid; see [`chi2_test_mapped`].
pub fn chi2_test_directions(
    sample: impl FnMut(Vec2) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f64,
    sample_count: usize,
    resolution: (usize, usize),
    supersampling: usize,
    rng_seed: u64,
) -> Chi2Result {
    chi2_test_mapped(sample, pdf, &CosThetaPhi, sample_count, resolution, supersampling, rng_seed)
}

/// Runs the test: `sample(u)` draws a direction (None = no sample, counted as
/// probability mass lost) and `pdf(w)` is its density per steradian. The
/// histogram is a `resolution` grid over `map`'s square; each cell's expected
/// probability is the midpoint rule with `supersampling`² points.
pub fn chi2_test_mapped(
    mut sample: impl FnMut(Vec2) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f64,
    map: &impl SphereMap,
    sample_count: usize,
    resolution: (usize, usize),
    supersampling: usize,
    rng_seed: u64,
) -> Chi2Result {
    let (nx, ny) = resolution;
    let mut observed = vec![0.0f64; nx * ny];
    let mut rng = crate::sampling::Pcg32::new(rng_seed, 0x2c);
    let mut invalid = 0usize;
    for _ in 0..sample_count {
        let u = Vec2::new(rng.next_f32(), rng.next_f32());
        let Some(w) = sample(u) else { continue };
        if !w.is_finite() || (w.length() - 1.0).abs() > 1e-3 {
            invalid += 1;
            continue;
        }
        let p = map.square_at(w);
        let i = ((p.x as f64 * nx as f64) as usize).min(nx - 1);
        let j = ((p.y as f64 * ny as f64) as usize).min(ny - 1);
        observed[i * ny + j] += 1.0;
    }
    let mut expected = vec![0.0f64; nx * ny];
    let mut integral = 0.0;
    let ss = supersampling as f64;
    for i in 0..nx {
        for j in 0..ny {
            let mut sum = 0.0;
            for a in 0..supersampling {
                for b in 0..supersampling {
                    let p = Vec2::new(
                        ((i as f64 + (a as f64 + 0.5) / ss) / nx as f64) as f32,
                        ((j as f64 + (b as f64 + 0.5) / ss) / ny as f64) as f32,
                    );
                    sum += pdf(map.direction_at(p)) * map.jacobian(p);
                }
            }
            let prob = sum / (ss * ss) / (nx * ny) as f64;
            integral += prob;
            expected[i * ny + j] = prob * sample_count as f64;
        }
    }
    let (statistic, dof) = pooled_statistic(&observed, &expected);
    Chi2Result {
        statistic,
        dof,
        p_value: chi2_survival(statistic, dof as f64),
        invalid_fraction: invalid as f64 / sample_count as f64,
        pdf_integral: integral,
    }
}

/// Pearson statistic with cells of expected count < 5 pooled together
/// (Mitsuba's rule). Returns (statistic, degrees of freedom).
pub fn pooled_statistic(observed: &[f64], expected: &[f64]) -> (f64, usize) {
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].partial_cmp(&expected[b]).unwrap_or(std::cmp::Ordering::Equal));
    let mut statistic = 0.0;
    let mut cells = 0usize;
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    for &k in &order {
        let (o, e) = (observed[k], expected[k]);
        if e < 5.0 {
            pool_o += o;
            pool_e += e;
            if pool_e >= 5.0 {
                statistic += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
                cells += 1;
                pool_o = 0.0;
                pool_e = 0.0;
            }
            continue;
        }
        statistic += (o - e) * (o - e) / e;
        cells += 1;
    }
    if pool_e > 0.0 {
        statistic += (pool_o - pool_e) * (pool_o - pool_e) / pool_e.max(1e-12);
        cells += 1;
    } else if pool_o > 0.0 {
        // Samples where the pdf says there should be none.
        statistic = f64::INFINITY;
    }
    (statistic, cells.saturating_sub(1))
}

/// P(X ≥ x) for X ~ χ²(k): the regularized upper incomplete gamma Q(k/2, x/2).
pub fn chi2_survival(x: f64, k: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    if x <= 0.0 {
        return 1.0;
    }
    upper_regularized_gamma(k / 2.0, x / 2.0)
}

/// Q(a, x) by series (x < a + 1) or continued fraction (Numerical Recipes §6.2).
fn upper_regularized_gamma(a: f64, x: f64) -> f64 {
    let ln_gamma_a = ln_gamma(a);
    if x < a + 1.0 {
        let mut sum = 1.0 / a;
        let mut term = sum;
        let mut n = a;
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        1.0 - sum * (-x + a * x.ln() - ln_gamma_a).exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (-x + a * x.ln() - ln_gamma_a).exp() * h
    }
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const COEFFS: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = COEFFS[0];
    let t = x + G + 0.5;
    for (i, c) in COEFFS.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Šidák-corrected per-test significance for an overall level `alpha` over
/// `tests` independent tests: 1 − (1 − α)^(1/m).
pub fn sidak(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn survival_function_matches_tables() {
        // χ²(1) at 3.841 → 0.05; χ²(10) at 18.307 → 0.05; χ²(100) at 124.342 → 0.05.
        assert!((chi2_survival(3.841459, 1.0) - 0.05).abs() < 1e-5);
        assert!((chi2_survival(18.307038, 10.0) - 0.05).abs() < 1e-5);
        assert!((chi2_survival(124.342113, 100.0) - 0.05).abs() < 1e-5);
        assert!((chi2_survival(2.0, 2.0) - (-1.0f64).exp()).abs() < 1e-12);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
    }

    #[test]
    fn lobe_map_round_trips_and_integrates_the_sphere() {
        for n in [0.0, 30.0, 1e5] {
            let map = LobeMap::new(Vec3::new(0.3, 0.4, 0.866).normalize(), n);
            for &(x, y) in &[(0.1f32, 0.2f32), (0.6, 0.7), (0.9, 0.05), (0.999, 0.5)] {
                let w = map.direction_at(Vec2::new(x, y));
                let back = map.square_at(w);
                assert!((back.x - x).abs() < 1e-3 && (back.y - y).abs() < 1e-3, "n {n}: {x},{y} -> {back:?}");
            }
            // ∫ dω = 4π over the square.
            let m = 4000;
            let mut area = 0.0;
            for i in 0..m {
                area += map.jacobian(Vec2::new((i as f32 + 0.5) / m as f32, 0.5)) / m as f64;
            }
            assert!((area / (4.0 * std::f64::consts::PI) - 1.0).abs() < 1e-2, "n {n}: {area}");
        }
    }

    #[test]
    fn detects_a_wrong_pdf() {
        let sample = |u: Vec2| Some(crate::sampling::warp::sample_cosine_hemisphere(u));
        let right = chi2_test_directions(
            sample,
            |w| crate::sampling::warp::cosine_hemisphere_pdf(w) as f64,
            200_000,
            (20, 40),
            4,
            1,
        );
        assert!(right.p_value > 1e-3, "{right:?}");
        let wrong = chi2_test_directions(
            sample,
            |w| if w.z > 0.0 { 1.0 / (2.0 * std::f64::consts::PI) } else { 0.0 },
            200_000,
            (20, 40),
            4,
            1,
        );
        assert!(wrong.p_value < 1e-10, "{wrong:?}");
    }
}
