//! The exact state of a film on disk, for checkpoints and `--resume`: every
//! pixel's sample count and exact sums (see [`super::exact`]), so a resumed
//! render equals the uninterrupted one bit for bit.
//!
//! Format (little endian): magic `PNBRSTAT`, version u32 = 5, width u32,
//! height u32, origin x u32, origin y u32, first sample u64, seed u64, scene
//! key u64 (a content hash of the scene, its includes and assets and the
//! `-D` values, so a state cannot resume a different scene), rejected
//! samples u64, contents u32 (bit 0: the film keeps sums of squares, see
//! [`Film::with_variance`]; bit 1: counts only, no S₁, a filtered film
//! without sums of squares, see [`Film::filtered`]; other bits 0), the sampler's and the
//! integrator's names (each a u8 length and that many bytes), then the
//! header's CRC-32 (u32, of every byte before it); then per pixel
//! (row-major) count u64, unless counts only S₁ 3×5 u64 limbs (320-bit two's complement, unit
//! 2⁻¹⁴⁹) and, with sums of squares, S₂ 3×10 u64 limbs; for a film with a
//! reconstruction filter other than `box` then, per pixel, its filtered sums
//! W 5 u64 limbs and A 3×5 limbs ([`super::SplatSums`]); last the pixel
//! data's CRC-32 (u32, of every byte after the header's). A state whose
//! checksums fail is refused as damaged; states of version 4 (no bit 1:
//! filtered films kept S₁ too) are read (their filtered films' S₁ dropped
//! unless they have S₂); states of version 2 (before checksums) and 3 (S₂
//! always, no contents field) are refused: rendering again is always possible.

use std::io::Write;
use std::path::Path;

use crate::diagnostic::{Diagnostic, Result};
use crate::io::atomic::write_file;

use super::exact::{WideInt, SQUARE_SUM_LIMBS, SUM_LIMBS};
use super::splat::SPLAT_WORDS;
use super::{Film, PixelRect, PixelStats, SplatSums, SquareSums};

const MAGIC: &[u8; 8] = b"PNBRSTAT";
const VERSION: u32 = 5;
/// The last version whose filtered films without S₂ kept S₁ (read still).
const FILTERED_SUMS_VERSION: u32 = 4;
/// The last version without checksums.
const UNCHECKED_VERSION: u32 = 2;
/// The last version with S₂ always and no contents field.
const ALWAYS_SQUARES_VERSION: u32 = 3;
/// The contents bit of a film with sums of squares.
const HAS_SQUARES: u32 = 1;
/// The contents bit of a film whose pixels are counts only (no S₁).
const COUNTS_ONLY: u32 = 2;
/// 64-bit words per pixel: the count, then S₁ and S₂ of three channels.
pub(crate) const PIXEL_WORDS: usize = 1 + 3 * (SUM_LIMBS + SQUARE_SUM_LIMBS);
/// 64-bit words per pixel without S₂: the count and S₁.
const SUM_WORDS: usize = 1 + 3 * SUM_LIMBS;
const SPLAT_BYTES: usize = 8 * SPLAT_WORDS;
/// Bytes of the header's fixed fields (the names and the checksum follow).
const FIXED_HEADER_BYTES: usize = 8 + 4 + 4 + 4 + 4 + 4 + 8 + 8 + 8 + 8 + 4;
/// Bytes of a checksum.
const CHECKSUM_BYTES: usize = 4;

/// A pixel's statistics as 64-bit words: count, S₁ limbs, S₂ limbs (the
/// order of the state file and of the part EXR's channels; S₂ is 0 without
/// sums of squares).
pub(crate) fn pixel_words(p: &PixelStats, squares: Option<&SquareSums>) -> [u64; PIXEL_WORDS] {
    let mut words = [0u64; PIXEL_WORDS];
    words[0] = p.count;
    let limbs = (0..3).flat_map(|c| p.sum.wide(c).0).chain(squares.iter().flat_map(|s| s.0.iter().flat_map(|w| w.0)));
    for (w, limb) in words[1..].iter_mut().zip(limbs) {
        *w = limb;
    }
    words
}

