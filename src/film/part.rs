//! A part of a render on disk: the exact statistics of a crop of the image
//! over a set of sample indices, as an OpenEXR file that `penumbra merge`
//! combines with the other parts into the image.
//!
//! The file is a valid RGB EXR — any viewer shows the part's mean in R, G, B
//! (float32) — whose data window is the crop and whose display window is the
//! whole image. Beside R, G, B it carries each pixel's exact statistics
//! ([`super::exact`]) as 32-bit unsigned channels, little-endian word order:
//!
//! | channels | what |
//! |---|---|
//! | `penumbra.count.00`–`01` | the pixel's sample count n (u64) |
//! | `penumbra.sum.R.00`–`09` (and `G`, `B`) | S₁ = Σ X, 320-bit two's complement, unit 2⁻¹⁴⁹ |
//! | `penumbra.sumsq.R.00`–`19` (and `G`, `B`) | S₂ = Σ X², 640 bits, unit 2⁻²⁹⁸ |
//!
//! | `penumbra.splat.W.00`–`09`, `penumbra.splat.R.00`–`09` (and `G`, `B`) | with a reconstruction filter other than `box`: the filtered sums W and A ([`super::SplatSums`]), 320-bit two's complement, unit 2⁻¹⁴⁹ |
//!
//! A sum channel that is 0 at every pixel is left out (readers take it as
//! 0): the sums of samples of ordinary size occupy a few of their words —
//! S₁ of values in [2⁻⁶², 2⁴³) lies in words 2–5 — so a part of the Cornell
//! box stores 20 of the 92, and writes and merges that much faster.
//!
//! and in its header the text attributes `penumbra:part` (format version,
//! 2), `penumbra:scene_hash` (hex; a content hash of the scene file, its
//! includes, meshes and textures and the `-D` values, the same on every
//! machine), `penumbra:scene` (path, for people), `penumbra:seed`,
//! `penumbra:sampler`, `penumbra:integrator`, `penumbra:resolution` (`WxH`),
//! `penumbra:crop` (`x0,y0,x1,y1`), `penumbra:samples` (the sample indices
//! every pixel holds, `A..B` or `A..B,C..D` for a merged part),
//! `penumbra:rejected_samples`, and `penumbra:filtered` (`1`) when it
//! carries filtered sums (its R, G, B are then the filtered image).
//!
//! Checksums (CRC-32, hex) make damage an error, never a wrong image:
//! `penumbra:checksum.header` of the other `penumbra:` attributes and the
//! data window, and for each statistic — `count`, `S1.R` (the `sum.R`
//! channels), …, `S2.B` (`sumsq`), `splat.W`, …, `splat.B` — and for `R`,
//! `G`, `B`, an attribute `penumbra:checksum.NAME` listing one checksum per
//! block of [`CHECKSUM_ROWS`] rows of the data window (over the values'
//! little-endian bytes, left-out channels as 0). A part failing one is
//! refused, naming the statistic and block; parts of version 1 (before
//! checksums) are refused too: nothing proves them intact, and rendering
//! again is always possible.

use std::path::Path;

use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, FlatSamples, Image as ExrImage, ImageAttributes, IntegerBounds, Layer,
    LayerAttributes, ReadChannels, ReadLayers, WritableImage,
};

use crate::diagnostic::{Diagnostic, Result};
use crate::io::atomic::write_file;

use super::io::exr_text;
use super::splat::SPLAT_WORDS;
use super::state::{pixel_from_words, pixel_words, PIXEL_WORDS};
use super::{Film, PixelRect, SplatSums};

/// Version of the part format, `penumbra:part`.
const PART_VERSION: &str = "2";
/// The last version without checksums.
const UNCHECKED_PART_VERSION: &str = "1";

/// Rows of the data window per checksum block.
pub const CHECKSUM_ROWS: usize = 16;
/// The prefix of the checksum attributes.
const CHECKSUM_PREFIX: &str = "penumbra:checksum.";

/// A set of sample indices: sorted, disjoint, non-adjacent half-open ranges.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SampleSet {
    ranges: Vec<(u64, u64)>,
}

