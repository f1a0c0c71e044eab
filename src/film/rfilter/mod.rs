//! Mitsuba's reconstruction filters (`<rfilter>` inside a film): how a
//! sample at a film position is spread over the pixels around it.
//!
//! A filter is an even function f(x) of one coordinate with support
//! [−r, r] (r its radius, in pixels), used separably: a sample at film
//! position s = (sₓ, s_y) (pixel (i, j) spans [i, i+1) × [j, j+1), its centre
//! is (i + ½, j + ½)) adds, to every pixel whose centre lies within the
//! radius on both axes,
//!
//! ```text
//! w = f(i + ½ − sₓ) · f(j + ½ − s_y),    A += w·L,    W += w
//! ```
//!
//! and the developed pixel is A / W (0 where W = 0): Mitsuba's
//! `ImageBlock::put` (pixels ⌈sₓ − ½ − r⌉ … ⌊sₓ − ½ + r⌋, clipped to the
//! image) and `HDRFilm::develop`. Samples are taken in the image's own
//! pixels only (Mitsuba's `sample_border` = false), so a pixel at the image
//! border gathers fewer samples and its weights are normalised by its own W:
//! a constant image stays constant. Weights are not normalised per sample.
//!
//! | filter | parameters (default) | radius r |
//! |---|---|---|
//! | `box` | — | ½ (each sample in its own pixel, weight 1: the fast path) |
//! | `tent` | `radius` (1) | `radius` |
//! | `gaussian` | `stddev` (0.5) | 4·`stddev` |
//! | `mitchell` | `B` (⅓), `C` (⅓) | 2 |
//! | `catmullrom` | — (B = 0, C = ½) | 2 |
//! | `lanczos` | `lobes` (3) | `lobes` |
//!
//! A film without `<rfilter>` uses `gaussian` with stddev 0.5, as Mitsuba.
//! f is evaluated as Mitsuba's JIT variants evaluate it (`eval`; its scalar
//! variants use a 32-entry table of it instead). Radii are limited to
//! [`MAX_RADIUS`] pixels.

mod box_filter;
mod catmullrom;
mod gaussian;
mod lanczos;
mod mitchell;
mod tent;

pub use box_filter::BoxFilter;
pub use catmullrom::CatmullRomFilter;
pub use gaussian::GaussianFilter;
pub use lanczos::LanczosFilter;
pub use mitchell::MitchellFilter;
pub use tent::TentFilter;

use std::ops::Range;

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::Props;

/// Largest filter radius accepted, in pixels (a sample then touches up to
/// 64 × 64 pixels).
pub const MAX_RADIUS: f32 = 32.0;

/// A reconstruction filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReconstructionFilter {
    /// `box`: every sample in its own pixel with weight 1.
    Box,
    /// `tent`.
    Tent(TentFilter),
    /// `gaussian`.
    Gaussian(GaussianFilter),
    /// `mitchell`.
    Mitchell(MitchellFilter),
    /// `catmullrom`.
    CatmullRom,
    /// `lanczos`.
    Lanczos(LanczosFilter),
}

impl Default for ReconstructionFilter {
    /// Mitsuba's default: a Gaussian of standard deviation 0.5.
    fn default() -> Self {
        ReconstructionFilter::Gaussian(GaussianFilter::new(gaussian::DEFAULT_STDDEV))
    }
}

/// A filter's `from_props`.
type FromProps = fn(&Props, &mut Vec<Diagnostic>) -> Result<ReconstructionFilter>;

/// Plugin names and their constructors.
const FILTERS: &[(&str, FromProps)] = &[
    ("box", BoxFilter::from_props),
    ("tent", TentFilter::from_props),
    ("gaussian", GaussianFilter::from_props),
    ("mitchell", MitchellFilter::from_props),
    ("catmullrom", CatmullRomFilter::from_props),
    ("lanczos", LanczosFilter::from_props),
];

impl ReconstructionFilter {
    /// The filter `<rfilter type="name">` with its parameters (warnings for
    /// parameters penumbra ignores go to `warnings`).
    pub fn from_props(name: &str, props: &Props, warnings: &mut Vec<Diagnostic>) -> Result<Self> {
        let Some((_, from_props)) = FILTERS.iter().find(|(n, _)| *n == name) else {
            let names: Vec<&str> = FILTERS.iter().map(|(n, _)| *n).collect();
            return Err(props.error(format!("unsupported rfilter; supported: {}", names.join(", "))));
        };
        let filter = from_props(props, warnings)?;
        if !(filter.radius() <= MAX_RADIUS) {
            return Err(props.error(format!(
                "a filter radius of {} pixels is more than penumbra supports ({MAX_RADIUS})",
                filter.radius()
            )));
        }
        Ok(filter)
    }

    /// The box filter: the fast path, no splatting.
    #[inline]
    pub fn is_box(&self) -> bool {
        matches!(self, ReconstructionFilter::Box)
    }

    /// The radius r in pixels: f(x) = 0 for |x| > r.
    pub fn radius(&self) -> f32 {
        match self {
            ReconstructionFilter::Box => box_filter::RADIUS,
            ReconstructionFilter::Tent(f) => f.radius(),
            ReconstructionFilter::Gaussian(f) => f.radius(),
            ReconstructionFilter::Mitchell(_) | ReconstructionFilter::CatmullRom => mitchell::RADIUS,
            ReconstructionFilter::Lanczos(f) => f.radius(),
        }
    }

