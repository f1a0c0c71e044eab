//! Mitsuba's `hdrfilm` and its reconstruction filter `rfilter`: what the
//! scene file says about the image (its resolution; the output format is
//! fixed: linear RGB in 32-bit float OpenEXR).
//!
//! | Parameter          | Type    | Default   | Meaning                                  |
//! |--------------------|---------|-----------|------------------------------------------|
//! | `width`            | integer | 768       | image width in pixels, in [1, 2²⁰]       |
//! | `height`           | integer | 576       | image height in pixels, in [1, 2²⁰]      |
//! | `pixel_format`     | string  | `rgb`     | `rgb` or `rgba` (written as rgb)         |
//! | `component_format` | string  | `float32` | `float16` or `float32` (written as float32) |
//! | `file_format`      | string  | `openexr` | `openexr` or `exr`                       |
//! | `banner`           | boolean | —         | accepted and ignored (as in Mitsuba 3, which has no banner) |
//! | `compensate`       | boolean | —         | accepted and ignored with a warning (as in Mitsuba 3) |
//! | `sample_border`    | boolean | `false`   | also sample the filter's border outside the film (see below) |
//!
//! `sample_border` (Mitsuba's `Film` base, `src/render/integrator.cpp`):
//! Mitsuba then renders a film grown by the filter's border b = ⌈r − ½⌉
//! on each side, so that the outermost b rows and columns of pixels also
//! receive the splats of samples taken outside the film. With a `box`
//! filter b = 0 and the image is the same, so the flag changes nothing. With
//! a wider filter penumbra does not yet sample outside the film: it renders
//! as with `false` and warns that those b pixels at the edges differ in
//! expectation from Mitsuba's (every other pixel is the same).
//!
//! At most 2²⁸ pixels, and no more than the memory
//! available holds (statistics, image and tile copies per pixel).
//!
//! Nested `<rfilter>`: `box`, `tent`, `gaussian`, `mitchell`, `catmullrom`,
//! `lanczos` with Mitsuba's parameters ([`super::rfilter`]); without one, a
//! `gaussian` of stddev 0.5, as in Mitsuba. A filter other than `box` keeps
//! filtered sums per pixel beside the sample statistics (more memory).

use crate::diagnostic::{Diagnostic, Result};
use crate::properties::Props;

use super::{PixelStats, ReconstructionFilter, SplatSums};

/// Largest film accepted (pixels).
pub(crate) const MAX_FILM_PIXELS: u64 = 1 << 28;
/// Bytes of exact sample statistics per pixel (see [`super::exact`]).
const STATISTICS_BYTES_PER_PIXEL: u64 = std::mem::size_of::<PixelStats>() as u64;
/// Bytes of memory per pixel while rendering (statistics, image, tile copies).
pub(crate) const FILM_BYTES_PER_PIXEL: u64 = 2 * STATISTICS_BYTES_PER_PIXEL + 12;
/// Bytes more per pixel with a filter other than `box` (filtered sums, tile copies).
const SPLAT_BYTES_PER_PIXEL: u64 = 2 * std::mem::size_of::<SplatSums>() as u64;

/// The film's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HdrFilm {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The reconstruction filter.
    pub rfilter: ReconstructionFilter,
}

impl Default for HdrFilm {
    /// Mitsuba's 768 × 576 with its Gaussian filter.
    fn default() -> Self {
        Self { width: 768, height: 576, rfilter: ReconstructionFilter::default() }
    }
}

impl HdrFilm {
    /// Reads the parameters and the nested `<rfilter>` (warnings for filters
    /// rendered differently go to `warnings`).
    pub fn from_props(props: &Props, warnings: &mut Vec<Diagnostic>) -> Result<Self> {
        let film = Self::base_from_props(props, warnings)?;
        props.choice("pixel_format", "rgb", &["rgb", "rgba"])?;
        props.choice("component_format", "float32", &["float16", "float32"])?;
        props.choice("file_format", "openexr", &["openexr", "exr"])?;
        props.boolean("banner", true)?;
        if props.has("compensate") {
            props.boolean("compensate", false)?;
            warnings.push(props.error("'compensate' has been removed from Mitsuba and is ignored"));
        }
        Ok(film)
    }

