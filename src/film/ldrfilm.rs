//! The `ldrfilm` plugin: an 8-bit PNG or JPEG image, tonemapped.
//!
//! Mitsuba 3.9.1 has no `ldrfilm` (its films are `hdrfilm` and `specfilm`;
//! loading one fails with "Plugin "ldrfilm" not found"), so this is
//! **Mitsuba 0.6's** `ldrfilm` (`src/films/ldrfilm.cpp`, `Bitmap::
//! tonemapReinhard`, `FormatConverter::convertScalar`), with Mitsuba 3's
//! snake_case parameter names (`fileFormat` → `file_format`; scene files of
//! version < 2.0 are upgraded by the parser). The rendering is the same as
//! with `hdrfilm`; only the file written differs.
//!
//! Tonemapping of a linear RGB value c (per channel, then to 8 bits):
//!
//! - `gamma`: c' = c · 2^exposure;
//! - `reinhard` (Reinhard et al. 2002, photographic, global): with the
//!   luminance Y = 0.212671 R + 0.715160 G + 0.072169 B of every pixel,
//!   L̄ = exp(mean ln(10⁻³ + Y)) over the image and Y_max its maximum,
//!   s = key / L̄, L_white = s · Y_max, b = clamp(1 − burn, 10⁻⁸, 1):
//!   L = s·Y, Y' = L (1 + L / (L_white² b⁴)) / (1 + L), and the pixel's
//!   chromaticity (x, y) is kept (Rec. 709 ↔ XYZ with Mitsuba 0.6's
//!   matrices). `exposure` is not used. A black image stays black; a black
//!   pixel (Y = 0, chromaticity undefined) is written black.
//!
//! then the transfer curve: `gamma` = −1 is the sRGB curve (IEC 61966-2-1),
//! otherwise c'^(1/gamma); an 8-bit value is ⌊clamp(255·v + 0.5, 0, 255)⌋
//! (non-finite values as 0). With `luminance`, Y is computed first and
//! tonemapped alone.
//!
//! | Parameter        | Type    | Default | Meaning                                            |
//! |------------------|---------|---------|----------------------------------------------------|
//! | `width`, `height`| integer | 768, 576 | image size in pixels (as `hdrfilm`)               |
//! | `file_format`    | string  | `png`   | `png`, `jpeg` (or `jpg`: quality 100, as Mitsuba 0.6) |
//! | `pixel_format`   | string  | `rgb`   | `rgb`, `rgba`, `luminance`, `luminance_alpha` (`luminanceAlpha`); alpha is not written (penumbra does not record coverage), as `hdrfilm`'s `rgba` |
//! | `tonemap_method` | string  | `gamma` | `gamma` or `reinhard`                              |
//! | `gamma`          | float   | −1      | transfer curve: −1 = sRGB, else the exponent 1/gamma (> 0) |
//! | `exposure`       | float   | 0       | `gamma` method: scale by 2^exposure (f-stops)      |
//! | `key`            | float   | 0.18    | `reinhard`: the image's key, in (0, 1]            |
//! | `burn`           | float   | 0       | `reinhard`: how much highlights may burn out, in [0, 1] |
//! | `banner`         | boolean | true    | accepted; no banner is drawn (Mitsuba 3 has none)  |
//!
//! Nested `<rfilter>`: as `hdrfilm`.

use std::path::Path;

use rayon::prelude::*;

use crate::diagnostic::{Diagnostic, Result};
use crate::io::atomic::write_file;
use crate::properties::Props;

use super::{srgb_encode_8bit, HdrFilm, RgbImage};

/// Mitsuba 0.6's JPEG quality.
const JPEG_QUALITY: u8 = 100;
/// Rec. 709 linear RGB → luminance Y (Mitsuba 0.6's weights).
const LUMINANCE: [f32; 3] = [0.212671, 0.715160, 0.072169];

/// The image file's format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LdrFileFormat {
    /// PNG.
    Png,
    /// JPEG at quality 100.
    Jpeg,
}

