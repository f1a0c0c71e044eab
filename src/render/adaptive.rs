//! Adaptive sample allocation, the renderer's part of the `path`
//! integrator's `adaptive` option (the estimator, its math and why it is
//! unbiased: [`crate::integrator::PathIntegrator`]'s documentation).
//!
//! A tile renders every cell it touches — the [`CELL`]×[`CELL`] blocks of
//! the sensor image, corners at multiples of [`CELL`] — as a whole pilot:
//! the allocation of a cell is a function of the pilot samples of its own
//! pixels only (sample indices 0…n_p − 1 of each pixel, drawn from the
//! sampler positioned on (pixel, index) as always), so it is the same for
//! any thread count, tiling or crop. A full render's tiles are its cells; a
//! crop whose edges are not on the grid traces the pilot of the cells'
//! pixels outside it (and discards them), so its pixels are the whole
//! render's bit for bit.

use std::sync::atomic::{AtomicBool, Ordering};

use glam::UVec2;

use super::{Progress, TILE_SIZE};
use crate::film::{PixelStats, SquareSums};
use crate::integrator::{AdaptiveSampling, PilotWeights};
use crate::math::{is_finite_rgb, Rgb};

/// Edge of the cells within which the budget is allocated (the tiles of a
/// full render).
pub const CELL: u32 = TILE_SIZE;

/// ε of the relative variance m = s²/(μ² + ε) (the relMSE of `compare/metrics.py`).
pub const RELATIVE_EPSILON: f64 = 0.01;

/// A pixel gets at least 1/MIN_DIVISOR and at most MAX_FACTOR times the
/// uniform count of post-pilot samples.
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

/// Where a tile is: its pixels in the sensor image (x0, y0, x1, y1) and the
/// sensor image's size.
#[derive(Clone, Copy, Debug)]
pub struct TilePlace {
    /// The tile's pixels in sensor-image coordinates.
    pub image_rect: (u32, u32, u32, u32),
    /// The sensor image's width and height.
    pub sensor: (u32, u32),
}

/// What a tile did.
#[derive(Clone, Copy, Debug, Default)]
pub struct TileOutcome {
    /// Camera paths traced (pilots outside the tile included).
    pub paths: u64,
    /// The tile's samples that were not finite (counted as 0).
    pub rejected: u64,
    /// The cancel flag stopped the tile before its last pixel.
    pub cancelled: bool,
}

/// Renders the pixels of a tile that hold no samples to `target` samples
/// adaptively (the `path` integrator's documentation), `pixels` and
/// `squares` (empty, or one per pixel) row-major over the tile,
/// `sample(pixel, index)` the radiance of one sample of a sensor-image
/// pixel. Pixels are finished one at a time (the cancel flag is read
/// between them, progress told per pixel).
#[allow(clippy::too_many_arguments)]
pub fn render_tile(
    settings: AdaptiveSampling,
    place: TilePlace,
    target: u64,
    pixels: &mut [PixelStats],
    squares: &mut [SquareSums],
    mut sample: impl FnMut(UVec2, u64) -> Rgb,
    cancel: &AtomicBool,
    progress: &dyn Progress,
) -> TileOutcome {
    let mut outcome = TileOutcome::default();
    let Some(pilot) = pilot_count(settings.pilot, target) else { return outcome };
    let (x0, y0, x1, y1) = place.image_rect;
    let tile_width = x1 - x0;
    let per_pixel = target - pilot;
    for cy in (y0 / CELL)..y1.div_ceil(CELL) {
        for cx in (x0 / CELL)..x1.div_ceil(CELL) {
            let cell =
                (cx * CELL, cy * CELL, ((cx + 1) * CELL).min(place.sensor.0), ((cy + 1) * CELL).min(place.sensor.1));
            let local = |x: u32, y: u32| {
                ((x0..x1).contains(&x) && (y0..y1).contains(&y)).then(|| ((y - y0) * tile_width + (x - x0)) as usize)
            };
            let cell_pixels: Vec<UVec2> =
                (cell.1..cell.3).flat_map(|y| (cell.0..cell.2).map(move |x| UVec2::new(x, y))).collect();
            if !cell_pixels.iter().any(|p| local(p.x, p.y).is_some_and(|k| pixels[k].count == 0)) {
                continue;
            }
            // The pilot of every pixel of the cell.
            let mut values = Vec::with_capacity(cell_pixels.len() * pilot as usize);
            let mut m = Vec::with_capacity(cell_pixels.len());
            let mut pilot_rejected = vec![0u64; cell_pixels.len()];
            for (&p, rejected) in cell_pixels.iter().zip(&mut pilot_rejected) {
                let (mut sum, mut sum_squares) = ([0.0f64; 3], [0.0f64; 3]);
                for index in 0..pilot {
                    let v = finite(sample(p, index), rejected);
                    for c in 0..3 {
                        sum[c] += v[c] as f64;
                        sum_squares[c] += v[c] as f64 * v[c] as f64;
                    }
                    values.push(v);
                }
                outcome.paths += pilot;
                m.push(relative_variance(sum, sum_squares, pilot));
            }
            let counts = allocate(&m, per_pixel);
            for (j, &p) in cell_pixels.iter().enumerate() {
                let Some(k) = local(p.x, p.y).filter(|&k| pixels[k].count == 0) else { continue };
                if cancel.load(Ordering::Relaxed) {
                    outcome.cancelled = true;
                    return outcome;
                }
                let count = counts[j];
                let mut added = Vec::with_capacity((pilot + count) as usize);
                added.extend_from_slice(&values[j * pilot as usize..(j + 1) * pilot as usize]);
                // The later samples' weight (N − n_p)/n_i relative to a pilot sample.
                let scale = match settings.weights {
                    PilotWeights::Fixed => (per_pixel as f64 / count as f64) as f32,
                    PilotWeights::Pooled => 1.0,
                };
                outcome.rejected += pilot_rejected[j];
                for index in pilot..pilot + count {
                    added.push(finite(sample(p, index), &mut outcome.rejected) * scale);
                }
                outcome.paths += count;
                let pixel = &mut pixels[k];
                for &v in &added {
                    pixel.add(v);
                }
                // The mean S₁/N is the estimate F (Fixed); the squares are
                // repeated so that N·S₂ ≥ S₁² still holds (Cauchy–Schwarz
                // over the n_p + n_i values), whatever they mean.
                let repeats = match settings.weights {
                    PilotWeights::Fixed => {
                        pixel.count = target;
                        (added.len() as u64).div_ceil(target)
                    }
                    PilotWeights::Pooled => 1,
                };
                if let Some(q) = squares.get_mut(k) {
                    for &v in &added {
                        q.add_repeated(v, repeats);
                    }
                }
                progress.advance(target);
            }
        }
    }
    outcome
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
