//! `penumbra render`: the flags of a render session, its progress bar and
//! its summary (the session itself is `penumbra::render::session`).

use std::io::IsTerminal;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use penumbra::diagnostic::Diagnostic;
use penumbra::film::exact::MAX_SAMPLES_PER_PIXEL;
use penumbra::film::{PixelRect, SampleSet};
use penumbra::integrator::Integrator;
use penumbra::loader::load_file;
use penumbra::render::sequence::{RadiosityUpdate, Sequence, SequenceOptions};
use penumbra::render::session::{
    output_plan, state_path, switch_integrator, RenderSession, SessionObserver, SessionOptions, SessionOutcome,
};
use penumbra::render::Progress;
use penumbra::sampling::SamplerKind;

use super::{parse_defines, positive_seconds, print_radiosity_summary, warn_rejected, AovArg};

/// `--sampler`: Mitsuba's sampler names.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum SamplerArg {
    Independent,
    Ldsampler,
}

impl From<SamplerArg> for SamplerKind {
    fn from(arg: SamplerArg) -> Self {
        match arg {
            SamplerArg::Independent => SamplerKind::Independent,
            SamplerArg::Ldsampler => SamplerKind::LowDiscrepancy,
        }
    }
}

/// `--integrator`: Mitsuba's integrator names.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum IntegratorArg {
    Path,
    Direct,
    Opengl,
    Radiosity,
}

impl IntegratorArg {
    /// The plugin name (`Integrator::with_defaults`).
    fn name(self) -> &'static str {
        match self {
            IntegratorArg::Path => "path",
            IntegratorArg::Direct => "direct",
            IntegratorArg::Opengl => "opengl",
            IntegratorArg::Radiosity => "radiosity",
        }
    }
}

/// `--mode`: the colour a path carries.
#[derive(Clone, Copy, Default, PartialEq, clap::ValueEnum)]
pub enum ModeArg {
    /// Three linear sRGB channels (the scene's colours converted to RGB at
    /// load, as Mitsuba's RGB variants do).
    #[default]
    Rgb,
    /// Radiance at four hero wavelengths per path (sampled over 360–830 nm
    /// as Mitsuba's spectral variants do), integrated against the CIE 1931
    /// colour matching functions into linear sRGB.
    Spectral,
}