impl LdrFileFormat {
    /// The file name extension Mitsuba 0.6 gives it.
    pub fn extension(self) -> &'static str {
        match self {
            LdrFileFormat::Png => "png",
            LdrFileFormat::Jpeg => "jpg",
        }
    }

    /// The format a file name's extension asks for (`png`, `jpg`, `jpeg`,
    /// any case), if any.
    pub fn of_path(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "png" => Some(LdrFileFormat::Png),
            "jpg" | "jpeg" => Some(LdrFileFormat::Jpeg),
            _ => None,
        }
    }
}

/// How radiance becomes a displayable value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tonemap {
    /// Scale by `multiplier` = 2^exposure.
    Gamma {
        /// 2^exposure.
        multiplier: f32,
    },
    /// Reinhard's global photographic operator.
    Reinhard {
        /// The key.
        key: f32,
        /// The burn.
        burn: f32,
    },
}

/// The `ldrfilm` settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LdrFilm {
    /// The parameters every film has (resolution, reconstruction filter),
    /// read as `hdrfilm` reads them.
    pub base: HdrFilm,
    /// PNG or JPEG.
    pub file_format: LdrFileFormat,
    /// One luminance channel instead of RGB.
    pub luminance: bool,
    /// The tonemapping method.
    pub tonemap: Tonemap,
    /// The transfer curve: −1 = sRGB, else the exponent 1/gamma.
    pub gamma: f32,
}

impl Default for LdrFilm {
    /// Mitsuba 0.6's defaults: sRGB PNG, no exposure change.
    fn default() -> Self {
        Self {
            base: HdrFilm::default(),
            file_format: LdrFileFormat::Png,
            luminance: false,
            tonemap: Tonemap::Gamma { multiplier: 1.0 },
            gamma: -1.0,
        }
    }
}

impl LdrFilm {
    /// Reads the parameters and the nested `<rfilter>` (its warnings go to
    /// `warnings`).
    pub fn from_props(props: &Props, warnings: &mut Vec<Diagnostic>) -> Result<Self> {
        let base = HdrFilm::base_from_props(props, warnings)?;
        let file_format = match props.choice("file_format", "png", &["png", "jpeg", "jpg"])?.as_str() {
            "png" => LdrFileFormat::Png,
            _ => LdrFileFormat::Jpeg,
        };
        let pixel_format =
            props.choice("pixel_format", "rgb", &["rgb", "rgba", "luminance", "luminance_alpha", "luminancealpha"])?;
        let method = props.choice("tonemap_method", "gamma", &["gamma", "reinhard"])?;
        let gamma = props.float("gamma", -1.0)?;
        if !(gamma == -1.0 || (gamma > 0.0 && gamma.is_finite())) {
            return Err(props.error(format!("'gamma' must be positive, or -1 for the sRGB curve, got {gamma}")));
        }
        let exposure = props.float("exposure", 0.0)?;
        let key = props.float("key", 0.18)?;
        let burn = props.float("burn", 0.0)?;
        props.boolean("banner", true)?;
        let tonemap = if method == "reinhard" {
            if !(key > 0.0 && key <= 1.0) {
                return Err(props.error(format!("'key' must be in (0, 1], got {key}")));
            }
            if !(0.0..=1.0).contains(&burn) {
                return Err(props.error(format!("'burn' must be in [0, 1], got {burn}")));
            }
            Tonemap::Reinhard { key: key as f32, burn: burn as f32 }
        } else {
            let multiplier = 2f64.powf(exposure) as f32;
            if !(multiplier > 0.0 && multiplier.is_finite()) {
                return Err(props.error(format!("'exposure' must be a moderate number of f-stops, got {exposure}")));
            }
            Tonemap::Gamma { multiplier }
        };
        Ok(Self { base, file_format, luminance: pixel_format.starts_with("luminance"), tonemap, gamma: gamma as f32 })
    }

