//! Merging parts of a render (crops × sample ranges, rendered anywhere) into
//! one film.
//!
//! Each pixel's statistics are exact integer sums (see [`super::exact`]), so
//! the merge weights every part by its sample count simply by adding them:
//! for pixel statistics (n, S₁, S₂) of parts a and b,
//!
//! ```text
//! n = nₐ + nᵦ,   S₁ = S₁ₐ + S₁ᵦ,   S₂ = S₂ₐ + S₂ᵦ
//! mean = S₁/n = (nₐ·meanₐ + nᵦ·meanᵦ)/n
//! M₂ = (n·S₂ − S₁²)/n = M₂ₐ + M₂ᵦ + δ²·nₐ·nᵦ/n,   δ = meanᵦ − meanₐ
//! ```
//!
//! (Chan, Golub & LeVeque's parallel variance, here without rounding), and
//! the merged film equals the one-machine render bit for bit, whatever the
//! grouping and order of the parts.
//!
//! Before adding, the parts are checked: they must come from the same render
//! (scene hash, seed, sampler, integrator, resolution), and no two may hold
//! the same sample of the same pixel. Missing samples or pixels are
//! reported as [`Gap`]s, for the caller to refuse or accept.

use std::path::PathBuf;

use crate::diagnostic::{Diagnostic, Result};

use super::exact::MAX_SAMPLES_PER_PIXEL;
use super::{Film, PartInfo, PixelRect, SampleSet};

/// A part read from a file.
#[derive(Clone, Debug)]
pub struct LoadedPart {
    /// Where it was read from (for messages).
    pub path: PathBuf,
    /// Its pixels.
    pub film: Film,
    /// What it belongs to and holds.
    pub info: PartInfo,
}

/// Samples missing from a merged render.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Gap {
    /// No part holds these samples of these pixels.
    Missing {
        /// The pixels.
        pixels: PixelRect,
        /// The sample indices none of the parts holds.
        samples: SampleSet,
    },
    /// Pixels of a part hold fewer samples than it declares (its render was
    /// interrupted).
    Short {
        /// The part.
        part: PathBuf,
        /// How many of its pixels are short.
        pixels: u64,
        /// The fewest samples a pixel of it holds.
        fewest: u64,
        /// The samples it declares.
        declared: SampleSet,
    },
}

impl std::fmt::Display for Gap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Gap::Missing { pixels, samples } => {
                write!(f, "pixels {} lack samples {samples} ({} per pixel)", pixels.span(), samples.len())
            }
            Gap::Short { part, pixels, fewest, declared } => write!(
                f,
                "{}: {pixels} pixels hold fewer than the {} samples of its range {declared} (as few as {fewest}): \
                 its render was interrupted; continue it with --resume",
                part.display(),
                declared.len()
            ),
        }
    }
}

/// The result of [`merge_parts`].
#[derive(Clone, Debug)]
pub struct Merged {
    /// The merged pixels, over the bounding box of the parts' crops.
    pub film: Film,
    /// The parts' common info, with the union of their samples.
    pub info: PartInfo,
    /// What is missing from the whole image over the expected samples.
    pub gaps: Vec<Gap>,
}

/// Checks that `part` comes from the same render as `first`.
fn check_same_render(first: &LoadedPart, part: &LoadedPart) -> Result<()> {
    let (a, b) = (&first.info, &part.info);
    let fields = [
        (
            "resolution",
            format!("{}×{}", b.resolution.0, b.resolution.1),
            format!("{}×{}", a.resolution.0, a.resolution.1),
        ),
        ("integrator", b.integrator.clone(), a.integrator.clone()),
        ("sampler", b.sampler.clone(), a.sampler.clone()),
        ("seed", b.seed.to_string(), a.seed.to_string()),
    ];
    for (what, theirs, ours) in fields {
        if theirs != ours {
            return Err(Diagnostic::new(format!(
                "{}: rendered with {what} {theirs}, but {} with {what} {ours}: parts of different renders cannot be merged",
                part.path.display(),
                first.path.display()
            )));
        }
    }
    if a.scene_hash != b.scene_hash {
        return Err(Diagnostic::new(format!(
            "{}: rendered from a different scene than {} (scene hash {:016x} vs {:016x}: the scene file, its \
             includes, meshes, textures or -D values differ; scene paths {} and {}): parts of different renders cannot be merged",
            part.path.display(),
            first.path.display(),
            b.scene_hash,
            a.scene_hash,
            b.scene,
            a.scene
        )));
    }
    Ok(())
}

