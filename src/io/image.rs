//! Reading images for textures and environment maps into linear RGB.
//!
//! Formats are recognised by their content (as Mitsuba does), not by the file
//! name: OpenEXR (via `exr`; half or float channels, linear), PNG and JPEG
//! (via `image`; 8 or 16 bits, sRGB-encoded), Radiance HDR / RGBE (via
//! `image`; linear). Grayscale images become equal RGB channels; alpha is
//! dropped, not multiplied in (as Mitsuba's conversion to RGB does).

use std::path::Path;

use exr::prelude::{ReadChannels, ReadLayers};

use crate::math::Rgb;

use super::limits;

/// Bytes per pixel that reading a texture or environment map holds at its
/// peak: the decoder's buffer (up to 16: RGBA float), [`Image::pixels`] (24)
/// and the caller's f32 RGB copy (12). Checked against the memory budget
/// from the dimensions in the header, before decoding.
const IMAGE_BYTES_PER_PIXEL: u64 = 16 + 24 + 12;

/// What the file stored per channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleFormat {
    /// 8-bit integers (sRGB-encoded).
    U8,
    /// 16-bit integers (sRGB-encoded).
    U16,
    /// Floating point (linear).
    Float,
}

/// A decoded image: row-major from the top, linear RGB.
#[derive(Clone, Debug)]
pub struct Image {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Linear RGB, in f64 so that callers round once to their storage.
    pub pixels: Vec<[f64; 3]>,
    /// The file's sample format.
    pub format: SampleFormat,
}

/// The sRGB decoding curve (IEC 61966-2-1) of a value in [0, 1].
#[inline]
pub fn srgb_to_linear(x: f64) -> f64 {
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Container {
    Exr,
    Png,
    Jpeg,
    Hdr,
}

fn sniff(head: &[u8]) -> Option<Container> {
    if head.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        Some(Container::Exr)
    } else if head.starts_with(&[0x89, b'P', b'N', b'G']) {
        Some(Container::Png)
    } else if head.starts_with(&[0xff, 0xd8, 0xff]) {
        Some(Container::Jpeg)
    } else if head.starts_with(b"#?") {
        Some(Container::Hdr)
    } else {
        None
    }
}

/// Reads `path`; 8- and 16-bit data are sRGB-decoded when `decode_srgb`
/// (else only normalised to [0, 1]). Errors are messages without the path
/// (the caller knows the file and the scene line).
pub fn read_image(path: &Path, decode_srgb: bool) -> Result<Image, String> {
    let bytes = super::limits::read_input(path, None).map_err(|e| format!("cannot read the file: {e}"))?;
    if bytes.is_empty() {
        return Err("the file is empty".into());
    }
    let container = sniff(&bytes).ok_or_else(|| {
        let ext = path.extension().map(|e| format!(" ('.{}' file)", e.to_string_lossy())).unwrap_or_default();
        format!("unsupported image format{ext}; supported: OpenEXR, PNG, JPEG, Radiance HDR")
    })?;
    if container == Container::Png && bytes.len() >= 24 && &bytes[12..16] == b"IHDR" {
        let width = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
        let height = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
        if width == 0 || height == 0 {
            return Err(format!("the image has zero size ({width}×{height} pixels)"));
        }
    }
    let image = match container {
        Container::Exr => {
            check_exr_header(std::io::Cursor::new(&bytes), IMAGE_BYTES_PER_PIXEL)?;
            read_exr(&bytes)?
        }
        Container::Png | Container::Jpeg | Container::Hdr => {
            let (format, name) = match container {
                Container::Png => (image::ImageFormat::Png, "PNG"),
                Container::Jpeg => (image::ImageFormat::Jpeg, "JPEG"),
                _ => (image::ImageFormat::Hdr, "Radiance HDR"),
            };
            let reader = || image::ImageReader::with_format(std::io::Cursor::new(&bytes), format);
            let (width, height) =
                reader().into_dimensions().map_err(|e| format!("cannot decode the {name} image: {e}"))?;
            check_dimensions(width as u64, height as u64, IMAGE_BYTES_PER_PIXEL)?;
            // The decoder's own allocation limit is the budget too (its
            // default, 512 MiB, is not this machine's).
            let mut decoder = reader();
            let mut decoder_limits = image::Limits::default();
            if let Some(budget) = limits::memory_budget() {
                decoder_limits.max_alloc = Some(budget.bytes);
            }
            decoder.limits(decoder_limits);
            let decoded = decoder.decode().map_err(|e| format!("cannot decode the {name} image: {e}"))?;
            from_dynamic(decoded, decode_srgb)
        }
    };
    if image.width == 0 || image.height == 0 {
        return Err(format!("the image has zero size ({}×{} pixels)", image.width, image.height));
    }
    Ok(image)
}