    /// The tonemapped 8-bit pixels, row-major: RGB triples, or one
    /// luminance byte per pixel.
    pub fn tonemap(&self, image: &RgbImage) -> Vec<u8> {
        let luminance = |p: &crate::math::Rgb| p.x * LUMINANCE[0] + p.y * LUMINANCE[1] + p.z * LUMINANCE[2];
        let reinhard = match self.tonemap {
            Tonemap::Reinhard { key, burn } => Reinhard::of_image(image.pixels.iter().map(luminance), key, burn),
            Tonemap::Gamma { .. } => None,
        };
        let multiplier = match self.tonemap {
            Tonemap::Gamma { multiplier } => multiplier,
            Tonemap::Reinhard { .. } => 1.0,
        };
        // In parallel (each pixel on its own: the same bytes for any thread
        // count): the transfer curve is most of an 8-bit image's writing time.
        // Rows of bytes written in place, a block of rows per task.
        const BLOCK_PIXELS: usize = 4096;
        let channels = if self.luminance { 1 } else { 3 };
        let mut bytes = vec![0u8; channels * image.pixels.len()];
        let blocks = bytes.par_chunks_mut(channels * BLOCK_PIXELS).zip(image.pixels.par_chunks(BLOCK_PIXELS));
        if self.luminance {
            let map = |y: f32| reinhard.map_or(y * multiplier, |r| r.map_luminance(y));
            blocks.for_each(|(out, pixels)| {
                for (o, p) in out.iter_mut().zip(pixels) {
                    *o = self.encode(map(luminance(p)));
                }
            });
        } else if let Some(r) = reinhard {
            blocks.for_each(|(out, pixels)| {
                for (o, p) in out.chunks_exact_mut(3).zip(pixels) {
                    let [r, g, b] = r.map_rgb(p.to_array());
                    o.copy_from_slice(&[self.encode(r), self.encode(g), self.encode(b)]);
                }
            });
        } else {
            blocks.for_each(|(out, pixels)| {
                for (o, p) in out.chunks_exact_mut(3).zip(pixels) {
                    let p = *p * multiplier;
                    o.copy_from_slice(&[self.encode(p.x), self.encode(p.y), self.encode(p.z)]);
                }
            });
        }
        bytes
    }

    /// The transfer curve and the 8-bit rounding of one value (sRGB by
    /// table: the same byte as `srgb_encode`, see [`srgb_encode_8bit`]).
    #[inline]
    fn encode(&self, v: f32) -> u8 {
        if self.gamma == -1.0 {
            return srgb_encode_8bit(v);
        }
        let v = if v.is_finite() { v } else { 0.0 };
        (v.clamp(0.0, 1.0).powf(1.0 / self.gamma) * 255.0 + 0.5) as u8
    }

    /// Writes `image` tonemapped to `path` in `format` (atomically).
    pub fn write(&self, path: &Path, image: &RgbImage, format: LdrFileFormat) -> Result<()> {
        let bytes = self.tonemap(image);
        let color = if self.luminance { ::image::ExtendedColorType::L8 } else { ::image::ExtendedColorType::Rgb8 };
        let (width, height) = (image.width, image.height);
        write_file(path, |w| {
            match format {
                LdrFileFormat::Png => {
                    ::image::write_buffer_with_format(w, &bytes, width, height, color, ::image::ImageFormat::Png)
                }
                LdrFileFormat::Jpeg => ::image::codecs::jpeg::JpegEncoder::new_with_quality(w, JPEG_QUALITY)
                    .encode(&bytes, width, height, color),
            }
            .map_err(std::io::Error::other)
        })
    }
}

/// Reinhard's operator fitted to one image.
#[derive(Clone, Copy, Debug)]
struct Reinhard {
    /// key / log-average luminance.
    scale: f32,
    /// 1 / (L_white² · b⁴).
    inv_white_squared: f32,
}

impl Reinhard {
    /// Fitted to the luminances of an image; `None` for a black image.
    fn of_image(luminances: impl Iterator<Item = f32>, key: f32, burn: f32) -> Option<Self> {
        let (mut max, mut log_sum, mut count) = (0.0f32, 0.0f64, 0usize);
        for y in luminances {
            let y = if y.is_finite() { y } else { 0.0 };
            max = max.max(y);
            log_sum += (1e-3 + y as f64).ln();
            count += 1;
        }
        if !(max > 0.0) {
            return None;
        }
        let log_average = (log_sum / count as f64).exp() as f32;
        let burn = (1.0 - burn).clamp(1e-8, 1.0);
        let scale = key / log_average;
        let white = max * scale;
        Some(Self { scale, inv_white_squared: 1.0 / (white * white * burn.powi(4)) })
    }

    /// The mapped luminance of luminance `y`.
    fn map_luminance(&self, y: f32) -> f32 {
        let l = y * self.scale;
        l * (1.0 + l * self.inv_white_squared) / (1.0 + l)
    }

