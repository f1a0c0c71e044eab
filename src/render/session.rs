//! A render session: a loaded scene rendered to an image, or to a part of it,
//! with everything around the passes of [`render_progressive`]: the sample
//! count, seed and sampler (the scene's unless overridden), worker threads,
//! a time budget, a convergence log against a reference, periodic
//! checkpoints, resumption from a saved state, and the files it writes.
//!
//! A session renders the sample indices [A, B) of every pixel of the
//! rectangle x0..x1 × y0..y1 of the sensor image (by default 0..spp of every
//! pixel). Sample i of pixel p is the same number in every session (it
//! depends on (seed, p, i) only), so parts rendered on different machines
//! merge into the one-machine image bit for bit ([`crate::render::merge`]),
//! and a session resumed from a state file ends with the image of an
//! uninterrupted one.
//!
//! Files, beside the output `OUT.exr`: `OUT.png` (the preview: sRGB, or
//! tonemapped as the scene's `ldrfilm` says, then `OUT.jpg` for a JPEG
//! one), `OUT.exr.state` (the exact render state, after a checkpoint or an
//! interruption), `OUT.variance.exr` (the per-pixel variance of one sample);
//! a part's `OUT.exr` holds its exact statistics (see
//! [`crate::film::write_part`]). An output named `.png`, `.jpg` or `.jpeg`
//! (the default `SCENE.png` / `SCENE.jpg` of a scene with an `ldrfilm`, as
//! Mitsuba 0.6 writes) is that 8-bit image alone, tonemapped by the film,
//! with no EXR. No file a session writes may be one of the scene's inputs
//! ([`RenderSession::run`] refuses before rendering).

use std::io::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crate::diagnostic::{Diagnostic, Location, Result};
use crate::film::{
    read_exr, read_state, write_exr, write_exr_with_channels, write_part, write_png, write_state, Film, LdrFileFormat,
    LdrFilm, PartInfo, PixelRect, RgbImage, SampleSet, StateKey,
};
use crate::integrator::{AovEstimator, Integrator, IntegratorSettings};
use crate::io::output_plan::{FileKind, OutputPlan};
use crate::loader::LoadedScene;
use crate::render::{
    check_reference_size, render_progressive, render_with, Checkpoint, Control, ConvergencePoint, PassStats, Progress,
    ProgressiveOptions,
};
use crate::sampling::{hash_combine, SamplerKind};

/// What a session renders and how; `None` fields take the scene's values.
#[derive(Clone, Debug, Default)]
pub struct SessionOptions {
    /// The scene file the scene was loaded from (named in the outputs).
    pub scene_file: PathBuf,
    /// The `-D` overrides the scene was loaded with (part of the scene hash,
    /// see [`scene_key`]).
    pub overrides: Vec<(String, String)>,
    /// Samples per pixel of the whole render (default: the scene's
    /// `sample_count`, or unlimited under a time budget).
    pub spp: Option<u32>,
    /// Sampler seed.
    pub seed: Option<u64>,
    /// Sampler.
    pub sampler: Option<SamplerKind>,
    /// Worker threads (default: all cores). The image does not depend on it.
    pub threads: Option<usize>,
    /// Stop after this much render time (up to `spp` if given as well).
    pub time_budget: Option<Duration>,
    /// Write the image so far and the render state this often.
    pub checkpoint: Option<Duration>,
    /// Continue the render saved in this state file.
    pub resume: Option<PathBuf>,
    /// Render only these sample indices of every pixel (a part; non-empty).
    pub samples: Option<Range<u64>>,
    /// Render only these pixels (a part).
    pub crop: Option<PixelRect>,
    /// A reference image (EXR) to measure the error against.
    pub reference: Option<PathBuf>,
    /// Render in passes of 1, 2, 4, … spp and write the error after each to
    /// this CSV (spp, seconds, MSE, relMSE, SMAPE).
    pub convergence: Option<PathBuf>,
    /// Also write `OUT.variance.exr`.
    pub variance: bool,
    /// Also render with the OpenGL model and the path tracer and write
    /// opengl | path tracer | false-color difference as this PNG.
    pub side_by_side: Option<PathBuf>,
}

/// What a session tells its caller while it runs.
pub trait SessionObserver: Progress {
    /// A periodic snapshot could not be written; the render goes on.
    fn checkpoint_failed(&self, error: &Diagnostic);
    /// The passes are over (finished, out of time or cancelled); the files
    /// are written next.
    fn passes_done(&self);
    /// Something worth knowing that is no problem (a stale temporary file
    /// removed).
    fn note(&self, _note: &str) {}
}

impl SessionObserver for () {
    fn checkpoint_failed(&self, _: &Diagnostic) {}
    fn passes_done(&self) {}
}