impl SampleSet {
    /// The indices [start, end) (empty when end ≤ start).
    pub fn range(start: u64, end: u64) -> Self {
        Self { ranges: if start < end { vec![(start, end)] } else { Vec::new() } }
    }

    /// Parses `A..B` or a comma-separated list of them; each needs A < B.
    pub fn parse(text: &str) -> std::result::Result<Self, String> {
        let mut set = SampleSet::default();
        for item in text.split(',') {
            let (a, b) = item
                .trim()
                .split_once("..")
                .ok_or_else(|| format!("expected a sample range A..B (indices A to B−1), got '{item}'"))?;
            let parse = |s: &str| {
                s.trim().parse::<u64>().map_err(|_| format!("'{s}' in '{item}' is not a non-negative integer"))
            };
            let (a, b) = (parse(a)?, parse(b)?);
            if a >= b {
                return Err(format!("the sample range {a}..{b} is empty: the end must be larger than the start"));
            }
            let range = SampleSet::range(a, b);
            if !set.intersection(&range).is_empty() {
                return Err(format!("'{text}' lists samples {} twice", set.intersection(&range)));
            }
            set = set.union(&range);
        }
        Ok(set)
    }

    /// The ranges, in order.
    pub fn ranges(&self) -> &[(u64, u64)] {
        &self.ranges
    }

    /// Number of indices.
    pub fn len(&self) -> u64 {
        self.ranges.iter().map(|(a, b)| b - a).sum()
    }

    /// True when there is no index.
    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty()
    }

    /// The smallest index, or 0 for an empty set.
    pub fn start(&self) -> u64 {
        self.ranges.first().map_or(0, |r| r.0)
    }

    /// One past the largest index, or 0 for an empty set.
    pub fn end(&self) -> u64 {
        self.ranges.last().map_or(0, |r| r.1)
    }

    /// Indices in either set.
    pub fn union(&self, other: &SampleSet) -> SampleSet {
        let mut all: Vec<(u64, u64)> = self.ranges.iter().chain(&other.ranges).copied().collect();
        all.sort_unstable();
        let mut ranges: Vec<(u64, u64)> = Vec::with_capacity(all.len());
        for (a, b) in all {
            match ranges.last_mut() {
                Some(last) if a <= last.1 => last.1 = last.1.max(b),
                _ => ranges.push((a, b)),
            }
        }
        SampleSet { ranges }
    }

    /// Indices in both sets.
    pub fn intersection(&self, other: &SampleSet) -> SampleSet {
        let mut ranges = Vec::new();
        for &(a, b) in &self.ranges {
            for &(c, d) in &other.ranges {
                let (start, end) = (a.max(c), b.min(d));
                if start < end {
                    ranges.push((start, end));
                }
            }
        }
        SampleSet { ranges }.union(&SampleSet::default())
    }

    /// Indices of `self` that are not in `other`.
    pub fn difference(&self, other: &SampleSet) -> SampleSet {
        let mut ranges = Vec::new();
        for &(a, b) in &self.ranges {
            let mut start = a;
            for &(c, d) in &other.ranges {
                if d <= start || c >= b {
                    continue;
                }
                if c > start {
                    ranges.push((start, c));
                }
                start = start.max(d);
            }
            if start < b {
                ranges.push((start, b));
            }
        }
        SampleSet { ranges }
    }
}

impl std::fmt::Display for SampleSet {
    /// `A..B` or `A..B,C..D` (half-open), or `none`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.ranges.is_empty() {
            return f.write_str("none");
        }
        for (i, (a, b)) in self.ranges.iter().enumerate() {
            write!(f, "{}{a}..{b}", if i > 0 { "," } else { "" })?;
        }
        Ok(())
    }
}

