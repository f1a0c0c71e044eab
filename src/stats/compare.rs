//! Image error metrics and the block-mean z-test of two renders.
//!
//! relMSE = mean over pixels and channels of (x − r)² / (r² + ε), ε = 0.01;
//! SMAPE = mean of 2|x − r| / (|x| + |r|) (0 where both are 0).
//!
//! Block z-test (../shared/TESTING.md): per-pixel z-scores at low spp are
//! unreliable, so pixels are grouped in b×b blocks and, per block and channel,
//! z = (mean_a − mean_b) / sqrt(Σ s²_a/(n_a·k²) + Σ s²_b/(n_b·k²)) over the k²
//! pixels, with s² the per-pixel variance of one sample and n the spp. The
//! test side's block variance is taken as max(Σ s²_a, Σ s²_b): at low spp a
//! block can show zero sample variance because it missed a rare feature,
//! and then the reference's variance is the honest prediction of its noise.

use crate::diagnostic::{Diagnostic, Result};
use crate::film::RgbImage;

/// ε of relMSE.
pub const REL_MSE_EPSILON: f64 = 0.01;

/// Error of image `a` against reference `b`.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageMetrics {
    /// Mean squared error.
    pub mse: f64,
    /// Relative MSE with ε = 0.01.
    pub rel_mse: f64,
    /// Symmetric mean absolute percentage error (as a fraction).
    pub smape: f64,
    /// Largest absolute difference of any channel.
    pub max_abs: f64,
    /// Mean per channel of `a`.
    pub mean_a: [f64; 3],
    /// Mean per channel of `b`.
    pub mean_b: [f64; 3],
    /// Channel values of `a` that are NaN or ±∞ (left out of the metrics).
    pub non_finite_a: usize,
    /// Channel values of `b` that are NaN or ±∞ (left out of the metrics).
    pub non_finite_b: usize,
}

impl ImageMetrics {
    /// Both images hold only finite values: the metrics cover every value.
    pub fn all_finite(&self) -> bool {
        self.non_finite_a == 0 && self.non_finite_b == 0
    }
}

fn same_size(a: &RgbImage, b: &RgbImage) -> Result<()> {
    if a.width != b.width || a.height != b.height {
        return Err(Diagnostic::new(format!(
            "image sizes differ: {}×{} vs {}×{}",
            a.width, a.height, b.width, b.height
        )));
    }
    Ok(())
}

/// Metrics of `a` against the reference `b`, over the channel values that
/// are finite in both (NaN and ±∞ are counted in `non_finite_a` and
/// `non_finite_b`, never silently lost in a NaN or a max that skips them).
pub fn metrics(a: &RgbImage, b: &RgbImage) -> Result<ImageMetrics> {
    same_size(a, b)?;
    let (mut se, mut rel, mut smape, mut max_abs) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut non_finite_a, mut non_finite_b, mut skipped) = (0usize, 0usize, 0usize);
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            let (x, r) = (pa[c] as f64, pb[c] as f64);
            if !(x.is_finite() && r.is_finite()) {
                non_finite_a += !x.is_finite() as usize;
                non_finite_b += !r.is_finite() as usize;
                skipped += 1;
                continue;
            }
            let d = x - r;
            se += d * d;
            rel += d * d / (r * r + REL_MSE_EPSILON);
            let denom = x.abs() + r.abs();
            if denom > 0.0 {
                smape += 2.0 * d.abs() / denom;
            }
            max_abs = max_abs.max(d.abs());
        }
    }
    let n = (a.pixels.len() * 3 - skipped).max(1) as f64;
    Ok(ImageMetrics {
        mse: se / n,
        rel_mse: rel / n,
        smape: smape / n,
        max_abs,
        mean_a: a.mean(),
        mean_b: b.mean(),
        non_finite_a,
        non_finite_b,
    })
}

/// How many channel values of `a` and `b` differ in their bits (0: the
/// images are identical; unlike |Δ| = 0 this also tells −0 from 0 and sees NaN).
pub fn differing_values(a: &RgbImage, b: &RgbImage) -> Result<usize> {
    same_size(a, b)?;
    Ok(a.pixels
        .iter()
        .zip(&b.pixels)
        .map(|(pa, pb)| (0..3).filter(|&c| pa[c].to_bits() != pb[c].to_bits()).count())
        .sum())
}

