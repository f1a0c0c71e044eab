//! The optimization that makes the sRGB upsampling table
//! ([`super::upsampling`]): penumbra's own implementation of Jakob and
//! Hanika 2019, Section 4 ("A Low-Dimensional Function Space for Efficient
//! Spectral Upsampling"), run by `examples/srgb_upsampling_table.rs`.
//!
//! # What is minimized
//!
//! For a target reflectance colour c (linear sRGB) find the three
//! coefficients of s(λ) = S(c₀ x² + c₁ x + c₂), x = (λ − 360)/470 ∈ [0, 1]
//! (a normalized wavelength, for conditioning; converted to coefficients in
//! nm at the end, [`to_nanometre_coefficients`]), S the sigmoid of
//! [`super::upsampling::sigmoid`], minimizing the CIELAB distance between c
//! and the colour of s under D65,
//!
//! ```text
//! E(c₀, c₁, c₂) = ‖ Lab(rgb(s)) − Lab(c) ‖²,
//! rgb_k(s) = Y_n ∫ s(λ) D65(λ) (M̃ (x̄, ȳ, z̄)(λ))_k dλ
//! ```
//!
//! with the film's own D65, Y_n and balanced XYZ → sRGB matrix M̃
//! ([`super::tristimulus`]: a constant s = v gives exactly (v, v, v)); Lab
//! is CIE 1976 L*a*b* of XYZ = M̃⁻¹ rgb against the white M̃⁻¹ (1, 1, 1) =
//! the XYZ of D65. The integral is composite Simpson 3/8 on the tables' 94
//! intervals split in three ([`FINE_SAMPLES`] = 283 wavelengths, h = 5/3 nm;
//! exact for the piecewise quadratic D65 · c̄ and for the constant s), as in
//! the paper.
//!
//! **Gauss–Newton.** r(c) = Lab(rgb(s_c)) − Lab(c) ∈ ℝ³ has the analytic
//! Jacobian J = (∂Lab/∂XYZ) M̃⁻¹ (∂rgb/∂c), ∂rgb_k/∂c_q = Σ_i w_ik S′(v_i)
//! x_i^(2−q), S′(v) = ½ (1 + v²)^(−3/2). Each iteration solves J δ = −r (3×3,
//! partial pivoting), halves δ until ‖r‖ decreases (at most 30 halvings:
//! Levenberg–Marquardt-like safety the paper does without), and, as the
//! paper does with 200, scales the coefficients down when the largest
//! (signed) one exceeds [`COEFFICIENT_LIMIT`] = 1000 (S(1000) is within
//! 2.5·10⁻⁷ of 1; white would otherwise run to +∞). The limit was measured:
//! with 200, or with 200 on |c_q|, the saturated corners (magenta (1, 0, 1),
//! dark pure blue) cannot be fitted and the round trip reaches 1.9·10⁻³
//! resp. 3.3·10⁻³ at n = 64; with 1000 it stays below 10⁻³ (the table in
//! `src/spectrum/data/README.md`). It stops when ‖r‖ <
//! [`RESIDUAL_TOLERANCE`] (ΔE*ab) or after [`MAX_ITERATIONS`].
//!
//! **The table** ([`fit_table`]): for each slab m (largest component), each
//! ratio pair (x_i, y_j) = (i, j)/(n − 1) and scale z_k of
//! [`super::upsampling::scale_axis`], the target is c_m = z_k, c_{m+1} = x_i
//! z_k, c_{m+2} = y_j z_k. As in the paper each column (m, j, i) is solved by
//! continuation: from zero coefficients at k₀ = ⌊n/5⌋, then upward
//! k₀+1 … n−1 and downward k₀−1 … 0, each fit starting from its
//! neighbour's solution ([`fit_column`]). z = 0 (black) cannot be reached
//! (S > 0) and very dark saturated colours (largest component below
//! ~0.01) only approximately: the sigmoid's tails fall as 1/(4v²), so the
//! family cannot keep a saturated shape while scaling it down. Their fits
//! stop at [`MAX_ITERATIONS`] with residuals up to ~2 ΔE*ab (absolute RGB
//! errors of a few 10⁻³ on colours below 0.01).

