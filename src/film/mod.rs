//! The film: per-pixel sample statistics (exact, so parts of a render merge
//! bit for bit), image files, render states and parts.

pub mod animation;
mod aov;
mod block_sum;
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
pub use io::{read_exr, srgb_encode, srgb_encode_8bit, write_exr, write_exr_with_channels, write_png};

pub use ldrfilm::{LdrFileFormat, LdrFilm, Tonemap};
pub use merge::{merge_parts, Gap, LoadedPart, Merged};
pub use part::{read_part, write_part, PartInfo, SampleSet};
pub use rfilter::ReconstructionFilter;
pub use settings::FilmSettings;
pub use splat::SplatSums;
pub use state::{read_state, write_state, StateKey};

use crate::math::Rgb;
pub use block_sum::BlockSums;
use exact::{WideInt, SQUARE_SUM_LIMBS, SQUARE_SUM_UNIT_EXPONENT, SUM_LIMBS};
use rayon::prelude::*;

/// The statistics of one pixel's samples: their count and, per channel, the
/// exact sum S₁ = Σ X of [`exact`], held in 48 bytes by [`BlockSums`], so
/// that adding samples and merging pixels are exact and order-independent.
/// The sums of squares, for the variance, are a film's [`SquareSums`], kept
/// only when asked for ([`Film::with_variance`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PixelStats {
    /// Number of samples.
    pub count: u64,
    /// S₁ per channel, in units of 2⁻¹⁴⁹.
    pub sum: BlockSums<3>,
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
            self.sum.add_f32(c, value[c], times);
        }
    }

    /// Merges another pixel's statistics: exact, so merging is associative
    /// and commutative and equals adding the other's samples one by one.
    pub fn merge(&mut self, other: &PixelStats) {
        self.count += other.count;
        self.sum.merge(&other.sum);
    }

    /// Mean per channel, S₁·2⁻¹⁴⁹/n (S₁ rounded once to f64, then divided); 0 without samples.
    pub fn mean(&self) -> [f64; 3] {
        if self.count == 0 {
            return [0.0; 3];
        }
        let n = self.count as f64;
        [0, 1, 2].map(|c| self.sum.to_f64(c) / n)
    }

    /// The pixel value: the sample mean (as [`mean`](Self::mean), rounded to f32).
    #[inline]
    pub fn value(&self) -> Rgb {
        if self.count == 0 {
            return Rgb::ZERO;
        }
        let n = self.count as f64;
        let channel = |c: usize| (self.sum.to_f64(c) / n) as f32;
        Rgb::new(channel(0), channel(1), channel(2))
    }

    /// M₂ = Σ (x − mean)² per channel from these sums and the pixel's sums
    /// of squares `squares`: (n·S₂ − S₁²)·2⁻²⁹⁸/n with the difference taken
    /// exactly in integers; 0 without samples.
    pub fn m2(&self, squares: &SquareSums) -> [f64; 3] {
        if self.count == 0 {
            return [0.0; 3];
        }
        [0, 1, 2].map(|c| {
            let mut centered = [0u64; SQUARE_SUM_LIMBS + 1];
            exact::mul_small(&squares.0[c].0, self.count, &mut centered);
            let mut sum_squared = [0u64; SQUARE_SUM_LIMBS + 1];
            exact::square(&self.sum.wide(c).magnitude(), &mut sum_squared[..2 * SUM_LIMBS]);
            // n·S₂ ≥ S₁² by the Cauchy–Schwarz inequality, exactly, in integers.
            exact::sub_assign(&mut centered, &sum_squared);
            exact::unsigned_to_f64(&centered, SQUARE_SUM_UNIT_EXPONENT) / self.count as f64
        })
    }

    /// Unbiased sample variance of one sample, s² = M₂/(n − 1) (0 for n < 2),
    /// with the pixel's sums of squares `squares`.
    #[inline]
    pub fn sample_variance(&self, squares: &SquareSums) -> Rgb {
        if self.count < 2 {
            return Rgb::ZERO;
        }
        let d = (self.count - 1) as f64;
        let m2 = self.m2(squares);
        Rgb::new((m2[0] / d) as f32, (m2[1] / d) as f32, (m2[2] / d) as f32)
    }
}