/// False-color signed luminance difference of `a` − `b`: red where `a` is
/// brighter, blue where darker, white = no difference; the 99th percentile of
/// |Δ| maps to full color.
pub fn false_color_difference(a: &RgbImage, b: &RgbImage) -> Result<RgbImage> {
    same_size(a, b)?;
    let diffs: Vec<f32> =
        a.pixels.iter().zip(&b.pixels).map(|(x, r)| crate::math::luminance(*x) - crate::math::luminance(*r)).collect();
    let mut magnitudes: Vec<f32> = diffs.iter().map(|d| d.abs()).filter(|d| d.is_finite()).collect();
    magnitudes.sort_by(|x, y| x.total_cmp(y));
    let scale = magnitudes.get(magnitudes.len() * 99 / 100).copied().unwrap_or(0.0).max(1e-20);
    let pixels = diffs
        .iter()
        .map(|&d| {
            let t = (d / scale).clamp(-1.0, 1.0);
            if !t.is_finite() {
                crate::math::Rgb::new(0.0, 1.0, 0.0)
            } else if t >= 0.0 {
                crate::math::Rgb::new(1.0, 1.0 - t, 1.0 - t)
            } else {
                crate::math::Rgb::new(1.0 + t, 1.0 + t, 1.0)
            }
        })
        .collect();
    Ok(RgbImage { width: a.width, height: a.height, pixels })
}

/// One side of a statistical comparison: mean image, per-pixel variance of
/// one sample, and the samples per pixel behind the mean.
#[derive(Clone, Copy, Debug)]
pub struct Estimate<'a> {
    /// Per-pixel mean.
    pub mean: &'a RgbImage,
    /// Per-pixel variance of one sample.
    pub variance: &'a RgbImage,
    /// Samples per pixel.
    pub spp: f64,
}

impl Estimate<'_> {
    /// A mean of fewer than one sample is no estimate: with spp 0 (or NaN)
    /// the noise would be infinite and every image "consistent".
    fn check_spp(&self) -> Result<()> {
        match self.spp.is_finite() && self.spp >= 1.0 {
            true => Ok(()),
            false => Err(Diagnostic::new(format!("samples per pixel must be at least 1, got {}", self.spp))),
        }
    }
}

/// Result of the block z-test.
#[derive(Clone, Debug)]
pub struct BlockZTest {
    /// Number of (block, channel) z-scores.
    pub tests: usize,
    /// Largest |z|.
    pub max_abs_z: f64,
    /// Block (x, y in blocks) and channel of the largest |z|.
    pub worst: (u32, u32, usize),
    /// Sample variance of the z-scores of the blocks with noise (≈ 1 when
    /// both sides agree); blocks compared exactly are left out, as they are
    /// no draws of N(0, 1).
    pub z_variance: f64,
    /// Mean of the same z-scores (≈ 0).
    pub z_mean: f64,
    /// The variance the z-scores should have when both sides' variances are
    /// right: the mean over the same blocks of σ²_honest/σ², where σ² is
    /// the z's denominator (with the larger of the two per-sample
    /// variances, see [`block_z_test`]) and σ²_honest the same with the
    /// test's own. 1 where the test's estimator is no better than the
    /// reference's; below 1 where it is. `z_variance / z_variance_expected`
    /// is then ≈ 1 either way.
    pub z_variance_expected: f64,
    /// (Block, channel) pairs without noise on either side, compared exactly.
    pub exact: usize,
}