/// Refuses two parts that hold the same sample of the same pixel.
fn check_no_overlap(a: &LoadedPart, b: &LoadedPart) -> Result<()> {
    let Some(pixels) = a.film.rect().intersection(&b.film.rect()) else { return Ok(()) };
    let common = a.info.samples.intersection(&b.info.samples);
    if common.is_empty() {
        return Ok(());
    }
    Err(Diagnostic::new(format!(
        "{} and {} both hold samples {common} of pixels {}: merging them would count those samples twice",
        a.path.display(),
        b.path.display(),
        pixels.span()
    )))
}

/// The parts' pixels that hold fewer samples than their part declares.
fn short_pixels(part: &LoadedPart) -> Result<Option<Gap>> {
    let declared = part.info.samples.len();
    if let Some(p) = part.film.pixels.iter().find(|p| p.count > declared) {
        return Err(Diagnostic::new(format!(
            "{}: a pixel holds {} samples, more than the {declared} of its range {}: the part is corrupt",
            part.path.display(),
            p.count,
            part.info.samples
        )));
    }
    let short: Vec<u64> = part.film.pixels.iter().map(|p| p.count).filter(|&c| c < declared).collect();
    Ok((!short.is_empty()).then(|| Gap::Short {
        part: part.path.clone(),
        pixels: short.len() as u64,
        fewest: short.iter().copied().min().unwrap_or(0),
        declared: part.info.samples.clone(),
    }))
}

/// The samples of `expected` that no part holds, per rectangle of the
/// image: the image is cut along every crop edge into cells that each part
/// covers wholly or not at all, and neighbouring cells that lack the same
/// samples are joined.
fn missing_samples(parts: &[LoadedPart], image: PixelRect, expected: &SampleSet) -> Vec<Gap> {
    let cuts = |edges: &mut Vec<u32>| {
        edges.sort_unstable();
        edges.dedup();
    };
    let mut xs: Vec<u32> = vec![image.x0, image.x1];
    let mut ys: Vec<u32> = vec![image.y0, image.y1];
    for part in parts {
        let r = part.film.rect();
        xs.extend([r.x0, r.x1]);
        ys.extend([r.y0, r.y1]);
    }
    cuts(&mut xs);
    cuts(&mut ys);
    let mut gaps: Vec<(PixelRect, SampleSet)> = Vec::new();
    for y in ys.windows(2) {
        for x in xs.windows(2) {
            let cell = PixelRect { x0: x[0], y0: y[0], x1: x[1], y1: y[1] };
            let held = parts
                .iter()
                .filter(|p| p.film.rect().intersection(&cell) == Some(cell))
                .fold(SampleSet::default(), |held, p| held.union(&p.info.samples));
            let missing = expected.difference(&held);
            if missing.is_empty() {
                continue;
            }
            // Join with the cell to the left (same row) or a gap just above with the same columns.
            let joinable = gaps.iter_mut().rev().find(|(r, m)| {
                *m == missing
                    && ((r.y0 == cell.y0 && r.y1 == cell.y1 && r.x1 == cell.x0)
                        || (r.x0 == cell.x0 && r.x1 == cell.x1 && r.y1 == cell.y0))
            });
            match joinable {
                Some((r, _)) => *r = r.union_bounds(&cell),
                None => gaps.push((cell, missing)),
            }
        }
    }
    gaps.into_iter().map(|(pixels, samples)| Gap::Missing { pixels, samples }).collect()
}