use super::cie::{CIE_MAX, CIE_MIN, CIE_SAMPLES};
use super::tristimulus::{D65_XYZ, XYZ_TO_LINEAR_SRGB, Y_NORMALIZATION};
use super::upsampling::{scale_axis, sigmoid, RgbUpsamplingTable};
use super::{cie1931_xyz, cie_d65};

/// Wavelengths of the quadrature: 3 per 5 nm interval, both ends included.
pub const FINE_SAMPLES: usize = (CIE_SAMPLES - 1) * 3 + 1;
/// Gauss–Newton iterations at most per fit.
pub const MAX_ITERATIONS: usize = 50;
/// The CIELAB residual (ΔE*ab) below which a fit stops.
pub const RESIDUAL_TOLERANCE: f64 = 1e-10;
/// The largest coefficient (normalized wavelength) a fit keeps: larger
/// sets are scaled down to it (see the [module documentation](self)).
pub const COEFFICIENT_LIMIT: f64 = 1000.0;

/// The projection of spectra onto linear sRGB under D65 at the
/// [`FINE_SAMPLES`] wavelengths: rgb_k(s) = Σ_i w_ki s(λ_i).
#[derive(Clone, Debug)]
pub struct Observer {
    /// Normalized wavelengths x_i = (λ_i − 360)/470.
    x: Vec<f64>,
    /// Simpson 3/8 weight × Y_n × D65(λ_i) × (M̃ c̄(λ_i))_k.
    weights: [Vec<f64>; 3],
    /// M̃⁻¹ (linear sRGB → XYZ).
    rgb_to_xyz: [[f64; 3]; 3],
}

/// The inverse of a 3×3 matrix (rows), by the adjugate.
fn invert3(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let cof = |r0: usize, r1: usize, c0: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
    let adj = [
        [cof(1, 2, 1, 2), -cof(0, 2, 1, 2), cof(0, 1, 1, 2)],
        [-cof(1, 2, 0, 2), cof(0, 2, 0, 2), -cof(0, 1, 0, 2)],
        [cof(1, 2, 0, 1), -cof(0, 2, 0, 1), cof(0, 1, 0, 1)],
    ];
    let det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0];
    adj.map(|row| row.map(|v| v / det))
}