#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene file (Mitsuba 3 XML).
    scene: PathBuf,
    /// Output image: an EXR, with the 8-bit preview written beside it (PNG,
    /// or as the scene's ldrfilm says), or a .png/.jpg/.jpeg 8-bit image
    /// alone (tonemapped by the ldrfilm). Default: the scene's name with
    /// .exr (with the ldrfilm's .png or .jpg) in the current directory.
    /// Never one of the scene's input files.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel (overrides the scene's sampler `sample_count`).
    #[arg(long, conflicts_with = "samples")]
    spp: Option<u32>,
    /// Render only the sample indices A to B−1 of every pixel and write a
    /// part (EXR with exact statistics) for `penumbra merge`: the parts of a
    /// render merge into the image of one machine, bit for bit.
    #[arg(long, value_name = "A..B", value_parser = parse_samples, conflicts_with_all = ["convergence", "side_by_side"])]
    samples: Option<Range<u64>>,
    /// Render only the pixels x0..x1−1 × y0..y1−1 and write a part (see
    /// --samples), for splitting an image by region.
    #[arg(long, value_name = "x0,y0,x1,y1", value_parser = parse_crop, conflicts_with_all = ["convergence", "side_by_side", "reference"])]
    crop: Option<PixelRect>,
    /// Sampler seed (overrides the scene's sampler `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Sampler (overrides the scene's): `independent` or `ldsampler`
    /// (padded Owen-scrambled (0,2)-sequences, Mitsuba's name).
    #[arg(long, value_enum)]
    sampler: Option<SamplerArg>,
    /// Worker threads (default: all cores). The image does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Set a scene parameter declared with <default name=.../>, like
    /// `mitsuba -D name=value`. Repeatable.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    define: Vec<String>,
    /// Also write per-pixel sample variance: `--aov variance` writes
    /// OUT.variance.exr (variance of one sample; divide by spp for the mean's).
    #[arg(long, value_enum)]
    aov: Vec<AovArg>,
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
    #[arg(long, value_name = "SECONDS", value_parser = budget_seconds)]
    time_budget: Option<Duration>,
    /// Use this integrator (path, direct, opengl) with its default
    /// parameters instead of the scene's (kept if it is of the same type).
    #[arg(long, value_enum)]
    integrator: Option<IntegratorArg>,
    /// Also render the scene with the OpenGL local lighting model and write
    /// opengl | path tracer | difference (false color: red where global
    /// illumination adds light) as one PNG.
    #[arg(long, value_name = "OUT.png")]
    side_by_side: Option<PathBuf>,
    /// Every SECONDS, write the image so far (OUT.exr, OUT.png) and the exact
    /// render state (OUT.exr.state) for --resume.
    #[arg(long, value_name = "SECONDS", value_parser = checkpoint_seconds)]
    checkpoint: Option<Duration>,
    /// Continue the render saved in this state file (written by --checkpoint
    /// or by an interrupted render) up to --spp; the result equals an
    /// uninterrupted render.
    #[arg(long, value_name = "OUT.exr.state")]
    resume: Option<PathBuf>,
    /// `rgb` (default) or `spectral`: render with RGB colours or per
    /// wavelength (Mitsuba's `*_spectral` variants; the film gets linear
    /// sRGB). Spectral mode supports the path and direct integrators and
    /// the diffuse, phong, dielectric (constant eta), conductor,
    /// roughconductor and twosided BSDFs (an error names anything else).
    #[arg(long, value_enum, default_value_t = ModeArg::Rgb)]
    mode: ModeArg,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
    /// Render N frames: each `-D name=A:B` goes from A (frame 0) to B
    /// (frame N−1), other -D values hold; writes OUT.0000.exr … and the
    /// animated preview OUT.gif, reusing meshes, textures, the BVH and the
    /// radiosity solution where the frames leave them unchanged.
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = parse_frames, conflicts_with_all = ["convergence", "side_by_side", "reference"])]
    frames: Option<u32>,
    /// With --frames: render only the frames A to B−1 (no preview unless
    /// all), e.g. one frame per machine.
    #[arg(long, value_name = "A..B", requires = "frames", value_parser = parse_frame_range)]
    frame_range: Option<Range<u32>>,
    /// With --frames and the radiosity integrator: `incremental` (default)
    /// updates the solution of the frame before where only the lights
    /// changed (within the solver's tolerance); `fresh` solves every frame
    /// anew (each frame bit for bit its single render).
    #[arg(long, value_enum, requires = "frames")]
    radiosity_update: Option<RadiosityUpdateArg>,
}

/// `--radiosity-update`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum RadiosityUpdateArg {
    Incremental,
    Fresh,
}

/// `--frames N`: N ≥ 1.
fn parse_frames(text: &str) -> Result<u32, String> {
    match text.trim().parse::<i64>() {
        Ok(n) if (1..=u32::MAX as i64).contains(&n) => Ok(n as u32),
        Ok(n) => Err(format!("--frames must be at least 1, got {n}")),
        Err(_) => Err(format!("--frames expects a number of frames (at least 1), got '{text}'")),
    }
}

/// `--frame-range A..B`: frames A to B−1.
fn parse_frame_range(text: &str) -> Result<Range<u32>, String> {
    let bounds = text.split_once("..").map(|(a, b)| (a.trim().parse::<u32>(), b.trim().parse::<u32>()));
    match bounds {
        Some((Ok(a), Ok(b))) if a < b => Ok(a..b),
        _ => Err(format!("--frame-range expects A..B with A < B (frames A to B−1), got '{text}'")),
    }
}

/// `--samples A..B`: one non-empty range of at most
/// `MAX_SAMPLES_PER_PIXEL` sample indices.
fn parse_samples(text: &str) -> Result<Range<u64>, String> {
    let set = SampleSet::parse(text).map_err(|e| format!("--samples: {e}"))?;
    match set.ranges() {
        [(a, b)] if b - a <= MAX_SAMPLES_PER_PIXEL => Ok(*a..*b),
        [_] => Err(format!("--samples {text}: a part holds at most {MAX_SAMPLES_PER_PIXEL} samples per pixel")),
        _ => Err(format!("--samples takes one range A..B, got '{text}'")),
    }
}

