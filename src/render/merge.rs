//! Merging the part files of a distributed render (written by sessions with
//! a sample range and/or a crop, on any machines) into its image: read the
//! parts, merge them exactly ([`merge_parts`]), refuse or report missing
//! samples, and write the image, its preview and optionally the merged part.

use std::path::{Path, PathBuf};

use crate::diagnostic::{Diagnostic, Result};
use crate::film::{merge_parts, read_part, write_exr, write_part, write_png, LoadedPart, Merged};
use crate::io::output_plan::{FileKind, OutputPlan};
use crate::render::session::{aov_path, preview_path, FinalWrites};

/// How to merge.
#[derive(Clone, Debug, Default)]
pub struct MergeOptions {
    /// Samples per pixel of the whole render: samples 0..N of every pixel
    /// must be present. Default: up to the largest index a part holds.
    pub spp: Option<u64>,
    /// Write the image even if samples or pixels are missing (each pixel the
    /// mean of the samples it has, black without any).
    pub allow_gaps: bool,
    /// Also write `OUT.variance.exr`.
    pub variance: bool,
    /// Also write the merged statistics as a part here.
    pub part: Option<PathBuf>,
}

/// What [`merge_files`] did.
pub struct MergeOutcome {
    /// The merged film and the parts' common info.
    pub merged: Merged,
    /// How many parts were merged.
    pub parts: usize,
    /// What is missing, when gaps were allowed and there are some.
    pub gaps: Option<String>,
    /// Notes of the output check (stale temporary files removed).
    pub notes: Vec<String>,
}

/// Gaps listed in a message before "and N more".
const GAPS_LISTED: usize = 8;

/// Merges the parts in the files `parts` and writes the image to `output`
/// (linear EXR) with an sRGB preview beside it.
pub fn merge_files(parts: &[PathBuf], output: &Path, options: &MergeOptions) -> Result<MergeOutcome> {
    if options.spp == Some(0) {
        return Err(Diagnostic::new("--spp must be at least 1"));
    }
    let notes = output_plan(parts, output, options).check()?;
    let parts = parts
        .iter()
        .map(|path| read_part(path).map(|(film, info)| LoadedPart { path: path.clone(), film, info }))
        .collect::<Result<Vec<_>>>()?;
    let merged = merge_parts(&parts, options.spp)?;
    let mut gaps = None;
    if !merged.gaps.is_empty() {
        let mut list: Vec<String> = merged.gaps.iter().take(GAPS_LISTED).map(|g| format!("  {g}")).collect();
        if merged.gaps.len() > GAPS_LISTED {
            list.push(format!("  and {} more", merged.gaps.len() - GAPS_LISTED));
        }
        let (width, height) = merged.info.resolution;
        let expected = options.spp.unwrap_or(merged.info.samples.end());
        let summary = format!(
            "the parts do not hold every sample 0..{expected} of every pixel of the {width}×{height} image:\n{}",
            list.join("\n")
        );
        if !options.allow_gaps {
            return Err(Diagnostic::new(format!(
                "{summary}\nrender the missing parts, or pass --allow-gaps to write the image of the samples present"
            )));
        }
        gaps = Some(summary);
    }
    let film = &merged.film;
    let image = film.image();
    let attributes = vec![
        ("penumbra:spp", film.min_samples().to_string()),
        ("penumbra:spp_max", film.max_samples().to_string()),
        ("penumbra:samples", merged.info.samples.to_string()),
        ("penumbra:seed", merged.info.seed.to_string()),
        ("penumbra:sampler", merged.info.sampler.clone()),
        ("penumbra:scene", merged.info.scene.clone()),
        ("penumbra:integrator", merged.info.integrator.clone()),
        ("penumbra:crop", film.rect().to_string()),
        ("penumbra:parts", parts.len().to_string()),
    ];
    let mut writes = FinalWrites::default();
    writes.attempt(vec![output.to_path_buf()], write_exr(output, &image, &attributes));
    writes.attempt(vec![preview_path(output)], write_png(&preview_path(output), &image));
    if options.variance {
        let variance = aov_path(output, "variance");
        writes.attempt(vec![variance.clone()], write_exr(&variance, &film.variance_image(), &attributes));
    }
    if let Some(path) = &options.part {
        writes.attempt(vec![path.clone()], write_part(path, film, &merged.info));
    }
    writes.finish()?;
    Ok(MergeOutcome { parts: parts.len(), merged, gaps, notes })
}

/// The files a merge of `parts` to `output` writes (the image, its PNG
/// preview, `OUT.variance.exr`, `--part`) and reads (the parts; `--part`
/// may replace one of them, the merged part holding it).
pub fn output_plan(parts: &[PathBuf], output: &Path, options: &MergeOptions) -> OutputPlan {
    let mut plan = OutputPlan::new();
    plan.output(output, "-o", FileKind::Exr);
    plan.derived_output(preview_path(output), "-o", FileKind::Png, "the preview");
    if options.variance {
        plan.derived_output(aov_path(output, "variance"), "-o", FileKind::Exr, "the variance image");
    }
    plan.output_opt(options.part.as_ref(), "--part", FileKind::Exr);
    for path in parts {
        match &options.part {
            Some(part) => plan.replaceable_input(path, "a part to merge", part),
            None => plan.input(path, "a part to merge"),
        };
    }
    plan
}
