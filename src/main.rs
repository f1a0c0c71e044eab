//! The `penumbra` command line: parse, call the library, report.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use clap::{Parser, Subcommand};

use penumbra::diagnostic::Diagnostic;
use penumbra::film::{write_exr, write_png, Film};
use penumbra::loader::{load_file, LoadedScene};
use penumbra::render::render_pass;

/// penumbra: a physically based path tracer for Mitsuba 3 scenes.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a Mitsuba 3 XML scene to a linear EXR plus an sRGB PNG preview.
    Render(RenderArgs),
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file (Mitsuba 3 XML).
    scene: PathBuf,
    /// Output EXR path; the PNG preview is written beside it. Default: the
    /// scene's name with .exr in the current directory.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel (overrides the scene's sampler `sample_count`).
    #[arg(long)]
    spp: Option<u32>,
    /// Sampler seed (overrides the scene's sampler `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores). The image does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Set a scene parameter declared with <default name=.../>, like
    /// `mitsuba -D name=value`. Repeatable.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    define: Vec<String>,
    /// Also write per-pixel sample variance: `--aov variance` writes
    /// OUT.variance.exr (variance of one sample; divide by spp for the mean's).
    #[arg(long, value_parser = ["variance"])]
    aov: Vec<String>,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
}

fn parse_defines(defines: &[String]) -> Result<Vec<(String, String)>, Diagnostic> {
    defines
        .iter()
        .map(|d| match d.split_once('=') {
            Some((k, v)) if !k.is_empty() => Ok((k.to_string(), v.to_string())),
            _ => Err(Diagnostic::new(format!("-D expects NAME=VALUE, got '{d}'"))),
        })
        .collect()
}

fn output_paths(args: &RenderArgs) -> (PathBuf, PathBuf) {
    let exr = args.output.clone().unwrap_or_else(|| {
        let stem = args.scene.file_stem().map(|s| s.to_os_string()).unwrap_or_else(|| "render".into());
        PathBuf::from(stem).with_extension("exr")
    });
    let png = exr.with_extension("png");
    (exr, png)
}

fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!("{stem}.{suffix}.exr"))
}

fn render(args: RenderArgs) -> Result<(), Diagnostic> {
    let process_start = Instant::now();
    let overrides = parse_defines(&args.define)?;
    let loaded: LoadedScene = load_file(&args.scene, &overrides)?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let spp = args.spp.unwrap_or(loaded.spp);
    if spp == 0 {
        return Err(Diagnostic::new("--spp must be at least 1"));
    }
    let seed = args.seed.unwrap_or(loaded.seed);
    let (exr_path, png_path) = output_paths(&args);
    let scene = &loaded.scene;
    let (width, height) = (scene.camera.width, scene.camera.height);

    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build().map_err(|e| Diagnostic::new(format!("cannot start worker threads: {e}")))?;
    let threads = pool.current_num_threads();

    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let progress = indicatif::ProgressBar::with_draw_target(
        Some(width as u64 * height as u64 * spp as u64),
        if show_progress { indicatif::ProgressDrawTarget::stderr() } else { indicatif::ProgressDrawTarget::hidden() },
    );
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] [{wide_bar}] {percent:>3}%  ETA {eta}")
    {
        progress.set_style(style);
    }
    let cancel = AtomicBool::new(false);
    let mut film = Film::new(width, height);
    let stats =
        pool.install(|| render_pass(scene, &loaded.integrator, seed, &mut film, 0..spp as u64, &progress, &cancel));
    progress.finish_and_clear();

    let image = film.image();
    let attributes = [
        ("penumbra:spp", spp.to_string()),
        ("penumbra:seed", seed.to_string()),
        ("penumbra:scene", args.scene.display().to_string()),
        ("penumbra:integrator", loaded.integrator.name().to_string()),
    ];
    write_exr(&exr_path, &image, &attributes)?;
    write_png(&png_path, &image)?;
    if args.aov.iter().any(|a| a == "variance") {
        write_exr(&with_suffix(&exr_path, "variance"), &film.variance_image(), &attributes)?;
    }
    if film.rejected_samples > 0 {
        eprintln!("warning: {} samples were NaN or infinite and were recorded as 0", film.rejected_samples);
    }
    if !args.quiet {
        let secs = stats.time.as_secs_f64();
        println!("scene       {}", args.scene.display());
        println!("resolution  {width}×{height}, {spp} spp, integrator {}, {threads} threads", loaded.integrator.name());
        println!(
            "time        load {:.3} s | BVH {:.3} s ({} triangles, {} analytic shapes) | render {:.3} s | total {:.3} s",
            loaded.load_time.as_secs_f64(),
            loaded.bvh_time.as_secs_f64(),
            scene.accel.stats.triangles,
            scene.accel.stats.analytic,
            secs,
            process_start.elapsed().as_secs_f64()
        );
        println!(
            "throughput  {:.3} Mpaths/s, {:.3} Mrays/s",
            stats.paths as f64 / secs / 1e6,
            stats.rays as f64 / secs / 1e6
        );
        println!("wrote       {} and {}", exr_path.display(), png_path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