/// `--crop x0,y0,x1,y1`: four pixel coordinates (checked against the image
/// by the session).
fn parse_crop(text: &str) -> Result<PixelRect, String> {
    let numbers: Vec<Option<u32>> = text.split(',').map(|n| n.trim().parse().ok()).collect();
    match numbers[..] {
        [Some(x0), Some(y0), Some(x1), Some(y1)] => Ok(PixelRect { x0, y0, x1, y1 }),
        _ => {
            Err(format!("--crop expects x0,y0,x1,y1 with x0 < x1 and y0 < y1 (pixels; x1, y1 exclusive), got '{text}'"))
        }
    }
}

fn budget_seconds(text: &str) -> Result<Duration, String> {
    positive_seconds(text, "--time-budget must be a positive number of seconds")
}

fn checkpoint_seconds(text: &str) -> Result<Duration, String> {
    positive_seconds(text, "--checkpoint must be a positive number of seconds")
}

/// The progress bar on stderr (hidden when quiet or not a terminal).
pub(super) struct ProgressDisplay(pub(super) indicatif::ProgressBar);

impl ProgressDisplay {
    /// A bar over `total` pixel samples, or a spinner counting them.
    pub(super) fn new(visible: bool, total: Option<u64>) -> Self {
        let target = match visible {
            true => indicatif::ProgressDrawTarget::stderr(),
            false => indicatif::ProgressDrawTarget::hidden(),
        };
        let bar = indicatif::ProgressBar::with_draw_target(total, target);
        let template = match total {
            None => "{spinner} [{elapsed_precise}] {pos} pixel samples",
            Some(_) => "{spinner} [{elapsed_precise}] [{wide_bar}] {percent:>3}%  ETA {eta}",
        };
        if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
            bar.set_style(style);
        }
        ProgressDisplay(bar)
    }
}

impl Progress for ProgressDisplay {
    fn advance(&self, samples: u64) {
        self.0.inc(samples);
    }
}

impl SessionObserver for ProgressDisplay {
    fn checkpoint_failed(&self, error: &Diagnostic) {
        eprintln!("warning: checkpoint failed: {error}");
    }

    fn passes_done(&self) {
        self.0.finish_and_clear();
    }

    fn note(&self, note: &str) {
        self.0.suspend(|| eprintln!("note: {note}"));
    }
}

impl RenderArgs {
    /// The options of the session(s) these flags ask for.
    fn session_options(&self, overrides: Vec<(String, String)>) -> SessionOptions {
        let args = self;
        SessionOptions {
            scene_file: args.scene.clone(),
            overrides,
            spp: args.spp,
            seed: args.seed,
            sampler: args.sampler.map(SamplerKind::from),
            threads: args.threads,
            time_budget: args.time_budget,
            checkpoint: args.checkpoint,
            resume: args.resume.clone(),
            samples: args.samples.clone(),
            crop: args.crop,
            reference: args.reference.clone(),
            convergence: args.convergence.clone(),
            variance: args.aov.contains(&AovArg::Variance),
            side_by_side: args.side_by_side.clone(),
        }
    }
}

/// `render --frames N`: the sequence (`penumbra::render::sequence`) and
/// its printing (`super::sequence`).
fn run_sequence(args: RenderArgs, frames: u32, cancel: &AtomicBool) -> Result<(), Diagnostic> {
    let defines = parse_defines(&args.define)?;
    let sequence = Sequence::new(frames, &defines)?;
    let options = SequenceOptions {
        session: args.session_options(defines),
        integrator: args.integrator.map(|i| i.name().to_string()),
        frames: args.frame_range.clone().unwrap_or(0..frames),
        radiosity: match args.radiosity_update {
            Some(RadiosityUpdateArg::Fresh) => RadiosityUpdate::Fresh,
            _ => RadiosityUpdate::Incremental,
        },
    };
    if let Some(w) = penumbra::render::thread_cap_warning(args.threads) {
        eprintln!("warning: {w}");
    }
    let printer = super::sequence::Printer::new(args.quiet, !args.quiet && std::io::stderr().is_terminal());
    super::sequence::run(&sequence, &options, args.output.as_deref(), &printer, cancel)
}

