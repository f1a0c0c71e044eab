//! Image files: linear float EXR (RLE compressed, see [`EXR_ENCODING`]) via
//! `exr`, sRGB PNG previews via `image`. Files are written by [`crate::io::atomic`], so a file with
//! the final name is always complete.

use std::path::Path;

use exr::block::lines::LineRefMut;
use exr::image::write::samples::{SamplesWriter, WritableSamples};
use exr::math::RoundingMode;
use exr::meta::attribute::{LevelMode, SampleType};
use exr::meta::header::Header;
use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, Blocks, Compression, Encoding, Image as ExrImage, Layer, LayerAttributes,
    LineOrder, SmallVec, Text, WritableImage,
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
    write_exr_with_channels(path, image, &[], attributes)
}

/// The layer attributes of an image: string header attributes.
fn text_attributes(attributes: &[(&str, String)]) -> LayerAttributes {
    let mut layer_attributes = LayerAttributes::named("");
    for (key, value) in attributes {
        layer_attributes.other.insert(exr_text(key), AttributeValue::Text(exr_text(value)));
    }
    layer_attributes
}

/// One float32 channel of an EXR being written, borrowed: a channel of the
/// RGB image or an extra channel's values. The `exr` crate asks for it line
/// by line; each line's samples are written straight into its buffer
/// (no copy of the image per channel, no call per pixel).
#[derive(Clone, Copy)]
enum ChannelSamples<'a> {
    /// Channel `c` (0, 1, 2: R, G, B) of the image.
    Rgb(&'a RgbImage, usize),
    /// Row-major values of a `width`-wide image.
    Plane(&'a [f32], usize),
}

impl<'s, 'a: 's> WritableSamples<'s> for ChannelSamples<'a> {
    type Writer = ChannelSamples<'a>;

    fn sample_type(&self) -> SampleType {
        SampleType::F32
    }

    fn infer_level_modes(&self) -> (LevelMode, RoundingMode) {
        (LevelMode::Singular, RoundingMode::Down)
    }

    fn create_samples_writer(&'s self, _: &Header) -> Self::Writer {
        *self
    }
}

