//! Frame sequences: a scene rendered N times with `-D` values that move
//! its camera, its lights or anything else its `<default>` parameters
//! reach, reusing what did not change from frame to frame.
//!
//! # Interpolation
//! `-D name=A:B` with N frames gives frame k (0 ≤ k < N) the value
//!
//! v_k = A + (B − A)·(k/(N − 1)),   v_{N−1} = B,   and v_0 = A for N = 1,
//!
//! computed in f64 (the last frame is B itself rather than
//! A + (B − A)·1, which can round away from B). A plain `-D name=value`
//! holds for every frame. The value is given to the scene as the text
//! Rust's `Display` writes for the f64 ([`value_text`]): the shortest
//! decimal that parses back to the same f64 (never an exponent), so frame k
//! is exactly the single render with `-D name=TEXT`, and the same seed: a
//! sequence's frames can be rendered apart (on other machines, as parts)
//! and match. [`Sequence::overrides`] lists them; the summary prints them.
//!
//! Only a parameter the scene declares with a numeric `<default>` can be
//! animated (the file stays a valid Mitsuba scene that renders its
//! defaults), and `A:B` must be two numbers.
//!
//! # Reuse
//! Frames are loaded through one [`SceneCache`]: meshes, bitmaps and the
//! BVH are built once while the frames change only the camera, emitters,
//! materials or settings (render space is fixed by the scene file's own
//! camera, so a moving camera moves no shape: see
//! `crate::loader::builder`). With the `radiosity` integrator, a frame on
//! the BVH of the frame before keeps its solution when nothing it reads
//! changed (a camera-only sequence solves once), and otherwise updates it
//! incrementally ([`crate::radiosity::incremental`]) when only the
//! emission changed. An incremental frame agrees with the single render
//! within the solver's tolerance, not bit for bit; [`RadiosityUpdate::Fresh`]
//! solves every frame afresh for bit-identical frames. Every frame says
//! what it rebuilt ([`FrameReport`]).
//!
//! # Outputs
//! Output `OUT.exr` gives `OUT.0000.exr`, `OUT.0001.exr`, … (with their
//! PNGs and the other files a single render writes beside them; four
//! digits, more for 10⁴ frames or more) and the animated preview
//! `OUT.gif` ([`crate::film::animation`]) of the frames rendered, when the
//! whole sequence was. Every frame's files are checked before anything is
//! loaded or rendered ([`Sequence::output_plan`]). Ctrl-C stops the
//! sequence as it stops a render: the frames done are kept, the current
//! frame is written with its state, and no preview is written.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::diagnostic::{Diagnostic, Location, Result};
use crate::film::{LdrFileFormat, RgbImage};
use crate::integrator::{Integrator, IntegratorSettings};
use crate::io::output_plan::{FileKind, OutputPlan};
use crate::loader::{load_frame, CacheCounters, SceneCache};
use crate::radiosity::incremental::{self, SolvedFrame, UpdateKind};
use crate::render::session::{output_plan, RenderSession, SessionObserver, SessionOptions, SessionOutcome};

/// A `-D name=A:B`: the parameter `name` going from `from` to `to`.
#[derive(Clone, Debug, PartialEq)]
pub struct Animated {
    /// The parameter.
    pub name: String,
    /// Its value in the first frame.
    pub from: f64,
    /// Its value in the last frame.
    pub to: f64,
}

/// One `-D` of a sequence, in the order given (a later one of the same
/// name wins, as for a single render).
#[derive(Clone, Debug, PartialEq)]
enum Define {
    Constant(String, String),
    Animated(Animated),
}

/// N frames and their `-D` values.
#[derive(Clone, Debug, PartialEq)]
pub struct Sequence {
    frames: u32,
    defines: Vec<Define>,
}

/// The text of an interpolated value: Rust's shortest round-trip decimal
/// (see the module documentation), so `value_text(v).parse() == Ok(v)`.
pub fn value_text(value: f64) -> String {
    format!("{value}")
}

