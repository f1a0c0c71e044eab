//! Adaptive sample allocation, the renderer's part of the `path`
//! integrator's `adaptive` option (the estimator, its math and why it is
//! unbiased: [`crate::integrator::PathIntegrator`]'s documentation).
//!
//! A pass runs in two steps. [`Plan::new`] traces the pilot of every pixel
//! of the cells the film touches — the `adaptive_cell`² blocks of the
//! sensor image, corners at multiples of the cell size, or the whole image
//! — in parallel, and allocates each cell's budget. The allocation of a
//! cell is a function of the pilot samples of its own pixels only (sample
//! indices 0…n_p − 1 of each pixel, drawn from the sampler positioned on
//! (pixel, index) as always), so it is the same for any thread count,
//! tiling or crop: a crop traces the pilot of its cells' pixels outside it
//! too (and discards them), so its pixels are the whole render's bit for
//! bit. Then each tile ([`Plan::render_tile`]) draws its pixels' later
//! samples.

use std::sync::atomic::{AtomicBool, Ordering};

use glam::UVec2;
use rayon::prelude::*;

use super::Progress;
use crate::film::{PixelStats, SquareSums};
use crate::integrator::{AdaptiveSampling, PilotWeights};
use crate::math::{is_finite_rgb, Rgb};

/// ε of the relative variance m = s²/(μ² + ε) (the relMSE of `compare/metrics.py`).
pub const RELATIVE_EPSILON: f64 = 0.01;

/// The radius of the box that smooths the pilot's relative variances
/// before the allocation (a pilot of a few samples estimates a pixel's
/// variance poorly; neighbours' variances are alike).
const SMOOTHING_RADIUS: usize = 2;

/// A pixel gets at least 1/MIN_DIVISOR and at most MAX_FACTOR times the
/// uniform count of post-pilot samples (so it holds at most MAX_FACTOR·N
/// samples in all).
const MIN_DIVISOR: u64 = 8;
const MAX_FACTOR: u64 = 8;

/// Pilot samples per pixel for a pass to `target` samples with pilot share
/// `share`: max(2, round(share·target)), leaving at least one later sample;
/// None (uniform sampling) when `target` < 3.
pub fn pilot_count(share: f32, target: u64) -> Option<u64> {
    if target < 3 {
        return None;
    }
    let pilot = ((share as f64 * target as f64).round() as u64).max(2);
    Some(pilot.min(target - 1))
}

/// Whether a tile's pixels can be rendered adaptively to `target`: each is
/// untouched or done (an interrupted adaptive pass); a pixel holding other
/// counts continues uniformly.
pub fn fits(pixels: &[PixelStats], target: u64) -> bool {
    pixels.iter().all(|p| p.count == 0 || p.count == target)
}

/// What a render session asks for that adaptive sampling cannot give: a
/// variance image (per-sample variances mean nothing when counts depend
/// on a pilot), sample ranges (`--samples`: the pilot is samples 0…n_p − 1
/// of the whole render), passes that end before the budget (a time budget
/// or a convergence curve: the allocation is of the whole budget), and a
/// filter whose samples reach other pixels. The error message, if any.
pub fn refused_option(variance: bool, samples: bool, passes: bool, box_filter: bool) -> Option<String> {
    let what = match (variance, samples, passes, box_filter) {
        (true, ..) => "--aov variance (per-sample variances mean nothing when a pilot decides the counts)",
        (_, true, ..) => "--samples (the pilot is the first samples of the whole render)",
        (_, _, true, _) => "--time or --convergence (the allocation spends the whole --spp in one pass)",
        (.., false) => "an <rfilter> other than 'box' (its samples reach other pixels)",
        _ => return None,
    };
    Some(format!("path: 'adaptive' sampling cannot be combined with {what}"))
}

