//! The exact state of a film on disk, for checkpoints and `--resume`: every
//! pixel's sample count, mean and M2 in full f64 precision, so a resumed
//! render equals the uninterrupted one bit for bit.
//!
//! Format (little endian): magic `PNBRSTAT`, version u32 = 1, width u32,
//! height u32, seed u64, scene key u64 (a hash of the scene text and
//! overrides, so a state cannot resume a different scene), rejected samples
//! u64, then per pixel (row-major) count u64, mean 3×f64, M2 3×f64.

use std::io::{Read, Write};
use std::path::Path;

use crate::diagnostic::{Diagnostic, Result};

use super::{Film, PixelStats};

const MAGIC: &[u8; 8] = b"PNBRSTAT";
const VERSION: u32 = 1;
const PIXEL_BYTES: usize = 8 + 6 * 8;
const HEADER_BYTES: usize = 8 + 4 + 4 + 4 + 8 + 8 + 8;

/// Identifies what a state belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateKey {
    /// Sampler seed.
    pub seed: u64,
    /// Hash of the scene description.
    pub scene: u64,
}

/// Writes the film's exact state to `path` (temporary file, then rename).
pub fn write_state(path: &Path, film: &Film, key: StateKey) -> Result<()> {
    let mut bytes = Vec::with_capacity(HEADER_BYTES + film.pixels.len() * PIXEL_BYTES);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&film.width.to_le_bytes());
    bytes.extend_from_slice(&film.height.to_le_bytes());
    bytes.extend_from_slice(&key.seed.to_le_bytes());
    bytes.extend_from_slice(&key.scene.to_le_bytes());
    bytes.extend_from_slice(&film.rejected_samples.to_le_bytes());
    for p in &film.pixels {
        bytes.extend_from_slice(&p.count.to_le_bytes());
        for v in p.mean.iter().chain(p.m2.iter()) {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    let temporary = path.with_extension(format!("partial-{}", std::process::id()));
    let result = std::fs::File::create(&temporary).and_then(|mut f| f.write_all(&bytes).and_then(|_| f.sync_all()));
    if let Err(e) = result.and_then(|_| std::fs::rename(&temporary, path)) {
        let _ = std::fs::remove_file(&temporary);
        return Err(Diagnostic::new(format!("cannot write {}: {e}", path.display())));
    }
    Ok(())
}

/// Reads a state written by [`write_state`], checking it belongs to `key`.
pub fn read_state(path: &Path, key: StateKey) -> Result<Film> {
    let fail = |m: String| Diagnostic::new(format!("{}: {m}", path.display()));
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(|e| fail(format!("cannot read the render state: {e}")))?;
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
    let (seed, scene) = (u64_at(20), u64_at(28));
    if seed != key.seed {
        return Err(fail(format!("the state was rendered with seed {seed}, not {}", key.seed)));
    }
    if scene != key.scene {
        return Err(fail("the state belongs to a different scene or different -D parameters".into()));
    }
    let pixels = width as usize * height as usize;
    if bytes.len() != HEADER_BYTES + pixels * PIXEL_BYTES {
        return Err(fail(format!(
            "truncated or corrupt render state: {} bytes for {width}×{height} pixels",
            bytes.len()
        )));
    }
    let f64_at = |o: usize| f64::from_bits(u64_at(o));
    let mut film = Film::new(width, height);
    film.rejected_samples = u64_at(36);
    for (i, p) in film.pixels.iter_mut().enumerate() {
        let o = HEADER_BYTES + i * PIXEL_BYTES;
        *p = PixelStats {
            count: u64_at(o),
            mean: [f64_at(o + 8), f64_at(o + 16), f64_at(o + 24)],
            m2: [f64_at(o + 32), f64_at(o + 40), f64_at(o + 48)],
        };
    }
    Ok(film)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rgb;

    #[test]
    fn state_round_trips_exactly_and_checks_its_key() {
        let mut film = Film::new(3, 2);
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
        assert_eq!(back.rejected_samples, 7);
        assert!(read_state(&path, StateKey { seed: 6, scene: 99 }).unwrap_err().message.contains("seed"));
        assert!(read_state(&path, StateKey { seed: 5, scene: 1 }).unwrap_err().message.contains("different scene"));
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        assert!(read_state(&path, key).unwrap_err().message.contains("truncated"));
        std::fs::remove_file(&path).ok();
    }
}
