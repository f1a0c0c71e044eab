//! Image files: linear float EXR (RLE compressed, see [`EXR_ENCODING`]) via
//! `exr`, sRGB PNG previews via `image`. Files are written by [`crate::io::atomic`], so a file with
//! the final name is always complete.

use std::path::Path;

use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, Blocks, Compression, Encoding, FlatSamples, Image as ExrImage, Layer,
    LayerAttributes, LineOrder, SmallVec, SpecificChannels, Text, WritableImage,
};

use crate::diagnostic::{Diagnostic, Result};
use crate::io::atomic::write_file;
use crate::math::Rgb;

use super::RgbImage;

/// A header string as EXR text (Latin-1): other characters become '?', so
/// that any scene path can be recorded.
pub(super) fn exr_text(value: &str) -> Text {
    let latin1: String = value.chars().map(|c| if (c as u32) < 256 { c } else { '?' }).collect();
    Text::new_or_none(&latin1).unwrap_or_default()
}

/// How EXR files are compressed: RLE by scanline. The float32 pixels of a
/// render are noisy in their low mantissa bits, so no lossless method
/// compresses them much, and ZIP costs most of a file's writing time:
/// measured on a 1024² Cornell box (`compare/film_memory.py`, instruction
/// counts of `exr` 1.74 alone), at 1 spp ZIP16 makes 85% of the raw 12.6 MB
/// for 2.8 G instructions, PIZ 95% for 2.7 G, RLE 89% for 0.24 G; on the
/// smooth image of the `opengl` integrator ZIP16 66%, RLE 71%. Parts use it
/// too (a 128² part: ~25 ms with RLE against ~60 ms with ZIP).
pub(super) const EXR_ENCODING: Encoding =
    Encoding { compression: Compression::RLE, blocks: Blocks::ScanLines, line_order: LineOrder::Increasing };

/// Writes a linear RGB float32 EXR with RLE compression and string header
/// attributes (e.g. sample count, scene).
pub fn write_exr(path: &Path, image: &RgbImage, attributes: &[(&str, String)]) -> Result<()> {
    let width = image.width as usize;
    let layer_attributes = text_attributes(attributes);
    let pixels = &image.pixels;
    let channels = SpecificChannels::rgb(|pos: exr::math::Vec2<usize>| {
        let p = pixels[pos.1 * width + pos.0];
        (p.x, p.y, p.z)
    });
    let layer = Layer::new((width, image.height as usize), layer_attributes, EXR_ENCODING, channels);
    write_file(path, |w| ExrImage::from_layer(layer).write().to_buffered(w).map_err(std::io::Error::other))
}

/// The layer attributes of an image: string header attributes.
fn text_attributes(attributes: &[(&str, String)]) -> LayerAttributes {
    let mut layer_attributes = LayerAttributes::named("");
    for (key, value) in attributes {
        layer_attributes.other.insert(exr_text(key), AttributeValue::Text(exr_text(value)));
    }
    layer_attributes
}

/// Writes a float32 EXR (RLE) of `image` as channels R, G, B plus the
/// named `channels` (row-major, one value per pixel each), as Mitsuba's
/// film writes AOVs: one layer, channel names as given (`nn.X`, `m2_a.Y`).
pub fn write_exr_with_channels(
    path: &Path,
    image: &RgbImage,
    channels: &[(String, Vec<f32>)],
    attributes: &[(&str, String)],
) -> Result<()> {
    let plane = |c: usize| FlatSamples::F32(image.pixels.iter().map(|p| p[c]).collect());
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> =
        ["R", "G", "B"].iter().enumerate().map(|(c, name)| AnyChannel::new(*name, plane(c))).collect();
    for (name, values) in channels {
        if values.len() != image.pixels.len() {
            return Err(Diagnostic::new(format!(
                "channel '{name}' has {} values for {} pixels",
                values.len(),
                image.pixels.len()
            )));
        }
        list.push(AnyChannel::new(exr_text(name), FlatSamples::F32(values.clone())));
    }
    let size = (image.width as usize, image.height as usize);
    let layer = Layer::new(size, text_attributes(attributes), EXR_ENCODING, AnyChannels::sort(list));
    write_file(path, |w| ExrImage::from_layer(layer).write().to_buffered(w).map_err(std::io::Error::other))
}

/// Reads the first RGB(A) layer of an EXR file as linear RGB.
pub fn read_exr(path: &Path) -> Result<RgbImage> {
    let pixel_bytes = std::mem::size_of::<Rgb>() as u64;
    crate::io::image::check_exr_file(path, pixel_bytes)
        .map_err(|e| Diagnostic::new(format!("{}: cannot read EXR: {e}", path.display())))?;
    let result = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |resolution, _| RgbImage::new(resolution.width() as u32, resolution.height() as u32),
        |image: &mut RgbImage, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let i = pos.y() * image.width as usize + pos.x();
            image.pixels[i] = Rgb::new(r, g, b);
        },
    )
    .map_err(|e| Diagnostic::new(format!("{}: cannot read EXR: {e}", path.display())))?;
    Ok(result.layer_data.channel_data.pixels)
}

/// sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1].
#[inline]
pub fn srgb_encode(linear: f32) -> f32 {
    let v = linear.clamp(0.0, 1.0);
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Writes an 8-bit sRGB PNG preview (values clamped to [0, 1]): the default
/// `ldrfilm`'s image.
pub fn write_png(path: &Path, image: &RgbImage) -> Result<()> {
    super::LdrFilm::default().write(path, image, super::LdrFileFormat::Png)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_round_trips_exactly() {
        let mut image = RgbImage::new(5, 3);
        for (i, p) in image.pixels.iter_mut().enumerate() {
            *p = Rgb::new(i as f32 * 0.1, 1e-20 * i as f32, 1e20);
        }
        let path = std::env::temp_dir().join(format!("penumbra-roundtrip-{}.exr", std::process::id()));
        write_exr(&path, &image, &[("spp", "4".into()), ("scene", "/tmp/日本/scene.xml".into())]).unwrap();
        let back = read_exr(&path).unwrap();
        std::fs::remove_file(&path).ok();
        assert_eq!(back, image);
    }

    #[test]
    fn srgb_endpoints() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_encode(0.5) - 0.7353569).abs() < 1e-5);
    }
}