/// Relative variance per sample of a pilot, mean over channels of
/// s²/(μ² + ε), from its sums Σx and Σx² per channel over `n` ≥ 2 samples.
pub fn relative_variance(sum: [f64; 3], sum_squares: [f64; 3], n: u64) -> f64 {
    let n = n as f64;
    let mut m = 0.0;
    for c in 0..3 {
        let mean = sum[c] / n;
        let variance = ((sum_squares[c] - sum[c] * mean) / (n - 1.0)).max(0.0);
        m += variance / (mean * mean + RELATIVE_EPSILON);
    }
    m / 3.0
}

/// The post-pilot samples of a cell's pixels with relative variances `m`:
/// n_i = clamp(λ·√m_i, n_min, n_max) with Σ n_i = `per_pixel`·len exactly
/// (floors, then one more each for the largest remainders, ties to the
/// lower index), n_min = max(1, ⌈per_pixel/8⌉), n_max = 8·per_pixel. A
/// cell without variance (every m_i = 0, or not finite) is uniform.
pub fn allocate(m: &[f64], per_pixel: u64) -> Vec<u64> {
    let budget = per_pixel * m.len() as u64;
    let (lo, hi) = (per_pixel.div_ceil(MIN_DIVISOR).max(1), per_pixel * MAX_FACTOR);
    let root: Vec<f64> = m.iter().map(|&v| if v.is_finite() && v > 0.0 { v.sqrt() } else { 0.0 }).collect();
    let mean_root = root.iter().sum::<f64>() / m.len().max(1) as f64;
    if !(mean_root > 0.0) || !mean_root.is_finite() {
        return vec![per_pixel; m.len()];
    }
    // Every weight positive (a pixel whose pilot saw no variance still
    // rises with λ), so λ = n_max/min(a) reaches the budget: the bisection
    // keeps Σ t(λ) ≤ budget at its low end.
    let a: Vec<f64> = root.iter().map(|r| r + 1e-3 * mean_root).collect();
    let targets = |lambda: f64| a.iter().map(move |&a| (lambda * a).clamp(lo as f64, hi as f64));
    let (mut low, mut high) = (0.0, hi as f64 / a.iter().fold(f64::INFINITY, |m, &a| m.min(a)));
    for _ in 0..100 {
        let mid = 0.5 * (low + high);
        match targets(mid).sum::<f64>() <= budget as f64 {
            true => low = mid,
            false => high = mid,
        }
    }
    let t: Vec<f64> = targets(low).collect();
    let mut n: Vec<u64> = t.iter().map(|&t| t.floor() as u64).collect();
    let mut order: Vec<usize> = (0..n.len()).collect();
    order.sort_by(|&i, &j| (t[j] - t[j].floor()).total_cmp(&(t[i] - t[i].floor())).then(i.cmp(&j)));
    let mut deficit = budget.saturating_sub(n.iter().sum());
    while deficit > 0 {
        for &i in &order {
            if deficit > 0 && n[i] < hi {
                n[i] += 1;
                deficit -= 1;
            }
        }
    }
    n
}

/// A pass's pilot and allocation (the module documentation).
pub struct Plan {
    settings: AdaptiveSampling,
    target: u64,
    pilot: u64,
    /// The film's pixels in the sensor image (x0, y0, x1, y1).
    film_rect: (u32, u32, u32, u32),
    /// Post-pilot samples of every film pixel (row-major over the film).
    counts: Vec<u64>,
    /// The pilot samples of every film pixel that holds none yet.
    pilots: Vec<PixelStats>,
    /// Their sums of squares, when the film keeps them.
    pilot_squares: Vec<SquareSums>,
    /// What the pilot traced: camera paths, rays, rejected samples of film pixels.
    pub paths: u64,
    /// Rays the pilot traced.
    pub rays: u64,
    /// The film pixels' pilot samples that were not finite (counted as 0).
    pub rejected: u64,
}

/// The pilot of one pixel: its statistics and relative variance.
struct PixelPilot {
    stats: PixelStats,
    squares: SquareSums,
    m: f64,
    rejected: u64,
}

