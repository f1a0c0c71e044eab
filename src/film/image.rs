//! A plain linear RGB image.

use crate::math::Rgb;

/// Row-major linear RGB pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major pixels.
    pub pixels: Vec<Rgb>,
}

impl RgbImage {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Self {
        Self { width, height, pixels: vec![Rgb::ZERO; width as usize * height as usize] }
    }

    /// The pixel at (x, y).
    #[inline]
    pub fn get(&self, x: u32, y: u32) -> Rgb {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Mean over all pixels per channel (in f64).
    pub fn mean(&self) -> [f64; 3] {
        let mut sum = [0.0f64; 3];
        for p in &self.pixels {
            for (c, s) in sum.iter_mut().enumerate() {
                *s += p[c] as f64;
            }
        }
        let n = self.pixels.len().max(1) as f64;
        sum.map(|s| s / n)
    }

    /// Images of equal height side by side, left to right.
    pub fn side_by_side(images: &[&RgbImage]) -> RgbImage {
        let height = images.iter().map(|i| i.height).max().unwrap_or(0);
        let width = images.iter().map(|i| i.width).sum();
        let mut out = RgbImage::new(width, height);
        let mut x0 = 0;
        for image in images {
            for y in 0..image.height.min(height) {
                for x in 0..image.width {
                    out.pixels[(y * width + x0 + x) as usize] = image.get(x, y);
                }
            }
            x0 += image.width;
        }
        out
    }

    /// True when every channel of every pixel is finite.
    pub fn all_finite(&self) -> bool {
        self.pixels.iter().all(|p| p.is_finite())
    }
}
