//! `penumbra merge`: the parts of a render (sample ranges and crops, from any
//! machines) into its image, exactly (see `penumbra::film::merge_parts`).

use std::path::PathBuf;
use std::time::Instant;

use penumbra::diagnostic::Diagnostic;
use penumbra::film::{merge_parts, read_part, write_exr, write_part, write_png, LoadedPart};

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
    #[arg(long, value_parser = ["variance"])]
    aov: Vec<String>,
    /// Also write the merged statistics as a part, which merges again with
    /// further parts (for merging as parts arrive).
    #[arg(long, value_name = "MERGED.exr")]
    part: Option<PathBuf>,
    /// No summary.
    #[arg(short, long)]
    quiet: bool,
}

/// Gaps listed in a message before "and N more".
const GAPS_LISTED: usize = 8;

pub fn run(args: MergeArgs) -> Result<(), Diagnostic> {
    let start = Instant::now();
    if args.spp == Some(0) {
        return Err(Diagnostic::new("--spp must be at least 1"));
    }
    let parts = args
        .parts
        .iter()
        .map(|path| read_part(path).map(|(film, info)| LoadedPart { path: path.clone(), film, info }))
        .collect::<Result<Vec<_>, _>>()?;
    let merged = merge_parts(&parts, args.spp)?;
    if !merged.gaps.is_empty() {
        let mut list: Vec<String> = merged.gaps.iter().take(GAPS_LISTED).map(|g| format!("  {g}")).collect();
        if merged.gaps.len() > GAPS_LISTED {
            list.push(format!("  and {} more", merged.gaps.len() - GAPS_LISTED));
        }
        let (width, height) = merged.info.resolution;
        let expected = args.spp.unwrap_or(merged.info.samples.end());
        let summary = format!(
            "the parts do not hold every sample 0..{expected} of every pixel of the {width}×{height} image:\n{}",
            list.join("\n")
        );
        if !args.allow_gaps {
            return Err(Diagnostic::new(format!(
                "{summary}\nrender the missing parts, or pass --allow-gaps to write the image of the samples present"
            )));
        }
        eprintln!("warning: {summary}");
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
    write_exr(&args.output, &image, &attributes)?;
    let png = args.output.with_extension("png");
    write_png(&png, &image)?;
    if args.aov.iter().any(|a| a == "variance") {
        write_exr(&super::with_suffix(&args.output, "variance"), &film.variance_image(), &attributes)?;
    }
    if let Some(path) = &args.part {
        write_part(path, film, &merged.info)?;
    }
    if film.rejected_samples > 0 {
        eprintln!("warning: {} samples were NaN or infinite and were recorded as 0", film.rejected_samples);
    }
    if !args.quiet {
        outln!("parts       {} (scene {})", parts.len(), merged.info.scene);
        outln!(
            "merged      pixels {} of {}×{}; samples {} ({}–{} per pixel); seed {}, sampler {}",
            film.rect().span(),
            merged.info.resolution.0,
            merged.info.resolution.1,
            merged.info.samples,
            film.min_samples(),
            film.max_samples(),
            merged.info.seed,
            merged.info.sampler
        );
        outln!("time        {:.3} s", start.elapsed().as_secs_f64());
        outln!("wrote       {} and {}", args.output.display(), png.display());
    }
    Ok(())
}