/// The inverse of [`pixel_words`]: the statistics and the sums of squares.
pub(crate) fn pixel_from_words(words: &[u64; PIXEL_WORDS]) -> (PixelStats, SquareSums) {
    let mut p = PixelStats { count: words[0], ..Default::default() };
    let mut q = SquareSums::default();
    let (sums, squares) = words[1..].split_at(3 * SUM_LIMBS);
    for c in 0..3 {
        let mut sum = WideInt::default();
        sum.0.copy_from_slice(&sums[c * SUM_LIMBS..(c + 1) * SUM_LIMBS]);
        p.sum.set_wide(c, &sum);
        q.0[c].0.copy_from_slice(&squares[c * SQUARE_SUM_LIMBS..(c + 1) * SQUARE_SUM_LIMBS]);
    }
    (p, q)
}

/// 64-bit words per pixel of a state: with or without S₂, or the count alone.
fn state_pixel_words(has_squares: bool, counts_only: bool) -> usize {
    match (has_squares, counts_only) {
        (true, _) => PIXEL_WORDS,
        (false, false) => SUM_WORDS,
        (false, true) => 1,
    }
}

/// Identifies what a state belongs to: a state resumes only a render with
/// the same key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateKey {
    /// Sampler seed.
    pub seed: u64,
    /// Content hash of the scene (see `render::session::scene_key`).
    pub scene: u64,
    /// Sampler name (`independent`, `ldsampler`).
    pub sampler: &'static str,
    /// Integrator name.
    pub integrator: &'static str,
}

/// Appends `name` as a u8 length and its bytes (names longer than 255
/// bytes are cut: plugin names are short).
fn push_name(bytes: &mut Vec<u8>, name: &str) {
    let name = &name.as_bytes()[..name.len().min(u8::MAX as usize)];
    bytes.push(name.len() as u8);
    bytes.extend_from_slice(name);
}

/// Writes the film's exact state to `path` (atomically, see [`crate::io::atomic`]).
pub fn write_state(path: &Path, film: &Film, key: StateKey) -> Result<()> {
    let has_squares = !film.squares.is_empty();
    let counts_only = film.counts_in_splats();
    let pixel_words_used = state_pixel_words(has_squares, counts_only);
    let per_pixel = 8 * pixel_words_used + if film.is_filtered() { SPLAT_BYTES } else { 0 };
    let mut bytes = Vec::with_capacity(FIXED_HEADER_BYTES + 64 + film.pixel_count() * per_pixel);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&film.width.to_le_bytes());
    bytes.extend_from_slice(&film.height.to_le_bytes());
    bytes.extend_from_slice(&film.origin[0].to_le_bytes());
    bytes.extend_from_slice(&film.origin[1].to_le_bytes());
    bytes.extend_from_slice(&film.first_sample.to_le_bytes());
    bytes.extend_from_slice(&key.seed.to_le_bytes());
    bytes.extend_from_slice(&key.scene.to_le_bytes());
    bytes.extend_from_slice(&film.rejected_samples.to_le_bytes());
    let contents = if has_squares { HAS_SQUARES } else { 0 } | if counts_only { COUNTS_ONLY } else { 0 };
    bytes.extend_from_slice(&contents.to_le_bytes());
    push_name(&mut bytes, key.sampler);
    push_name(&mut bytes, key.integrator);
    bytes.extend_from_slice(&crc32fast::hash(&bytes).to_le_bytes());
    let header_bytes = bytes.len();
    for i in 0..film.pixel_count() {
        for w in &pixel_words(&film.pixel_stats(i), film.squares.get(i))[..pixel_words_used] {
            bytes.extend_from_slice(&w.to_le_bytes());
        }
    }
    for s in &film.splats {
        for w in s.words() {
            bytes.extend_from_slice(&w.to_le_bytes());
        }
    }
    let data_checksum = crc32fast::hash(&bytes[header_bytes..]);
    bytes.extend_from_slice(&data_checksum.to_le_bytes());
    write_file(path, |w| w.write_all(&bytes))
}