/// Block-mean z-test of `a` against `b` with square blocks of `block` pixels
/// (edge blocks are smaller). Blocks whose combined variance is 0 are
/// compared exactly: any difference beyond 1e-6 relative counts as |z| = ∞.
pub fn block_z_test(a: Estimate, b: Estimate, block: u32) -> Result<BlockZTest> {
    a.check_spp()?;
    b.check_spp()?;
    same_size(a.mean, b.mean)?;
    same_size(a.mean, a.variance)?;
    same_size(b.mean, b.variance)?;
    let (w, h) = (a.mean.width, a.mean.height);
    let mut zs = Vec::new();
    let mut worst = (0, 0, 0);
    let mut max_abs_z = 0.0f64;
    let mut exact = 0usize;
    let mut honest_share = 0.0f64;
    for by in 0..h.div_ceil(block) {
        for bx in 0..w.div_ceil(block) {
            for c in 0..3 {
                let (mut ma, mut mb, mut va, mut vb, mut k) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
                for y in by * block..((by + 1) * block).min(h) {
                    for x in bx * block..((bx + 1) * block).min(w) {
                        ma += a.mean.get(x, y)[c] as f64;
                        mb += b.mean.get(x, y)[c] as f64;
                        va += a.variance.get(x, y)[c] as f64;
                        vb += b.variance.get(x, y)[c] as f64;
                        k += 1.0;
                    }
                }
                // A block where the test render found no variance at all may
                // simply have missed a rare feature (a thin edge lit by few
                // paths) that the reference resolves: its true per-sample
                // variance is then better predicted by the reference's.
                // Taking the larger of the two everywhere also guards against
                // a test variance that 64 samples of a heavy-tailed pixel
                // underestimate (bunny, veach-mis: using the test's own variance
                // wherever it is nonzero failed 12 and 4 of 50 seeds). Where the
                // test's estimator is genuinely better than the reference's, the
                // z's then have a variance below 1.
                let honest = va / (a.spp * k * k) + vb / (b.spp * k * k);
                let va = va.max(vb);
                let sigma = (va / (a.spp * k * k) + vb / (b.spp * k * k)).sqrt();
                let diff = ma / k - mb / k;
                let z = if sigma > 0.0 {
                    diff / sigma
                } else if diff.abs() <= 1e-6 * (ma / k).abs().max(mb / k).abs().max(1e-30) {
                    0.0
                } else {
                    f64::INFINITY
                };
                if z.abs() > max_abs_z || !z.is_finite() {
                    max_abs_z = max_abs_z.max(z.abs());
                    worst = (bx, by, c);
                }
                if sigma > 0.0 {
                    zs.push(z);
                    if z.is_finite() {
                        honest_share += honest / (sigma * sigma);
                    }
                } else {
                    exact += 1;
                }
            }
        }
    }
    let finite: Vec<f64> = zs.iter().copied().filter(|z| z.is_finite()).collect();
    let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
    let var = finite.iter().map(|z| (z - mean) * (z - mean)).sum::<f64>() / (finite.len().max(2) - 1) as f64;
    let z_variance_expected = if finite.is_empty() { 1.0 } else { honest_share / finite.len() as f64 };
    Ok(BlockZTest {
        tests: zs.len() + exact,
        max_abs_z,
        worst,
        z_variance: var,
        z_mean: mean,
        exact,
        z_variance_expected,
    })
}

/// z-score per channel of the difference of the two whole-image means:
/// sensitive to a global bias far below what any single block can detect.
pub fn image_z(a: Estimate, b: Estimate) -> Result<[f64; 3]> {
    a.check_spp()?;
    b.check_spp()?;
    same_size(a.mean, b.mean)?;
    let n = a.mean.pixels.len() as f64;
    let mut z = [0.0; 3];
    for (c, zc) in z.iter_mut().enumerate() {
        let sum = |img: &RgbImage| img.pixels.iter().map(|p| p[c] as f64).sum::<f64>();
        let diff = (sum(a.mean) - sum(b.mean)) / n;
        let sigma = (sum(a.variance) / a.spp + sum(b.variance) / b.spp).sqrt() / n;
        *zc = if sigma > 0.0 {
            diff / sigma
        } else if diff == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
    }
    Ok(z)
}

/// A Mitsuba reference: `NAME.exr` (mean), `NAME.var.exr` (per-pixel
/// variance of one sample) and `NAME.json` (with its `"spp"`), as written by
/// `reference/render.py`.
#[derive(Clone, Debug)]
pub struct Reference {
    /// Per-pixel mean.
    pub mean: RgbImage,
    /// Per-pixel variance of one sample.
    pub variance: RgbImage,
    /// Samples per pixel.
    pub spp: f64,
}

impl Reference {
    /// Loads the reference whose mean is `mean_exr` (NAME.exr).
    pub fn load(mean_exr: &std::path::Path) -> Result<Self> {
        let [var_path, json_path] = Self::sidecars(mean_exr);
        let mean = crate::film::read_exr(mean_exr)?;
        let variance = crate::film::read_exr(&var_path)?;
        let json = crate::io::limits::read_input(&json_path, Some(MAX_JSON_BYTES))
            .map(|bytes| String::from_utf8_lossy(&bytes).into_owned())
            .map_err(|e| Diagnostic::new(format!("cannot read {}: {e}", json_path.display())))?;
        let spp = json_number(&json, "spp")
            .ok_or_else(|| Diagnostic::new(format!("{}: no \"spp\" number", json_path.display())))?;
        if !(spp.is_finite() && spp >= 1.0) {
            return Err(Diagnostic::new(format!("{}: \"spp\" must be at least 1, got {spp}", json_path.display())));
        }
        Ok(Self { mean, variance, spp })
    }