/// Refuses a `width`×`height` image at `bytes_per_pixel` beyond the memory
/// budget.
fn check_dimensions(width: u64, height: u64, bytes_per_pixel: u64) -> Result<(), String> {
    let bytes = width.saturating_mul(height).saturating_mul(bytes_per_pixel);
    limits::check_memory(&format!("the {width}×{height} image"), bytes)
}

/// Reads the header of the EXR in `reader` alone and refuses an image
/// whose largest layer's data window exceeds the memory budget at its
/// channels' bytes plus `bytes_per_pixel` (the reader's own copy) per pixel:
/// a 300-byte file may declare 100000×100000 pixels.
fn check_exr_header(reader: impl std::io::Read, bytes_per_pixel: u64) -> Result<(), String> {
    let meta = exr::meta::MetaData::read_from_buffered(reader, false)
        .map_err(|e| format!("cannot read the OpenEXR header: {e}"))?;
    let cost = |h: &exr::meta::header::Header| {
        (h.layer_size.area() as u64).saturating_mul(bytes_per_pixel + h.channels.bytes_per_pixel as u64)
    };
    match meta.headers.iter().max_by_key(|h| cost(h)) {
        Some(h) => check_dimensions(
            h.layer_size.width() as u64,
            h.layer_size.height() as u64,
            bytes_per_pixel + h.channels.bytes_per_pixel as u64,
        ),
        None => Ok(()),
    }
}

/// [`check_exr_header`] of the file `path`, which must be a regular file:
/// for the readers of whole EXR images (references, `compare`, `merge`
/// parts) before they read the pixels.
pub fn check_exr_file(path: &Path, bytes_per_pixel: u64) -> Result<(), String> {
    let (file, _) = limits::open_input(path)?;
    check_exr_header(std::io::BufReader::new(file), bytes_per_pixel)
}

fn read_exr(bytes: &[u8]) -> Result<Image, String> {
    struct Pixels {
        width: usize,
        data: Vec<[f64; 3]>,
    }
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |resolution: exr::math::Vec2<usize>, _: &exr::prelude::RgbaChannels| Pixels {
                width: resolution.width(),
                data: vec![[0.0; 3]; resolution.width() * resolution.height()],
            },
            |p: &mut Pixels, pos: exr::math::Vec2<usize>, (r, g, b, _a): (f32, f32, f32, f32)| {
                let i = pos.y() * p.width + pos.x();
                p.data[i] = [r as f64, g as f64, b as f64];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(|e| format!("cannot read the OpenEXR image (RGB channels needed): {e}"))?;
    let pixels = image.layer_data.channel_data.pixels;
    let width = pixels.width;
    let height = pixels.data.len().checked_div(width).unwrap_or(0);
    Ok(Image { width, height, pixels: pixels.data, format: SampleFormat::Float })
}

fn from_dynamic(decoded: image::DynamicImage, decode_srgb: bool) -> Image {
    use image::DynamicImage as D;
    let (width, height) = (decoded.width() as usize, decoded.height() as usize);
    let curve = |x: f64| if decode_srgb { srgb_to_linear(x) } else { x };
    match decoded {
        D::ImageLuma8(_) | D::ImageLumaA8(_) | D::ImageRgb8(_) | D::ImageRgba8(_) => {
            // A table: 256 values.
            let table: Vec<f64> = (0..256).map(|v| curve(v as f64 / 255.0)).collect();
            let rgb = decoded.to_rgb8();
            let pixels = rgb.pixels().map(|p| p.0.map(|c| table[c as usize])).collect();
            Image { width, height, pixels, format: SampleFormat::U8 }
        }
        D::ImageLuma16(_) | D::ImageLumaA16(_) | D::ImageRgb16(_) | D::ImageRgba16(_) => {
            let rgb = decoded.to_rgb16();
            let pixels = rgb.pixels().map(|p| p.0.map(|c| curve(c as f64 / 65535.0))).collect();
            Image { width, height, pixels, format: SampleFormat::U16 }
        }
        other => {
            let rgb = other.to_rgb32f();
            let pixels = rgb.pixels().map(|p| p.0.map(|c| c as f64)).collect();
            Image { width, height, pixels, format: SampleFormat::Float }
        }
    }
}

/// How many channel values of an image [`Image::clamp_invalid`] set to 0.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InvalidValues {
    /// Values below 0.
    pub negative: usize,
    /// NaN and ±∞.
    pub non_finite: usize,
    /// All channel values of the image.
    pub total: usize,
}