impl Sequence {
    /// `frames` frames with the `-D` pairs `defines`: a value `A:B` of two
    /// numbers is animated, any other value is constant; a value with a
    /// `:` that is not two numbers is an error.
    pub fn new(frames: u32, defines: &[(String, String)]) -> Result<Self> {
        if frames < 1 {
            return Err(Diagnostic::new(format!("--frames must be at least 1, got {frames}")));
        }
        let defines = defines
            .iter()
            .map(|(name, value)| match value.split_once(':') {
                None => Ok(Define::Constant(name.clone(), value.clone())),
                Some((a, b)) => match (number(a), number(b)) {
                    (Some(from), Some(to)) => Ok(Define::Animated(Animated { name: name.clone(), from, to })),
                    _ => Err(Diagnostic::new(format!(
                        "-D {name}={value}: with --frames, a value A:B animates the parameter from A to B, and A \
                         and B must be numbers"
                    ))),
                },
            })
            .collect::<Result<_>>()?;
        Ok(Self { frames, defines })
    }

    /// Frames in the sequence.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// The animated parameters.
    pub fn animated(&self) -> impl Iterator<Item = &Animated> {
        self.defines.iter().filter_map(|d| match d {
            Define::Animated(a) => Some(a),
            Define::Constant(..) => None,
        })
    }

    /// The value of `animated` in frame `k` (module documentation).
    pub fn value(&self, animated: &Animated, k: u32) -> f64 {
        let last = self.frames.saturating_sub(1);
        match k {
            0 => animated.from,
            k if k >= last => animated.to,
            k => animated.from + (animated.to - animated.from) * (k as f64 / last as f64),
        }
    }

    /// The `-D` pairs of frame `k`, in the order given: what a single
    /// render of that frame is given.
    pub fn overrides(&self, k: u32) -> Vec<(String, String)> {
        self.defines
            .iter()
            .map(|d| match d {
                Define::Constant(name, value) => (name.clone(), value.clone()),
                Define::Animated(a) => (a.name.clone(), value_text(self.value(a, k))),
            })
            .collect()
    }