impl Plan {
    /// The pilot and allocation of a pass to `target` samples (None where
    /// adaptive sampling does not apply: `target` < 3) of the film pixels
    /// `film_rect` (in the sensor image of size `sensor`) whose counts are
    /// `counts` (0: to render); `trace(sampler, rays, pixel, index)` is the
    /// radiance of one sample of a sensor-image pixel, `with_squares` whether
    /// the film keeps sums of squares.
    #[allow(clippy::too_many_arguments)]
    pub fn new<S: Clone + Sync>(
        settings: AdaptiveSampling,
        target: u64,
        film_rect: (u32, u32, u32, u32),
        sensor: (u32, u32),
        counts: &[u64],
        with_squares: bool,
        sampler: &S,
        trace: impl Fn(&mut S, &mut u64, UVec2, u64) -> Rgb + Sync,
    ) -> Option<Plan> {
        let pilot = pilot_count(settings.pilot, target)?;
        let cell = |extent: u32| match settings.cell {
            0 => extent,
            c => c,
        };
        let (cw, ch) = (cell(sensor.0), cell(sensor.1));
        let (fx0, fy0, fx1, fy1) = film_rect;
        // The cells the film touches.
        let union = (
            fx0 / cw * cw,
            fy0 / ch * ch,
            (fx1.div_ceil(cw) * cw).min(sensor.0),
            (fy1.div_ceil(ch) * ch).min(sensor.1),
        );
        let union_width = union.2 - union.0;
        let film_width = fx1 - fx0;
        let in_film = |x: u32, y: u32| {
            ((fx0..fx1).contains(&x) && (fy0..fy1).contains(&y)).then(|| ((y - fy0) * film_width + (x - fx0)) as usize)
        };
        let rows: Vec<(Vec<PixelPilot>, u64)> = (union.1..union.3)
            .into_par_iter()
            .map(|y| {
                let (mut sampler, mut rays) = (sampler.clone(), 0u64);
                let row = (union.0..union.2)
                    .map(|x| {
                        let wanted = in_film(x, y).is_some_and(|k| counts[k] == 0);
                        let mut p = PixelPilot {
                            stats: PixelStats::default(),
                            squares: SquareSums::default(),
                            m: 0.0,
                            rejected: 0,
                        };
                        let (mut sum, mut sum_squares) = ([0.0f64; 3], [0.0f64; 3]);
                        for index in 0..pilot {
                            let v = finite(trace(&mut sampler, &mut rays, UVec2::new(x, y), index), &mut p.rejected);
                            for c in 0..3 {
                                sum[c] += v[c] as f64;
                                sum_squares[c] += v[c] as f64 * v[c] as f64;
                            }
                            if wanted {
                                p.stats.add(v);
                                if with_squares {
                                    p.squares.add_repeated(v, square_repeats(settings.weights));
                                }
                            }
                        }
                        p.m = relative_variance(sum, sum_squares, pilot);
                        p
                    })
                    .collect();
                (row, rays)
            })
            .collect();
        let mut plan = Plan {
            settings,
            target,
            pilot,
            film_rect,
            counts: vec![0; counts.len()],
            pilots: Vec::new(),
            pilot_squares: Vec::new(),
            paths: pilot * union_width as u64 * (union.3 - union.1) as u64,
            rays: rows.iter().map(|r| r.1).sum(),
            rejected: 0,
        };
        let pixels: Vec<PixelPilot> = rows.into_iter().flat_map(|r| r.0).collect();
        let at = |x: u32, y: u32| ((y - union.1) * union_width + (x - union.0)) as usize;
        let cells: Vec<(u32, u32)> = (union.1..union.3)
            .step_by(ch as usize)
            .flat_map(|y| (union.0..union.2).step_by(cw as usize).map(move |x| (x, y)))
            .collect();
        let allocations: Vec<Vec<u64>> = cells
            .par_iter()
            .map(|&(x0, y0)| {
                let (x1, y1) = ((x0 + cw).min(sensor.0), (y0 + ch).min(sensor.1));
                let m: Vec<f64> =
                    (y0..y1).flat_map(|y| (x0..x1).map(move |x| (x, y))).map(|(x, y)| pixels[at(x, y)].m).collect();
                allocate(&smooth(&m, (x1 - x0) as usize, SMOOTHING_RADIUS), target - pilot)
            })
            .collect();
        for (&(x0, y0), allocation) in cells.iter().zip(allocations) {
            let x1 = (x0 + cw).min(sensor.0);
            for (j, n) in allocation.into_iter().enumerate() {
                let (x, y) = (x0 + j as u32 % (x1 - x0), y0 + j as u32 / (x1 - x0));
                if let Some(k) = in_film(x, y) {
                    plan.counts[k] = n;
                }
            }
        }
        let film_pixels = (fy0..fy1).flat_map(|y| (fx0..fx1).map(move |x| (x, y)));
        for (x, y) in film_pixels {
            let p = &pixels[at(x, y)];
            plan.rejected += if counts[in_film(x, y).unwrap_or(0)] == 0 { p.rejected } else { 0 };
            plan.pilots.push(p.stats.clone());
            if with_squares {
                plan.pilot_squares.push(p.squares);
            }
        }
        Some(plan)
    }