    /// The files beside the mean NAME.exr: NAME.var.exr and NAME.json.
    pub fn sidecars(mean_exr: &std::path::Path) -> [std::path::PathBuf; 2] {
        let stem = mean_exr.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        ["var.exr", "json"].map(|extension| mean_exr.with_file_name(format!("{stem}.{extension}")))
    }

    /// This reference as one side of a comparison.
    pub fn estimate(&self) -> Estimate<'_> {
        Estimate { mean: &self.mean, variance: &self.variance, spp: self.spp }
    }
}

/// Largest reference JSON read (they are a few hundred bytes).
const MAX_JSON_BYTES: u64 = 1 << 20;

/// The number after `"key":` in a flat JSON text.
fn json_number(json: &str, key: &str) -> Option<f64> {
    let pattern = format!("\"{key}\"");
    let start = json.find(&pattern)? + pattern.len();
    let rest = json[start..].trim_start().strip_prefix(':')?.trim_start();
    let end = rest.find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c))).unwrap_or(rest.len());
    rest[..end].parse().ok()
}

/// Two-sided critical |z| for `tests` tests at overall false-failure rate
/// `alpha` (Šidák): Φ⁻¹(1 − α'/2) with α' = 1 − (1 − α)^(1/tests).
pub fn sidak_z(alpha: f64, tests: usize) -> f64 {
    let per_test = 1.0 - (1.0 - alpha).powf(1.0 / tests as f64);
    inverse_normal_upper(per_test / 2.0)
}