/// The result of [`RenderSession::run`].
pub struct SessionOutcome {
    /// The rendered pixels with their exact statistics.
    pub film: Film,
    /// What the passes did (paths, rays, render time).
    pub stats: PassStats,
    /// The error after each pass (with a reference; one point per pass).
    pub curve: Vec<ConvergencePoint>,
    /// The render was cancelled: the image and state are written, the
    /// variance and side-by-side files are not.
    pub interrupted: bool,
}

/// A loaded scene with everything decided about how to render it.
pub struct RenderSession {
    loaded: Arc<LoadedScene>,
    options: SessionOptions,
    seed: u64,
    sampler: SamplerKind,
    /// Made on first use (it reads the scene's files again): before the
    /// render when it writes a part or states, else if it is interrupted.
    key: std::sync::OnceLock<StateKey>,
    /// The pixels rendered.
    region: PixelRect,
    /// The first sample index rendered and how many from there.
    first_sample: u64,
    max_spp: u64,
    /// The session renders a part (`samples` or `crop` given).
    is_part: bool,
    reference: Option<RgbImage>,
    pool: rayon::ThreadPool,
}

/// Replaces the scene's integrator by `name` with its default parameters
/// (and prepares it) unless the scene's already is of that type.
pub fn switch_integrator(loaded: &mut LoadedScene, name: &str) -> Result<()> {
    if name != loaded.integrator.name() {
        let settings = IntegratorSettings::with_defaults(name)
            .ok_or_else(|| Diagnostic::new(format!("unknown integrator '{name}'")))?;
        let start = std::time::Instant::now();
        let (integrator, warnings) = settings.prepare(&loaded.scene, &loaded.gl_lights)?;
        loaded.integrator = integrator;
        for w in warnings {
            loaded.warnings.push(Diagnostic::new(w));
        }
        loaded.preprocess_time = start.elapsed();
    }
    Ok(())
}

impl RenderSession {
    /// Decides the sample count, seed, sampler, pixels and samples of the
    /// render, reads the reference and starts the worker threads. Errors
    /// name the option at fault.
    pub fn new(loaded: LoadedScene, options: SessionOptions) -> Result<Self> {
        Self::shared(Arc::new(loaded), options)
    }

    /// [`Self::new`] for a scene shared with other sessions: a scene loaded
    /// once renders many times (other seeds, sample counts, parts, at the
    /// same time from several threads) without loading it again.
    pub fn shared(loaded: Arc<LoadedScene>, options: SessionOptions) -> Result<Self> {
        let full_spp: u64 = match (options.spp, options.time_budget) {
            (Some(n), _) => n as u64,
            (None, Some(_)) => u32::MAX as u64,
            (None, None) => loaded.spp as u64,
        };
        if full_spp == 0 {
            return Err(Diagnostic::new("--spp must be at least 1"));
        }
        let seed = options.seed.unwrap_or(loaded.seed);
        let sampler = options.sampler.unwrap_or(loaded.sampler);
        let (full_width, full_height) = (loaded.scene.camera.width(), loaded.scene.camera.height());
        let region = match options.crop {
            Some(r) if r.x0 < r.x1 && r.y0 < r.y1 && r.x1 <= full_width && r.y1 <= full_height => r,
            Some(r) => {
                return Err(Diagnostic::new(format!(
                    "--crop expects x0,y0,x1,y1 with x0 < x1 ≤ {full_width} and y0 < y1 ≤ {full_height} (pixels; x1, \
                     y1 exclusive) for this {full_width}×{full_height} image, got '{r}'"
                )))
            }
            None => PixelRect::full(full_width, full_height),
        };
        if options.crop.is_some() && !loaded.rfilter.is_box() {
            return Err(Diagnostic::new(
                "--crop needs the box filter: with another <rfilter> the samples of a crop reach pixels outside \
                 it (render parts with --samples instead)",
            ));
        }
        let samples = options.samples.clone().unwrap_or(0..full_spp);
        let (width, height) = (region.width(), region.height());
        let reference = match &options.reference {
            // "PATH: the reference is …"
            Some(path) => {
                let r = read_exr(path)?;
                check_reference_size(&r, width, height).map_err(|e| e.with_location(Location::file(path)))?;
                Some(r)
            }
            None => None,
        };
        let has_aovs = !loaded.integrator.aov_names().is_empty();
        if has_aovs && (options.samples.is_some() || options.crop.is_some() || options.resume.is_some()) {
            return Err(Diagnostic::new(format!(
                "the '{}' integrator's extra channels are not kept in parts or render states: render it whole (no \
                 --samples, --crop or --resume)",
                loaded.integrator.name()
            )));
        }
        if loaded.integrator.adaptive().is_some() {
            let passes = options.time_budget.is_some() || options.convergence.is_some();
            let box_filter = loaded.rfilter.is_box();
            if let Some(e) =
                super::adaptive::refused_option(options.variance, options.samples.is_some(), passes, box_filter)
            {
                return Err(Diagnostic::new(e));
            }
        }
        let pool = crate::render::thread_pool(options.threads)?;
        Ok(RenderSession {
            is_part: options.samples.is_some() || options.crop.is_some(),
            first_sample: samples.start,
            max_spp: samples.end - samples.start,
            loaded,
            options,
            seed,
            sampler,
            key: std::sync::OnceLock::new(),
            region,
            reference,
            pool,
        })
    }