/// Reads a state written by [`write_state`], checking that it is intact
/// (its checksums) and belongs to `key`; every error names the file and
/// what is wrong.
pub fn read_state(path: &Path, key: StateKey) -> Result<Film> {
    let fail = |m: String| Diagnostic::new(format!("{}: {m}", path.display()));
    let damaged = |what: &str| fail(format!("{what} fails its checksum: the render state is damaged (render again)"));
    let bytes =
        crate::io::limits::read_input(path, None).map_err(|e| fail(format!("cannot read the render state: {e}")))?;
    if bytes.len() < FIXED_HEADER_BYTES || &bytes[..8] != MAGIC {
        return Err(fail("not a penumbra render state (write one with --checkpoint)".into()));
    }
    let u32_at = |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let u64_at = |o: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[o..o + 8]);
        u64::from_le_bytes(b)
    };
    let version = u32_at(8);
    match version {
        VERSION | FILTERED_SUMS_VERSION => {}
        UNCHECKED_VERSION => {
            return Err(fail(format!(
                "render state version {UNCHECKED_VERSION} has no checksums (an older penumbra wrote it), so it \
                 cannot be proved intact: render again"
            )))
        }
        ALWAYS_SQUARES_VERSION => {
            return Err(fail(format!(
                "render state version {ALWAYS_SQUARES_VERSION} was written by an older penumbra (this one writes \
                 version {VERSION}, which keeps sums of squares only when the render needs them): render again"
            )))
        }
        version => return Err(fail(format!("render state version {version} is not supported (expected {VERSION})"))),
    }
    // The two names, then the header's checksum.
    let name_at = |o: usize| -> Option<(&[u8], usize)> {
        let len = *bytes.get(o)? as usize;
        Some((bytes.get(o + 1..o + 1 + len)?, o + 1 + len))
    };
    let header = name_at(FIXED_HEADER_BYTES)
        .and_then(|(sampler, o)| name_at(o).map(|(integrator, o)| (sampler, integrator, o)))
        .filter(|&(_, _, o)| o + CHECKSUM_BYTES <= bytes.len());
    let Some((sampler, integrator, header_bytes)) = header else {
        return Err(fail(format!("truncated or corrupt render state: {} bytes", bytes.len())));
    };
    if crc32fast::hash(&bytes[..header_bytes]) != u32_at(header_bytes) {
        return Err(damaged("its header"));
    }
    let data_start = header_bytes + CHECKSUM_BYTES;
    let (width, height) = (u32_at(12), u32_at(16));
    let (origin, first_sample) = ([u32_at(20), u32_at(24)], u64_at(28));
    let (seed, scene) = (u64_at(36), u64_at(44));
    let (sampler, integrator) = (String::from_utf8_lossy(sampler), String::from_utf8_lossy(integrator));
    if seed != key.seed {
        return Err(fail(format!("the state was rendered with seed {seed}, not {}", key.seed)));
    }
    if scene != key.scene {
        return Err(fail(
            "the state belongs to a different scene or different -D parameters (the scene file, its includes, \
             meshes or textures changed)"
                .into(),
        ));
    }
    if sampler != key.sampler {
        return Err(fail(format!(
            "the state was rendered with sampler {sampler}, not {} (give --sampler {sampler})",
            key.sampler
        )));
    }
    if integrator != key.integrator {
        return Err(fail(format!(
            "the state was rendered with integrator {integrator}, not {} (give --integrator {integrator})",
            key.integrator
        )));
    }
    let contents = u32_at(60);
    let known = if version == VERSION { HAS_SQUARES | COUNTS_ONLY } else { HAS_SQUARES };
    if contents & !known != 0 || contents == HAS_SQUARES | COUNTS_ONLY {
        return Err(fail(format!("corrupt render state: unknown contents {contents:#x}")));
    }
    let counts_only = contents & COUNTS_ONLY != 0;
    let words_per_pixel = state_pixel_words(contents & HAS_SQUARES != 0, counts_only);
    let pixel_bytes = 8 * words_per_pixel;
    let pixels = width as usize * height as usize;
    let box_bytes = (data_start + CHECKSUM_BYTES) as u128 + pixels as u128 * pixel_bytes as u128;
    let filtered = bytes.len() as u128 == box_bytes + pixels as u128 * SPLAT_BYTES as u128 && pixels > 0;
    if (bytes.len() as u128 != box_bytes || counts_only) && !filtered {
        return Err(fail(format!(
            "truncated or corrupt render state: {} bytes for {width}×{height} pixels",
            bytes.len()
        )));
    }
    let data_end = bytes.len() - CHECKSUM_BYTES;
    if crc32fast::hash(&bytes[data_start..data_end]) != u32_at(data_end) {
        return Err(damaged("its pixel data"));
    }
    let (Some(x1), Some(y1)) = (origin[0].checked_add(width), origin[1].checked_add(height)) else {
        return Err(fail(format!("corrupt render state: origin {origin:?} and size {width}×{height}")));
    };
    let rect = PixelRect { x0: origin[0], y0: origin[1], x1, y1 };
    let mut film = Film::part(rect, first_sample);
    if contents & HAS_SQUARES != 0 {
        film = film.with_variance();
    }
    film.rejected_samples = u64_at(52);
    for (i, p) in film.pixels.iter_mut().enumerate() {
        let o = data_start + i * pixel_bytes;
        let mut words = [0u64; PIXEL_WORDS];
        for (k, w) in words[..words_per_pixel].iter_mut().enumerate() {
            *w = u64_at(o + 8 * k);
        }
        let (stats, squares) = pixel_from_words(&words);
        *p = stats;
        if let Some(q) = film.squares.get_mut(i) {
            *q = squares;
        }
    }
    if filtered {
        let start = data_start + pixels * pixel_bytes;
        film.splats = (0..pixels)
            .map(|i| {
                let mut words = [0u64; SPLAT_WORDS];
                for (k, w) in words.iter_mut().enumerate() {
                    *w = u64_at(start + i * SPLAT_BYTES + 8 * k);
                }
                SplatSums::from_words(&words)
            })
            .collect();
        film.keep_counts_only();
    }
    Ok(film)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rgb;

    #[test]
    fn state_round_trips_exactly_and_checks_its_key() {
        let mut film = Film::part(PixelRect { x0: 4, y0: 1, x1: 7, y1: 3 }, 96);
        for (i, p) in film.pixels.iter_mut().enumerate() {
            for k in 0..=i {
                p.add(Rgb::new(k as f32 * 0.3, 1e30, -2.5));
            }
        }
        film.rejected_samples = 7;
        let key = StateKey { seed: 5, scene: 99, sampler: "independent", integrator: "path" };
        let path = std::env::temp_dir().join(format!("penumbra-state-{}.state", std::process::id()));
        write_state(&path, &film, key).unwrap();
        let back = read_state(&path, key).unwrap();
        assert_eq!(back.pixels, film.pixels);
        assert_eq!((back.rect(), back.first_sample), (film.rect(), 96));
        assert_eq!(back.rejected_samples, 7);
        let refused = |other: StateKey| read_state(&path, other).unwrap_err().message;
        assert!(refused(StateKey { seed: 6, ..key }).contains("seed 5, not 6"));
        assert!(refused(StateKey { scene: 1, ..key }).contains("different scene"));
        assert!(refused(StateKey { sampler: "ldsampler", ..key }).contains("sampler independent, not ldsampler"));
        assert!(refused(StateKey { integrator: "direct", ..key }).contains("integrator path, not direct"));
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        assert!(read_state(&path, key).unwrap_err().message.contains("truncated"));
        std::fs::remove_file(&path).ok();
    }

    /// A film with sums of squares keeps them through a state (and the
    /// variance with them); one without writes a state of S₁ alone, a
    /// third of the size.
    #[test]
    fn sums_of_squares_are_kept_when_the_film_has_them() {
        let rect = PixelRect { x0: 0, y0: 0, x1: 4, y1: 3 };
        let key = StateKey { seed: 2, scene: 3, sampler: "independent", integrator: "path" };
        let mut sizes = Vec::new();
        for film in [Film::part(rect, 0), Film::part(rect, 0).with_variance()] {
            let mut film = film;
            for i in 0..film.pixels.len() {
                for k in 0..3 {
                    let value = Rgb::new(i as f32 + k as f32 * 0.25, 1e-40, -7.0);
                    film.pixels[i].add(value);
                    if let Some(q) = film.squares.get_mut(i) {
                        q.add_repeated(value, 1);
                    }
                }
            }
            let path = std::env::temp_dir().join(format!("penumbra-squares-{}.state", std::process::id()));
            write_state(&path, &film, key).unwrap();
            sizes.push(std::fs::metadata(&path).unwrap().len());
            let back = read_state(&path, key).unwrap();
            assert_eq!(
                (&back.pixels, &back.squares, back.has_variance()),
                (&film.pixels, &film.squares, film.has_variance())
            );
            assert_eq!(back.variance_image(), film.variance_image());
            // Samples 0, 0.25, 0.5 of pixel 0: s² = 0.0625 exactly (0 without sums of squares).
            let expected = if film.has_variance() { 0.0625 } else { 0.0 };
            assert_eq!(back.variance_image().pixels[0].x, expected);
            std::fs::remove_file(&path).ok();
        }
        assert!(sizes[1] > 2 * sizes[0], "{sizes:?}");
    }

    #[test]
    fn filtered_states_round_trip_exactly() {
        let rect = PixelRect { x0: 0, y0: 0, x1: 3, y1: 2 };
        let rfilter = crate::film::ReconstructionFilter::default();
        let key = StateKey { seed: 1, scene: 2, sampler: "ldsampler", integrator: "direct" };
        let path = std::env::temp_dir().join(format!("penumbra-filtered-{}.state", std::process::id()));
        let mut sizes = Vec::new();
        // Without sums of squares (counts in the splats) and with them (PixelStats).
        for film in [Film::filtered(rect, 0, rfilter), Film::filtered(rect, 0, rfilter).with_variance()] {
            let mut film = film;
            for i in 0..film.pixel_count() {
                let mut p = film.pixel_stats(i);
                p.add(Rgb::splat(i as f32));
                if let Some(q) = film.squares.get_mut(i) {
                    q.add_repeated(Rgb::splat(i as f32), 1);
                }
                film.set_pixel_stats(i, p);
                film.splats[i].add(Rgb::new(0.5, i as f32, -1e-30), 0.25 * i as f32 - 0.1);
            }
            write_state(&path, &film, key).unwrap();
            sizes.push(std::fs::metadata(&path).unwrap().len());
            let back = read_state(&path, key).unwrap();
            assert_eq!((&back.pixels, &back.splats, &back.squares), (&film.pixels, &film.splats, &film.squares));
            assert_eq!(back.counts().collect::<Vec<_>>(), vec![1; 6]);
            let bytes = std::fs::read(&path).unwrap();
            std::fs::write(&path, &bytes[..bytes.len() - 8]).unwrap();
            assert!(read_state(&path, key).unwrap_err().message.contains("truncated"));
        }
        // Counts only: 8 bytes per pixel beside the splats' 160.
        let header = sizes[0] - 6 * (8 + SPLAT_BYTES as u64);
        assert_eq!(sizes[1], header + 6 * (8 * PIXEL_WORDS + SPLAT_BYTES) as u64);
        std::fs::remove_file(&path).ok();
    }

    /// A state of version 4 of a filtered film without sums of squares
    /// (S₁ beside the splats) is read into the 64-byte film: the counts
    /// kept, S₁ dropped, the same image; the version-5 contents bit is
    /// refused in a version-4 state.
    #[test]
    fn version_4_filtered_states_are_read() {
        let rect = PixelRect { x0: 2, y0: 0, x1: 5, y1: 2 };
        let mut film = Film::filtered(rect, 8, crate::film::ReconstructionFilter::default());
        film.pixels = vec![PixelStats::default(); 6];
        for (i, (p, s)) in film.pixels.iter_mut().zip(film.splats.iter_mut()).enumerate() {
            (0..=i).for_each(|k| p.add(Rgb::splat(k as f32)));
            s.add(Rgb::new(0.5, i as f32, 3.0), 0.5);
        }
        // The version-4 layout: count and S₁ per pixel, then the splats.
        let key = StateKey { seed: 1, scene: 2, sampler: "independent", integrator: "path" };
        let path = std::env::temp_dir().join(format!("penumbra-v4-{}.state", std::process::id()));
        write_state(&path, &film, key).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        assert_eq!(u32::from_le_bytes(bytes[60..64].try_into().unwrap()), 0);
        bytes[8..12].copy_from_slice(&4u32.to_le_bytes());
        let header_end = FIXED_HEADER_BYTES + 2 + "independent".len() + "path".len();
        let checksum = crc32fast::hash(&bytes[..header_end]);
        bytes[header_end..header_end + 4].copy_from_slice(&checksum.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let back = read_state(&path, key).unwrap();
        assert!(back.pixels.is_empty() && !back.has_variance());
        assert_eq!(back.counts().collect::<Vec<_>>(), (1..=6).collect::<Vec<u64>>());
        assert_eq!(back.image(), film.image());
        // Bit 1 (counts only) is not a version-4 contents.
        bytes[60..64].copy_from_slice(&COUNTS_ONLY.to_le_bytes());
        let checksum = crc32fast::hash(&bytes[..header_end]);
        bytes[header_end..header_end + 4].copy_from_slice(&checksum.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let message = read_state(&path, key).unwrap_err().to_string();
        assert!(message.starts_with(&path.display().to_string()) && message.contains("unknown contents 0x2"));
        std::fs::remove_file(&path).ok();
    }

    /// Every single-bit flip of a small state's header and data is refused
    /// as damaged (or, in the magic, version and sizes, as not a state of
    /// this format), naming the file.
    #[test]
    fn every_flipped_bit_is_refused() {
        let mut film = Film::part(PixelRect { x0: 0, y0: 0, x1: 2, y1: 1 }, 0);
        film.pixels[1].add(Rgb::new(0.25, 2.0, 1e-3));
        let key = StateKey { seed: 3, scene: 4, sampler: "independent", integrator: "path" };
        let path = std::env::temp_dir().join(format!("penumbra-flips-{}.state", std::process::id()));
        write_state(&path, &film, key).unwrap();
        let good = std::fs::read(&path).unwrap();
        assert_eq!(read_state(&path, key).unwrap().pixels, film.pixels);
        let header_end = FIXED_HEADER_BYTES + 2 + "independent".len() + "path".len();
        for bit in 0..8 * good.len() {
            let mut bytes = good.clone();
            bytes[bit / 8] ^= 1 << (bit % 8);
            std::fs::write(&path, &bytes).unwrap();
            let message = read_state(&path, key).unwrap_err().to_string();
            assert!(message.starts_with(&path.display().to_string()), "bit {bit}: {message}");
            let byte = bit / 8;
            if (FIXED_HEADER_BYTES..header_end).contains(&byte) || byte >= header_end + CHECKSUM_BYTES {
                assert!(
                    message.contains("fails its checksum") || message.contains("truncated"),
                    "bit {bit}: {message}"
                );
            }
            if byte >= header_end + CHECKSUM_BYTES {
                assert!(message.contains("pixel data fails its checksum"), "bit {bit}: {message}");
            }
        }
        // States of version 2 (no checksums) and 3 (S₂ always) are refused with a reason.
        let mut old = good.clone();
        old[8..12].copy_from_slice(&2u32.to_le_bytes());
        std::fs::write(&path, &old).unwrap();
        assert!(read_state(&path, key).unwrap_err().message.contains("has no checksums"));
        old[8..12].copy_from_slice(&3u32.to_le_bytes());
        std::fs::write(&path, &old).unwrap();
        let message = read_state(&path, key).unwrap_err().message;
        assert!(message.contains("render state version 3 was written by an older penumbra"), "{message}");
        std::fs::remove_file(&path).ok();
    }
}