impl InvalidValues {
    /// "N negative and M non-finite (NaN, ±inf) values of T set to 0"
    /// (what was found), or `None` when nothing was changed.
    pub fn describe(&self) -> Option<String> {
        let mut found = Vec::new();
        if self.negative > 0 {
            found.push(format!("{} negative", self.negative));
        }
        if self.non_finite > 0 {
            found.push(format!("{} non-finite (NaN, ±inf)", self.non_finite));
        }
        (!found.is_empty()).then(|| format!("{} values of {} set to 0", found.join(" and "), self.total))
    }
}

impl Image {
    /// Sets the values that are no light or color to 0: NaN and ±∞, and
    /// negative values when `negative` (filtered EXRs hold tiny negative
    /// values: clamping them is what they mean, refusing the file would
    /// refuse real maps). Returns how many were changed.
    pub fn clamp_invalid(&mut self, negative: bool) -> InvalidValues {
        let mut found = InvalidValues { total: self.pixels.len() * 3, ..InvalidValues::default() };
        for v in self.pixels.iter_mut().flatten() {
            if !v.is_finite() {
                found.non_finite += 1;
                *v = 0.0;
            } else if negative && *v < 0.0 {
                found.negative += 1;
                *v = 0.0;
            }
        }
        found
    }

    /// The pixels as f32 linear RGB.
    pub fn to_rgb(&self) -> Vec<Rgb> {
        self.pixels.iter().map(|p| Rgb::new(p[0] as f32, p[1] as f32, p[2] as f32)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-15);
        assert!((srgb_to_linear(0.5) - 0.214041140482).abs() < 1e-10);
        assert!((srgb_to_linear(0.04) - 0.04 / 12.92).abs() < 1e-15);
    }

    #[test]
    fn invalid_values_are_counted_and_cleared() {
        let pixels = vec![[-1.0, f64::NAN, 0.5], [f64::INFINITY, -1e-9, 2.0]];
        let mut image = Image { width: 2, height: 1, pixels, format: SampleFormat::Float };
        let found = image.clone().clamp_invalid(false);
        assert_eq!(found, InvalidValues { negative: 0, non_finite: 2, total: 6 });
        let found = image.clamp_invalid(true);
        assert_eq!(found, InvalidValues { negative: 2, non_finite: 2, total: 6 });
        assert_eq!(image.pixels, [[0.0, 0.0, 0.5], [0.0, 0.0, 2.0]]);
        assert_eq!(found.describe().unwrap(), "2 negative and 2 non-finite (NaN, ±inf) values of 6 set to 0");
        assert_eq!(image.clamp_invalid(true).describe(), None);
    }

    #[test]
    fn formats_by_content() {
        assert_eq!(sniff(b"\x76\x2f\x31\x01rest"), Some(Container::Exr));
        assert_eq!(sniff(b"\x89PNG\r\n"), Some(Container::Png));
        assert_eq!(sniff(b"#?RADIANCE\n"), Some(Container::Hdr));
        assert_eq!(sniff(b"BM...."), None);
    }
}