    /// The scene and its integrator.
    pub fn loaded(&self) -> &LoadedScene {
        &self.loaded
    }

    /// The options the session was made with.
    pub fn options(&self) -> &SessionOptions {
        &self.options
    }

    /// The sampler seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The sampler.
    pub fn sampler(&self) -> SamplerKind {
        self.sampler
    }

    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// The pixels rendered.
    pub fn region(&self) -> PixelRect {
        self.region
    }

    /// The session renders a part of the image (`samples` or `crop` given).
    pub fn is_part(&self) -> bool {
        self.is_part
    }

    /// The key its state files carry: a state resumes only the render that
    /// wrote it.
    pub fn key(&self) -> StateKey {
        *self.key.get_or_init(|| StateKey {
            seed: self.seed,
            scene: scene_key(&self.loaded.inputs, &self.options.overrides),
            sampler: self.sampler.name(),
            integrator: self.loaded.integrator_label(self.loaded.integrator.name()),
        })
    }

    /// Pixel samples of the whole session (pixels × samples per pixel).
    pub fn pixel_samples(&self) -> u64 {
        self.region.area().saturating_mul(self.max_spp)
    }

    /// The output file when none is given: `SCENE.exr` in the current
    /// directory, or for a part `SCENE.part-A-B.exr` (with
    /// `.crop-x0_y0_x1_y1` for a crop).
    pub fn default_output(&self) -> PathBuf {
        let scene = &self.options.scene_file;
        let stem = scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "render".into());
        if !self.is_part {
            let extension = self.loaded.film.ldr().map_or("exr", |f| f.file_format.extension());
            return PathBuf::from(format!("{stem}.{extension}"));
        }
        let crop = self.options.crop.map(|_| format!(".crop-{}", self.region).replace(',', "_")).unwrap_or_default();
        let (start, end) = (self.first_sample, self.first_sample + self.max_spp);
        PathBuf::from(format!("{stem}.part-{start}-{end}{crop}.exr"))
    }

    /// What a part written from `film` declares: the samples its pixels
    /// hold, [A, A + count) (see `merge` for pixels that hold fewer, after an
    /// interruption).
    pub fn part_info(&self, film: &Film) -> PartInfo {
        let camera = &self.loaded.scene.camera;
        PartInfo {
            scene_hash: self.key().scene,
            scene: self.options.scene_file.display().to_string(),
            seed: self.seed,
            sampler: self.sampler.name().to_string(),
            integrator: self.loaded.integrator_label(self.loaded.integrator.name()).to_string(),
            resolution: (camera.width(), camera.height()),
            samples: SampleSet::range(film.first_sample, film.first_sample + film.max_samples()),
        }
    }

    /// The EXR metadata of an image rendered from `film`.
    fn attributes(&self, film: &Film) -> Vec<(&'static str, String)> {
        let (lo, hi) = (film.min_samples(), film.max_samples());
        vec![
            ("penumbra:spp", lo.to_string()),
            ("penumbra:spp_max", hi.to_string()),
            ("penumbra:seed", self.seed.to_string()),
            ("penumbra:scene", self.options.scene_file.display().to_string()),
            ("penumbra:integrator", self.loaded.integrator_label(self.loaded.integrator.name()).to_string()),
        ]
    }

    /// Whether the output `output` is an EXR (a part always is; otherwise
    /// unless it is named `.png`, `.jpg` or `.jpeg`).
    pub fn writes_exr(&self, output: &Path) -> bool {
        writes_exr(self.is_part, output)
    }

    /// The 8-bit image written for output `output` and its format: `output`
    /// itself when it is no EXR, else the preview beside it, in the format
    /// of the scene's `ldrfilm` (PNG without one).
    pub fn ldr_output(&self, output: &Path) -> (PathBuf, LdrFileFormat) {
        match LdrFileFormat::of_path(output) {
            Some(format) if !self.writes_exr(output) => (output.to_path_buf(), format),
            _ => {
                let format = self.ldr_film().file_format;
                (output.with_extension(format.extension()), format)
            }
        }
    }

    /// How the 8-bit image is tonemapped: the scene's `ldrfilm`, or sRGB.
    fn ldr_film(&self) -> LdrFilm {
        self.loaded.film.ldr().copied().unwrap_or_default()
    }

    /// Writes `film`'s image to `output`: the EXR (a part with its
    /// statistics, for a part) and the 8-bit image beside it, or the 8-bit
    /// image alone (see [`Self::ldr_output`]).
    fn write_image(&self, output: &Path, film: &Film) -> Result<()> {
        let image = film.image();
        if self.writes_exr(output) {
            match self.is_part {
                true => write_part(output, film, &self.part_info(film))?,
                false if film.aovs.channels() > 0 => {
                    write_exr_with_channels(output, &image, &film.aov_means(), &self.attributes(film))?
                }
                false => write_exr(output, &image, &self.attributes(film))?,
            }
        }
        let (path, format) = self.ldr_output(output);
        self.ldr_film().write(&path, &image, format)
    }

    /// The files the session writes for output `output` and reads, for
    /// [`OutputPlan::check`] (see [`output_plan`]).
    pub fn output_plan(&self, output: Option<&Path>) -> OutputPlan {
        output_plan(&self.options, output, Some(self.ldr_film().file_format), &self.loaded.inputs)
    }

    /// The image files [`Self::write_image`] writes for `output`.
    fn written_images(&self, output: &Path) -> Vec<PathBuf> {
        let ldr = self.ldr_output(output).0;
        match self.writes_exr(output) {
            true => vec![output.to_path_buf(), ldr],
            false => vec![ldr],
        }
    }

    /// The render keeps sums of squares ([`Film::with_variance`]): for its
    /// variance image, or as a part (a merge may write one).
    fn needs_variance(&self) -> bool {
        self.options.variance || self.is_part
    }

    /// The film to start from: the resumed state, or an empty one.
    fn start_film(&self) -> Result<Film> {
        let Some(path) = &self.options.resume else {
            let film = self.loaded.film(self.region, self.first_sample).with_aovs(self.loaded.integrator.aov_names());
            return Ok(if self.needs_variance() { film.with_variance() } else { film });
        };
        let mut film = read_state(path, self.key())?;
        if film.is_filtered() == self.loaded.rfilter.is_box() {
            return Err(Diagnostic::new(format!(
                "{}: the state was rendered with another reconstruction filter than the scene's",
                path.display()
            )));
        }
        film.rfilter = self.loaded.rfilter;
        if (film.rect(), film.first_sample) != (self.region, self.first_sample) {
            return Err(Diagnostic::new(format!(
                "{}: the state holds pixels {} from sample {}, not pixels {} from sample {} as asked (give the same \
                 --crop and --samples as the interrupted render)",
                path.display(),
                film.rect().span(),
                film.first_sample,
                self.region.span(),
                self.first_sample
            )));
        }
        let held = film.max_samples();
        if held > self.max_spp {
            let (first, end) = (self.first_sample, self.first_sample + self.max_spp);
            let asked = match self.options.samples {
                Some(_) => format!("--samples {first}..{end}"),
                None => format!("--spp {end}"),
            };
            return Err(Diagnostic::new(format!(
                "{}: the state already holds {held} samples per pixel (samples {first}..{}), more than the {} of \
                 {asked}: resume with at least as many",
                path.display(),
                first + held,
                self.max_spp
            )));
        }
        if self.loaded.integrator.adaptive().is_some() && film.counts().any(|n| n != 0 && n != self.max_spp) {
            return Err(Diagnostic::new(format!(
                "{}: the state holds pixels with other than 0 or {} samples: 'adaptive' sampling resumes only an \
                 interrupted render of the same --spp",
                path.display(),
                self.max_spp
            )));
        }
        if self.needs_variance() && !film.has_variance() {
            return Err(Diagnostic::new(format!(
                "{}: the state holds no sums of squares (its render wrote no variance image), so it cannot resume \
                 a render that needs them (one writing the variance image, or a part): render again, or resume \
                 without --aov variance",
                path.display()
            )));
        }
        Ok(film)
    }

    /// Renders, writing the image to `output` (and the files beside it; no
    /// image files without one). Stops early when `cancel` becomes true:
    /// then the image and the state are written and the outcome says
    /// `interrupted`.
    pub fn run(
        &self,
        output: Option<&Path>,
        observer: &dyn SessionObserver,
        cancel: &AtomicBool,
    ) -> Result<SessionOutcome> {
        for note in self.output_plan(output).check()? {
            observer.note(&note);
        }
        if self.is_part || self.options.checkpoint.is_some() || self.options.resume.is_some() {
            // The key of the scene as loaded, not as it may be edited during the render.
            self.key();
        }
        let mut film = self.start_film()?;
        observer.advance(film.counts().map(|count| count.min(self.max_spp)).sum());
        let state = output.map(state_path);
        let write_snapshot = |film: &Film| {
            let (Some(exr), Some(state)) = (output, &state) else { return };
            let written = self.write_image(exr, film).and_then(|_| write_state(state, film, self.key()));
            if let Err(e) = written {
                observer.checkpoint_failed(&e);
            }
        };
        let checkpoint = self.options.checkpoint.map(|interval| Checkpoint::new(interval, &write_snapshot));
        let control = Control { progress: observer, cancel, checkpoint: checkpoint.as_ref() };
        let options = ProgressiveOptions {
            max_spp: self.max_spp,
            time_budget: self.options.time_budget,
            doubling: self.options.convergence.is_some(),
        };
        let (scene, integrator) = (&self.loaded.scene, &self.loaded.integrator);
        let (stats, curve) = self.pool.install(|| {
            render_progressive(
                scene,
                integrator,
                self.sampler,
                self.seed,
                &mut film,
                options,
                self.reference.as_ref(),
                control,
            )
        });
        observer.passes_done();
        let interrupted = cancel.load(Ordering::SeqCst);
        // Every file is tried, the image first: one that cannot be written
        // (a full disk) loses no other, and the error says what was kept.
        let mut writes = FinalWrites::default();
        if let (Some(exr), Some(state)) = (output, &state) {
            // In the session's worker threads (the conversions run in parallel).
            writes.attempt(self.written_images(exr), self.pool.install(|| self.write_image(exr, &film)));
            if interrupted || self.options.checkpoint.is_some() {
                writes.attempt(vec![state.clone()], write_state(state, &film, self.key()));
            } else if self.options.resume.as_deref() == Some(state.as_path()) {
                // The render is complete: its state file is no longer needed.
                let _ = std::fs::remove_file(state);
            }
            if !interrupted && self.options.variance {
                let variance = aov_path(exr, "variance");
                let written = write_exr(&variance, &film.variance_image(), &self.attributes(&film));
                writes.attempt(vec![variance], written);
            }
        }
        if let Some(path) = &self.options.convergence {
            let mut csv = String::from("spp,seconds,mse,rel_mse,smape\n");
            for p in &curve {
                if let Some(m) = &p.metrics {
                    csv += &format!("{},{:.6},{:.9e},{:.9e},{:.9e}\n", p.spp, p.seconds, m.mse, m.rel_mse, m.smape);
                }
            }
            let written = crate::io::atomic::write_file(path, |w| w.write_all(csv.as_bytes()));
            writes.attempt(vec![path.clone()], written);
        }
        if let (false, Some(path)) = (interrupted, &self.options.side_by_side) {
            writes.attempt(vec![path.clone()], self.write_side_by_side(path, film.min_samples()));
        }
        writes.finish()?;
        Ok(SessionOutcome { film, stats, curve, interrupted })
    }

    /// Renders the scene with the OpenGL model and with the path tracer at
    /// `spp` and writes opengl | path tracer | difference as one PNG.
    fn write_side_by_side(&self, path: &Path, spp: u64) -> Result<()> {
        let loaded = &self.loaded;
        let integrator_of =
            |name: &str| match (loaded.integrator.name() == name, IntegratorSettings::with_defaults(name)) {
                (false, Some(settings)) => settings.prepare(&loaded.scene, &loaded.gl_lights).map(|(i, _)| i),
                _ => Ok(loaded.integrator.clone()),
            };
        let (opengl, path_tracer) = (integrator_of("opengl")?, integrator_of("path")?);
        let render = |integrator: &Integrator| {
            self.pool.install(|| render_with(&loaded.scene, integrator, self.sampler, self.seed, spp.max(1) as u32))
        };
        let (gl, _) = render(&opengl);
        let (pt, _) = render(&path_tracer);
        let (gl, pt) = (gl.image(), pt.image());
        let difference = crate::stats::compare::false_color_difference(&pt, &gl)?;
        write_png(path, &RgbImage::side_by_side(&[&gl, &pt, &difference]))
    }
}

