//! `penumbra merge`: the parts of a render (sample ranges and crops, from any
//! machines) into its image, exactly (see `penumbra::render::merge`).

use std::path::PathBuf;
use std::time::Instant;

use penumbra::diagnostic::Diagnostic;
use penumbra::render::merge::{merge_files, MergeOptions};
use penumbra::render::session::preview_path;

use super::AovArg;

#[derive(clap::Args)]
pub struct MergeArgs {
    /// The parts: EXRs written by `penumbra render --samples A..B` (and/or
    /// `--crop`), or by `merge --part`.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Output EXR (linear float32); an sRGB PNG preview is written beside it.
    #[arg(short, long)]
    output: PathBuf,
    /// Samples per pixel of the whole render: samples 0..N of every pixel
    /// must be present. Default: up to the largest index a part holds.
    #[arg(long)]
    spp: Option<u64>,
    /// Write the image even if samples or pixels are missing: each pixel is
    /// then the mean of the samples it has (still unbiased), black without any.
    #[arg(long)]
    allow_gaps: bool,
    /// Also write per-pixel sample variance: `--aov variance` writes
    /// OUT.variance.exr (variance of one sample; divide by spp for the mean's).
    #[arg(long, value_enum)]
    aov: Vec<AovArg>,
    /// Also write the merged statistics as a part, which merges again with
    /// further parts (for merging as parts arrive).
    #[arg(long, value_name = "MERGED.exr")]
    part: Option<PathBuf>,
    /// No summary.
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: MergeArgs) -> Result<(), Diagnostic> {
    let start = Instant::now();
    let options = MergeOptions {
        spp: args.spp,
        allow_gaps: args.allow_gaps,
        variance: args.aov.contains(&AovArg::Variance),
        part: args.part,
    };
    let outcome = merge_files(&args.parts, &args.output, &options)?;
    for note in &outcome.notes {
        eprintln!("note: {note}");
    }
    if let Some(gaps) = &outcome.gaps {
        eprintln!("warning: {gaps}");
    }
    let (film, info) = (&outcome.merged.film, &outcome.merged.info);
    super::warn_rejected(film);
    if !args.quiet {
        outln!("parts       {} (scene {})", outcome.parts, info.scene);
        outln!(
            "merged      pixels {} of {}×{}; samples {} ({}–{} per pixel); seed {}, sampler {}",
            film.rect().span(),
            info.resolution.0,
            info.resolution.1,
            info.samples,
            film.min_samples(),
            film.max_samples(),
            info.seed,
            info.sampler
        );
        outln!("time        {:.3} s", start.elapsed().as_secs_f64());
        outln!("wrote       {} and {}", args.output.display(), preview_path(&args.output).display());
    }
    Ok(())
}