    /// Checks that every animated parameter is declared by the scene file
    /// `scene` with a numeric `<default>` (parsed with frame 0's values).
    pub fn check_declared(&self, scene: &Path) -> Result<()> {
        if self.animated().next().is_none() {
            return Ok(());
        }
        let tree = crate::loader::xml::parse_file(scene, &self.overrides(0))?;
        for a in self.animated() {
            let Some(declared) = tree.defaults.iter().find(|d| d.name == a.name) else {
                return Err(Diagnostic::at(
                    Location::file(scene),
                    format!(
                        "-D {}=A:B animates ${}, but the scene declares no <default name=\"{}\" value=\"...\"/> (only \
                         declared parameters can be animated)",
                        a.name, a.name, a.name
                    ),
                ));
            };
            if number(&declared.value).is_none() {
                return Err(Diagnostic::at(
                    declared.location.clone(),
                    format!(
                        "<default name=\"{}\">: -D {}=A:B animates it, but its value '{}' is not a number",
                        a.name, a.name, declared.value
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The digits of a frame number in file names: 4, or more for 10⁴
    /// frames or more.
    fn digits(&self) -> usize {
        (self.frames.saturating_sub(1)).to_string().len().max(4)
    }

    /// Frame `k`'s output for the sequence's output `output`: `OUT.exr` →
    /// `OUT.000k.exr`.
    pub fn frame_output(&self, output: &Path, k: u32) -> PathBuf {
        let stem = output.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let name = match output.extension() {
            Some(ext) => format!("{stem}.{k:0width$}.{}", ext.to_string_lossy(), width = self.digits()),
            None => format!("{stem}.{k:0width$}", width = self.digits()),
        };
        output.with_file_name(name)
    }

    /// The animated preview of output `output`: `OUT.gif`.
    pub fn preview_output(output: &Path) -> PathBuf {
        output.with_extension("gif")
    }

    /// Every file the frames `frames` write and read (each frame's
    /// [`output_plan`] with its own `-D` values, and the preview), for
    /// [`OutputPlan::check`] before any work.
    pub fn output_plan(
        &self,
        options: &SequenceOptions,
        output: Option<&Path>,
        preview: Option<LdrFileFormat>,
        scene_inputs: &[PathBuf],
    ) -> OutputPlan {
        let mut plan = OutputPlan::new();
        for k in options.frames.clone() {
            let frame = options.frame_session(self, k);
            let out = output.map(|o| self.frame_output(o, k));
            plan.extend(output_plan(&frame, out.as_deref(), preview, scene_inputs));
        }
        if let (Some(out), true) = (output, options.frames == (0..self.frames)) {
            plan.derived_output(Self::preview_output(out), "-o", FileKind::Gif, "the animated preview");
        }
        plan
    }
}

/// A finite number, as the scene parser reads one.
fn number(text: &str) -> Option<f64> {
    text.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

/// How the `radiosity` integrator follows a sequence.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RadiosityUpdate {
    /// Keep the solution while nothing it reads changes, update it
    /// incrementally when only the emission does (module documentation).
    #[default]
    Incremental,
    /// Solve every frame afresh (each frame is then bit for bit the single
    /// render).
    Fresh,
}

/// How a sequence renders.
#[derive(Clone, Debug)]
pub struct SequenceOptions {
    /// The options of every frame's session (its `overrides` are replaced
    /// by the frame's; `resume` applies to the first frame rendered).
    pub session: SessionOptions,
    /// Render with this integrator (its defaults) unless the scene's is of
    /// that type.
    pub integrator: Option<String>,
    /// The frames to render (a part of the sequence; all by default).
    pub frames: Range<u32>,
    /// How the radiosity solution follows the frames.
    pub radiosity: RadiosityUpdate,
}

impl SequenceOptions {
    /// The session options of frame `k`.
    fn frame_session(&self, sequence: &Sequence, k: u32) -> SessionOptions {
        let mut options = self.session.clone();
        options.overrides = sequence.overrides(k);
        if k != self.frames.start {
            options.resume = None;
        }
        options
    }
}

/// What one frame built and reused.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameWork {
    /// Shapes whose geometry was built / reused.
    pub shapes_built: usize,
    /// See `shapes_built`.
    pub shapes_reused: usize,
    /// Bitmaps read / reused.
    pub textures_built: usize,
    /// See `textures_built`.
    pub textures_reused: usize,
    /// The BVH was built (not reused).
    pub bvh_built: bool,
    /// The radiosity solution: `None` without the radiosity integrator.
    pub radiosity: Option<RadiosityWork>,
}

/// What the radiosity solution of a frame took.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RadiosityWork {
    /// Solved from nothing, in this many shots.
    Solved {
        /// Shots.
        shots: u64,
    },
    /// The frame before's, unchanged.
    Reused,
    /// The frame before's, updated in this many shots.
    Updated {
        /// Shots.
        shots: u64,
    },
}

impl FrameWork {
    fn between(before: CacheCounters, after: CacheCounters) -> Self {
        FrameWork {
            shapes_built: after.shapes_built - before.shapes_built,
            shapes_reused: after.shapes_reused - before.shapes_reused,
            textures_built: after.textures_built - before.textures_built,
            textures_reused: after.textures_reused - before.textures_reused,
            bvh_built: after.bvh_builds > before.bvh_builds,
            radiosity: None,
        }
    }
}

/// A rendered frame.
pub struct FrameReport {
    /// The frame number.
    pub index: u32,
    /// Its `-D` values.
    pub overrides: Vec<(String, String)>,
    /// What it built and reused.
    pub work: FrameWork,
    /// Its session (scene, options; [`RenderSession::loaded`] for its times).
    pub session: RenderSession,
    /// The render.
    pub outcome: SessionOutcome,
    /// Its image file.
    pub output: PathBuf,
    /// From the start of its load to its files written.
    pub seconds: f64,
}

/// What a sequence tells its caller.
pub trait SequenceObserver {
    /// The observer of frame `k`'s session (progress), which renders
    /// `pixel_samples` (`None`: under a time budget).
    fn frame_started(&self, k: u32, frames: u32, pixel_samples: Option<u64>) -> Box<dyn SessionObserver>;
    /// A warning of a frame's load (each is said once per sequence).
    fn warning(&self, warning: &Diagnostic);
    /// Frame `report.index` is written.
    fn frame_done(&self, report: &FrameReport);
}

/// What [`render`] did.
pub struct SequenceOutcome {
    /// The frames rendered, in order.
    pub frames: Vec<u32>,
    /// The sequence stopped at a Ctrl-C (the last frame is partial).
    pub interrupted: bool,
    /// The animated preview written.
    pub preview: Option<PathBuf>,
    /// The cache counters at the end.
    pub counters: CacheCounters,
}

/// Renders `options.frames` of `sequence` of the scene
/// `options.session.scene_file` to `output` (frame files named by
/// [`Sequence::frame_output`]; the scene's default output without one).
pub fn render(
    sequence: &Sequence,
    options: &SequenceOptions,
    output: Option<&Path>,
    observer: &dyn SequenceObserver,
    cancel: &AtomicBool,
) -> Result<SequenceOutcome> {
    let scene = options.session.scene_file.clone();
    if options.frames.start >= options.frames.end || options.frames.end > sequence.frames {
        return Err(Diagnostic::new(format!(
            "--frame-range {}..{} must be a non-empty range of the {} frames 0..{}",
            options.frames.start, options.frames.end, sequence.frames, sequence.frames
        )));
    }
    sequence.check_declared(&scene)?;
    for note in sequence.output_plan(options, output, None, &[]).check()? {
        observer.warning(&Diagnostic::new(format!("note: {note}")));
    }
    let mut cache = SceneCache::new();
    let mut radiosity: Option<SolvedFrame> = None;
    let mut said: Vec<String> = Vec::new();
    let mut outcome =
        SequenceOutcome { frames: Vec::new(), interrupted: false, preview: None, counters: cache.counters };
    let mut images: Vec<RgbImage> = Vec::new();
    let mut base_output: Option<PathBuf> = output.map(Path::to_path_buf);
    let mut ldr = None;
    for k in options.frames.clone() {
        let frame_start = Instant::now();
        let session_options = options.frame_session(sequence, k);
        let before = cache.counters;
        let (mut loaded, location) = load_frame(&scene, &session_options.overrides, &mut cache)?;
        let mut work = FrameWork::between(before, cache.counters);
        if let Some(name) = &options.integrator {
            if name != loaded.integrator.name() {
                loaded.integrator = IntegratorSettings::with_defaults(name)
                    .ok_or_else(|| Diagnostic::new(format!("unknown integrator '{name}'")))?;
            }
        }
        let prepare_start = Instant::now();
        let previous = if work.bvh_built { None } else { radiosity.take() };
        let (integrator, warnings) = match (&loaded.integrator, previous, options.radiosity) {
            (IntegratorSettings::Radiosity(r), Some(prev), RadiosityUpdate::Incremental) => {
                let s = &loaded.scene;
                match incremental::update(prev, &s.shapes, &s.materials, &s.emitters, &r.settings, r.bounce_limit()) {
                    Some((solved, kind)) => {
                        work.radiosity = Some(match kind {
                            UpdateKind::Reused => RadiosityWork::Reused,
                            UpdateKind::Incremental { shots } => RadiosityWork::Updated { shots },
                        });
                        let mut warnings = solved.solution.mesh.warnings.clone();
                        warnings.extend(crate::radiosity::texture_warnings(s));
                        let view = r.with_solution(solved.solution.clone());
                        radiosity = Some(solved);
                        (Integrator::Radiosity(view), warnings)
                    }
                    None => loaded.integrator.prepare(&loaded.scene, &loaded.gl_lights)?,
                }
            }
            _ => loaded.integrator.prepare(&loaded.scene, &loaded.gl_lights)?,
        };
        if let (Integrator::Radiosity(view), None) = (&integrator, work.radiosity) {
            let solution = view.solution().clone();
            work.radiosity = Some(RadiosityWork::Solved { shots: solution.stats.shots });
            if let IntegratorSettings::Radiosity(r) = &loaded.integrator {
                let s = &loaded.scene;
                radiosity = Some(SolvedFrame::fresh(solution, &s.shapes, &s.emitters, &r.settings.clone()));
            }
        }
        let warnings = warnings.into_iter().map(|w| Diagnostic::at(location.clone(), w)).collect();
        let loaded = loaded.with_integrator(integrator, warnings, prepare_start.elapsed());
        for w in &loaded.warnings {
            if !said.contains(&w.to_string()) {
                said.push(w.to_string());
                observer.warning(w);
            }
        }
        let loaded = Arc::new(loaded);
        let session = RenderSession::shared(loaded.clone(), session_options)?;
        let base = base_output.get_or_insert_with(|| session.default_output()).clone();
        let frame_out = sequence.frame_output(&base, k);
        if k == options.frames.start {
            // The outputs of every frame, now with the scene's files and preview format.
            let format = session.ldr_output(&frame_out).1;
            sequence.output_plan(options, Some(&base), Some(format), &loaded.inputs).check()?;
        }
        let budget = options.session.time_budget;
        let progress = observer.frame_started(k, sequence.frames, budget.is_none().then(|| session.pixel_samples()));
        let rendered = session.run(Some(&frame_out), progress.as_ref(), cancel)?;
        drop(progress);
        let interrupted = rendered.interrupted || cancel.load(Ordering::SeqCst);
        images.push(rendered.film.image());
        ldr = Some(loaded.film.ldr().copied().unwrap_or_default());
        outcome.frames.push(k);
        let report = FrameReport {
            index: k,
            overrides: session.options().overrides.clone(),
            work,
            session,
            outcome: rendered,
            output: frame_out,
            seconds: frame_start.elapsed().as_secs_f64(),
        };
        observer.frame_done(&report);
        drop(report);
        // The BVH goes back to the cache for the next frame.
        if let Ok(mut done) = Arc::try_unwrap(loaded) {
            cache.keep_accel(std::mem::take(&mut done.scene.accel));
        }
        if interrupted || crate::interrupt::happened() {
            outcome.interrupted = true;
            break;
        }
    }
    outcome.counters = cache.counters;
    if let (false, true, Some(base), Some(ldr)) =
        (outcome.interrupted, options.frames == (0..sequence.frames), &base_output, ldr)
    {
        let path = Sequence::preview_output(base);
        crate::film::animation::write_gif(&path, &ldr, &images, PREVIEW_FRAME_MS)?;
        outcome.preview = Some(path);
    }
    Ok(outcome)
}

/// How long the animated preview shows each frame.
pub const PREVIEW_FRAME_MS: u32 = 120;

#[cfg(test)]
mod tests {
    use super::*;

    fn defines(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
        pairs.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect()
    }

    /// The endpoints are A and B exactly, the middle is the formula, and
    /// every value's text parses back to the same f64.
    #[test]
    fn interpolates_with_exact_endpoints_and_round_trip_text() {
        let s = Sequence::new(7, &defines(&[("x", "0.1:0.7"), ("c", "abc")])).unwrap();
        let a = s.animated().next().unwrap().clone();
        assert_eq!(s.value(&a, 0), 0.1);
        assert_eq!(s.value(&a, 6), 0.7);
        assert_eq!(s.value(&a, 3), 0.1 + (0.7 - 0.1) * 0.5);
        for k in 0..7 {
            let o = s.overrides(k);
            assert_eq!(o[1], ("c".to_string(), "abc".to_string()));
            assert_eq!(o[0].1.parse::<f64>().unwrap().to_bits(), s.value(&a, k).to_bits());
        }
        for v in [
            1e-30,
            1e300,
            -0.0,
            0.30000000000000004,
            123_456_789.123_456_79,
            0.1 + 0.2 * (2.0 / 7.0),
            f64::MIN_POSITIVE,
        ] {
            assert_eq!(value_text(v).parse::<f64>().unwrap().to_bits(), v.to_bits(), "{v}");
        }
        let one = Sequence::new(1, &defines(&[("x", "2:5")])).unwrap();
        assert_eq!(one.overrides(0), defines(&[("x", "2")]));
    }

    #[test]
    fn rejects_bad_counts_and_non_numbers() {
        assert!(Sequence::new(0, &[]).unwrap_err().to_string().contains("--frames must be at least 1, got 0"));
        let e = Sequence::new(3, &defines(&[("x", "a:2")])).unwrap_err().to_string();
        assert!(e.contains("-D x=a:2") && e.contains("must be numbers"), "{e}");
        assert!(Sequence::new(3, &defines(&[("x", "1:inf")])).is_err());
    }

    #[test]
    fn names_frame_files() {
        let s = Sequence::new(3, &[]).unwrap();
        assert_eq!(s.frame_output(Path::new("out/a.exr"), 2), PathBuf::from("out/a.0002.exr"));
        assert_eq!(s.frame_output(Path::new("a.png"), 0), PathBuf::from("a.0000.png"));
        let many = Sequence::new(12000, &[]).unwrap();
        assert_eq!(many.frame_output(Path::new("a.exr"), 7), PathBuf::from("a.00007.exr"));
        assert_eq!(Sequence::preview_output(Path::new("out/a.exr")), PathBuf::from("out/a.gif"));
    }
}