/// The files a render with `options` to `output` writes and the files it
/// reads: `preview` is the format of the 8-bit image beside an EXR output
/// and `scene_inputs` the files the scene reads, once the scene is loaded
/// (before, only the files named by the options are known: their
/// directories and names are checked before loading, the rest after).
///
/// Outputs: `-o` (an EXR; a `.png`/`.jpg`/`.jpeg` 8-bit image alone for a
/// whole render), its preview, `OUT.variance.exr`, the state `OUT.exr.state`
/// (written by checkpoints and by an interruption, so always planned),
/// `--convergence` (CSV), `--side-by-side` (PNG); without `-o`, the current
/// directory. Inputs: the scene and its files, `--reference`, `--resume`
/// (which the new state may replace: it is read whole first).
pub fn output_plan(
    options: &SessionOptions,
    output: Option<&Path>,
    preview: Option<LdrFileFormat>,
    scene_inputs: &[PathBuf],
) -> OutputPlan {
    let mut plan = OutputPlan::new();
    let is_part = options.samples.is_some() || options.crop.is_some();
    match output {
        Some(out) => {
            match writes_exr(is_part, out) {
                true => plan.output(out, "-o", FileKind::Exr),
                false => plan.output(out, "-o", FileKind::Ldr),
            };
            if let (true, Some(format)) = (writes_exr(is_part, out), preview) {
                plan.derived_output(out.with_extension(format.extension()), "-o", FileKind::Ldr, "the preview");
            }
            if options.variance {
                plan.derived_output(aov_path(out, "variance"), "-o", FileKind::Exr, "the variance image");
            }
            plan.derived_output(state_path(out), "-o", FileKind::State, "the render state");
            if let Some(resume) = &options.resume {
                plan.replaceable_input(resume, "the state to resume (--resume)", &state_path(out));
            }
        }
        None => {
            plan.directory_of_output("render.exr", "-o");
            plan.inputs(options.resume.as_slice(), "the state to resume (--resume)");
        }
    }
    plan.output_opt(options.convergence.as_ref(), "--convergence", FileKind::Csv)
        .output_opt(options.side_by_side.as_ref(), "--side-by-side", FileKind::Png)
        .scene_inputs(&options.scene_file, scene_inputs, options.reference.as_ref());
    plan
}