    /// Draws the later samples of the tile `rect` (film pixels x0, y0, x1,
    /// y1) for its pixels that hold no samples: `pixels` and `squares`
    /// (empty, or one per pixel) row-major over the tile, `sample(pixel,
    /// index)` the radiance of one sample of a sensor-image pixel. Pixels
    /// are finished one at a time (the cancel flag read between them,
    /// progress told per pixel). Returns (paths, rejected samples, cancelled).
    pub fn render_tile(
        &self,
        (x0, y0, x1, y1): (u32, u32, u32, u32),
        pixels: &mut [PixelStats],
        squares: &mut [SquareSums],
        mut sample: impl FnMut(UVec2, u64) -> Rgb,
        cancel: &AtomicBool,
        progress: &dyn Progress,
    ) -> (u64, u64, bool) {
        let (fx0, fy0, fx1, _) = self.film_rect;
        let film_width = fx1 - fx0;
        let (mut paths, mut rejected) = (0, 0);
        let mut k = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                k += 1;
                let pixel = &mut pixels[k - 1];
                if pixel.count != 0 {
                    continue;
                }
                if cancel.load(Ordering::Relaxed) {
                    return (paths, rejected, true);
                }
                let i = (y * film_width + x) as usize;
                let count = self.counts[i];
                // The later samples' weight (N − n_p)/n_i relative to a pilot sample.
                let scale = match self.settings.weights {
                    PilotWeights::Fixed => ((self.target - self.pilot) as f64 / count as f64) as f32,
                    PilotWeights::Pooled => 1.0,
                };
                let repeats = square_repeats(self.settings.weights);
                *pixel = self.pilots[i].clone();
                let image = UVec2::new(fx0 + x, fy0 + y);
                for index in self.pilot..self.pilot + count {
                    let value = finite(sample(image, index), &mut rejected) * scale;
                    pixel.add(value);
                    if let Some(q) = squares.get_mut(k - 1) {
                        q.add_repeated(value, repeats);
                    }
                }
                if let (Some(q), Some(p)) = (squares.get_mut(k - 1), self.pilot_squares.get(i)) {
                    q.merge(p);
                }
                // The mean S₁/N is the estimate F (Fixed).
                if self.settings.weights == PilotWeights::Fixed {
                    pixel.count = self.target;
                }
                paths += count;
                progress.advance(self.target);
            }
        }
        (paths, rejected, false)
    }
}