pub fn run(args: RenderArgs, cancel: &AtomicBool) -> Result<(), Diagnostic> {
    if let Some(frames) = args.frames {
        return run_sequence(args, frames, cancel);
    }
    let process_start = Instant::now();
    let overrides = parse_defines(&args.define)?;
    let options = args.session_options(overrides.clone());
    // The outputs named on the command line, before the scene is loaded
    // (the session checks them all again with the scene's files).
    for note in output_plan(&options, args.output.as_deref(), None, &[]).check()? {
        eprintln!("note: {note}");
    }
    let mut loaded = load_file(&args.scene, &overrides)?;
    if let Some(integrator) = args.integrator {
        switch_integrator(&mut loaded, integrator.name())?;
    }
    if args.mode == ModeArg::Spectral {
        loaded.use_spectral_mode()?;
    }
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    if let Integrator::Radiosity(r) = &loaded.integrator {
        super::report_interrupted_solve(r.solution());
    }
    if let Some(w) = penumbra::render::thread_cap_warning(args.threads) {
        eprintln!("warning: {w}");
    }
    let session = RenderSession::new(loaded, options)?;
    let exr = args.output.clone().unwrap_or_else(|| session.default_output());
    let visible = !args.quiet && std::io::stderr().is_terminal();
    let progress = ProgressDisplay::new(visible, args.time_budget.is_none().then_some(session.pixel_samples()));
    let rendering = penumbra::interrupt::enter(penumbra::interrupt::Phase::Rendering);
    let outcome = session.run(Some(&exr), &progress, cancel)?;
    drop(rendering);
    let film = &outcome.film;
    if outcome.interrupted {
        let (lo, hi) = (film.min_samples(), film.max_samples());
        let done: u64 = film.counts().sum();
        eprintln!(
            "interrupted: {done} of {} pixel samples done ({lo}–{hi} per pixel); wrote {}; continue with --resume {}",
            session.pixel_samples(),
            written(&session, &exr),
            state_path(&exr).display()
        );
        // The exit status says it (130, `main`); the message above says what was kept.
        return Ok(());
    }
    warn_rejected(film);
    if !args.quiet {
        print_summary(&session, &outcome, &exr, process_start);
    }
    Ok(())
}

/// The summary on stdout.
fn print_summary(session: &RenderSession, outcome: &SessionOutcome, exr: &Path, process_start: Instant) {
    let (loaded, film, stats, curve) = (session.loaded(), &outcome.film, &outcome.stats, &outcome.curve);
    let scene = &loaded.scene;
    let (width, height) = (film.width, film.height);
    let (full_width, full_height) = (scene.camera.width(), scene.camera.height());
    let secs = stats.time.as_secs_f64();
    outln!("scene       {}", session.options().scene_file.display());
    outln!(
        "resolution  {width}×{height}, {} spp, integrator {}, mode {}, sampler {}, {} threads",
        film.min_samples(),
        loaded.integrator.name(),
        if scene.is_spectral() { "spectral" } else { "rgb" },
        session.sampler().name(),
        session.threads()
    );
    if session.is_part() {
        let samples = session.part_info(film).samples;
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
        outln!("error       relMSE {:.4e}, MSE {:.4e}, SMAPE {:.4e} against the reference", m.rel_mse, m.mse, m.smape);
    }
    if let Some(path) = &session.options().convergence {
        outln!("curve       {} ({} steps)", path.display(), curve.len());
    }
    outln!("wrote       {}", written(session, exr));
}

/// The images a session with output `output` writes: "OUT.exr and OUT.png",
/// or the 8-bit image alone.
fn written(session: &RenderSession, output: &Path) -> String {
    let ldr = session.ldr_output(output).0;
    match session.writes_exr(output) {
        true => format!("{} and {}", output.display(), ldr.display()),
        false => ldr.display().to_string(),
    }
}