/// A pixel's exact sums of squared samples S₂ = Σ X² per channel (units of
/// 2⁻²⁹⁸, in WideInt<10>: 640 bits, room for 2⁸⁵ samples of any size; see
/// [`exact`]): what the variance needs beside [`PixelStats`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SquareSums(pub [WideInt<SQUARE_SUM_LIMBS>; 3]);

impl SquareSums {
    /// Adds `times` samples of `value` (a non-finite channel counts as 0).
    #[inline(always)]
    pub fn add_repeated(&mut self, value: Rgb, times: u64) {
        for c in 0..3 {
            let (mantissa, shift, _) = exact::decompose(value[c]);
            if mantissa != 0 {
                self.0[c].add_shifted((mantissa * mantissa) as u128 * times as u128, 2 * shift, false);
            }
        }
    }

    /// Adds another pixel's sums of squares (exact).
    pub fn merge(&mut self, other: &SquareSums) {
        for c in 0..3 {
            self.0[c].add(&other.0[c]);
        }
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
    /// Row-major pixel statistics; empty in a filtered film without sums
    /// of squares, whose pixel values come from `splats` and whose counts
    /// are the splats' ([`Film::pixel_stats`] reads either).
    pub pixels: Vec<PixelStats>,
    /// Row-major sums of squares for the variance (see
    /// [`Film::with_variance`]); empty unless asked for.
    pub squares: Vec<SquareSums>,
    /// Samples whose value was NaN or infinite, recorded as 0 instead.
    pub rejected_samples: u64,
    /// Extra channels (none unless the integrator gives them; see
    /// [`Film::with_aovs`]).
    pub aovs: AovLayers,
    /// With a reconstruction filter other than `box`: every pixel's filtered
    /// sums (row-major), which make its value. With sums of squares,
    /// `pixels` hold the statistics of the samples taken in each pixel
    /// (their count says which sample indices are rendered; they give the
    /// variance layer); without, `pixels` is empty and each splat's count
    /// says it: 64 bytes per pixel. Empty for the box filter, whose pixel
    /// values are the samples' means.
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
            squares: Vec::new(),
            rejected_samples: 0,
            aovs: AovLayers::default(),
            splats: Vec::new(),
            rfilter: ReconstructionFilter::Box,
        }
    }

    /// The film with the extra channels `names` (what
    /// [`crate::integrator::Integrator::aov_names`] gives), without samples.
    pub fn with_aovs(mut self, names: Vec<String>) -> Self {
        self.aovs = AovLayers::new(names, self.pixel_count());
        self
    }

    /// The film with sums of squares S₂ beside the sums (240 bytes more per
    /// pixel): what the variance image, render parts and estimators that
    /// look at a pixel's noise need. Without samples; a plain render's
    /// film has none.
    pub fn with_variance(mut self) -> Self {
        self.squares = empty_pixels(self.pixel_count());
        if self.pixels.is_empty() {
            self.pixels = empty_pixels(self.pixel_count());
        }
        self
    }

    /// The film keeps sums of squares ([`Film::with_variance`]).
    pub fn has_variance(&self) -> bool {
        !self.squares.is_empty() || self.pixel_count() == 0
    }

    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The film keeps its pixels' counts in the splats, and no
    /// [`PixelStats`] (a filtered film without sums of squares).
    pub(crate) fn counts_in_splats(&self) -> bool {
        self.pixels.is_empty() && !self.splats.is_empty()
    }

    /// Pixel `i`'s statistics: in a film without [`PixelStats`] (see
    /// [`Film::pixels`]) its count with no sums.
    #[inline]
    pub fn pixel_stats(&self, i: usize) -> PixelStats {
        match self.pixels.get(i) {
            Some(p) => p.clone(),
            None => PixelStats { count: self.splats[i].count, sum: BlockSums::default() },
        }
    }

    /// Sets pixel `i`'s statistics (in a film without [`PixelStats`], its count).
    #[inline]
    pub fn set_pixel_stats(&mut self, i: usize, stats: PixelStats) {
        match self.pixels.get_mut(i) {
            Some(p) => *p = stats,
            None => self.splats[i].count = stats.count,
        }
    }

    /// Pixel `i`'s sample count.
    #[inline]
    pub fn count(&self, i: usize) -> u64 {
        self.pixels.get(i).map_or_else(|| self.splats[i].count, |p| p.count)
    }

    /// Every pixel's sample count, row-major.
    pub fn counts(&self) -> impl Iterator<Item = u64> + '_ {
        let splats = if self.pixels.is_empty() { &self.splats[..] } else { &[] };
        self.pixels.iter().map(|p| p.count).chain(splats.iter().map(|s| s.count))
    }

    /// Drops the [`PixelStats`] of a filtered film without sums of squares,
    /// keeping their counts in the splats (what [`Film::filtered`] makes;
    /// a state of version 4 held both).
    pub(crate) fn keep_counts_only(&mut self) {
        if self.is_filtered() && self.squares.is_empty() && !self.pixels.is_empty() {
            for (s, p) in self.splats.iter_mut().zip(&self.pixels) {
                s.count = p.count;
            }
            self.pixels = Vec::new();
        }
    }

    /// Each AOV channel's image of pixel means, named ([`AovLayers::means`]).
    pub fn aov_means(&self) -> Vec<(String, Vec<f32>)> {
        self.aovs.means(|i| self.count(i))
    }

    /// Pixel `i`'s sample variance of one sample ([`PixelStats::sample_variance`]);
    /// 0 in a film without sums of squares.
    pub fn sample_variance(&self, i: usize) -> Rgb {
        match self.squares.get(i) {
            Some(squares) => self.pixels[i].sample_variance(squares),
            None => Rgb::ZERO,
        }
    }

    /// Σᵢ s²ᵢ/nᵢ per channel over the pixels with samples: the variance of
    /// the sum of the pixel means (for the standard error of an image's
    /// mean); 0 without sums of squares.
    pub fn variance_of_pixel_sum(&self) -> [f64; 3] {
        let mut sum = [0.0f64; 3];
        for (i, p) in self.pixels.iter().enumerate().filter(|(_, p)| p.count > 0) {
            let variance = self.sample_variance(i);
            for (c, s) in sum.iter_mut().enumerate() {
                *s += variance[c] as f64 / p.count as f64;
            }
        }
        sum
    }

    /// An empty film of the pixels `rect` for `rfilter` (with filtered sums
    /// unless it is `box`, then without [`PixelStats`], 64 bytes per pixel,
    /// until [`Film::with_variance`]), whose samples start at index `first_sample`.
    pub fn filtered(rect: PixelRect, first_sample: u64, rfilter: ReconstructionFilter) -> Self {
        let film = Self::part(rect, first_sample);
        match rfilter.is_box() {
            true => film,
            false => Self { splats: empty_pixels(rect.area() as usize), pixels: Vec::new(), rfilter, ..film },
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
            false => self.pixels.par_iter().map(|p| p.value()).collect(),
            true => self.splats.par_iter().map(|s| s.value()).collect(),
        };
        RgbImage { width: self.width, height: self.height, pixels }
    }

    /// Per-pixel sample variance (of a single sample; divide by the count for
    /// the variance of the pixel mean). With a filter other than `box` it is
    /// the variance of the samples taken in the pixel, as with `box`: the
    /// noise of the pixel's own samples, not of its filtered value (which
    /// mixes the samples of its neighbours with weights). Black in a film
    /// without sums of squares ([`Film::with_variance`]).
    pub fn variance_image(&self) -> RgbImage {
        let pixels = (0..self.pixel_count()).into_par_iter().map(|i| self.sample_variance(i)).collect();
        RgbImage { width: self.width, height: self.height, pixels }
    }

    /// Smallest per-pixel sample count.
    pub fn min_samples(&self) -> u64 {
        self.counts().min().unwrap_or(0)
    }

    /// Largest per-pixel sample count.
    pub fn max_samples(&self) -> u64 {
        self.counts().max().unwrap_or(0)
    }
}