/// What a part belongs to and holds, beside its pixels: the render parts
/// must agree on to be merged, and the samples it has.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartInfo {
    /// Content hash of the scene file, its includes and assets and the `-D`
    /// values (`render::session::scene_key`).
    pub scene_hash: u64,
    /// The scene's path when it was rendered (informative: machines differ).
    pub scene: String,
    /// Sampler seed.
    pub seed: u64,
    /// Sampler name (`independent`, `ldsampler`).
    pub sampler: String,
    /// Integrator name.
    pub integrator: String,
    /// The whole image's width and height.
    pub resolution: (u32, u32),
    /// The sample indices every pixel of the part holds.
    pub samples: SampleSet,
}

/// The count's two u32 channels come first and are always stored.
const COUNT_HALVES: usize = 2;

/// Names of the u32 channels holding the statistics, in the order of the
/// 32-bit halves of [`pixel_words`] (low half first).
fn statistics_channel_names() -> Vec<String> {
    let mut names: Vec<String> = (0..2).map(|k| format!("penumbra.count.{k:02}")).collect();
    for (kind, words) in [("sum", super::exact::SUM_LIMBS), ("sumsq", super::exact::SQUARE_SUM_LIMBS)] {
        for channel in ["R", "G", "B"] {
            names.extend((0..2 * words).map(|k| format!("penumbra.{kind}.{channel}.{k:02}")));
        }
    }
    debug_assert_eq!(names.len(), 2 * PIXEL_WORDS);
    names
}

/// Names of the u32 channels holding the filtered sums, in the order of
/// the 32-bit halves of [`SplatSums::words`] (low half first).
fn splat_channel_names() -> Vec<String> {
    let names: Vec<String> = ["W", "R", "G", "B"]
        .into_iter()
        .flat_map(|c| (0..2 * super::exact::SUM_LIMBS).map(move |k| format!("penumbra.splat.{c}.{k:02}")))
        .collect();
    debug_assert_eq!(names.len(), 2 * SPLAT_WORDS);
    names
}

/// The u32 channels `names` of the 32-bit halves of `words` (low half
/// first), leaving out those after the first `required` that are 0 everywhere.
fn u32_channels<const N: usize>(
    words: &[[u64; N]],
    names: Vec<String>,
    required: usize,
) -> Vec<AnyChannel<FlatSamples>> {
    names
        .into_iter()
        .enumerate()
        .filter_map(|(k, name)| {
            let (word, half) = (k / 2, 32 * (k % 2));
            let values: Vec<u32> = words.iter().map(|w| (w[word] >> half) as u32).collect();
            let always_zero = k >= required && values.iter().all(|&v| v == 0);
            (!always_zero).then(|| AnyChannel::new(exr_text(&name), FlatSamples::U32(values)))
        })
        .collect()
}

/// The inverse of [`u32_channels`]: each stored channel adds its 32-bit half
/// to its word; a left-out channel (after the first `required`) is 0 everywhere.
fn read_u32_channels<const N: usize>(
    layer: &Layer<AnyChannels<FlatSamples>>,
    names: &[String],
    pixel_count: usize,
    required: usize,
) -> std::result::Result<Vec<[u64; N]>, String> {
    let mut words = vec![[0u64; N]; pixel_count];
    for (k, name) in names.iter().enumerate() {
        let found = layer.channel_data.list.iter().find(|c| c.name.eq(name.as_str()));
        let values = match found.map(|c| &c.sample_data) {
            Some(FlatSamples::U32(values)) if values.len() == pixel_count => values,
            Some(_) => return Err(format!("channel {name} is not {pixel_count} u32 values")),
            None if k >= required => continue,
            None => return Err(format!("channel {name} is missing: not a complete penumbra part")),
        };
        let (word, shift) = (k / 2, 32 * (k % 2));
        for (pixel_words, &v) in words.iter_mut().zip(values) {
            pixel_words[word] |= (v as u64) << shift;
        }
    }
    Ok(words)
}

/// The checksums of `words`' words `range` per block of [`CHECKSUM_ROWS`]
/// rows of `width` pixels.
fn block_checksums<const N: usize>(words: &[[u64; N]], width: usize, range: std::ops::Range<usize>) -> Vec<u32> {
    words
        .chunks(width.max(1) * CHECKSUM_ROWS)
        .map(|block| {
            let mut crc = crc32fast::Hasher::new();
            for w in block {
                for v in &w[range.clone()] {
                    crc.update(&v.to_le_bytes());
                }
            }
            crc.finalize()
        })
        .collect()
}