    /// How many pixels beyond its own a sample reaches on each side,
    /// ⌈r − ½⌉ (Mitsuba's `border_size`, without its 2·10⁻⁴ tolerance).
    pub fn border(&self) -> u32 {
        (self.radius() - 0.5).ceil().max(0.0) as u32
    }

    /// f(x), x in pixels.
    #[inline]
    pub fn eval(&self, x: f32) -> f32 {
        match self {
            ReconstructionFilter::Box => BoxFilter.eval(x),
            ReconstructionFilter::Tent(f) => f.eval(x),
            ReconstructionFilter::Gaussian(f) => f.eval(x),
            ReconstructionFilter::Mitchell(f) => f.eval(x),
            ReconstructionFilter::CatmullRom => CatmullRomFilter.eval(x),
            ReconstructionFilter::Lanczos(f) => f.eval(x),
        }
    }

    /// The weights of the pixels a sample at coordinate `s` (one axis, film
    /// pixels) reaches among the pixels `pixels`: the first one reached and
    /// f(pixel + ½ − s) for it and the following ones (at most
    /// `weights.len()`; none if it reaches none).
    #[inline]
    pub fn axis_weights<'w>(&self, s: f32, pixels: Range<u32>, weights: &'w mut [f32]) -> (u32, &'w [f32]) {
        let r = self.radius();
        let first = (s - 0.5 - r).ceil().max(pixels.start as f32);
        let last = (s - 0.5 + r).floor().min(pixels.end as f32 - 1.0);
        if !(last >= first) {
            return (pixels.start, &weights[..0]);
        }
        let n = ((last - first) as usize + 1).min(weights.len());
        let mut x = first + 0.5 - s;
        for w in weights[..n].iter_mut() {
            *w = self.eval(x);
            x += 1.0;
        }
        (first as u32, &weights[..n])
    }

    /// Longest run of pixels a sample reaches on one axis: ⌊2r⌋ + 1.
    pub fn max_footprint(&self) -> usize {
        (2.0 * self.radius()).floor() as usize + 1
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::properties::with_props;

    /// The filter of `<rfilter type="name">xml</rfilter>`.
    pub(crate) fn filter(name: &str, xml: &str) -> Result<ReconstructionFilter> {
        let text = format!(r#"<rfilter type="{name}">{xml}</rfilter>"#);
        with_props(&text, |p| ReconstructionFilter::from_props(name, p, &mut Vec::new()))
    }

    /// Checks f against Mitsuba 3.9.1's `eval` at `XS` (relative 2·10⁻⁶,
    /// absolute 10⁻⁷), its evenness, f(x) = 0 beyond the radius, and the radius.
    pub(crate) fn matches_mitsuba(f: &ReconstructionFilter, radius: f32, expected: &[f64]) {
        assert_eq!(f.radius(), radius);
        for (&x, &e) in XS.iter().zip(expected) {
            let v = f.eval(x) as f64;
            assert!((v - e).abs() <= 2e-6 * e.abs() + 1e-7, "{f:?} at {x}: {v} vs Mitsuba's {e}");
            assert_eq!(f.eval(-x), f.eval(x), "{f:?} is even at {x}");
        }
        for x in [radius + 0.5, radius * 2.0 + 1.0] {
            assert_eq!(f.eval(x), 0.0, "{f:?} beyond its radius at {x}");
        }
    }

    /// The points at which Mitsuba's filters were evaluated.
    pub(crate) const XS: [f32; 12] = [0.0, 0.1, 0.25, 0.5, 0.75, 1.0, 1.3, 1.5, 1.9, 2.2, 2.9, 3.5];

    #[test]
    fn names_borders_and_footprints() {
        assert_eq!(ReconstructionFilter::default(), filter("gaussian", "").unwrap());
        let border = |name: &str, xml: &str| filter(name, xml).unwrap().border();
        // Mitsuba's border_size: box 0, tent 1, gaussian 2, mitchell 2, lanczos 3.
        assert_eq!(
            [
                border("box", ""),
                border("tent", ""),
                border("gaussian", ""),
                border("mitchell", ""),
                border("lanczos", "")
            ],
            [0, 1, 2, 2, 3]
        );
        let e = filter("sinc", "").unwrap_err().to_string();
        assert!(
            e.contains("unsupported rfilter; supported: box, tent, gaussian, mitchell, catmullrom, lanczos"),
            "{e}"
        );
        let e = filter("gaussian", r#"<float name="stddev" value="10"/>"#).unwrap_err().to_string();
        assert!(e.contains("a filter radius of 40 pixels is more than penumbra supports"), "{e}");
    }

    #[test]
    fn axis_weights_cover_the_pixels_whose_centres_are_within_the_radius() {
        let tent = filter("tent", "").unwrap();
        let mut w = [0.0; 8];
        // A sample at 3.25 reaches the centres 2.5 and 3.5 (distances 0.75, 0.25).
        let (first, weights) = tent.axis_weights(3.25, 0..10, &mut w);
        assert_eq!((first, weights), (2, &[0.25, 0.75][..]));
        // At the image border the pixels outside are left out.
        let (first, weights) = tent.axis_weights(0.25, 0..10, &mut w);
        assert_eq!((first, weights), (0, &[0.75][..]));
        let gaussian = ReconstructionFilter::default();
        let (first, weights) = gaussian.axis_weights(5.0, 0..10, &mut w);
        assert_eq!((first, weights.len()), (3, 4));
        assert_eq!(gaussian.max_footprint(), 5);
    }
}