/// Merges `parts` after checking they belong together. The expected samples
/// are [0, `expected_spp`), or [0, the largest index any part holds] when
/// it is None; what the parts lack of them over the whole image is
/// returned as gaps.
pub fn merge_parts(parts: &[LoadedPart], expected_spp: Option<u64>) -> Result<Merged> {
    let Some(first) = parts.first() else { return Err(Diagnostic::new("no parts to merge")) };
    for part in &parts[1..] {
        check_same_render(first, part)?;
    }
    for (i, a) in parts.iter().enumerate() {
        for b in &parts[i + 1..] {
            check_no_overlap(a, b)?;
        }
    }
    let mut gaps = Vec::new();
    for part in parts {
        gaps.extend(short_pixels(part)?);
    }
    let samples = parts.iter().fold(SampleSet::default(), |all, p| all.union(&p.info.samples));
    let bounds = parts.iter().skip(1).fold(first.film.rect(), |r, p| r.union_bounds(&p.film.rect()));
    // Each part fits in memory, but parts far apart in a (claimed) huge image
    // would span a film of any size: bound it as a scene's film is bounded.
    if bounds.area() > super::hdrfilm::MAX_FILM_PIXELS {
        return Err(Diagnostic::new(format!(
            "the parts span {} pixels, more than a film may hold ({} pixels)",
            bounds.span(),
            super::hdrfilm::MAX_FILM_PIXELS
        )));
    }
    let film_bytes = bounds.area().saturating_mul(super::hdrfilm::FILM_BYTES_PER_PIXEL);
    crate::io::limits::check_memory(&format!("merging parts that span {}", bounds.span()), film_bytes)
        .map_err(Diagnostic::new)?;
    let filtered = first.film.is_filtered();
    if let Some(other) = parts.iter().find(|p| p.film.is_filtered() != filtered) {
        return Err(Diagnostic::new(format!(
            "{} and {}: one was rendered with a reconstruction filter and the other without: parts of different \
             renders cannot be merged",
            first.path.display(),
            other.path.display()
        )));
    }
    let mut film = Film::part(bounds, samples.start());
    if filtered {
        film.splats = vec![Default::default(); film.pixels.len()];
    }
    if parts.iter().all(|p| p.film.has_variance()) {
        film = film.with_variance();
    }
    for part in parts {
        let r = part.film.rect();
        for y in 0..r.height() {
            for x in 0..r.width() {
                let target =
                    (r.y0 - bounds.y0 + y) as usize * bounds.width() as usize + (r.x0 - bounds.x0 + x) as usize;
                let source = &part.film.pixels[(y * r.width() + x) as usize];
                let merged = &mut film.pixels[target];
                if merged.count + source.count > MAX_SAMPLES_PER_PIXEL {
                    return Err(Diagnostic::new(format!(
                        "{}: a pixel would hold more than {MAX_SAMPLES_PER_PIXEL} samples, more than penumbra's \
                         exact sums have room for",
                        part.path.display()
                    )));
                }
                merged.merge(source);
                if let (Some(merged), Some(source)) =
                    (film.squares.get_mut(target), part.film.squares.get((y * r.width() + x) as usize))
                {
                    merged.merge(source);
                }
                if filtered {
                    film.splats[target].merge(&part.film.splats[(y * r.width() + x) as usize]);
                }
            }
        }
        film.rejected_samples += part.film.rejected_samples;
    }
    let (width, height) = first.info.resolution;
    let expected = SampleSet::range(0, expected_spp.unwrap_or(samples.end()));
    gaps.extend(missing_samples(parts, PixelRect::full(width, height), &expected));
    Ok(Merged { film, info: PartInfo { samples, ..first.info.clone() }, gaps })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rgb;

    fn part(name: &str, rect: PixelRect, samples: SampleSet) -> LoadedPart {
        let mut film = Film::part(rect, samples.start());
        for (i, p) in film.pixels.iter_mut().enumerate() {
            // The same value for the same (image pixel, sample index) in every part.
            let pixel = (rect.y0 + i as u32 / rect.width()) * 4 + rect.x0 + i as u32 % rect.width();
            for &(a, b) in samples.ranges() {
                for s in a..b {
                    p.add(Rgb::splat(((pixel as u64 * 31 + s * 17) % 13) as f32 * 0.1));
                }
            }
        }
        let info = PartInfo {
            scene_hash: 1,
            scene: "s.xml".into(),
            seed: 0,
            sampler: "independent".into(),
            integrator: "path".into(),
            resolution: (4, 2),
            samples,
        };
        LoadedPart { path: PathBuf::from(name), film, info }
    }

    const FULL: PixelRect = PixelRect { x0: 0, y0: 0, x1: 4, y1: 2 };

    #[test]
    fn parts_spanning_more_than_a_film_are_refused() {
        let far = PixelRect { x0: 1 << 30, y0: 1 << 30, x1: (1 << 30) + 1, y1: (1 << 30) + 1 };
        let parts = [
            part("a", PixelRect { x1: 1, y1: 1, ..FULL }, SampleSet::range(0, 1)),
            part("b", far, SampleSet::range(0, 1)),
        ];
        let Err(err) = merge_parts(&parts, Some(1)) else { panic!("parts spanning 2^60 pixels were merged") };
        let err = err.to_string();
        assert!(err.contains("more than a film may hold"), "{err}");
    }

    #[test]
    fn crops_and_ranges_merge_to_the_whole() {
        let whole = part("whole", FULL, SampleSet::range(0, 8));
        let left = PixelRect { x1: 2, ..FULL };
        let right = PixelRect { x0: 2, ..FULL };
        let parts = [
            part("a", left, SampleSet::range(0, 8)),
            part("b", right, SampleSet::range(4, 8)),
            part("c", right, SampleSet::range(0, 4)),
        ];
        let merged = merge_parts(&parts, Some(8)).unwrap();
        assert_eq!(merged.film.pixels, whole.film.pixels);
        assert!(merged.gaps.is_empty(), "{:?}", merged.gaps);
        assert_eq!(merged.info.samples, SampleSet::range(0, 8));
    }

    #[test]
    fn gaps_are_reported_per_region() {
        let left = PixelRect { x1: 2, ..FULL };
        let parts = [part("a", left, SampleSet::range(0, 8)), part("b", FULL, SampleSet::range(8, 12))];
        let merged = merge_parts(&parts, Some(16)).unwrap();
        let text: Vec<String> = merged.gaps.iter().map(|g| g.to_string()).collect();
        assert_eq!(
            text,
            [
                "pixels x 0..2, y 0..2 lack samples 12..16 (4 per pixel)",
                "pixels x 2..4, y 0..2 lack samples 0..8,12..16 (12 per pixel)"
            ]
        );
    }

    #[test]
    fn mismatched_and_overlapping_parts_are_refused() {
        let a = part("a.exr", FULL, SampleSet::range(0, 8));
        let mut b = part("b.exr", FULL, SampleSet::range(8, 16));
        b.info.seed = 5;
        let e = merge_parts(&[a.clone(), b.clone()], None).unwrap_err().message;
        assert!(e.contains("b.exr: rendered with seed 5, but a.exr with seed 0"), "{e}");
        b.info.seed = 0;
        b.info.scene_hash = 2;
        assert!(merge_parts(&[a.clone(), b], None).unwrap_err().message.contains("different scene"));
        let c = part("c.exr", PixelRect { x0: 1, ..FULL }, SampleSet::range(4, 12));
        let e = merge_parts(&[a, c], None).unwrap_err().message;
        assert!(e.contains("a.exr and c.exr both hold samples 4..8 of pixels x 1..4, y 0..2"), "{e}");
    }

    #[test]
    fn interrupted_parts_are_reported() {
        let mut a = part("a.exr", FULL, SampleSet::range(0, 8));
        a.film.pixels[3] = Default::default();
        let merged = merge_parts(&[a], None).unwrap();
        assert!(matches!(merged.gaps[..], [Gap::Short { pixels: 1, fewest: 0, .. }]), "{:?}", merged.gaps);
    }
}
