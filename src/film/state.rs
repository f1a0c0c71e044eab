//! The exact state of a film on disk, for checkpoints and `--resume`: every
//! pixel's sample count and exact sums (see [`super::exact`]), so a resumed
//! render equals the uninterrupted one bit for bit.
//!
//! Format (little endian): magic `PNBRSTAT`, version u32 = 2, width u32,
//! height u32, origin x u32, origin y u32, first sample u64, seed u64, scene
//! key u64 (a hash of the scene text and overrides, so a state cannot resume
//! a different scene), rejected samples u64, then per pixel (row-major) count
//! u64, S₁ 3×5 u64 limbs, S₂ 3×10 u64 limbs; for a film with a
//! reconstruction filter other than `box` then, per pixel, its filtered sums
//! W 5 u64 limbs and A 3×5 limbs ([`super::SplatSums`]).

use std::io::Write;
use std::path::Path;

use crate::diagnostic::{Diagnostic, Result};
use crate::io::atomic::write_file;

use super::exact::{SQUARE_SUM_LIMBS, SUM_LIMBS};
use super::splat::SPLAT_WORDS;
use super::{Film, PixelRect, PixelStats, SplatSums};

const MAGIC: &[u8; 8] = b"PNBRSTAT";
const VERSION: u32 = 2;
/// 64-bit words per pixel: the count, then S₁ and S₂ of three channels.
pub(crate) const PIXEL_WORDS: usize = 1 + 3 * (SUM_LIMBS + SQUARE_SUM_LIMBS);
const PIXEL_BYTES: usize = 8 * PIXEL_WORDS;
const SPLAT_BYTES: usize = 8 * SPLAT_WORDS;
const HEADER_BYTES: usize = 8 + 4 + 4 + 4 + 4 + 4 + 8 + 8 + 8 + 8;

/// A pixel's statistics as 64-bit words: count, S₁ limbs, S₂ limbs (the
/// order of the state file and of the part EXR's channels).
pub(crate) fn pixel_words(p: &PixelStats) -> [u64; PIXEL_WORDS] {
    let mut words = [0u64; PIXEL_WORDS];
    words[0] = p.count;
    let limbs = p.sum.iter().flat_map(|s| s.0).chain(p.square_sum.iter().flat_map(|s| s.0));
    for (w, limb) in words[1..].iter_mut().zip(limbs) {
        *w = limb;
    }
    words
}

/// The inverse of [`pixel_words`].
pub(crate) fn pixel_from_words(words: &[u64; PIXEL_WORDS]) -> PixelStats {
    let mut p = PixelStats { count: words[0], ..Default::default() };
    let (sums, squares) = words[1..].split_at(3 * SUM_LIMBS);
    for c in 0..3 {
        p.sum[c].0.copy_from_slice(&sums[c * SUM_LIMBS..(c + 1) * SUM_LIMBS]);
        p.square_sum[c].0.copy_from_slice(&squares[c * SQUARE_SUM_LIMBS..(c + 1) * SQUARE_SUM_LIMBS]);
    }
    p
}

/// Identifies what a state belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateKey {
    /// Sampler seed.
    pub seed: u64,
    /// Hash of the scene description.
    pub scene: u64,
}

/// Writes the film's exact state to `path` (atomically, see [`crate::io::atomic`]).
pub fn write_state(path: &Path, film: &Film, key: StateKey) -> Result<()> {
    let mut bytes = Vec::with_capacity(HEADER_BYTES + film.pixels.len() * PIXEL_BYTES);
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
    for p in &film.pixels {
        for w in pixel_words(p) {
            bytes.extend_from_slice(&w.to_le_bytes());
        }
    }
    for s in &film.splats {
        for w in s.words() {
            bytes.extend_from_slice(&w.to_le_bytes());
        }
    }
    write_file(path, |w| w.write_all(&bytes))
}