/// Each statistic's name and checksums per block: the count, S₁ and S₂ of
/// R, G, B, the filtered sums (when `splats` is not empty) and the mean's
/// R, G, B (`rgb`, as f32 bits).
fn statistics_checksums(
    words: &[[u64; PIXEL_WORDS]],
    splats: &[[u64; SPLAT_WORDS]],
    rgb: &[Vec<f32>; 3],
    width: usize,
) -> Vec<(String, Vec<u32>)> {
    use super::exact::{SQUARE_SUM_LIMBS, SUM_LIMBS};
    let mut groups = vec![("count".to_string(), block_checksums(words, width, 0..1))];
    for (kind, start, limbs) in [("S1", 1, SUM_LIMBS), ("S2", 1 + 3 * SUM_LIMBS, SQUARE_SUM_LIMBS)] {
        for (c, channel) in ["R", "G", "B"].into_iter().enumerate() {
            let first = start + c * limbs;
            groups.push((format!("{kind}.{channel}"), block_checksums(words, width, first..first + limbs)));
        }
    }
    if !splats.is_empty() {
        for (c, channel) in ["W", "R", "G", "B"].into_iter().enumerate() {
            let range = c * SUM_LIMBS..(c + 1) * SUM_LIMBS;
            groups.push((format!("splat.{channel}"), block_checksums(splats, width, range)));
        }
    }
    for (channel, values) in ["R", "G", "B"].into_iter().zip(rgb) {
        let bits: Vec<[u64; 1]> = values.iter().map(|v| [v.to_bits() as u64]).collect();
        groups.push((channel.to_string(), block_checksums(&bits, width, 0..1)));
    }
    groups
}

/// The checksum of a part's header: its `penumbra:` attributes other than
/// the checksums (in name order) and its data window.
fn header_checksum(
    attributes: &std::collections::HashMap<exr::prelude::Text, AttributeValue>,
    position: exr::math::Vec2<i32>,
    size: exr::math::Vec2<usize>,
) -> u32 {
    let mut fields: Vec<String> = attributes
        .iter()
        .map(|(key, value)| (key.to_string(), value))
        .filter(|(key, _)| key.starts_with("penumbra:") && !key.starts_with(CHECKSUM_PREFIX))
        .map(|(key, value)| match value {
            AttributeValue::Text(t) => format!("{key}={t}"),
            other => format!("{key}:{other:?}"),
        })
        .collect();
    fields.sort_unstable();
    fields.push(format!("window={},{},{},{}", position.0, position.1, size.0, size.1));
    let mut crc = crc32fast::Hasher::new();
    for field in fields {
        crc.update(field.as_bytes());
        crc.update(&[0]);
    }
    crc.finalize()
}

/// The header attribute of a part with filtered sums.
const FILTERED_ATTRIBUTE: &str = "penumbra:filtered";

