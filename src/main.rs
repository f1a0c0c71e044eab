//! The `penumbra` command line: parse, call the library, report.

/// `println!` that ignores a closed stdout: `penumbra compare … | head`
/// must not panic on a broken pipe, and a finished render's summary must not
/// abort the process after its images are written.
macro_rules! outln {
    () => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout());
    }};
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// `print!` that ignores a closed stdout (see `outln!`).
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use clap::{Parser, Subcommand};

use penumbra::diagnostic::Diagnostic;
use penumbra::film::exact::MAX_SAMPLES_PER_PIXEL;
use penumbra::film::RgbImage;
use penumbra::film::{read_state, write_state, StateKey};
use penumbra::film::{write_exr, write_part, write_png, Film, PartInfo, PixelRect, SampleSet};
use penumbra::integrator::{Integrator, IntegratorSettings};
use penumbra::loader::{load_file, LoadedScene};
use penumbra::render::{render_progressive, render_with, Checkpoint, Control, ProgressiveOptions};
use penumbra::sampling::SamplerKind;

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
    /// Compare two EXR images: error metrics, and a block z-test when the
    /// variances of both are known.
    Compare(CompareArgs),
    /// Solve a scene by radiosity: mesh, form factors, progressive
    /// refinement; export the mesh with per-vertex radiosity (PLY) and
    /// render views of the solution.
    Radiosity(radiosity_cli::RadiosityArgs),
    /// Merge parts of a render (written by `render --samples A..B` and/or
    /// `--crop`) into its image: exact, so the parts of a render merge into
    /// the one-machine image bit for bit.
    Merge(merge_cli::MergeArgs),
}

#[derive(clap::Args)]
struct CompareArgs {
    /// The image under test.
    test: PathBuf,
    /// The reference. If NAME.var.exr and NAME.json (with "spp") lie beside
    /// it, as reference/render.py writes them, they are used for the z-test.
    reference: PathBuf,
    /// Per-pixel variance of one sample of the test image (as written by
    /// `render --aov variance`); enables the z-test together with --test-spp.
    #[arg(long)]
    test_variance: Option<PathBuf>,
    /// Samples per pixel of the test image.
    #[arg(long)]
    test_spp: Option<f64>,
    /// Exit with an error unless the two images are identical bit for bit.
    #[arg(long)]
    expect_identical: bool,
    /// Block edge in pixels for the z-test.
    #[arg(long, default_value_t = 16)]
    block: u32,
    /// Write a false-color image of the signed luminance difference (red:
    /// test brighter, blue: darker; full color at the 99th percentile).
    #[arg(long)]
    diff: Option<PathBuf>,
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
    #[arg(long, conflicts_with = "samples")]
    spp: Option<u32>,
    /// Render only the sample indices A to B−1 of every pixel and write a
    /// part (EXR with exact statistics) for `penumbra merge`: the parts of a
    /// render merge into the image of one machine, bit for bit.
    #[arg(long, value_name = "A..B", conflicts_with_all = ["convergence", "side_by_side"])]
    samples: Option<String>,
    /// Render only the pixels x0..x1−1 × y0..y1−1 and write a part (see
    /// --samples), for splitting an image by region.
    #[arg(long, value_name = "x0,y0,x1,y1", conflicts_with_all = ["convergence", "side_by_side", "reference"])]
    crop: Option<String>,
    /// Sampler seed (overrides the scene's sampler `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Sampler (overrides the scene's): `independent` or `ldsampler`
    /// (padded Owen-scrambled (0,2)-sequences, Mitsuba's name).
    #[arg(long, value_parser = ["independent", "ldsampler"])]
    sampler: Option<String>,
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
    /// A reference EXR: the summary reports the final error against it.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Render progressively (1, 2, 4, … spp, adding samples, never
    /// restarting) and write, per step, the render time, spp, MSE, relMSE
    /// and SMAPE against --reference to this CSV.
    #[arg(long, requires = "reference")]
    convergence: Option<PathBuf>,
    /// Render until this many seconds of render time are spent (up to --spp
    /// if given as well).
    #[arg(long, value_name = "SECONDS")]
    time_budget: Option<f64>,
    /// Use this integrator (path, direct, opengl) with its default
    /// parameters instead of the scene's (kept if it is of the same type).
    #[arg(long, value_parser = ["path", "direct", "opengl", "radiosity"])]
    integrator: Option<String>,
    /// Also render the scene with the OpenGL local lighting model and write
    /// opengl | path tracer | difference (false color: red where global
    /// illumination adds light) as one PNG.
    #[arg(long, value_name = "OUT.png")]
    side_by_side: Option<PathBuf>,
    /// Every SECONDS, write the image so far (OUT.exr, OUT.png) and the exact
    /// render state (OUT.exr.state) for --resume.
    #[arg(long, value_name = "SECONDS")]
    checkpoint: Option<f64>,
    /// Continue the render saved in this state file (written by --checkpoint
    /// or by an interrupted render) up to --spp; the result equals an
    /// uninterrupted render.
    #[arg(long, value_name = "OUT.exr.state")]
    resume: Option<PathBuf>,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
}

