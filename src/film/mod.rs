//! The film: per-pixel sample statistics (exact, so parts of a render merge
//! bit for bit), image files, render states and parts.

pub mod animation;
mod aov;
pub mod exact;
mod hdrfilm;
mod image;
mod io;
mod ldrfilm;
mod merge;
mod part;
pub mod rfilter;
mod settings;
mod splat;
mod state;

pub use aov::AovLayers;
pub use hdrfilm::HdrFilm;
pub use image::RgbImage;
pub use io::{read_exr, srgb_encode, write_exr, write_exr_with_channels, write_png};

pub use ldrfilm::{LdrFileFormat, LdrFilm, Tonemap};
pub use merge::{merge_parts, Gap, LoadedPart, Merged};
pub use part::{read_part, write_part, PartInfo, SampleSet};
pub use rfilter::ReconstructionFilter;
pub use settings::FilmSettings;
pub use splat::SplatSums;
pub use state::{read_state, write_state, StateKey};

use crate::math::Rgb;
use exact::{WideInt, SQUARE_SUM_LIMBS, SQUARE_SUM_UNIT_EXPONENT, SUM_LIMBS, SUM_UNIT_EXPONENT};

/// The statistics of one pixel's samples: their count and, per channel, the
/// exact integer sums S₁ = Σ X and S₂ = Σ X² described in [`exact`], so that
/// adding samples and merging pixels are exact and order-independent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelStats {
    /// Number of samples.
    pub count: u64,
    /// S₁ per channel, in units of 2⁻¹⁴⁹.
    pub sum: [WideInt<SUM_LIMBS>; 3],
    /// S₂ per channel, in units of 2⁻²⁹⁸.
    pub square_sum: [WideInt<SQUARE_SUM_LIMBS>; 3],
}

impl PixelStats {
    /// Adds one sample (a non-finite channel counts as 0).
    #[inline]
    pub fn add(&mut self, value: Rgb) {
        self.add_repeated(value, 1);
    }

    /// Adds `times` samples of the same value, as `times` calls of [`add`](Self::add) would.
    #[inline(always)]
    pub fn add_repeated(&mut self, value: Rgb, times: u64) {
        self.count += times;
        for c in 0..3 {
            let (mantissa, shift, negative) = exact::decompose(value[c]);
            if mantissa != 0 {
                let times = times as u128;
                self.sum[c].add_shifted(mantissa as u128 * times, shift, negative);
                self.square_sum[c].add_shifted((mantissa * mantissa) as u128 * times, 2 * shift, false);
            }
        }
    }

    /// Merges another pixel's statistics: exact, so merging is associative
    /// and commutative and equals adding the other's samples one by one.
    pub fn merge(&mut self, other: &PixelStats) {
        self.count += other.count;
        for c in 0..3 {
            self.sum[c].add(&other.sum[c]);
            self.square_sum[c].add(&other.square_sum[c]);
        }
    }

    /// Mean per channel, S₁·2⁻¹⁴⁹/n (S₁ rounded once to f64, then divided); 0 without samples.
    pub fn mean(&self) -> [f64; 3] {
        if self.count == 0 {
            return [0.0; 3];
        }
        let n = self.count as f64;
        [0, 1, 2].map(|c| self.sum[c].to_f64(SUM_UNIT_EXPONENT) / n)
    }

    /// M₂ = Σ (x − mean)² per channel, (n·S₂ − S₁²)·2⁻²⁹⁸/n with the
    /// difference taken exactly in integers; 0 without samples.
    pub fn m2(&self) -> [f64; 3] {
        if self.count == 0 {
            return [0.0; 3];
        }
        [0, 1, 2].map(|c| {
            let mut centered = [0u64; SQUARE_SUM_LIMBS + 1];
            exact::mul_small(&self.square_sum[c].0, self.count, &mut centered);
            let mut sum_squared = [0u64; SQUARE_SUM_LIMBS + 1];
            exact::square(&self.sum[c].magnitude(), &mut sum_squared[..2 * SUM_LIMBS]);
            // n·S₂ ≥ S₁² by the Cauchy–Schwarz inequality, exactly, in integers.
            exact::sub_assign(&mut centered, &sum_squared);
            exact::unsigned_to_f64(&centered, SQUARE_SUM_UNIT_EXPONENT) / self.count as f64
        })
    }

    /// The pixel value: the sample mean.
    #[inline]
    pub fn value(&self) -> Rgb {
        let mean = self.mean();
        Rgb::new(mean[0] as f32, mean[1] as f32, mean[2] as f32)
    }

    /// Unbiased sample variance of one sample, s² = M₂/(n − 1) (0 for n < 2).
    #[inline]
    pub fn sample_variance(&self) -> Rgb {
        if self.count < 2 {
            return Rgb::ZERO;
        }
        let d = (self.count - 1) as f64;
        let m2 = self.m2();
        Rgb::new((m2[0] / d) as f32, (m2[1] / d) as f32, (m2[2] / d) as f32)
    }
}