    /// The parameters of every film (Mitsuba's `Film` base): the resolution
    /// and the nested `<rfilter>`.
    pub(crate) fn base_from_props(props: &Props, warnings: &mut Vec<Diagnostic>) -> Result<Self> {
        let defaults = Self::default();
        let width = props.integer_in("width", defaults.width as i64, 1, 1 << 20)? as u32;
        let height = props.integer_in("height", defaults.height as i64, 1, 1 << 20)? as u32;
        if width as u64 * height as u64 > MAX_FILM_PIXELS {
            return Err(props.error(format!(
                "a {width}×{height} film needs {} GiB of sample statistics; the limit is {MAX_FILM_PIXELS} pixels",
                (width as u64 * height as u64 * STATISTICS_BYTES_PER_PIXEL) >> 30
            )));
        }
        let rfilter = match props.child("rfilter")? {
            Some(filter) => {
                let fp = Props::new(filter);
                let rfilter = ReconstructionFilter::from_props(&filter.plugin_type, &fp, warnings)?;
                fp.finish()?;
                rfilter
            }
            None => defaults.rfilter,
        };
        if props.boolean("sample_border", false)? && rfilter.border() > 0 {
            warnings.push(props.error(format!(
                "'sample_border' is not supported with a filter reaching beyond its pixel: the outermost {} \
                 pixel(s) of each edge lack the samples Mitsuba takes outside the film (the rest of the image \
                 is the same)",
                rfilter.border()
            )));
        }
        let per_pixel = FILM_BYTES_PER_PIXEL + if rfilter.is_box() { 0 } else { SPLAT_BYTES_PER_PIXEL };
        props.check_memory(&format!("a {width}×{height} film"), width as u64 * height as u64 * per_pixel)?;
        Ok(Self { width, height, rfilter })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::properties::with_props;

    fn film(xml: &str) -> (Result<HdrFilm>, Vec<Diagnostic>) {
        let mut warnings = Vec::new();
        let text = format!(r#"<film type="hdrfilm">{xml}</film>"#);
        (with_props(&text, |p| HdrFilm::from_props(p, &mut warnings)), warnings)
    }

    #[test]
    fn parameters_filters_and_their_errors() {
        assert_eq!(film("").0.unwrap(), HdrFilm::default());
        let (sized, warnings) = film(r#"<integer name="width" value="64"/><rfilter type="tent"/>"#);
        let sized = sized.unwrap();
        assert_eq!((sized.width, sized.height, sized.rfilter.radius()), (64, 576, 1.0));
        assert!(warnings.is_empty(), "{warnings:?}");
        // Without <rfilter>: Mitsuba's gaussian, stddev 0.5.
        let gaussian = film(r#"<rfilter type="gaussian"><float name="stddev" value="0.5"/></rfilter>"#).0.unwrap();
        assert_eq!(film("").0.unwrap().rfilter, gaussian.rfilter);
        assert!(film(r#"<rfilter type="box"/>"#).0.unwrap().rfilter.is_box());
        let (_, warnings) = film(r#"<rfilter type="box"><float name="radius" value="1"/></rfilter>"#);
        assert!(warnings[0].to_string().contains("rendered as radius 0.5"), "{warnings:?}");
        let e = film(r#"<integer name="width" value="1000000"/><integer name="height" value="1000000"/>"#).0;
        assert!(e.unwrap_err().to_string().contains("1000000×1000000 film"));
        let (banner, warnings) =
            film(r#"<boolean name="banner" value="false"/><boolean name="compensate" value="true"/>"#);
        assert_eq!(banner.unwrap(), HdrFilm::default());
        assert!(warnings[0].to_string().contains("'compensate' has been removed"), "{warnings:?}");
        let e = film(r#"<rfilter type="sinc"/>"#).0.unwrap_err();
        assert!(e.to_string().contains("unsupported rfilter"), "{e}");
        let e = film(r#"<rfilter type="gaussian"><float name="radius" value="2"/></rfilter>"#).0.unwrap_err();
        assert!(e.to_string().contains("radius"), "{e}");
    }

    #[test]
    fn sample_border_is_exact_with_a_box_and_warns_with_a_wider_filter() {
        let (boxed, warnings) = film(r#"<boolean name="sample_border" value="true"/><rfilter type="box"/>"#);
        assert!(boxed.unwrap().rfilter.is_box() && warnings.is_empty(), "{warnings:?}");
        let (_, warnings) = film(r#"<boolean name="sample_border" value="false"/>"#);
        assert!(warnings.is_empty(), "{warnings:?}");
        // The default gaussian reaches ⌈2 − ½⌉ = 2 pixels, a tent ⌈1 − ½⌉ = 1.
        let (_, warnings) = film(r#"<boolean name="sample_border" value="true"/>"#);
        assert!(warnings[0].to_string().contains("outermost 2 pixel(s)"), "{warnings:?}");
        let (_, warnings) = film(r#"<boolean name="sample_border" value="true"/><rfilter type="tent"/>"#);
        assert!(warnings[0].to_string().contains("outermost 1 pixel(s)"), "{warnings:?}");
        assert!(film(r#"<string name="sample_border" value="yes"/>"#).0.is_err());
    }
}