/// Whether the output `output` of a session is an EXR: a part always is;
/// a whole render unless it is named `.png`, `.jpg` or `.jpeg`.
fn writes_exr(is_part: bool, output: &Path) -> bool {
    is_part || LdrFileFormat::of_path(output).is_none()
}

/// The files written at the end of a command and the writes that failed.
#[derive(Default)]
pub(crate) struct FinalWrites {
    written: Vec<PathBuf>,
    failed: Vec<Diagnostic>,
}

impl FinalWrites {
    /// Records the result of writing `files`.
    pub(crate) fn attempt(&mut self, files: Vec<PathBuf>, result: Result<()>) {
        match result {
            Ok(()) => self.written.extend(files),
            Err(e) => self.failed.push(e),
        }
    }

    /// An error naming every failed write and the files kept, if a write
    /// failed.
    pub(crate) fn finish(self) -> Result<()> {
        if self.failed.is_empty() {
            return Ok(());
        }
        let failures: Vec<String> = self.failed.iter().map(|e| e.to_string()).collect();
        let kept = match self.written.is_empty() {
            true => "no file was written".to_string(),
            false => {
                let names: Vec<String> = self.written.iter().map(|p| p.display().to_string()).collect();
                format!("written: {}", names.join(", "))
            }
        };
        Err(Diagnostic::new(format!("{}\n({kept})", failures.join("\n"))))
    }
}