/// A rectangle of pixels [x0, x1) × [y0, y1) of the sensor's image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PixelRect {
    /// Left column (inclusive).
    pub x0: u32,
    /// Top row (inclusive).
    pub y0: u32,
    /// Right column (exclusive).
    pub x1: u32,
    /// Bottom row (exclusive).
    pub y1: u32,
}

impl PixelRect {
    /// The whole `width`×`height` image.
    pub fn full(width: u32, height: u32) -> Self {
        Self { x0: 0, y0: 0, x1: width, y1: height }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    /// Number of pixels.
    pub fn area(&self) -> u64 {
        self.width() as u64 * self.height() as u64
    }

    /// The common part, if any pixel is in both.
    pub fn intersection(&self, other: &PixelRect) -> Option<PixelRect> {
        let r = PixelRect {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (r.x0 < r.x1 && r.y0 < r.y1).then_some(r)
    }

    /// `x 0..32, y 0..16`, for messages.
    pub fn span(&self) -> String {
        format!("x {}..{}, y {}..{}", self.x0, self.x1, self.y0, self.y1)
    }

    /// The smallest rectangle holding both.
    pub fn union_bounds(&self, other: &PixelRect) -> PixelRect {
        PixelRect {
            x0: self.x0.min(other.x0),
            y0: self.y0.min(other.y0),
            x1: self.x1.max(other.x1),
            y1: self.y1.max(other.y1),
        }
    }
}

impl std::fmt::Display for PixelRect {
    /// `x0,y0,x1,y1`, the form `--crop` takes.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.y0, self.x1, self.y1)
    }
}

/// The image being rendered, or a part of it: the pixels of `rect()` of the
/// sensor's image, each holding its samples with indices
/// [first_sample, first_sample + count).
#[derive(Clone, Debug)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The sensor-image position of this film's top-left pixel ((0, 0) unless it is a crop).
    pub origin: [u32; 2],
    /// Index of every pixel's first sample (0 unless this film renders a sample range).
    pub first_sample: u64,
    /// Row-major pixel statistics.
    pub pixels: Vec<PixelStats>,
    /// Samples whose value was NaN or infinite, recorded as 0 instead.
    pub rejected_samples: u64,
    /// Extra channels (none unless the integrator gives them; see
    /// [`Film::with_aovs`]).
    pub aovs: AovLayers,
    /// With a reconstruction filter other than `box`: every pixel's filtered
    /// sums (row-major like `pixels`), which make its value; `pixels` then
    /// hold the samples taken in each pixel (their count says which sample
    /// indices are rendered; their statistics give the variance layer).
    /// Empty for the box filter, whose pixel values are the samples' means.
    pub splats: Vec<SplatSums>,
    /// The filter that renders into it: `box` (no splats), or the filter
    /// of the splats (a film read from a file has `box` here until its
    /// render session sets its scene's filter).
    pub rfilter: ReconstructionFilter,
}

impl Film {
    /// An empty film of a whole `width`×`height` image, from sample 0.
    pub fn new(width: u32, height: u32) -> Self {
        Self::part(PixelRect::full(width, height), 0)
    }

    /// An empty film of the pixels `rect`, whose samples start at index `first_sample`.
    pub fn part(rect: PixelRect, first_sample: u64) -> Self {
        Self {
            width: rect.width(),
            height: rect.height(),
            origin: [rect.x0, rect.y0],
            first_sample,
            pixels: empty_pixels(rect.area() as usize),
            rejected_samples: 0,
            aovs: AovLayers::default(),
            splats: Vec::new(),
            rfilter: ReconstructionFilter::Box,
        }
    }

    /// The film with the extra channels `names` (what
    /// [`crate::integrator::Integrator::aov_names`] gives), without samples.
    pub fn with_aovs(mut self, names: Vec<String>) -> Self {
        self.aovs = AovLayers::new(names, self.pixels.len());
        self
    }

    /// An empty film of the pixels `rect` for `rfilter` (with filtered sums
    /// unless it is `box`), whose samples start at index `first_sample`.
    pub fn filtered(rect: PixelRect, first_sample: u64, rfilter: ReconstructionFilter) -> Self {
        let film = Self::part(rect, first_sample);
        match rfilter.is_box() {
            true => film,
            false => Self { splats: vec![SplatSums::default(); rect.area() as usize], rfilter, ..film },
        }
    }

    /// The film holds filtered sums (a filter other than `box`).
    pub fn is_filtered(&self) -> bool {
        !self.splats.is_empty()
    }

    /// The pixels of the sensor's image this film covers.
    pub fn rect(&self) -> PixelRect {
        let [x0, y0] = self.origin;
        PixelRect { x0, y0, x1: x0 + self.width, y1: y0 + self.height }
    }