/// Writes `film` (a crop of the image, see [`Film::rect`]) with `info` as a part EXR.
pub fn write_part(path: &Path, film: &Film, info: &PartInfo) -> Result<()> {
    let words: Vec<[u64; PIXEL_WORDS]> =
        (0..film.pixel_count()).map(|i| pixel_words(&film.pixel_stats(i), film.squares.get(i))).collect();
    let mut channels = u32_channels(&words, statistics_channel_names(), COUNT_HALVES);
    let splats: Vec<[u64; SPLAT_WORDS]> = match film.is_filtered() {
        true => film.splats.iter().map(SplatSums::words).collect(),
        false => Vec::new(),
    };
    if film.is_filtered() {
        channels.extend(u32_channels(&splats, splat_channel_names(), 0));
    }
    let image = film.image();
    let rgb: [Vec<f32>; 3] = std::array::from_fn(|c| image.pixels.iter().map(|p| p[c]).collect());
    let checksums = statistics_checksums(&words, &splats, &rgb, film.width as usize);
    for (name, values) in ["R", "G", "B"].into_iter().zip(rgb) {
        channels.push(AnyChannel::new(exr_text(name), FlatSamples::F32(values)));
    }
    let rect = film.rect();
    let mut attributes = LayerAttributes::named("");
    if film.is_filtered() {
        attributes.other.insert(exr_text(FILTERED_ATTRIBUTE), AttributeValue::Text(exr_text("1")));
    }
    attributes.layer_position = exr::math::Vec2(rect.x0 as i32, rect.y0 as i32);
    for (key, value) in [
        ("penumbra:part", PART_VERSION.to_string()),
        ("penumbra:scene_hash", format!("{:016x}", info.scene_hash)),
        ("penumbra:scene", info.scene.clone()),
        ("penumbra:seed", info.seed.to_string()),
        ("penumbra:sampler", info.sampler.clone()),
        ("penumbra:integrator", info.integrator.clone()),
        ("penumbra:resolution", format!("{}x{}", info.resolution.0, info.resolution.1)),
        ("penumbra:crop", rect.to_string()),
        ("penumbra:samples", info.samples.to_string()),
        ("penumbra:rejected_samples", film.rejected_samples.to_string()),
    ] {
        attributes.other.insert(exr_text(key), AttributeValue::Text(exr_text(&value)));
    }
    let size = (film.width as usize, film.height as usize);
    let header = header_checksum(&attributes.other, attributes.layer_position, exr::math::Vec2(size.0, size.1));
    let checksum_lists = checksums.into_iter().map(|(name, blocks)| {
        let list: Vec<String> = blocks.iter().map(|c| format!("{c:08x}")).collect();
        (name, list.join(","))
    });
    for (name, value) in checksum_lists.chain([("header".to_string(), format!("{header:08x}"))]) {
        attributes.other.insert(exr_text(&format!("{CHECKSUM_PREFIX}{name}")), AttributeValue::Text(exr_text(&value)));
    }
    let layer = Layer::new(size, attributes, super::io::EXR_ENCODING, AnyChannels::sort(channels.into()));
    let display = IntegerBounds::from_dimensions((info.resolution.0 as usize, info.resolution.1 as usize));
    let image = ExrImage::new(ImageAttributes::new(display), layer);
    write_file(path, |w| image.write().to_buffered(w).map_err(std::io::Error::other))
}

/// The first layer of the EXR at `path`, all its channels and attributes.
fn read_layer(path: &Path) -> exr::error::Result<ExrImage<Layer<AnyChannels<FlatSamples>>>> {
    exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
}