#[path = "cli/radiosity.rs"]
mod radiosity_cli;

#[path = "cli/merge.rs"]
mod merge_cli;

/// The radiosity summary lines of `render` and `radiosity`.
fn print_radiosity_summary(solution: &penumbra::radiosity::Solution, seconds: f64) {
    let s = &solution.stats;
    outln!(
        "radiosity   {} patches, {} elements, {} vertices (patch size {:.4}); {} shots, {} sweeps, unshot fraction {:.3e}",
        s.patches, s.elements, s.vertices, s.patch_size, s.shots, s.sweeps, s.unshot_fraction
    );
    outln!(
        "            meshing {:.3} s | set-up {:.3} s | solve {:.3} s | preprocess total {:.3} s",
        s.meshing.as_secs_f64(),
        s.setup.as_secs_f64(),
        s.solve.as_secs_f64(),
        seconds
    );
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

/// What part of the render `--samples` and `--crop` ask for: the pixels and
/// sample indices [start, end) (None: the whole render, a plain image).
struct PartRequest {
    crop: PixelRect,
    start: u64,
    end: u64,
}

/// Parses `--samples A..B` and `--crop x0,y0,x1,y1` for a `width`×`height`
/// image whose full render has `spp` samples.
fn part_request(args: &RenderArgs, width: u32, height: u32, spp: u64) -> Result<Option<PartRequest>, Diagnostic> {
    if args.samples.is_none() && args.crop.is_none() {
        return Ok(None);
    }
    let (start, end) = match &args.samples {
        Some(text) => {
            let set = SampleSet::parse(text).map_err(|e| Diagnostic::new(format!("--samples: {e}")))?;
            match set.ranges() {
                [(a, b)] if b - a <= MAX_SAMPLES_PER_PIXEL => (*a, *b),
                [_] => {
                    return Err(Diagnostic::new(format!(
                        "--samples {text}: a part holds at most {MAX_SAMPLES_PER_PIXEL} samples per pixel"
                    )))
                }
                _ => return Err(Diagnostic::new(format!("--samples takes one range A..B, got '{text}'"))),
            }
        }
        None => (0, spp),
    };
    let crop = match &args.crop {
        Some(text) => {
            let numbers: Vec<Option<u32>> = text.split(',').map(|n| n.trim().parse().ok()).collect();
            match numbers[..] {
                [Some(x0), Some(y0), Some(x1), Some(y1)] if x0 < x1 && y0 < y1 && x1 <= width && y1 <= height => {
                    PixelRect { x0, y0, x1, y1 }
                }
                _ => {
                    return Err(Diagnostic::new(format!(
                        "--crop expects x0,y0,x1,y1 with x0 < x1 ≤ {width} and y0 < y1 ≤ {height} (pixels; x1, y1 \
                         exclusive) for this {width}×{height} image, got '{text}'"
                    )))
                }
            }
        }
        None => PixelRect::full(width, height),
    };
    Ok(Some(PartRequest { crop, start, end }))
}

fn output_paths(args: &RenderArgs, part: Option<&PartRequest>) -> (PathBuf, PathBuf) {
    let exr = args.output.clone().unwrap_or_else(|| {
        let stem = args.scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "render".into());
        match part {
            None => PathBuf::from(format!("{stem}.exr")),
            Some(p) => {
                let crop =
                    args.crop.as_ref().map(|_| format!(".crop-{}", p.crop).replace(',', "_")).unwrap_or_default();
                PathBuf::from(format!("{stem}.part-{}-{}{crop}.exr", p.start, p.end))
            }
        }
    });
    let png = exr.with_extension("png");
    (exr, png)
}

fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!("{stem}.{suffix}.exr"))
}

/// Set by Ctrl-C (SIGINT): the render stops after the tiles in flight and
/// writes what it has.
static CANCEL: AtomicBool = AtomicBool::new(false);

/// `path` with `.suffix` appended (OUT.exr → OUT.exr.state).
fn with_extension_suffix(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_os_string();
    name.push(".");
    name.push(suffix);
    PathBuf::from(name)
}

/// A hash of what determines a render besides the seed: the scene file's
/// bytes, the -D overrides (in name order: `-D a=1 -D b=2` is `-D b=2 -D
/// a=1`) and the integrator.
fn scene_key(scene: &Path, overrides: &[(String, String)], integrator: &str) -> u64 {
    use penumbra::sampling::hash_combine;
    let mut h = 0x5ce7e_u64;
    for b in std::fs::read(scene).unwrap_or_default() {
        h = hash_combine(h, b as u64);
    }
    let mut by_name: Vec<&(String, String)> = overrides.iter().collect();
    by_name.sort_by(|a, b| a.0.cmp(&b.0)); // stable: repeats of one name keep their order
    let integrator = ("integrator".to_string(), integrator.to_string());
    for (k, v) in by_name.into_iter().chain(std::iter::once(&integrator)) {
        for b in k.bytes().chain([b'=']).chain(v.bytes()).chain([0]) {
            h = hash_combine(h, b as u64);
        }
    }
    h
}