    /// A pixel mapped with its chromaticity kept.
    fn map_rgb(&self, [r, g, b]: [f32; 3]) -> [f32; 3] {
        let x = r * 0.412453 + g * 0.357580 + b * 0.180423;
        let y = r * 0.212671 + g * 0.715160 + b * 0.072169;
        let z = r * 0.019334 + g * 0.119193 + b * 0.950227;
        if !(y > 0.0) {
            return [0.0; 3];
        }
        let normalization = 1.0 / (x + y + z);
        let (cx, cy) = (x * normalization, y * normalization);
        let mapped = self.map_luminance(y);
        let ratio = mapped / cy;
        let (x, z) = (ratio * cx, ratio * (1.0 - cx - cy));
        [
            3.240479 * x - 1.53715 * mapped - 0.498535 * z,
            -0.969256 * x + 1.875991 * mapped + 0.041556 * z,
            0.055648 * x - 0.204043 * mapped + 1.057311 * z,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::super::srgb_encode;
    use super::*;
    use crate::math::Rgb;
    use crate::properties::with_props;

    fn film(xml: &str) -> Result<LdrFilm> {
        with_props(&format!(r#"<film type="ldrfilm">{xml}</film>"#), |p| LdrFilm::from_props(p, &mut Vec::new()))
    }

    fn image(values: &[[f32; 3]]) -> RgbImage {
        let mut image = RgbImage::new(values.len() as u32, 1);
        for (p, v) in image.pixels.iter_mut().zip(values) {
            *p = Rgb::from_array(*v);
        }
        image
    }

    #[test]
    fn parameters_and_their_errors() {
        assert_eq!(film("").unwrap(), LdrFilm::default());
        let f = film(
            r#"<string name="file_format" value="jpeg"/><string name="pixel_format" value="luminanceAlpha"/>
            <string name="tonemap_method" value="reinhard"/><float name="key" value="0.5"/>
            <float name="burn" value="0.2"/><boolean name="banner" value="false"/><integer name="width" value="32"/>"#,
        )
        .unwrap();
        assert_eq!(
            (f.file_format, f.luminance, f.tonemap, f.base.width),
            (LdrFileFormat::Jpeg, true, Tonemap::Reinhard { key: 0.5, burn: 0.2 }, 32)
        );
        let exposed = film(r#"<float name="exposure" value="-2"/><float name="gamma" value="2.2"/>"#).unwrap();
        assert_eq!((exposed.tonemap, exposed.gamma), (Tonemap::Gamma { multiplier: 0.25 }, 2.2));
        for (xml, message) in [
            (r#"<string name="file_format" value="tiff"/>"#, "must be one of png, jpeg, jpg"),
            (r#"<string name="tonemap_method" value="aces"/>"#, "must be one of gamma, reinhard"),
            (r#"<float name="gamma" value="0"/>"#, "'gamma' must be positive, or -1"),
            (
                r#"<string name="tonemap_method" value="reinhard"/><float name="key" value="2"/>"#,
                "'key' must be in (0, 1]",
            ),
            (
                r#"<string name="tonemap_method" value="reinhard"/><float name="burn" value="-1"/>"#,
                "'burn' must be in [0, 1]",
            ),
            (r#"<float name="exposure" value="1000"/>"#, "'exposure' must be"),
        ] {
            let e = film(xml).unwrap_err();
            assert!(e.to_string().contains(message), "{xml}: {e}");
        }
    }

    /// The default is the sRGB curve with Mitsuba's rounding: the preview
    /// PNG's bytes; exposure doubles per f-stop; gamma 2 is a square root.
    #[test]
    fn gamma_tonemapping_is_mitsubas() {
        let values = [[0.0, 0.5, 1.0], [0.002, 0.2140411, 7.0], [-1.0, f32::NAN, 0.25]];
        let bytes = LdrFilm::default().tonemap(&image(&values));
        let srgb = |v: f32| (srgb_encode(v) * 255.0 + 0.5) as u8;
        assert_eq!((srgb(0.5), srgb(0.002)), (188, 7));
        assert_eq!(bytes, [0, srgb(0.5), 255, srgb(0.002), srgb(0.2140411), 255, 0, 0, srgb(0.25)]);
        let brighter = LdrFilm { tonemap: Tonemap::Gamma { multiplier: 2.0 }, ..LdrFilm::default() };
        assert_eq!(brighter.tonemap(&image(&[[0.1, 0.2, 0.4]])), [srgb(0.2), srgb(0.4), srgb(0.8)]);
        let gamma2 = LdrFilm { gamma: 2.0, ..LdrFilm::default() };
        assert_eq!(gamma2.tonemap(&image(&[[0.25, 0.0, 1.0]])), [128, 0, 255]);
        let grey = LdrFilm { luminance: true, ..LdrFilm::default() };
        assert_eq!(grey.tonemap(&image(&[[1.0, 1.0, 1.0], [0.0, 0.3, 0.0]])), [255, srgb(0.3 * 0.715160)]);
    }

    /// Reinhard: the log-average maps to key/(1 + key) (with burn making the
    /// brightest pixel white), chromaticity is kept, a black image stays black.
    #[test]
    fn reinhard_tonemapping_is_mitsubas() {
        let linear = LdrFilm { gamma: 1.0, ..LdrFilm::default() };
        let film = |key, burn| LdrFilm { tonemap: Tonemap::Reinhard { key, burn }, ..linear };
        // Uniform grey image of luminance Y: L = key·Y/(1e-3 + Y) ≈ key, and
        // with L_white = L: Y' = L(1 + 1/L)/(1 + L) = 1 whatever the key.
        let grey = image(&[[0.5, 0.5, 0.5]; 4]);
        assert_eq!(film(0.18, 0.0).tonemap(&grey), [255; 12]);
        // Two pixels: Y = 0.01 and 1. Compute the operator by hand.
        let two = image(&[[0.01, 0.01, 0.01], [1.0, 1.0, 1.0]]);
        let log_average = (((1e-3f64 + 0.01).ln() + (1e-3f64 + 1.0).ln()) / 2.0).exp();
        let scale = 0.18 / log_average;
        let (white, burn) = (scale, 0.5f64);
        let map = |y: f64| {
            let l = y * scale;
            l * (1.0 + l / (white * white * burn.powi(4))) / (1.0 + l)
        };
        let expected = [map(0.01), map(1.0)].map(|v| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8);
        let bytes = film(0.18, 0.5).tonemap(&two);
        assert_eq!(bytes, [expected[0], expected[0], expected[0], expected[1], expected[1], expected[1]]);
        // A colored pixel keeps its chromaticity: RGB scales uniformly.
        let r = Reinhard { scale: 1.0, inv_white_squared: 0.0 };
        let [a, b, c] = r.map_rgb([0.2, 0.4, 0.1]);
        let y = 0.2 * 0.212671 + 0.4 * 0.715160 + 0.1 * 0.072169;
        let k = (y / (1.0 + y)) / y;
        assert!((a - 0.2 * k).abs() < 1e-4 && (b - 0.4 * k).abs() < 1e-4 && (c - 0.1 * k).abs() < 1e-4, "{a} {b} {c}");
        assert_eq!(film(0.18, 0.0).tonemap(&image(&[[0.0; 3]; 2])), [0; 6]);
    }

    #[test]
    fn writes_png_and_jpeg_that_read_back() {
        let dir = std::env::temp_dir().join(format!("penumbra-ldrfilm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let picture = image(&[[0.0, 0.5, 1.0], [0.25, 0.25, 0.25], [2.0, 0.0, 0.1]]);
        let film = LdrFilm::default();
        film.write(&dir.join("a.png"), &picture, LdrFileFormat::Png).unwrap();
        let back = ::image::open(dir.join("a.png")).unwrap().to_rgb8();
        assert_eq!(back.as_raw(), &film.tonemap(&picture));
        film.write(&dir.join("a.jpg"), &picture, LdrFileFormat::Jpeg).unwrap();
        let jpeg = ::image::open(dir.join("a.jpg")).unwrap();
        assert_eq!((jpeg.width(), jpeg.height()), (3, 1));
        let grey = LdrFilm { luminance: true, ..film };
        grey.write(&dir.join("g.png"), &picture, LdrFileFormat::Png).unwrap();
        assert_eq!(::image::open(dir.join("g.png")).unwrap().color(), ::image::ColorType::L8);
        std::fs::remove_dir_all(&dir).ok();
    }
}