/// Reads a part written by [`write_part`]: its film (with its crop as
/// origin and size, and `first_sample` the smallest sample index) and info.
pub fn read_part(path: &Path) -> Result<(Film, PartInfo)> {
    let fail = |m: String| Diagnostic::new(format!("{}: {m}", path.display()));
    crate::io::image::check_exr_file(path, super::hdrfilm::FILM_BYTES_PER_PIXEL)
        .map_err(|e| fail(format!("cannot read EXR: {e}")))?;
    let image = read_layer(path).map_err(|e| fail(format!("cannot read EXR: {e}")))?;
    let layer = &image.layer_data;
    let attribute = |key: &str| -> Result<String> {
        match layer.attributes.other.get(&exr_text(key)) {
            Some(AttributeValue::Text(t)) => Ok(t.to_string()),
            Some(_) => Err(fail(format!("header attribute {key} is not text"))),
            None => Err(fail(format!("the header lacks {key}: not a complete penumbra part"))),
        }
    };
    let number = |key: &str| -> Result<u64> {
        let text = attribute(key)?;
        text.parse().map_err(|_| fail(format!("header attribute {key} is '{text}', expected a non-negative integer")))
    };
    match layer.attributes.other.get(&exr_text("penumbra:part")) {
        Some(AttributeValue::Text(t)) if *t == exr_text(PART_VERSION) => {}
        Some(AttributeValue::Text(t)) if *t == exr_text(UNCHECKED_PART_VERSION) => {
            return Err(fail(format!(
                "part format version {t} has no checksums (an older penumbra wrote it), so it cannot be proved \
                 intact: render the part again"
            )))
        }
        Some(AttributeValue::Text(t)) => {
            return Err(fail(format!("part format version {t} is not supported (expected {PART_VERSION})")))
        }
        _ => {
            return Err(fail(
                "not a penumbra part: it has no penumbra:part header (parts are written by `penumbra render --samples A..B`)"
                    .into(),
            ))
        }
    }
    let damaged = |what: String| fail(format!("{what} fails its checksum: the file is damaged"));
    let checksums = |name: &str| -> Result<Vec<u32>> {
        let text = attribute(&format!("{CHECKSUM_PREFIX}{name}"))?;
        text.split(',')
            .map(|c| u32::from_str_radix(c, 16))
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| damaged(format!("the header attribute {CHECKSUM_PREFIX}{name}")))
    };
    let header = header_checksum(&layer.attributes.other, layer.attributes.layer_position, layer.size);
    if checksums("header")? != [header] {
        return Err(damaged("its header".into()));
    }
    let scene_hash_text = attribute("penumbra:scene_hash")?;
    let scene_hash = u64::from_str_radix(&scene_hash_text, 16)
        .map_err(|_| fail(format!("header attribute penumbra:scene_hash is '{scene_hash_text}', expected hex")))?;
    let resolution_text = attribute("penumbra:resolution")?;
    let resolution = resolution_text
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
        .ok_or_else(|| fail(format!("header attribute penumbra:resolution is '{resolution_text}', expected WxH")))?;
    let samples = SampleSet::parse(&attribute("penumbra:samples")?)
        .map_err(|e| fail(format!("header attribute penumbra:samples: {e}")))?;
    let info = PartInfo {
        scene_hash,
        scene: attribute("penumbra:scene")?,
        seed: number("penumbra:seed")?,
        sampler: attribute("penumbra:sampler")?,
        integrator: attribute("penumbra:integrator")?,
        resolution,
        samples,
    };

    let (position, size) = (layer.attributes.layer_position, layer.size);
    let rect = (|| {
        let (x0, y0) = (u32::try_from(position.0).ok()?, u32::try_from(position.1).ok()?);
        let (x1, y1) = (x0.checked_add(u32::try_from(size.0).ok()?)?, y0.checked_add(u32::try_from(size.1).ok()?)?);
        (x1 <= resolution.0 && y1 <= resolution.1).then_some(PixelRect { x0, y0, x1, y1 })
    })()
    .ok_or_else(|| {
        fail(format!(
            "its data window ({}, {}) + {}×{} does not lie in the {}×{} image",
            position.0, position.1, size.0, size.1, resolution.0, resolution.1
        ))
    })?;
    let pixel_count = rect.area() as usize;
    let words: Vec<[u64; PIXEL_WORDS]> =
        read_u32_channels(layer, &statistics_channel_names(), pixel_count, COUNT_HALVES).map_err(fail)?;
    let splats: Vec<[u64; SPLAT_WORDS]> = match layer.attributes.other.contains_key(&exr_text(FILTERED_ATTRIBUTE)) {
        true => read_u32_channels(layer, &splat_channel_names(), pixel_count, 0).map_err(fail)?,
        false => Vec::new(),
    };
    let mut rgb: [Vec<f32>; 3] = Default::default();
    for (values, name) in rgb.iter_mut().zip(["R", "G", "B"]) {
        let found = layer.channel_data.list.iter().find(|c| c.name.eq(name));
        *values = match found.map(|c| &c.sample_data) {
            Some(FlatSamples::F32(values)) if values.len() == pixel_count => values.clone(),
            _ => return Err(fail(format!("channel {name} is missing or not {pixel_count} f32 values"))),
        };
    }
    for (name, sums) in statistics_checksums(&words, &splats, &rgb, rect.width() as usize) {
        let stored = checksums(&name)?;
        if stored.len() != sums.len() {
            return Err(damaged(format!("the header attribute {CHECKSUM_PREFIX}{name}")));
        }
        if let Some(block) = (0..sums.len()).find(|&b| stored[b] != sums[b]) {
            let rows = rect.y0 as usize + block * CHECKSUM_ROWS;
            let last = (rows + CHECKSUM_ROWS).min(rect.y1 as usize) - 1;
            return Err(damaged(format!("channel {name} block {block} (rows {rows}–{last})")));
        }
    }
    let mut film = Film::part(rect, info.samples.start()).with_variance();
    film.rejected_samples = number("penumbra:rejected_samples")?;
    for ((pixel, squares), w) in film.pixels.iter_mut().zip(film.squares.iter_mut()).zip(&words) {
        (*pixel, *squares) = pixel_from_words(w);
    }
    if !splats.is_empty() {
        film.splats = splats.iter().map(SplatSums::from_words).collect();
    }
    Ok((film, info))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rgb;

    #[test]
    fn sample_sets() {
        let set = SampleSet::parse("32..48, 0..16").unwrap();
        assert_eq!(set.to_string(), "0..16,32..48");
        assert_eq!((set.len(), set.start(), set.end()), (32, 0, 48));
        assert_eq!(set.union(&SampleSet::range(16, 32)), SampleSet::range(0, 48));
        assert_eq!(SampleSet::range(0, 64).difference(&set).to_string(), "16..32,48..64");
        assert_eq!(set.intersection(&SampleSet::range(10, 40)).to_string(), "10..16,32..40");
        assert!(set.intersection(&SampleSet::range(16, 32)).is_empty());
        for bad in ["", "5", "4..4", "9..2", "a..3", "0..8,4..12", "-1..3"] {
            assert!(SampleSet::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(SampleSet::default().to_string(), "none");
    }

    /// A path-traced part of `resolution` holding `samples`.
    fn info(resolution: (u32, u32), samples: SampleSet) -> PartInfo {
        let (sampler, integrator) = ("independent".into(), "path".into());
        PartInfo { scene_hash: 5, scene: "a.xml".into(), seed: 0, sampler, integrator, resolution, samples }
    }

    #[test]
    fn parts_round_trip_exactly() {
        let rect = PixelRect { x0: 3, y0: 2, x1: 8, y1: 5 };
        let mut film = Film::part(rect, 16).with_variance();
        for (i, (p, q)) in film.pixels.iter_mut().zip(film.squares.iter_mut()).enumerate() {
            for k in 0..=i {
                p.add(Rgb::new(k as f32 * 0.3, 1e30, -2.5e-40));
                q.add_repeated(Rgb::new(k as f32 * 0.3, 1e30, -2.5e-40), 1);
            }
        }
        film.rejected_samples = 3;
        let info = PartInfo {
            scene_hash: 0xfeed_beef_0123_4567,
            scene: "/tmp/日本/scene.xml".into(),
            seed: 7,
            sampler: "ldsampler".into(),
            ..info((10, 6), SampleSet::range(16, 64))
        };
        let path = std::env::temp_dir().join(format!("penumbra-part-{}.exr", std::process::id()));
        write_part(&path, &film, &info).unwrap();
        // Sum words that are 0 everywhere are left out; sign words of negative sums are not.
        let bytes = std::fs::read(&path).unwrap();
        let has = |name: &[u8]| bytes.windows(name.len()).any(|w| w == name);
        assert!(!has(b"penumbra.sum.R.09") && has(b"penumbra.sum.B.09") && has(b"penumbra.count.01"));
        let (back, back_info) = read_part(&path).unwrap();
        assert_eq!((&back.pixels, &back.squares), (&film.pixels, &film.squares));
        assert_eq!((back.rect(), back.first_sample, back.rejected_samples), (rect, 16, 3));
        assert_eq!(back_info, PartInfo { scene: "/tmp/??/scene.xml".into(), ..info });
        // Any EXR reader sees the mean as RGB.
        assert_eq!(super::super::read_exr(&path).unwrap(), film.image());
        // A plain image is not a part.
        super::super::write_exr(&path, &film.image(), &[]).unwrap();
        assert!(read_part(&path).unwrap_err().message.contains("not a penumbra part"));
        std::fs::remove_file(&path).ok();
    }

    /// Rewrites the part at `path` with `change` applied to its layer.
    fn rewrite(path: &Path, change: impl FnOnce(&mut Layer<AnyChannels<FlatSamples>>)) {
        let mut image = read_layer(path).unwrap();
        change(&mut image.layer_data);
        image.write().to_file(path).unwrap();
    }

    /// A changed value is refused naming its statistic and block, a changed
    /// header attribute or data window as a damaged header; parts of
    /// version 1 (no checksums) are refused.
    #[test]
    fn damaged_parts_are_refused_saying_what_is_damaged() {
        let rect = PixelRect { x0: 1, y0: 2, x1: 4, y1: 40 };
        let mut film = Film::part(rect, 0);
        for (i, p) in film.pixels.iter_mut().enumerate() {
            p.add(Rgb::new(i as f32, 0.5, 2.0));
        }
        let info = info((8, 48), SampleSet::range(0, 1));
        let path = std::env::temp_dir().join(format!("penumbra-damaged-{}.exr", std::process::id()));
        let error = |change: &dyn Fn(&mut Layer<AnyChannels<FlatSamples>>)| {
            write_part(&path, &film, &info).unwrap();
            assert!(read_part(&path).is_ok());
            rewrite(&path, change);
            read_part(&path).unwrap_err().to_string()
        };
        let set_u32 = |name: &'static str, index: usize, value: u32| {
            move |layer: &mut Layer<AnyChannels<FlatSamples>>| {
                let channel = layer.channel_data.list.iter_mut().find(|c| c.name.eq(name)).unwrap();
                match &mut channel.sample_data {
                    FlatSamples::U32(values) => values[index] = value,
                    FlatSamples::F32(values) => values[index] = f32::from_bits(value),
                    _ => unreachable!(),
                }
            }
        };
        // Pixel 3·17 is in row 2 + 17 = 19, the second block (rows 18–33).
        let message = error(&set_u32("penumbra.sum.R.04", 3 * 17, 7));
        assert!(
            message.contains("channel S1.R block 1 (rows 18–33) fails its checksum: the file is damaged"),
            "{message}"
        );
        assert!(message.starts_with(&path.display().to_string()), "{message}");
        let message = error(&set_u32("penumbra.count.00", 3 * 37, 2));
        assert!(message.contains("channel count block 2 (rows 34–39)"), "{message}");
        let message = error(&set_u32("G", 0, 0));
        assert!(message.contains("channel G block 0 (rows 2–17)"), "{message}");
        // A left-out (zero) sum channel that appears is a change too.
        let message = error(&|layer: &mut Layer<AnyChannels<FlatSamples>>| {
            let ones = FlatSamples::U32(vec![1; rect.area() as usize]);
            let mut list = layer.channel_data.list.to_vec();
            list.push(AnyChannel::new(exr_text("penumbra.sumsq.B.19"), ones));
            layer.channel_data = AnyChannels::sort(list.into());
        });
        assert!(message.contains("channel S2.B block 0"), "{message}");
        let text = |key: &str, value: &str| {
            let (key, value) = (exr_text(key), AttributeValue::Text(exr_text(value)));
            move |layer: &mut Layer<AnyChannels<FlatSamples>>| {
                layer.attributes.other.insert(key.clone(), value.clone());
            }
        };
        for change in [text("penumbra:scene", "b.xml"), text("penumbra:samples", "0..2"), text("penumbra:seed", "1")] {
            assert!(error(&change).contains("its header fails its checksum: the file is damaged"));
        }
        let moved = error(&|layer: &mut Layer<AnyChannels<FlatSamples>>| layer.attributes.layer_position.0 = 0);
        assert!(moved.contains("its header fails its checksum"), "{moved}");
        let message = error(&text("penumbra:checksum.S1.R", "0"));
        assert!(message.contains("penumbra:checksum.S1.R fails its checksum"), "{message}");
        let message = error(&text("penumbra:part", "1"));
        assert!(message.contains("part format version 1 has no checksums"), "{message}");
        std::fs::remove_file(&path).ok();
    }
}