/// `n` pixels (or sums of squares) without samples, as zeroed memory from the allocator.
///
/// A film of a large image is hundreds of megabytes. Memory that the
/// allocator hands out zeroed (`calloc`: fresh pages are zero already) costs
/// nothing until a sample touches it, where filling a vector with
/// `PixelStats::default()` writes every byte first (the render session's
/// film showed up as a 36 M-instruction memset, +3.6% of a 1-spp veach-mis
/// render, when LLVM stopped fusing the fill into `calloc`). All-zero bytes
/// are `T::default()` for the two types it makes: every field is an integer
/// or (the overflow of [`BlockSums`]) an `Option<Box>`, whose all-zero bytes
/// are `None` (test `zeroed_pixels_are_default`).
fn empty_pixels<T: ZeroIsDefault>(n: usize) -> Vec<T> {
    let layout = std::alloc::Layout::array::<T>(n)
        .expect("film sizes are bounded by the loader, parts and states by their data, merges by MAX_FILM_PIXELS");
    if layout.size() == 0 {
        return Vec::new();
    }
    // SAFETY: the layout has a nonzero size; the pointer comes from the
    // global allocator with the layout of `n` `T`, as
    // `Vec::from_raw_parts` requires; zero bytes are a valid `T` (integers
    // and a null `Option<Box>`), so all `n` elements are initialised.
    unsafe {
        let pixels = std::alloc::alloc_zeroed(layout).cast::<T>();
        if pixels.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Vec::from_raw_parts(pixels, n, n)
    }
}