/// Reads a state written by [`write_state`], checking it belongs to `key`.
pub fn read_state(path: &Path, key: StateKey) -> Result<Film> {
    let fail = |m: String| Diagnostic::new(format!("{}: {m}", path.display()));
    let bytes =
        crate::io::limits::read_input(path, None).map_err(|e| fail(format!("cannot read the render state: {e}")))?;
    if bytes.len() < HEADER_BYTES || &bytes[..8] != MAGIC {
        return Err(fail("not a penumbra render state (write one with --checkpoint)".into()));
    }
    let u32_at = |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let u64_at = |o: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&bytes[o..o + 8]);
        u64::from_le_bytes(b)
    };
    if u32_at(8) != VERSION {
        return Err(fail(format!("render state version {} is not supported (expected {VERSION})", u32_at(8))));
    }
    let (width, height) = (u32_at(12), u32_at(16));
    let (origin, first_sample) = ([u32_at(20), u32_at(24)], u64_at(28));
    let (seed, scene) = (u64_at(36), u64_at(44));
    if seed != key.seed {
        return Err(fail(format!("the state was rendered with seed {seed}, not {}", key.seed)));
    }
    if scene != key.scene {
        return Err(fail("the state belongs to a different scene or different -D parameters".into()));
    }
    let pixels = width as usize * height as usize;
    let box_bytes = HEADER_BYTES as u128 + pixels as u128 * PIXEL_BYTES as u128;
    let filtered = bytes.len() as u128 == box_bytes + pixels as u128 * SPLAT_BYTES as u128 && pixels > 0;
    if bytes.len() as u128 != box_bytes && !filtered {
        return Err(fail(format!(
            "truncated or corrupt render state: {} bytes for {width}×{height} pixels",
            bytes.len()
        )));
    }
    let (Some(x1), Some(y1)) = (origin[0].checked_add(width), origin[1].checked_add(height)) else {
        return Err(fail(format!("corrupt render state: origin {origin:?} and size {width}×{height}")));
    };
    let rect = PixelRect { x0: origin[0], y0: origin[1], x1, y1 };
    let mut film = Film::part(rect, first_sample);
    film.rejected_samples = u64_at(52);
    for (i, p) in film.pixels.iter_mut().enumerate() {
        let o = HEADER_BYTES + i * PIXEL_BYTES;
        let mut words = [0u64; PIXEL_WORDS];
        for (k, w) in words.iter_mut().enumerate() {
            *w = u64_at(o + 8 * k);
        }
        *p = pixel_from_words(&words);
    }
    if filtered {
        let start = HEADER_BYTES + pixels * PIXEL_BYTES;
        film.splats = (0..pixels)
            .map(|i| {
                let mut words = [0u64; SPLAT_WORDS];
                for (k, w) in words.iter_mut().enumerate() {
                    *w = u64_at(start + i * SPLAT_BYTES + 8 * k);
                }
                SplatSums::from_words(&words)
            })
            .collect();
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
        let key = StateKey { seed: 5, scene: 99 };
        let path = std::env::temp_dir().join(format!("penumbra-state-{}.state", std::process::id()));
        write_state(&path, &film, key).unwrap();
        let back = read_state(&path, key).unwrap();
        assert_eq!(back.pixels, film.pixels);
        assert_eq!((back.rect(), back.first_sample), (film.rect(), 96));
        assert_eq!(back.rejected_samples, 7);
        assert!(read_state(&path, StateKey { seed: 6, scene: 99 }).unwrap_err().message.contains("seed"));
        assert!(read_state(&path, StateKey { seed: 5, scene: 1 }).unwrap_err().message.contains("different scene"));
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        assert!(read_state(&path, key).unwrap_err().message.contains("truncated"));
        std::fs::remove_file(&path).ok();
    }

    #[test]
    fn filtered_states_round_trip_exactly() {
        let rect = PixelRect { x0: 0, y0: 0, x1: 3, y1: 2 };
        let mut film = Film::filtered(rect, 0, crate::film::ReconstructionFilter::default());
        for (i, (p, s)) in film.pixels.iter_mut().zip(film.splats.iter_mut()).enumerate() {
            p.add(Rgb::splat(i as f32));
            s.add(Rgb::new(0.5, i as f32, -1e-30), 0.25 * i as f32 - 0.1);
        }
        let key = StateKey { seed: 1, scene: 2 };
        let path = std::env::temp_dir().join(format!("penumbra-filtered-{}.state", std::process::id()));
        write_state(&path, &film, key).unwrap();
        let back = read_state(&path, key).unwrap();
        assert_eq!((back.pixels, back.splats), (film.pixels, film.splats));
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 8]).unwrap();
        assert!(read_state(&path, key).unwrap_err().message.contains("truncated"));
        std::fs::remove_file(&path).ok();
    }
}