/// The box mean of `m` (a cell's values, row-major, `width` wide) over the
/// (2r + 1)² pixels around each, clipped to the cell.
fn smooth(m: &[f64], width: usize, r: usize) -> Vec<f64> {
    if r == 0 || width == 0 {
        return m.to_vec();
    }
    let height = m.len() / width;
    let mut out = vec![0.0; m.len()];
    for y in 0..height {
        for x in 0..width {
            let (ys, xs) = (y.saturating_sub(r)..(y + r + 1).min(height), x.saturating_sub(r)..(x + r + 1).min(width));
            let n = (ys.len() * xs.len()) as f64;
            out[y * width + x] = ys.flat_map(|yy| xs.clone().map(move |xx| m[yy * width + xx])).sum::<f64>() / n;
        }
    }
    out
}

/// How often each value's square is added: with the count set to N and up
/// to MAX_FACTOR·N values, MAX_FACTOR times keeps N·S₂ ≥ S₁² (Cauchy–Schwarz),
/// so no variance comes out negative, whatever it means.
fn square_repeats(weights: PilotWeights) -> u64 {
    match weights {
        PilotWeights::Fixed => MAX_FACTOR,
        PilotWeights::Pooled => 1,
    }
}

/// A sample's value, or 0 where a channel is not finite (counted in
/// `rejected`), as the render loop takes it.
fn finite(value: Rgb, rejected: &mut u64) -> Rgb {
    if is_finite_rgb(value) {
        value
    } else {
        *rejected += 1;
        Rgb::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The allocation spends the cell's budget exactly, within the clamps,
    /// more where the relative variance is higher (n ∝ √m between the
    /// clamps), uniformly where there is none.
    #[test]
    fn allocation_sums_to_the_budget() {
        let m: Vec<f64> = (0..256).map(|i| ((i * 37 % 101) as f64 / 10.0).powi(3)).collect();
        for per_pixel in [1, 2, 7, 56, 1000] {
            let n = allocate(&m, per_pixel);
            assert_eq!(n.iter().sum::<u64>(), per_pixel * 256, "{per_pixel}");
            let lo = per_pixel.div_ceil(MIN_DIVISOR).max(1);
            assert!(n.iter().all(|&n| (lo..=MAX_FACTOR * per_pixel).contains(&n)), "{per_pixel}: {n:?}");
            for i in 0..256 {
                for j in 0..256 {
                    if m[i] > m[j] {
                        assert!(n[i] + 1 >= n[j], "{per_pixel}: m {} > {} but n {} < {}", m[i], m[j], n[i], n[j]);
                    }
                }
            }
        }
        let n = allocate(&m, 56);
        let (i, j) = (m.iter().position(|&v| v > 100.0).unwrap_or(0), m.iter().position(|&v| v == 0.0).unwrap_or(0));
        assert!(n[i] > 56 && n[j] == 7, "{} {}", n[i], n[j]);
        assert_eq!(allocate(&[0.0; 10], 9), vec![9; 10]);
        assert_eq!(allocate(&[f64::NAN, 0.0, f64::INFINITY], 4), vec![4; 3]);
        assert!(allocate(&[], 4).is_empty());
    }

    #[test]
    fn pilot_counts_and_relative_variance() {
        assert_eq!(pilot_count(0.125, 2), None);
        assert_eq!(pilot_count(0.125, 3), Some(2));
        assert_eq!(pilot_count(0.125, 64), Some(8));
        assert_eq!(pilot_count(0.9, 10), Some(9));
        // Samples 0 and 2: mean 1, s² = 2, m = 2/(1 + ε).
        let m = relative_variance([2.0; 3], [4.0; 3], 2);
        assert!((m - 2.0 / 1.01).abs() < 1e-12, "{m}");
        assert_eq!(smooth(&[1.0, 2.0, 3.0, 4.0], 2, 1), vec![2.5; 4]);
        assert_eq!(smooth(&[1.0, 5.0, 3.0], 3, 0), vec![1.0, 5.0, 3.0]);
        assert!(refused_option(false, false, false, true).is_none());
        assert!(refused_option(false, false, false, false).is_some_and(|e| e.contains("rfilter")));
    }
}