impl SamplesWriter for ChannelSamples<'_> {
    fn extract_line(&self, line: LineRefMut<'_>) {
        let location = line.location;
        let out = line.value.chunks_exact_mut(4);
        match *self {
            ChannelSamples::Rgb(image, c) => {
                let start = location.position.y() * image.width as usize + location.position.x();
                for (o, p) in out.zip(&image.pixels[start..start + location.sample_count]) {
                    o.copy_from_slice(&p[c].to_ne_bytes());
                }
            }
            ChannelSamples::Plane(values, width) => {
                let start = location.position.y() * width + location.position.x();
                for (o, v) in out.zip(&values[start..start + location.sample_count]) {
                    o.copy_from_slice(&v.to_ne_bytes());
                }
            }
        }
    }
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
    let mut list: SmallVec<[AnyChannel<ChannelSamples>; 4]> = ["R", "G", "B"]
        .iter()
        .enumerate()
        .map(|(c, name)| AnyChannel::new(*name, ChannelSamples::Rgb(image, c)))
        .collect();
    for (name, values) in channels {
        if values.len() != image.pixels.len() {
            return Err(Diagnostic::new(format!(
                "channel '{name}' has {} values for {} pixels",
                values.len(),
                image.pixels.len()
            )));
        }
        list.push(AnyChannel::new(exr_text(name), ChannelSamples::Plane(values, image.width as usize)));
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

/// The 8-bit sRGB code of a linear value, `(srgb_encode(v) * 255 + 0.5) as u8`
/// (0 for a value that is not finite), without `powf`: the same byte for
/// every f32 (test `srgb_bytes_equal_the_transfer_function_on_every_f32`).
///
/// The code is a step function of v, nondecreasing, so it is the number of
/// its 255 steps at or below v: step k starts at the smallest f32 whose code
/// is k (found once by bisection over the f32s in [0, 1], ordered as their
/// bits). A table of the code at every 2¹⁶th f32 below 1 (16257 entries)
/// gives the code at the start of v's stretch of f32s, and at most one step
/// lies inside a stretch (one is 2⁻⁷ of a binade, where the curve rises by
/// at most 0.7 codes), found by comparing v's bits with the next step's.
#[inline]
pub fn srgb_encode_8bit(linear: f32) -> u8 {
    let table = SrgbTable::get();
    // Not finite (as `encode`) or not positive: 0; above 1: 1's code. The
    // positive finite f32s are the bits 1..=0x7f7f_ffff, ordered as their values.
    let bits = linear.to_bits();
    let bits = if bits.wrapping_sub(1) < f32::MAX.to_bits() { bits.min(SrgbTable::ONE) } else { 0 };
    let mut code = table.stretch_codes[(bits >> SrgbTable::STRETCH_BITS) as usize];
    while code < 255 && bits >= table.steps[code as usize + 1] {
        code += 1;
    }
    code
}

/// The 8-bit sRGB code with `powf`, as the PNG writer computes it.
fn srgb_code_by_powf(v: f32) -> u8 {
    (srgb_encode(v) * 255.0 + 0.5) as u8
}

/// The steps of [`srgb_encode_8bit`] and the code at every stretch of f32s.
struct SrgbTable {
    /// steps[k]: the bits of the smallest f32 in [0, 1] with code ≥ k (steps[0] = 0).
    steps: [u32; 256],
    /// The code of the first f32 of each stretch of 2^STRETCH_BITS f32s up to 1.
    stretch_codes: Box<[u8; Self::STRETCHES]>,
}

impl SrgbTable {
    const STRETCH_BITS: u32 = 16;
    /// The bits of 1.0.
    const ONE: u32 = 0x3f80_0000;
    /// Stretches from 0 to 1.
    const STRETCHES: usize = (Self::ONE >> Self::STRETCH_BITS) as usize + 1;

    fn get() -> &'static SrgbTable {
        static TABLE: std::sync::OnceLock<SrgbTable> = std::sync::OnceLock::new();
        TABLE.get_or_init(|| {
            let one = Self::ONE;
            let mut steps = [0u32; 256];
            for (k, step) in steps.iter_mut().enumerate().skip(1) {
                // The first bits in [0, one] whose code is ≥ k (the code is nondecreasing).
                let (mut low, mut high) = (0u32, one + 1);
                while low < high {
                    let mid = low + (high - low) / 2;
                    match srgb_code_by_powf(f32::from_bits(mid)) as usize >= k {
                        true => high = mid,
                        false => low = mid + 1,
                    }
                }
                *step = low;
            }
            let mut stretch_codes = Box::new([0u8; Self::STRETCHES]);
            for (j, code) in stretch_codes.iter_mut().enumerate() {
                *code = steps[1..].iter().filter(|&&s| s <= (j as u32) << Self::STRETCH_BITS).count() as u8;
            }
            SrgbTable { steps, stretch_codes }
        })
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

    /// Every 64th f32 from 0 to 1 (and the two sides of every step, and
    /// values outside [0, 1]) gives the same byte as `powf`; the test
    /// `srgb_bytes_on_every_f32` (ignored: a billion `powf`, about
    /// 10 s on two cores) checks all 2³⁰ + 1 f32s in [0, 1].
    #[test]
    fn srgb_bytes_equal_the_transfer_function_on_every_f32() {
        let table = SrgbTable::get();
        for k in 1..256 {
            let step = table.steps[k];
            assert_eq!(srgb_code_by_powf(f32::from_bits(step)) as usize, k);
            assert_eq!(srgb_code_by_powf(f32::from_bits(step - 1)) as usize, k - 1);
            assert_eq!(srgb_encode_8bit(f32::from_bits(step)) as usize, k);
            assert_eq!(srgb_encode_8bit(f32::from_bits(step - 1)) as usize, k - 1);
        }
        for bits in (0..=1.0f32.to_bits()).step_by(64) {
            let v = f32::from_bits(bits);
            assert_eq!(srgb_encode_8bit(v), srgb_code_by_powf(v), "{v:e}");
        }
        assert_eq!(SrgbTable::ONE, 1.0f32.to_bits());
        for v in [-0.0, -1e-30, -5.0, 1.0000001, 7.0, 3e38, f32::MAX, f32::from_bits(1), -f32::from_bits(1)] {
            assert_eq!(srgb_encode_8bit(v), srgb_code_by_powf(v), "{v:e}");
        }
        for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(srgb_encode_8bit(v), 0);
        }
        assert_eq!((srgb_encode_8bit(0.0), srgb_encode_8bit(1.0), srgb_encode_8bit(0.5)), (0, 255, 188));
    }

    #[test]
    #[ignore]
    fn srgb_bytes_on_every_f32() {
        use rayon::prelude::*;
        let bad = (0..=1.0f32.to_bits())
            .into_par_iter()
            .filter(|&bits| srgb_encode_8bit(f32::from_bits(bits)) != srgb_code_by_powf(f32::from_bits(bits)))
            .count();
        assert_eq!(bad, 0);
    }

    #[test]
    fn srgb_endpoints() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        assert!((srgb_encode(0.5) - 0.7353569).abs() < 1e-5);
    }
}