fn render(args: RenderArgs) -> Result<(), Diagnostic> {
    let process_start = Instant::now();
    let overrides = parse_defines(&args.define)?;
    let mut loaded: LoadedScene = load_file(&args.scene, &overrides)?;
    if let Some(name) = &args.integrator {
        if name != loaded.integrator.name() {
            let settings = IntegratorSettings::with_defaults(name)
                .ok_or_else(|| Diagnostic::new(format!("unknown integrator '{name}'")))?;
            let start = Instant::now();
            let (integrator, warnings) = settings.prepare(&loaded.scene, &loaded.gl_lights)?;
            loaded.integrator = integrator;
            for w in warnings {
                loaded.warnings.push(Diagnostic::new(w));
            }
            loaded.preprocess_time = start.elapsed();
        }
    }
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let full_spp: u64 = match (args.spp, args.time_budget) {
        (Some(n), _) => n as u64,
        (None, Some(_)) => u32::MAX as u64,
        (None, None) => loaded.spp as u64,
    };
    if full_spp == 0 {
        return Err(Diagnostic::new("--spp must be at least 1"));
    }
    let time_budget = match args.time_budget {
        Some(t) if t.is_finite() && t > 0.0 => Some(std::time::Duration::from_secs_f64(t)),
        Some(t) => return Err(Diagnostic::new(format!("--time-budget must be a positive number of seconds, got {t}"))),
        None => None,
    };
    let seed = args.seed.unwrap_or(loaded.seed);
    let sampler = match args.sampler.as_deref() {
        Some("ldsampler") => SamplerKind::LowDiscrepancy,
        Some(_) => SamplerKind::Independent,
        None => loaded.sampler,
    };
    let scene = &loaded.scene;
    let (full_width, full_height) = (scene.camera.width, scene.camera.height);
    let part = part_request(&args, full_width, full_height, full_spp)?;
    let (exr_path, png_path) = output_paths(&args, part.as_ref());
    let region = part.as_ref().map_or(PixelRect::full(full_width, full_height), |p| p.crop);
    let first_sample = part.as_ref().map_or(0, |p| p.start);
    let max_spp = part.as_ref().map_or(full_spp, |p| p.end - p.start);
    let (width, height) = (region.width(), region.height());
    let reference = match &args.reference {
        Some(path) => {
            let r = penumbra::film::read_exr(path)?;
            if (r.width, r.height) != (width, height) {
                return Err(Diagnostic::new(format!(
                    "{}: the reference is {}×{}, the render {width}×{height}",
                    path.display(),
                    r.width,
                    r.height
                )));
            }
            Some(r)
        }
        None => None,
    };

    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build().map_err(|e| Diagnostic::new(format!("cannot start worker threads: {e}")))?;
    let threads = pool.current_num_threads();

    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let progress = indicatif::ProgressBar::with_draw_target(
        (time_budget.is_none()).then_some((width as u64 * height as u64).saturating_mul(max_spp)),
        if show_progress { indicatif::ProgressDrawTarget::stderr() } else { indicatif::ProgressDrawTarget::hidden() },
    );
    let template = if time_budget.is_some() {
        "{spinner} [{elapsed_precise}] {pos} pixel samples"
    } else {
        "{spinner} [{elapsed_precise}] [{wide_bar}] {percent:>3}%  ETA {eta}"
    };
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        progress.set_style(style);
    }
    let key = StateKey { seed, scene: scene_key(&args.scene, &overrides, loaded.integrator.name()) };
    let state_path = with_extension_suffix(&exr_path, "state");
    let mut film = match &args.resume {
        Some(path) => {
            let film = read_state(path, key)?;
            if (film.rect(), film.first_sample) != (region, first_sample) {
                return Err(Diagnostic::new(format!(
                    "{}: the state holds pixels {} from sample {}, not pixels {} from sample {first_sample} as \
                     asked (give the same --crop and --samples as the interrupted render)",
                    path.display(),
                    film.rect().span(),
                    film.first_sample,
                    region.span()
                )));
            }
            progress.inc(film.pixels.iter().map(|p| p.count.min(max_spp)).sum());
            film
        }
        None => Film::part(region, first_sample),
    };
    let attributes_for = |film: &Film| {
        let (lo, hi) = (film.min_samples(), film.max_samples());
        vec![
            ("penumbra:spp", lo.to_string()),
            ("penumbra:spp_max", hi.to_string()),
            ("penumbra:seed", seed.to_string()),
            ("penumbra:scene", args.scene.display().to_string()),
            ("penumbra:integrator", loaded.integrator.name().to_string()),
        ]
    };
    // A part declares the samples its pixels hold: [A, A + count) (see
    // `merge` for pixels that hold fewer, after an interruption).
    let part_info = |film: &Film| PartInfo {
        scene_hash: key.scene,
        scene: args.scene.display().to_string(),
        seed,
        sampler: sampler.name().to_string(),
        integrator: loaded.integrator.name().to_string(),
        resolution: (full_width, full_height),
        samples: SampleSet::range(film.first_sample, film.first_sample + film.max_samples()),
    };
    let write_image = |film: &Film| -> Result<(), Diagnostic> {
        let image = film.image();
        match part {
            Some(_) => write_part(&exr_path, film, &part_info(film))?,
            None => write_exr(&exr_path, &image, &attributes_for(film))?,
        }
        write_png(&png_path, &image)
    };
    let write_snapshot = |film: &Film| {
        let written = write_image(film).and_then(|_| write_state(&state_path, film, key));
        if let Err(e) = written {
            eprintln!("warning: checkpoint failed: {e}");
        }
    };
    let checkpoint = match args.checkpoint {
        Some(t) if t.is_finite() && t > 0.0 => {
            Some(Checkpoint::new(std::time::Duration::from_secs_f64(t), &write_snapshot))
        }
        Some(t) => return Err(Diagnostic::new(format!("--checkpoint must be a positive number of seconds, got {t}"))),
        None => None,
    };
    let control = Control { progress: &progress, cancel: &CANCEL, checkpoint: checkpoint.as_ref() };
    let options = ProgressiveOptions { max_spp, time_budget, doubling: args.convergence.is_some() };
    let (stats, curve) = pool.install(|| {
        render_progressive(scene, &loaded.integrator, sampler, seed, &mut film, options, reference.as_ref(), control)
    });
    progress.finish_and_clear();
    let interrupted = CANCEL.load(Ordering::SeqCst);
    let spp = film.min_samples();
    if let Some(path) = &args.convergence {
        let mut csv = String::from("spp,seconds,mse,rel_mse,smape\n");
        for p in &curve {
            if let Some(m) = &p.metrics {
                csv += &format!("{},{:.6},{:.9e},{:.9e},{:.9e}\n", p.spp, p.seconds, m.mse, m.rel_mse, m.smape);
            }
        }
        std::fs::write(path, csv).map_err(|e| Diagnostic::new(format!("cannot write {}: {e}", path.display())))?;
    }

    write_image(&film)?;
    let attributes = attributes_for(&film);
    if interrupted || args.checkpoint.is_some() {
        write_state(&state_path, &film, key)?;
    } else if args.resume.as_deref() == Some(state_path.as_path()) {
        // The render is complete: its state file is no longer needed.
        let _ = std::fs::remove_file(&state_path);
    }
    if interrupted {
        let (lo, hi) = (film.min_samples(), film.max_samples());
        let done: u64 = film.pixels.iter().map(|p| p.count).sum();
        eprintln!(
            "interrupted: {done} of {} pixel samples done ({lo}–{hi} per pixel); wrote {} and {}; continue with --resume {}",
            (width as u64 * height as u64).saturating_mul(max_spp),
            exr_path.display(),
            png_path.display(),
            state_path.display()
        );
        return Err(Diagnostic::new("render interrupted"));
    }
    if args.aov.iter().any(|a| a == "variance") {
        write_exr(&with_suffix(&exr_path, "variance"), &film.variance_image(), &attributes)?;
    }
    if let Some(path) = &args.side_by_side {
        let integrator_of =
            |name: &str| match (loaded.integrator.name() == name, IntegratorSettings::with_defaults(name)) {
                (false, Some(settings)) => settings.prepare(scene, &loaded.gl_lights).map(|(integrator, _)| integrator),
                _ => Ok(loaded.integrator.clone()),
            };
        let (opengl, path_tracer) = (integrator_of("opengl")?, integrator_of("path")?);
        let (gl, _) = pool.install(|| render_with(scene, &opengl, sampler, seed, spp.max(1) as u32));
        let (pt, _) = pool.install(|| render_with(scene, &path_tracer, sampler, seed, spp.max(1) as u32));
        let (gl, pt) = (gl.image(), pt.image());
        let difference = penumbra::stats::compare::false_color_difference(&pt, &gl)?;
        write_png(path, &RgbImage::side_by_side(&[&gl, &pt, &difference]))?;
    }
    if film.rejected_samples > 0 {
        eprintln!("warning: {} samples were NaN or infinite and were recorded as 0", film.rejected_samples);
    }
    if !args.quiet {
        let secs = stats.time.as_secs_f64();
        outln!("scene       {}", args.scene.display());
        outln!(
            "resolution  {width}×{height}, {spp} spp, integrator {}, sampler {}, {threads} threads",
            loaded.integrator.name(),
            sampler.name()
        );
        if part.is_some() {
            let samples = part_info(&film).samples;
            outln!("part        pixels {} of {full_width}×{full_height}, samples {samples}", film.rect().span());
        }
        outln!(
            "time        load {:.3} s | BVH {:.3} s ({} triangles, {} analytic shapes) | render {:.3} s | total {:.3} s",
            loaded.load_time.as_secs_f64(),
            loaded.bvh_time.as_secs_f64(),
            scene.accel.stats.triangles,
            scene.accel.stats.analytic,
            secs,
            process_start.elapsed().as_secs_f64()
        );
        if let Integrator::Radiosity(r) = &loaded.integrator {
            print_radiosity_summary(r.solution(), loaded.preprocess_time.as_secs_f64());
        }
        outln!(
            "throughput  {:.3} Mpaths/s, {:.3} Mrays/s",
            stats.paths as f64 / secs / 1e6,
            stats.rays as f64 / secs / 1e6
        );
        if let Some(m) = curve.last().and_then(|p| p.metrics.as_ref()) {
            outln!(
                "error       relMSE {:.4e}, MSE {:.4e}, SMAPE {:.4e} against the reference",
                m.rel_mse,
                m.mse,
                m.smape
            );
        }
        if let Some(path) = &args.convergence {
            outln!("curve       {} ({} steps)", path.display(), curve.len());
        }
        outln!("wrote       {} and {}", exr_path.display(), png_path.display());
    }
    Ok(())
}