/// Types whose all-zero bytes are a valid value equal to `Default::default()`.
///
/// # Safety
/// Implement it only for such types: [`empty_pixels`] hands out zeroed memory as them.
unsafe trait ZeroIsDefault: Default {}
// SAFETY: integers, and an `Option<Box>` whose all-zero bytes are `None`.
unsafe impl ZeroIsDefault for PixelStats {}
// SAFETY: integers only.
unsafe impl ZeroIsDefault for SquareSums {}
// SAFETY: as `PixelStats`: integers and an `Option<Box>`.
unsafe impl ZeroIsDefault for SplatSums {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_pixels_are_default() {
        // The film of a plain render: 56 bytes per pixel.
        assert_eq!(std::mem::size_of::<PixelStats>(), 56);
        let pixels: Vec<PixelStats> = empty_pixels(3);
        assert_eq!(pixels, vec![PixelStats::default(); 3]);
        assert!(empty_pixels::<PixelStats>(0).is_empty());
        assert_eq!(empty_pixels::<SquareSums>(2), vec![SquareSums::default(); 2]);
        let film = Film::new(3, 2);
        assert!(!film.has_variance() && film.clone().with_variance().has_variance());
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
        let (mut all, mut all_squares) = (PixelStats::default(), SquareSums::default());
        values.iter().for_each(|&v| all.add(Rgb::splat(v)));
        values.iter().for_each(|&v| all_squares.add_repeated(Rgb::splat(v), 1));
        assert!((all.mean()[0] - mean).abs() <= 1e-15 * mean);
        let variance = all.sample_variance(&all_squares).x as f64;
        assert!((variance - var).abs() <= 1e-7 * var, "{variance} vs {var}");
        for split in [1, 40, 99] {
            let (mut a, mut b) = (PixelStats::default(), PixelStats::default());
            let (mut sa, mut sb) = (SquareSums::default(), SquareSums::default());
            values[..split].iter().for_each(|&v| a.add(Rgb::splat(v)));
            values[..split].iter().for_each(|&v| sa.add_repeated(Rgb::splat(v), 1));
            values[split..].iter().for_each(|&v| b.add(Rgb::splat(v)));
            values[split..].iter().for_each(|&v| sb.add_repeated(Rgb::splat(v), 1));
            b.merge(&a);
            sb.merge(&sa);
            assert_eq!((b, sb), (all.clone(), all_squares), "split at {split}, merged in reverse order");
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
        let mut squares = SquareSums::default();
        squares.add_repeated(Rgb::new(3e38, -1e-45, 0.0), 1000);
        assert_eq!(repeated.sample_variance(&squares), Rgb::ZERO);
        let mut p = PixelStats::default();
        p.add(Rgb::new(f32::NAN, f32::INFINITY, 2.0));
        assert_eq!((p.count, p.value()), (1, Rgb::new(0.0, 0.0, 2.0)));
        assert_eq!(PixelStats::default().value(), Rgb::ZERO);
    }
}