    /// The image: each pixel's sample mean, or with a filter its filtered
    /// value A / W ([`SplatSums::value`]).
    pub fn image(&self) -> RgbImage {
        let pixels = match self.is_filtered() {
            false => self.pixels.iter().map(|p| p.value()).collect(),
            true => self.splats.iter().map(|s| s.value()).collect(),
        };
        RgbImage { width: self.width, height: self.height, pixels }
    }

    /// Per-pixel sample variance (of a single sample; divide by the count for
    /// the variance of the pixel mean). With a filter other than `box` it is
    /// the variance of the samples taken in the pixel, as with `box`: the
    /// noise of the pixel's own samples, not of its filtered value (which
    /// mixes the samples of its neighbours with weights).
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

    /// Largest per-pixel sample count.
    pub fn max_samples(&self) -> u64 {
        self.pixels.iter().map(|p| p.count).max().unwrap_or(0)
    }
}

/// `n` pixels without samples, as zeroed memory from the allocator.
///
/// A film of a large image is hundreds of megabytes. Memory that the
/// allocator hands out zeroed (`calloc`: fresh pages are zero already) costs
/// nothing until a sample touches it, where filling a vector with
/// `PixelStats::default()` writes every byte first (the render session's
/// film showed up as a 36 M-instruction memset, +3.6% of a 1-spp veach-mis
/// render, when LLVM stopped fusing the fill into `calloc`). All-zero bytes
/// are `PixelStats::default()`: every field is an integer and there is no
/// padding (test `zeroed_pixels_are_default`).
fn empty_pixels(n: usize) -> Vec<PixelStats> {
    let layout = std::alloc::Layout::array::<PixelStats>(n)
        .expect("film sizes are bounded by the loader, parts and states by their data, merges by MAX_FILM_PIXELS");
    if layout.size() == 0 {
        return Vec::new();
    }
    // SAFETY: the layout has a nonzero size; the pointer comes from the
    // global allocator with the layout of `n` `PixelStats`, as
    // `Vec::from_raw_parts` requires; zero bytes are a valid `PixelStats`
    // (integers only), so all `n` elements are initialised.
    unsafe {
        let pixels = std::alloc::alloc_zeroed(layout).cast::<PixelStats>();
        if pixels.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Vec::from_raw_parts(pixels, n, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_pixels_are_default() {
        assert_eq!(std::mem::size_of::<PixelStats>() % 8, 0);
        let pixels = empty_pixels(3);
        assert_eq!(pixels, vec![PixelStats::default(); 3]);
        assert!(empty_pixels(0).is_empty());
        // No padding: the fields' sizes add up to the struct's.
        let p = PixelStats::default();
        let fields =
            std::mem::size_of_val(&p.count) + std::mem::size_of_val(&p.sum) + std::mem::size_of_val(&p.square_sum);
        assert_eq!(fields, std::mem::size_of::<PixelStats>());
    }

    fn two_pass(values: &[f32]) -> (f64, f64) {
        let n = values.len() as f64;
        let mean = values.iter().map(|&v| v as f64).sum::<f64>() / n;
        (mean, values.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / (n - 1.0))
    }

    #[test]
    fn statistics_match_two_pass_and_merge_exactly() {
        // A large offset with a small spread: the case where one-pass sums in floats cancel.
        let values: Vec<f32> = (0..100).map(|i| ((i * 37) % 17) as f32 * 0.25 + 1e6).collect();
        let (mean, var) = two_pass(&values);
        let mut all = PixelStats::default();
        values.iter().for_each(|&v| all.add(Rgb::splat(v)));
        assert!((all.mean()[0] - mean).abs() <= 1e-15 * mean);
        assert!((all.sample_variance().x as f64 - var).abs() <= 1e-7 * var, "{} vs {var}", all.sample_variance().x);
        for split in [1, 40, 99] {
            let (mut a, mut b) = (PixelStats::default(), PixelStats::default());
            values[..split].iter().for_each(|&v| a.add(Rgb::splat(v)));
            values[split..].iter().for_each(|&v| b.add(Rgb::splat(v)));
            b.merge(&a);
            assert_eq!(b, all, "split at {split}, merged in reverse order");
        }
    }

    #[test]
    fn repeated_samples_and_extremes() {
        let mut looped = PixelStats::default();
        for _ in 0..1000 {
            looped.add(Rgb::new(3e38, -1e-45, 0.0));
        }
        let mut repeated = PixelStats::default();
        repeated.add_repeated(Rgb::new(3e38, -1e-45, 0.0), 1000);
        assert_eq!(looped, repeated);
        assert_eq!(repeated.value(), Rgb::new(3e38, -1e-45, 0.0));
        assert_eq!(repeated.sample_variance(), Rgb::ZERO);
        let mut p = PixelStats::default();
        p.add(Rgb::new(f32::NAN, f32::INFINITY, 2.0));
        assert_eq!((p.count, p.value()), (1, Rgb::new(0.0, 0.0, 2.0)));
        assert_eq!(PixelStats::default().value(), Rgb::ZERO);
    }
}