/// Solves A δ = b (3×3) by Gaussian elimination with partial pivoting;
/// `None` when A is singular.
fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let pivot = (col..3).max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))?;
        if !(a[pivot][col].abs() > 1e-300) {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..3 {
            let f = a[row][col] / a[col][col];
            let pivot_row = a[col];
            for (value, above) in a[row].iter_mut().zip(pivot_row).skip(col) {
                *value -= f * above;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let tail: f64 = (row + 1..3).map(|q| a[row][q] * x[q]).sum();
        x[row] = (b[row] - tail) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// CIE L*a*b*'s f(t) and its derivative.
fn lab_f(t: f64) -> (f64, f64) {
    const DELTA: f64 = 6.0 / 29.0;
    if t > DELTA * DELTA * DELTA {
        let c = t.cbrt();
        (c, 1.0 / (3.0 * c * c))
    } else {
        (t / (3.0 * DELTA * DELTA) + 4.0 / 29.0, 1.0 / (3.0 * DELTA * DELTA))
    }
}

impl Observer {
    /// The projection of the [module documentation](self).
    pub fn new() -> Self {
        Self::with_subdivision(1)
    }

    /// The same projection by Simpson 3/8 on 3 · `subdivision` intervals per
    /// 5 nm table interval (the fit uses 1; finer ones check it).
    pub fn with_subdivision(subdivision: usize) -> Self {
        let samples = (CIE_SAMPLES - 1) * 3 * subdivision.max(1) + 1;
        let last = samples - 1;
        let h = (CIE_MAX - CIE_MIN) / last as f64;
        let mut x = Vec::with_capacity(samples);
        let mut weights: [Vec<f64>; 3] = std::array::from_fn(|_| Vec::with_capacity(samples));
        for i in 0..samples {
            let lambda = CIE_MIN + i as f64 * h;
            // Simpson 3/8: 1, 3, 3, 2, 3, 3, 2, …, 3, 3, 1 times 3h/8.
            let simpson = if i == 0 || i == last {
                1.0
            } else if i % 3 == 0 {
                2.0
            } else {
                3.0
            } * 3.0
                * h
                / 8.0;
            let cmf = cie1931_xyz(lambda);
            let scale = simpson * Y_NORMALIZATION * cie_d65(lambda);
            for (k, row) in XYZ_TO_LINEAR_SRGB.iter().enumerate() {
                weights[k].push(scale * (row[0] * cmf[0] + row[1] * cmf[1] + row[2] * cmf[2]));
            }
            x.push((lambda - CIE_MIN) / (CIE_MAX - CIE_MIN));
        }
        Self { x, weights, rgb_to_xyz: invert3(XYZ_TO_LINEAR_SRGB) }
    }

    /// The linear sRGB colour of s(λ) under D65 by the quadrature, `s` given
    /// at the normalized wavelengths x ∈ [0, 1].
    pub fn project(&self, s: impl Fn(f64) -> f64) -> [f64; 3] {
        let mut rgb = [0.0; 3];
        for (i, &x) in self.x.iter().enumerate() {
            let value = s(x);
            for (k, sum) in rgb.iter_mut().enumerate() {
                *sum += self.weights[k][i] * value;
            }
        }
        rgb
    }

    /// CIELAB of a linear sRGB colour (white: D65) and ∂Lab/∂rgb.
    fn lab(&self, rgb: [f64; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
        let m = &self.rgb_to_xyz;
        let xyz: [f64; 3] = std::array::from_fn(|r| m[r][0] * rgb[0] + m[r][1] * rgb[1] + m[r][2] * rgb[2]);
        let f: [(f64, f64); 3] = std::array::from_fn(|r| lab_f(xyz[r] / D65_XYZ[r]));
        let lab = [116.0 * f[1].0 - 16.0, 500.0 * (f[0].0 - f[1].0), 200.0 * (f[1].0 - f[2].0)];
        // ∂Lab/∂XYZ is [[0, 116 f'_Y, 0], [500 f'_X, −500 f'_Y, 0], [0, 200 f'_Y, −200 f'_Z]] / white.
        let dx = [f[0].1 / D65_XYZ[0], f[1].1 / D65_XYZ[1], f[2].1 / D65_XYZ[2]];
        let d_lab_d_xyz =
            [[0.0, 116.0 * dx[1], 0.0], [500.0 * dx[0], -500.0 * dx[1], 0.0], [0.0, 200.0 * dx[1], -200.0 * dx[2]]];
        let jacobian =
            std::array::from_fn(|r| std::array::from_fn(|c| (0..3).map(|q| d_lab_d_xyz[r][q] * m[q][c]).sum::<f64>()));
        (lab, jacobian)
    }

    /// The residual r = Lab(rgb(s_c)) − target and ∂r/∂c for normalized
    /// coefficients `c`.
    fn residual(&self, c: [f64; 3], target: [f64; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
        let mut rgb = [0.0; 3];
        let mut d_rgb = [[0.0; 3]; 3];
        for (i, &x) in self.x.iter().enumerate() {
            let v = (c[0] * x + c[1]) * x + c[2];
            let s = sigmoid(v);
            let ds = 0.5 / (1.0 + v * v).powf(1.5);
            let basis = [x * x, x, 1.0];
            for k in 0..3 {
                let w = self.weights[k][i];
                rgb[k] += w * s;
                for q in 0..3 {
                    d_rgb[k][q] += w * ds * basis[q];
                }
            }
        }
        let (lab, d_lab) = self.lab(rgb);
        let r = std::array::from_fn(|k| lab[k] - target[k]);
        let jacobian =
            std::array::from_fn(|k| std::array::from_fn(|q| (0..3).map(|p| d_lab[k][p] * d_rgb[p][q]).sum()));
        (r, jacobian)
    }

    /// Fits the coefficients (normalized wavelength) for the reflectance
    /// colour `rgb`, starting from `start` (see the [module
    /// documentation](self)).
    pub fn fit(&self, rgb: [f64; 3], start: [f64; 3]) -> Fit {
        let target = self.lab(rgb).0;
        let norm = |r: [f64; 3]| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let mut c = start;
        let (mut r, mut jacobian) = self.residual(c, target);
        let mut residual = norm(r);
        let mut iterations = 0;
        while residual >= RESIDUAL_TOLERANCE && iterations < MAX_ITERATIONS {
            iterations += 1;
            let Some(step) = solve3(jacobian, r.map(|v| -v)) else { break };
            let mut t = 1.0;
            let mut accepted = None;
            for _ in 0..30 {
                let mut trial: [f64; 3] = std::array::from_fn(|q| c[q] + t * step[q]);
                let largest = trial.iter().fold(f64::NEG_INFINITY, |a, &v| a.max(v));
                if largest > COEFFICIENT_LIMIT {
                    trial = trial.map(|v| v * (COEFFICIENT_LIMIT / largest));
                }
                let (r_trial, j_trial) = self.residual(trial, target);
                if norm(r_trial) < residual {
                    accepted = Some((trial, r_trial, j_trial));
                    break;
                }
                t *= 0.5;
            }
            let Some((trial, r_trial, j_trial)) = accepted else { break };
            c = trial;
            r = r_trial;
            jacobian = j_trial;
            residual = norm(r);
        }
        Fit { coefficients: c, residual, iterations }
    }
}

impl Default for Observer {
    fn default() -> Self {
        Self::new()
    }
}

/// The result of one fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// Coefficients of x², x, 1 (normalized wavelength x).
    pub coefficients: [f64; 3],
    /// Final ‖Lab(rgb(s)) − Lab(c)‖ (ΔE*ab).
    pub residual: f64,
    /// Gauss–Newton iterations taken.
    pub iterations: usize,
}

/// Coefficients in x = (λ − 360)/470 → coefficients of λ², λ, 1 (λ in nm):
/// with w = 470, a x² + b x + c = (a/w²) λ² + (b/w − 2 a 360/w²) λ +
/// (a 360²/w² − b 360/w + c).
pub fn to_nanometre_coefficients(c: [f64; 3]) -> [f64; 3] {
    let (w, l0) = (CIE_MAX - CIE_MIN, CIE_MIN);
    [c[0] / (w * w), c[1] / w - 2.0 * c[0] * l0 / (w * w), c[0] * l0 * l0 / (w * w) - c[1] * l0 / w + c[2]]
}

/// The target colour of table node (slab m, scale z, ratios x, y).
pub fn node_colour(m: usize, z: f64, x: f64, y: f64) -> [f64; 3] {
    let mut rgb = [0.0; 3];
    rgb[m] = z;
    rgb[(m + 1) % 3] = x * z;
    rgb[(m + 2) % 3] = y * z;
    rgb
}

/// Statistics of a column's or a table's fits.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitStatistics {
    /// Number of fits.
    pub fits: usize,
    /// Gauss–Newton iterations in all.
    pub iterations: usize,
    /// The most iterations one fit took.
    pub max_iterations: usize,
    /// The largest final residual (ΔE*ab) over fits with z > 0.
    pub max_residual: f64,
    /// Fits with z > 0 that ended above 10⁻³ ΔE*ab.
    pub unconverged: usize,
}

impl FitStatistics {
    fn add(&mut self, fit: &Fit, z: f64) {
        self.fits += 1;
        self.iterations += fit.iterations;
        self.max_iterations = self.max_iterations.max(fit.iterations);
        if z > 0.0 {
            self.max_residual = self.max_residual.max(fit.residual);
            if fit.residual > 1e-3 {
                self.unconverged += 1;
            }
        }
    }

    fn merge(&mut self, other: &FitStatistics) {
        self.fits += other.fits;
        self.iterations += other.iterations;
        self.max_iterations = self.max_iterations.max(other.max_iterations);
        self.max_residual = self.max_residual.max(other.max_residual);
        self.unconverged += other.unconverged;
    }
}

/// The nm coefficients (as stored, `f32`) of column (slab `m`, y index `j`,
/// x index `i`) of a table of `resolution` nodes, k = 0 … n−1, by the
/// continuation of the [module documentation](self).
pub fn fit_column(
    observer: &Observer,
    resolution: usize,
    m: usize,
    j: usize,
    i: usize,
) -> (Vec<[f32; 3]>, FitStatistics) {
    let scale = scale_axis(resolution);
    let last = (resolution - 1) as f64;
    let (x, y) = (i as f64 / last, j as f64 / last);
    let start = resolution / 5;
    let mut out = vec![[0.0f32; 3]; resolution];
    let mut stats = FitStatistics::default();
    let mut solve = |k: usize, from: [f64; 3], stats: &mut FitStatistics| {
        let fit = observer.fit(node_colour(m, scale[k], x, y), from);
        stats.add(&fit, scale[k]);
        out[k] = to_nanometre_coefficients(fit.coefficients).map(|v| v as f32);
        fit.coefficients
    };
    let at_start = solve(start, [0.0; 3], &mut stats);
    let mut previous = at_start;
    for k in start + 1..resolution {
        previous = solve(k, previous, &mut stats);
    }
    previous = at_start;
    for k in (0..start).rev() {
        previous = solve(k, previous, &mut stats);
    }
    (out, stats)
}

/// The whole table of `resolution` nodes per axis, columns split over
/// `threads` threads (the result does not depend on the thread count).
pub fn fit_table(resolution: usize, threads: usize) -> Result<(RgbUpsamplingTable, FitStatistics), String> {
    if resolution < 2 {
        return Err(format!("an upsampling table needs at least 2 nodes per axis, got {resolution}"));
    }
    let observer = Observer::new();
    let n = resolution;
    let columns: Vec<(usize, usize, usize)> =
        (0..3).flat_map(|m| (0..n).flat_map(move |j| (0..n).map(move |i| (m, j, i)))).collect();
    let threads = threads.max(1);
    let chunk = columns.len().div_ceil(threads);
    let results: Vec<Vec<(Vec<[f32; 3]>, FitStatistics)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = columns
            .chunks(chunk)
            .map(|part| {
                let observer = &observer;
                scope.spawn(move || part.iter().map(|&(m, j, i)| fit_column(observer, n, m, j, i)).collect())
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap_or_default()).collect()
    });
    let mut coefficients = vec![0.0f32; 9 * n * n * n];
    let mut stats = FitStatistics::default();
    let mut fitted = 0;
    for (&(m, j, i), (column, column_stats)) in columns.iter().zip(results.iter().flatten()) {
        for (k, c) in column.iter().enumerate() {
            let at = 3 * (((m * n + k) * n + j) * n + i);
            coefficients[at..at + 3].copy_from_slice(c);
        }
        stats.merge(column_stats);
        fitted += 1;
    }
    if fitted != columns.len() {
        return Err("a fitting thread failed".into());
    }
    Ok((RgbUpsamplingTable::new(n, coefficients)?, stats))
}

/// The round trip RGB → table → spectrum → RGB of `rgb` (the film's
/// projection by a quadrature 4 times finer than the fit's, the spectrum
/// evaluated in `f32` as at render time): the largest |Δ| over the channels.
pub fn round_trip_error(table: &RgbUpsamplingTable, fine: &Observer, rgb: [f32; 3]) -> f64 {
    let spectrum = table.fetch(rgb);
    let back = fine.project(|x| f64::from(spectrum.eval((CIE_MIN + x * (CIE_MAX - CIE_MIN)) as f32)));
    (0..3).map(|k| (back[k] - f64::from(rgb[k])).abs()).fold(0.0, f64::max)
}

/// [`round_trip_error`] of every colour of the grid {0, 1/steps, …, 1}³
/// (the whole of [0, 1]³ is inside the sRGB gamut), with the colour.
pub fn round_trip_errors(table: &RgbUpsamplingTable, steps: usize) -> Vec<(f64, [f32; 3])> {
    let fine = Observer::with_subdivision(4);
    let grid = |v: usize| v as f32 / steps as f32;
    (0..=steps)
        .flat_map(|r| (0..=steps).flat_map(move |g| (0..=steps).map(move |b| [grid(r), grid(g), grid(b)])))
        .map(|rgb| (round_trip_error(table, &fine, rgb), rgb))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::tristimulus::xyz_to_linear_srgb;
    use crate::spectrum::upsampling::srgb_table;

    #[test]
    fn the_projection_maps_constants_to_greys_and_is_linear() {
        let observer = Observer::new();
        for v in [0.0, 0.25, 1.0] {
            let rgb = observer.project(|_| v);
            for c in rgb {
                assert!((c - v).abs() < 1e-13, "{rgb:?}");
            }
        }
        let a = observer.project(|x| x);
        let b = observer.project(|x| 1.0 - x);
        for k in 0..3 {
            assert!((a[k] + b[k] - 1.0).abs() < 1e-13);
        }
        // A rising spectrum is reddish, a falling one bluish.
        assert!(a[0] > a[1] && a[1] > a[2], "{a:?}");
    }

    #[test]
    fn the_jacobian_is_the_derivative() {
        let observer = Observer::new();
        let target = observer.lab([0.3, 0.5, 0.2]).0;
        let c = [1.5, -2.0, 0.3];
        let (r, jacobian) = observer.residual(c, target);
        for q in 0..3 {
            let h = 1e-6;
            let mut plus = c;
            plus[q] += h;
            let mut minus = c;
            minus[q] -= h;
            let (rp, _) = observer.residual(plus, target);
            let (rm, _) = observer.residual(minus, target);
            for k in 0..3 {
                let numeric = (rp[k] - rm[k]) / (2.0 * h);
                assert!((numeric - jacobian[k][q]).abs() < 1e-5 * numeric.abs().max(1.0), "{k} {q}");
            }
        }
        assert!(r.iter().any(|v| v.abs() > 1.0));
    }

    #[test]
    fn nanometre_coefficients_give_the_same_polynomial() {
        let c = [3.0, -1.25, 0.5];
        let nm = to_nanometre_coefficients(c);
        for lambda in [360.0, 500.0, 830.0] {
            let x = (lambda - CIE_MIN) / (CIE_MAX - CIE_MIN);
            let normalized = (c[0] * x + c[1]) * x + c[2];
            let direct = (nm[0] * lambda + nm[1]) * lambda + nm[2];
            assert!((normalized - direct).abs() < 1e-9, "{lambda}");
        }
    }

    #[test]
    fn a_fit_reproduces_its_colour() {
        let observer = Observer::new();
        for rgb in [[0.5, 0.3, 0.1], [0.05, 0.6, 0.8], [0.9, 0.9, 0.2], [0.18, 0.18, 0.18]] {
            let fit = observer.fit(rgb, [0.0; 3]);
            assert!(fit.residual < 1e-8, "{rgb:?}: {fit:?}");
            let back = observer.project(|x| {
                let c = fit.coefficients;
                sigmoid((c[0] * x + c[1]) * x + c[2])
            });
            for k in 0..3 {
                assert!((back[k] - rgb[k]).abs() < 1e-9, "{rgb:?} -> {back:?}");
            }
        }
    }

    /// The committed table is what the generator makes: columns refitted
    /// here (each by its continuation from k₀) equal the stored nodes bit
    /// for bit.
    #[test]
    fn the_generator_reproduces_the_committed_table() {
        let table = srgb_table();
        let n = table.resolution();
        let observer = Observer::new();
        for (m, j, i) in [(0, 0, 0), (1, n / 2, n / 3), (2, n - 1, 1), (0, n / 4, n - 1)] {
            let (column, _) = fit_column(&observer, n, m, j, i);
            for (k, c) in column.iter().enumerate() {
                assert_eq!(*c, table.node(m, k, j, i), "slab {m}, k {k}, j {j}, i {i}");
            }
        }
    }

    /// Metamerism: two reflectances with the same RGB under D65 — an
    /// upsampled grey s₁ = 0.5 and s₂ = s₁ + ε b, b a "metameric black"
    /// (b(x) = sin(12πx) minus the quadratic with the same D65 colour, so
    /// rgb(b) = 0) — look different under a narrow-band light (a 10 nm box
    /// at 615 nm) when rendered spectrally, while RGB mode, which only knows
    /// their equal RGB, renders them alike.
    #[test]
    fn metamers_match_under_d65_and_differ_under_a_narrow_band_light() {
        let observer = Observer::with_subdivision(4);
        let basis = [|x: f64| x * x, |x: f64| x, |_: f64| 1.0];
        let wave = |x: f64| (12.0 * std::f64::consts::PI * x).sin();
        let columns = basis.map(|u| observer.project(u));
        let target = observer.project(wave);
        let matrix = std::array::from_fn(|k| std::array::from_fn(|q| columns[q][k]));
        let alpha = solve3(matrix, target).unwrap();
        let black = |x: f64| wave(x) - (0..3).map(|q| alpha[q] * basis[q](x)).sum::<f64>();
        assert!(observer.project(black).iter().all(|c| c.abs() < 1e-12));
        let first = srgb_table().fetch([0.5; 3]);
        let s1 = |x: f64| f64::from(first.eval((CIE_MIN + x * (CIE_MAX - CIE_MIN)) as f32));
        let epsilon = 0.1;
        let s2 = |x: f64| s1(x) + epsilon * black(x);
        for i in 0..=1000 {
            let v = s2(i as f64 / 1000.0);
            assert!((0.0..=1.0).contains(&v), "s2 must be a reflectance: {v}");
        }
        // Same colour under D65 (RGB mode's view of both).
        let (rgb1, rgb2) = (observer.project(s1), observer.project(s2));
        for k in 0..3 {
            assert!((rgb1[k] - rgb2[k]).abs() < 1e-12, "{rgb1:?} {rgb2:?}");
        }
        // Under the narrow-band light: the film's Y_n ∫ s L M̃c̄ dλ with L a
        // unit box on [610, 620] nm (where b peaks), by the midpoint rule on
        // 0.01 nm steps.
        let under_light = |s: &dyn Fn(f64) -> f64| -> [f64; 3] {
            let mut xyz = [0.0; 3];
            for i in 0..1000 {
                let lambda = 610.0 + (i as f64 + 0.5) * 0.01;
                let value = s((lambda - CIE_MIN) / (CIE_MAX - CIE_MIN)) * 0.01;
                for (sum, c) in xyz.iter_mut().zip(crate::spectrum::cie1931_xyz(lambda)) {
                    *sum += value * c;
                }
            }
            xyz_to_linear_srgb(xyz.map(|v| v * Y_NORMALIZATION))
        };
        let (spectral1, spectral2) = (under_light(&s1), under_light(&s2));
        let relative = (spectral2[0] - spectral1[0]).abs() / spectral1[0];
        assert!(relative > 0.1, "spectral: {spectral1:?} vs {spectral2:?}");
        // RGB mode: the light's RGB times the (equal) reflectance RGBs.
        let light_rgb = under_light(&|_| 1.0);
        let rgb_mode = |rgb: [f64; 3]| std::array::from_fn::<f32, 3, _>(|k| (light_rgb[k] * rgb[k]) as f32);
        assert_eq!(rgb_mode(rgb1), rgb_mode(rgb2));
    }

    /// RGB → spectrum → RGB within 1e-3 over a grid of the sRGB gamut: every
    /// colour (r, g, b) with components in {0, 1/15, …, 1} (4096 colours,
    /// all of [0, 1]³ is inside the gamut), projected by the film's integral
    /// (a quadrature 4 times finer than the fit's).
    #[test]
    fn the_round_trip_is_within_1e_3_over_the_gamut() {
        let errors = round_trip_errors(srgb_table(), 15);
        assert_eq!(errors.len(), 4096);
        let worst = errors.iter().fold((0.0, [0.0f32; 3]), |w, e| if e.0 > w.0 { *e } else { w });
        assert!(worst.0 < 1e-3, "largest error {} at {:?}", worst.0, worst.1);
    }
}