fn compare(args: CompareArgs) -> Result<(), Diagnostic> {
    use penumbra::stats::compare::{block_z_test, image_z, metrics, sidak_z, Estimate, Reference};
    let test = penumbra::film::read_exr(&args.test)?;
    let reference_mean = penumbra::film::read_exr(&args.reference)?;
    let m = metrics(&test, &reference_mean)?;
    outln!("MSE         {:.6e}", m.mse);
    outln!("relMSE      {:.6e}  (ε = 0.01)", m.rel_mse);
    outln!("SMAPE       {:.6e}", m.smape);
    outln!("max |Δ|     {:.6e}", m.max_abs);
    outln!("mean test   {:.6} {:.6} {:.6}", m.mean_a[0], m.mean_a[1], m.mean_a[2]);
    outln!("mean ref    {:.6} {:.6} {:.6}", m.mean_b[0], m.mean_b[1], m.mean_b[2]);
    let differing = penumbra::stats::compare::differing_values(&test, &reference_mean)?;
    let values = test.pixels.len() * 3;
    match differing {
        0 => outln!("identical   yes, bit for bit ({values} values)"),
        n => outln!("identical   no: {n} of {values} values differ in their bits"),
    }
    let reference = Reference::load(&args.reference).ok();
    let verdict = match (&args.test_variance, args.test_spp, &reference) {
        (Some(var_path), Some(spp), Some(reference)) => {
            let variance = penumbra::film::read_exr(var_path)?;
            let ours = Estimate { mean: &test, variance: &variance, spp };
            let blocks = block_z_test(ours, reference.estimate(), args.block.max(1))?;
            let critical = sidak_z(1e-3, blocks.tests);
            let global = image_z(ours, reference.estimate())?;
            outln!(
                "block z     max |z| = {:.2} at block ({}, {}) channel {} (critical {:.2} for α = 1e-3 over {} tests), var(z) = {:.3}",
                blocks.max_abs_z, blocks.worst.0, blocks.worst.1, blocks.worst.2, critical, blocks.tests, blocks.z_variance
            );
            outln!("image z     {:.2} {:.2} {:.2}", global[0], global[1], global[2]);
            let pass = blocks.max_abs_z < critical && global.iter().all(|z| z.abs() < 4.5);
            outln!(
                "verdict     {}",
                if pass { "consistent with the reference" } else { "DIFFERENT from the reference" }
            );
            Some(pass)
        }
        _ => {
            outln!("block z     skipped (needs --test-variance, --test-spp and NAME.var.exr + NAME.json beside the reference)");
            None
        }
    };
    if let Some(path) = &args.diff {
        write_png(path, &penumbra::stats::compare::false_color_difference(&test, &reference_mean)?)?;
        outln!("wrote       {}", path.display());
    }
    if args.expect_identical && differing > 0 {
        return Err(Diagnostic::new(format!(
            "{} and {} are not identical: {differing} of {values} values differ",
            args.test.display(),
            args.reference.display()
        )));
    }
    match verdict {
        Some(false) => Err(Diagnostic::new("the images differ beyond their noise")),
        _ => Ok(()),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // First Ctrl-C: finish the tiles in flight, write the image and state.
    // Second: leave at once.
    let _ = ctrlc::set_handler(|| {
        if CANCEL.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: finishing the tiles in flight and writing the image (Ctrl-C again to abort)");
    });
    let result = match cli.command {
        Command::Render(args) => render(args),
        Command::Compare(args) => compare(args),
        Command::Radiosity(args) => radiosity_cli::run(args),
        Command::Merge(args) => merge_cli::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(_) if CANCEL.load(Ordering::SeqCst) => ExitCode::from(130),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