/// The sRGB preview written beside `exr`: OUT.exr → OUT.png.
pub fn preview_path(exr: &Path) -> PathBuf {
    exr.with_extension("png")
}

/// The render state written beside `exr`: OUT.exr → OUT.exr.state.
pub fn state_path(exr: &Path) -> PathBuf {
    let mut name = exr.as_os_str().to_os_string();
    name.push(".state");
    PathBuf::from(name)
}

/// An extra image (AOV) written beside `exr`: OUT.exr → OUT.NAME.exr.
pub fn aov_path(exr: &Path, name: &str) -> PathBuf {
    let stem = exr.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    exr.with_file_name(format!("{stem}.{name}.exr"))
}

/// A hash of what determines a render's scene, the same on every machine:
/// the contents (not the paths) of the scene's input files in the order the
/// loader lists them (the scene file, its includes, meshes, textures; see
/// `LoadedScene::inputs`) and the -D overrides (in name order: `-D a=1 -D
/// b=2` is `-D b=2 -D a=1`). A CRC-32 (it runs at GB/s), with the total
/// length mixed in. Files that are not regular files (or cannot be read)
/// count as a marker, never read to their end.
pub fn scene_key(inputs: &[PathBuf], overrides: &[(String, String)]) -> u64 {
    use std::io::Read as _;
    let mut crc = crc32fast::Hasher::new();
    let mut length = 0u64;
    let mut buffer = vec![0u8; 1 << 16];
    for file in inputs {
        let regular = std::fs::metadata(file).ok().filter(|m| m.is_file());
        let opened = regular.and_then(|m| std::fs::File::open(file).ok().map(|f| f.take(m.len())));
        let Some(mut reader) = opened else {
            crc.update(b"\0unreadable\0");
            continue;
        };
        let mut file_length = 0u64;
        while let Ok(n @ 1..) = reader.read(&mut buffer) {
            crc.update(&buffer[..n]);
            file_length += n as u64;
        }
        crc.update(&file_length.to_le_bytes());
        length += file_length;
    }
    let mut by_name: Vec<&(String, String)> = overrides.iter().collect();
    by_name.sort_by(|a, b| a.0.cmp(&b.0)); // stable: repeats of one name keep their order
    for (k, v) in by_name {
        crc.update(format!("-D {k}={v}\0").as_bytes());
    }
    hash_combine(crc.finalize() as u64, length)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::{merge_parts, LoadedPart};
    use crate::loader::load_str;

    /// A 12×8 diffuse sphere under a constant sky, 5 samples per pixel.
    const SCENE: &str = r#"<scene version="3.0.0"><emitter type="constant"/><shape type="sphere"><bsdf type="diffuse"/></shape>
        <sensor type="perspective"><transform name="to_world"><lookat origin="0,0,4" target="0,0,0" up="0,1,0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="5"/></sampler><film type="hdrfilm">
        <integer name="width" value="12"/><integer name="height" value="8"/><rfilter type="box"/></film></sensor></scene>"#;

    fn loaded() -> LoadedScene {
        load_str(SCENE, Path::new("session-test.xml"), &[]).unwrap()
    }

    fn options() -> SessionOptions {
        SessionOptions { scene_file: "session-test.xml".into(), threads: Some(2), ..Default::default() }
    }

    /// The image of `film`, as bits.
    fn bits(film: &Film) -> Vec<[u32; 3]> {
        film.image().pixels.iter().map(|p| p.to_array().map(f32::to_bits)).collect()
    }

    /// The plain render of the scene at `spp` with `sampler` and seed 11.
    fn plain(sampler: SamplerKind, spp: u32) -> Vec<[u32; 3]> {
        let loaded = loaded();
        bits(&render_with(&loaded.scene, &loaded.integrator, sampler, 11, spp).0)
    }

    fn run(options: SessionOptions) -> (SessionOutcome, RenderSession) {
        let session = RenderSession::new(loaded(), SessionOptions { seed: Some(11), ..options }).unwrap();
        let outcome = session.run(None, &(), &AtomicBool::new(false)).unwrap();
        assert!(!outcome.interrupted);
        (outcome, session)
    }

    #[test]
    fn a_plain_session_is_the_plain_render() {
        let (outcome, _) = run(options());
        assert_eq!(bits(&outcome.film), plain(SamplerKind::Independent, 5));
        assert_eq!(outcome.stats.paths, 12 * 8 * 5);
        let (outcome, _) =
            run(SessionOptions { sampler: Some(SamplerKind::LowDiscrepancy), spp: Some(3), ..options() });
        assert_eq!(bits(&outcome.film), plain(SamplerKind::LowDiscrepancy, 3));
        assert_ne!(bits(&outcome.film), plain(SamplerKind::Independent, 3));
    }

    /// Samples 0..2 of the whole image, 2..5 of its left and right halves:
    /// merged, the plain 5-sample render bit for bit.
    #[test]
    fn parts_of_sessions_merge_into_the_plain_render() {
        let halves = [PixelRect { x0: 0, y0: 0, x1: 5, y1: 8 }, PixelRect { x0: 5, y0: 0, x1: 12, y1: 8 }];
        let mut parts = Vec::new();
        for (samples, crop) in [(0..2, None), (2..5, Some(halves[0])), (2..5, Some(halves[1]))] {
            let (outcome, session) = run(SessionOptions { samples: Some(samples), crop, ..options() });
            assert!(session.is_part());
            let info = session.part_info(&outcome.film);
            parts.push(LoadedPart { path: session.default_output(), film: outcome.film, info });
        }
        assert_eq!(parts[1].path, Path::new("session-test.part-2-5.crop-0_0_5_8.exr"));
        let merged = merge_parts(&parts, None).unwrap();
        assert!(merged.gaps.is_empty());
        assert_eq!(bits(&merged.film), plain(SamplerKind::Independent, 5));
        // The first samples of every pixel are the plain render's first samples.
        assert_eq!(bits(&parts[0].film), plain(SamplerKind::Independent, 2));
    }

    /// A session that stops at 2 samples, saved and resumed to 5, ends with
    /// the uninterrupted image; a state resumes only its own render.
    #[test]
    fn a_resumed_session_equals_the_uninterrupted_one() {
        let (first, session) = run(SessionOptions { spp: Some(2), ..options() });
        assert_eq!(bits(&first.film), plain(SamplerKind::Independent, 2));
        let dir = std::env::temp_dir().join(format!("penumbra-session-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let state = dir.join("out.exr.state");
        write_state(&state, &first.film, session.key()).unwrap();
        let (resumed, _) = run(SessionOptions { resume: Some(state.clone()), ..options() });
        assert_eq!(bits(&resumed.film), plain(SamplerKind::Independent, 5));
        assert_eq!(resumed.stats.paths, 12 * 8 * 3, "only the missing samples are rendered");
        let other_seed =
            RenderSession::new(loaded(), SessionOptions { resume: Some(state), seed: Some(12), ..options() });
        let other_seed = other_seed.and_then(|s| s.run(None, &(), &AtomicBool::new(false)).map(|_| ()));
        assert!(other_seed.is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A plain session's film has no sums of squares; one writing the
    /// variance image, or a part, has them; a state without them cannot
    /// resume a render that needs them.
    #[test]
    fn sums_of_squares_only_when_needed() {
        let (first, session) = run(SessionOptions { spp: Some(2), ..options() });
        assert!(!first.film.has_variance());
        let (with_variance, _) = run(SessionOptions { spp: Some(2), variance: true, ..options() });
        assert!(with_variance.film.has_variance());
        assert_eq!(bits(&with_variance.film), bits(&first.film));
        let (part, _) = run(SessionOptions { samples: Some(0..2), ..options() });
        assert!(part.film.has_variance());
        let dir = scratch("squares");
        let state = dir.join("out.exr.state");
        write_state(&state, &first.film, session.key()).unwrap();
        let resumed = RenderSession::new(
            loaded(),
            SessionOptions { resume: Some(state.clone()), variance: true, seed: Some(11), ..options() },
        )
        .unwrap();
        let error = resumed.run(None, &(), &AtomicBool::new(false)).err().unwrap().to_string();
        assert!(error.contains("the state holds no sums of squares"), "{error}");
        let (resumed, _) = run(SessionOptions { resume: Some(state), ..options() });
        assert_eq!(bits(&resumed.film), plain(SamplerKind::Independent, 5));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_cancelled_session_renders_nothing_and_says_so() {
        let session = RenderSession::new(loaded(), options()).unwrap();
        let outcome = session.run(None, &(), &AtomicBool::new(true)).unwrap();
        assert!(outcome.interrupted);
        assert_eq!(outcome.film.max_samples(), 0);
    }

    /// A scratch directory for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("penumbra-session-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// With an `ldrfilm`, the default output is the 8-bit image alone
    /// (SCENE.png, SCENE.jpg for JPEG), tonemapped by the film; an EXR output
    /// gets the film's image as its preview.
    #[test]
    fn an_ldrfilm_writes_its_tonemapped_image() {
        let film =
            r#"<film type="ldrfilm"><string name="file_format" value="jpeg"/><float name="exposure" value="1"/>"#;
        let text = SCENE.replace(r#"<film type="hdrfilm">"#, film);
        let dir = scratch("ldrfilm");
        let loaded = load_str(&text, &dir.join("ldr.xml"), &[]).unwrap();
        let session = RenderSession::new(loaded, SessionOptions { seed: Some(11), ..options() }).unwrap();
        assert_eq!(session.default_output(), Path::new("session-test.jpg"));
        let output = dir.join("out.png");
        let outcome = session.run(Some(&output), &(), &AtomicBool::new(false)).unwrap();
        assert!(!dir.join("out.exr").exists() && output.exists());
        let written = ::image::open(&output).unwrap().to_rgb8();
        let ldr = session.loaded().film.ldr().copied().unwrap();
        assert_eq!(written.as_raw(), &ldr.tonemap(&outcome.film.image()), "PNG as asked, tonemapped by the film");
        assert_ne!(written.as_raw(), &LdrFilm::default().tonemap(&outcome.film.image()), "exposure +1 applied");
        let exr = dir.join("out.exr");
        session.run(Some(&exr), &(), &AtomicBool::new(false)).unwrap();
        assert!(exr.exists() && dir.join("out.jpg").exists());
        std::fs::remove_dir_all(&dir).ok();
    }

    /// No output may overwrite a file the scene reads: the scene file
    /// itself, or a texture where the preview would go.
    #[test]
    fn outputs_never_overwrite_inputs() {
        let dir = scratch("inputs");
        write_png(&dir.join("wood.png"), &RgbImage::new(2, 2)).unwrap();
        let texture = r#"<bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="wood.png"/></texture></bsdf>"#;
        let text = SCENE.replace(r#"<bsdf type="diffuse"/>"#, texture);
        let scene = dir.join("wood.xml");
        std::fs::write(&scene, &text).unwrap();
        let loaded = crate::loader::load_file(&scene, &[]).unwrap();
        let session = RenderSession::new(loaded, options()).unwrap();
        let before = std::fs::read(dir.join("wood.png")).unwrap();
        for output in [dir.join("wood.exr"), dir.join("wood.png"), scene.clone()] {
            let error = session.run(Some(&output), &(), &AtomicBool::new(false)).err().unwrap();
            assert!(error.to_string().contains("refusing to write over a file the scene reads"), "{error}");
        }
        assert_eq!(std::fs::read(dir.join("wood.png")).unwrap(), before);
        assert!(!dir.join("wood.exr").exists());
        assert_eq!(std::fs::read_to_string(&scene).unwrap(), text);
        session.run(Some(&dir.join("out.exr")), &(), &AtomicBool::new(false)).unwrap();
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn options_outside_the_image_are_errors() {
        let crop = Some(PixelRect { x0: 0, y0: 0, x1: 13, y1: 8 });
        let error = RenderSession::new(loaded(), SessionOptions { crop, ..options() }).err().unwrap();
        assert!(error.to_string().contains("for this 12×8 image, got '0,0,13,8'"), "{error}");
        let error = RenderSession::new(loaded(), SessionOptions { spp: Some(0), ..options() }).err().unwrap();
        assert!(error.to_string().contains("--spp must be at least 1"), "{error}");
    }
}