/// z with P(Z > z) = p for a standard normal Z (bisection on erfc; p in (0, ½]).
pub fn inverse_normal_upper(p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if 0.5 * erfc(mid / std::f64::consts::SQRT_2) > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Complementary error function (Numerical Recipes' erfcc, relative error < 1.2e-7).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let r = t
        * (-z * z - 1.26551223
            + t * (1.00002368
                + t * (0.37409196
                    + t * (0.09678418
                        + t * (-0.18628806
                            + t * (0.27886807
                                + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))))
            .exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rgb;

    fn image(values: &[f32]) -> RgbImage {
        RgbImage { width: values.len() as u32, height: 1, pixels: values.iter().map(|&v| Rgb::splat(v)).collect() }
    }

    #[test]
    fn metrics_by_hand() {
        let a = image(&[1.0, 0.0, 3.0]);
        let b = image(&[0.5, 0.0, 1.0]);
        let m = metrics(&a, &b).unwrap();
        // Per channel: differences 0.5, 0, 2 (three channels each).
        assert!((m.mse - (0.25 + 0.0 + 4.0) / 3.0).abs() < 1e-12);
        let rel = (0.25 / (0.25 + 0.01) + 0.0 + 4.0 / (1.0 + 0.01)) / 3.0;
        assert!((m.rel_mse - rel).abs() < 1e-12);
        let smape = (2.0 * 0.5 / 1.5 + 0.0 + 2.0 * 2.0 / 4.0) / 3.0;
        assert!((m.smape - smape).abs() < 1e-12);
        assert_eq!(m.max_abs, 2.0);
        assert!((m.mean_a[0] - 4.0 / 3.0).abs() < 1e-12 && (m.mean_b[1] - 0.5).abs() < 1e-12);
        assert!(metrics(&a, &image(&[1.0])).is_err());
    }

    #[test]
    fn z_test_by_hand() {
        let a = image(&[1.0, 1.2]);
        let b = image(&[1.1, 1.0]);
        let va = image(&[0.4, 0.4]);
        let vb = image(&[0.0, 0.0]);
        let t = block_z_test(
            Estimate { mean: &a, variance: &va, spp: 10.0 },
            Estimate { mean: &b, variance: &vb, spp: 1.0 },
            2,
        )
        .unwrap();
        // One 2×1 block: diff = 0.05, σ = sqrt(0.8 / (10·4)) = 0.1414.
        assert_eq!(t.tests, 3);
        assert!((t.max_abs_z - 0.05 / (0.8f64 / 40.0).sqrt()).abs() < 1e-5);
    }

    /// A test estimator 4× better per sample than the reference's: the z's,
    /// divided with the reference's larger variance, have variance 0.4 (4
    /// spp of a unit-variance test, 16 spp of a variance-4 reference:
    /// (1/4 + 1/4) / (4/4 + 4/16)), and `z_variance_expected` predicts it. Synthetic normal
    /// pixels from a fixed seed; the tolerance is 4.5 standard errors of a
    /// variance estimated from 2400 z's (false failure < 1e-5).
    #[test]
    fn expected_z_variance_follows_the_better_estimator() {
        let (w, h) = (80, 60);
        let mut rng = crate::sampling::Pcg32::new(7, 11);
        let mut normal = move || {
            let (u1, u2) = (rng.next_f32().max(1e-7) as f64, rng.next_f32() as f64);
            ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
        };
        let (mut a, mut b) = (RgbImage::new(w, h), RgbImage::new(w, h));
        for (pa, pb) in a.pixels.iter_mut().zip(&mut b.pixels) {
            // Block means of 1×1 blocks: the test's mean of 4 samples of
            // variance 1, the reference's of 16 samples of variance 4.
            *pa = Rgb::new(normal() * 0.5, normal() * 0.5, normal() * 0.5);
            *pb = Rgb::new(normal() * 0.5, normal() * 0.5, normal() * 0.5);
        }
        let n = (w * h) as usize;
        let va = RgbImage { width: w, height: h, pixels: vec![Rgb::splat(1.0); n] };
        let vb = RgbImage { width: w, height: h, pixels: vec![Rgb::splat(4.0); n] };
        let t = block_z_test(
            Estimate { mean: &a, variance: &va, spp: 4.0 },
            Estimate { mean: &b, variance: &vb, spp: 16.0 },
            1,
        )
        .unwrap();
        assert!((t.z_variance_expected - 0.4).abs() < 1e-6, "{}", t.z_variance_expected);
        let standard_error = t.z_variance_expected * (2.0 / t.tests as f64).sqrt();
        assert!((t.z_variance - 0.4).abs() < 4.5 * standard_error, "var(z) {} vs 0.4", t.z_variance);
    }

    #[test]
    fn json_numbers() {
        assert_eq!(json_number("{\n \"spp\": 4096,\n \"x\": 1}", "spp"), Some(4096.0));
        assert_eq!(json_number("{\"batch_spp\": 2, \"spp\" : 3.5e1}", "spp"), Some(35.0));
        assert_eq!(json_number("{}", "spp"), None);
    }

    /// NaN and ±∞ are counted and left out, not hidden in a max of 0.
    #[test]
    fn metrics_count_non_finite_values() {
        let mut a = RgbImage::new(2, 1);
        let b = RgbImage::new(2, 1);
        a.pixels[0] = crate::math::Rgb::new(f32::NAN, f32::INFINITY, 0.5);
        let m = metrics(&a, &b).unwrap();
        assert_eq!((m.non_finite_a, m.non_finite_b), (2, 0));
        assert!(!m.all_finite());
        assert_eq!(m.max_abs, 0.5);
        assert!(m.mse.is_finite() && (m.mse - 0.25 / 4.0).abs() < 1e-12, "{}", m.mse);
        assert!(metrics(&b, &b).unwrap().all_finite());
    }

    #[test]
    fn an_estimate_of_fewer_than_one_sample_is_refused() {
        let img = RgbImage::new(4, 4);
        for spp in [0.0, 0.5, -1.0, f64::NAN, f64::INFINITY] {
            let bad = Estimate { mean: &img, variance: &img, spp };
            let good = Estimate { mean: &img, variance: &img, spp: 4.0 };
            let e = block_z_test(bad, good, 2).unwrap_err().to_string();
            assert!(e.contains("samples per pixel must be at least 1"), "{e}");
            assert!(image_z(good, bad).is_err());
        }
    }

    #[test]
    fn sidak_critical_values() {
        assert!((inverse_normal_upper(0.025) - 1.959964).abs() < 1e-5);
        assert!((sidak_z(0.05, 1) - 1.959964).abs() < 1e-5);
        assert!(sidak_z(1e-3, 768) > 4.5 && sidak_z(1e-3, 768) < 5.0);
    }
}
