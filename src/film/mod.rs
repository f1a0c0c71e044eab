//! The film: per-pixel sample statistics, and image files.

mod image;
mod io;
mod state;

pub use image::RgbImage;
pub use io::{read_exr, srgb_encode, write_exr, write_png};
pub use state::{read_state, write_state, StateKey};

use crate::math::Rgb;

/// Running statistics of one pixel's samples (Welford's algorithm in f64:
/// stable for millions of samples and for very bright ones).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelStats {
    /// Number of samples.
    pub count: u64,
    /// Mean per channel.
    pub mean: [f64; 3],
    /// Σ (x − mean)² per channel.
    pub m2: [f64; 3],
}

impl PixelStats {
    /// Adds one sample.
    #[inline]
    pub fn add(&mut self, value: Rgb) {
        self.count += 1;
        let n = self.count as f64;
        for c in 0..3 {
            let x = value[c] as f64;
            let delta = x - self.mean[c];
            self.mean[c] += delta / n;
            self.m2[c] += delta * (x - self.mean[c]);
        }
    }

    /// Merges another pixel's statistics (Chan et al.'s parallel formula).
    pub fn merge(&mut self, other: &PixelStats) {
        if other.count == 0 {
            return;
        }
        if self.count == 0 {
            *self = *other;
            return;
        }
        let (na, nb) = (self.count as f64, other.count as f64);
        let n = na + nb;
        for c in 0..3 {
            let delta = other.mean[c] - self.mean[c];
            self.mean[c] += delta * nb / n;
            self.m2[c] += other.m2[c] + delta * delta * na * nb / n;
        }
        self.count += other.count;
    }

    /// The pixel value: the sample mean.
    #[inline]
    pub fn value(&self) -> Rgb {
        Rgb::new(self.mean[0] as f32, self.mean[1] as f32, self.mean[2] as f32)
    }

    /// Unbiased sample variance of one sample, s² = M2/(n − 1) (0 for n < 2).
    #[inline]
    pub fn sample_variance(&self) -> Rgb {
        if self.count < 2 {
            return Rgb::ZERO;
        }
        let d = (self.count - 1) as f64;
        Rgb::new((self.m2[0] / d) as f32, (self.m2[1] / d) as f32, (self.m2[2] / d) as f32)
    }
}

/// The image being rendered.
#[derive(Clone, Debug)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major pixel statistics.
    pub pixels: Vec<PixelStats>,
    /// Samples whose value was NaN or infinite, recorded as 0 instead.
    pub rejected_samples: u64,
}

impl Film {
    /// An empty film.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: vec![PixelStats::default(); width as usize * height as usize],
            rejected_samples: 0,
        }
    }

    /// The mean image.
    pub fn image(&self) -> RgbImage {
        RgbImage { width: self.width, height: self.height, pixels: self.pixels.iter().map(|p| p.value()).collect() }
    }

    /// Per-pixel sample variance (of a single sample; divide by the count for
    /// the variance of the pixel mean).
    pub fn variance_image(&self) -> RgbImage {
        RgbImage {
            width: self.width,
            height: self.height,
            pixels: self.pixels.iter().map(|p| p.sample_variance()).collect(),
        }
    }

    /// Smallest per-pixel sample count.
    pub fn min_samples(&self) -> u64 {
        self.pixels.iter().map(|p| p.count).min().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welford_matches_two_pass_and_merges() {
        let values: Vec<f32> = (0..100).map(|i| ((i * 37) % 17) as f32 * 0.25 + 1e6).collect();
        let mut a = PixelStats::default();
        let mut b = PixelStats::default();
        let mut all = PixelStats::default();
        for (i, &v) in values.iter().enumerate() {
            let c = Rgb::splat(v);
            all.add(c);
            if i < 40 {
                a.add(c)
            } else {
                b.add(c)
            }
        }
        let mean: f64 = values.iter().map(|&v| v as f64).sum::<f64>() / 100.0;
        let var: f64 = values.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / 99.0;
        assert!((all.mean[0] - mean).abs() < 1e-9 * mean);
        assert!((all.sample_variance().x as f64 - var).abs() < 1e-6 * var);
        a.merge(&b);
        assert_eq!(a.count, 100);
        assert!((a.mean[0] - all.mean[0]).abs() < 1e-9 * mean);
        assert!((a.m2[0] - all.m2[0]).abs() < 1e-6 * all.m2[0]);
    }
}
