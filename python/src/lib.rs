//! `penumbra._penumbra`: the Python module over penumbra's library (the
//! package `penumbra` re-exports it; python/penumbra/_penumbra.pyi has the
//! types). Every call is a library call the CLI makes too, so the images are
//! the CLI's bit for bit: [`load_file`] is `penumbra::loader::load_file`,
//! [`render`] a `penumbra::render::session::RenderSession` run, progressive
//! renders are `penumbra::render::render_pass` calls adding samples to one
//! film.
//!
//! The GIL is released while the library works, and renders run on a
//! thread of their own while the calling thread checks for signals every
//! [`SIGNAL_POLL`]: Ctrl-C sets the render's cancel flag, the tiles in
//! flight finish, and [`RenderInterrupted`] (a `KeyboardInterrupt`) carries
//! the image of the samples done.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::{PyException, PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyTuple};

use penumbra::diagnostic::Diagnostic;
use penumbra::film::exact::MAX_SAMPLES_PER_PIXEL;
use penumbra::film::{Film, LoadedPart, PartInfo, PixelRect, RgbImage};
use penumbra::integrator::AovEstimator;
use penumbra::loader::LoadedScene;
use penumbra::math::Rgb;
use penumbra::render::session::{switch_integrator, RenderSession, SessionOptions};
use penumbra::render::{render_pass, Control};
use penumbra::sampling::SamplerKind;
use penumbra::stats::compare as stats;

/// How often a waiting caller checks for signals (Ctrl-C).
const SIGNAL_POLL: Duration = Duration::from_millis(50);

pyo3::create_exception!(
    penumbra,
    SceneError,
    PyException,
    "An error in penumbra's input (scene file, options, image files), as the CLI reports it: `str(e)` is the \
     CLI's text (`file:line:column: message`); `e.file` (str or None), `e.line` and `e.column` (1-based, 0 when \
     unknown) and `e.message` are its parts."
);

pyo3::create_exception!(
    penumbra,
    RenderInterrupted,
    PyKeyboardInterrupt,
    "A render stopped by Ctrl-C (a KeyboardInterrupt, so `except KeyboardInterrupt` catches it). The tiles in \
     flight were finished and kept: `e.image` is the (H, W, 3) float32 image of the samples done (black where a \
     pixel has none), `e.spp` the (H, W) uint64 sample count of each pixel, `e.variance` the per-pixel variance \
     of one sample (None unless the render keeps it: `variance=True` or a part), `e.part` the samples as a `Part` (for a render of parts) or None."
);

/// A diagnostic as a `SceneError` with its parts as attributes.
fn scene_error(py: Python<'_>, diagnostic: Diagnostic) -> PyErr {
    let error = SceneError::new_err(diagnostic.to_string());
    let value = error.value(py);
    let (file, line, column) = match &diagnostic.location {
        Some(l) => (Some(l.file.display().to_string()), l.line, l.column),
        None => (None, 0, 0),
    };
    let set = || -> PyResult<()> {
        value.setattr("file", file)?;
        value.setattr("line", line)?;
        value.setattr("column", column)?;
        value.setattr("message", diagnostic.message.as_str())
    };
    match set() {
        Ok(()) => error,
        Err(e) => e,
    }
}

/// `Result<T, Diagnostic>` into a Python result.
trait IntoPy<T> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> IntoPy<T> for penumbra::diagnostic::Result<T> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|d| scene_error(py, d))
    }
}

/// Runs `work` on a thread of its own with the GIL released and checks for
/// signals every [`SIGNAL_POLL`] (Python runs signal handlers on its main
/// thread only: elsewhere the check does nothing). When a handler raises
/// (Ctrl-C's `KeyboardInterrupt`), sets `cancel` and waits for `work` to
/// end. Returns `work`'s result and the handler's exception.
fn run_watched<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    let caller = std::thread::current();
    std::thread::scope(|scope| {
        let worker = scope.spawn(move || {
            let result = work();
            caller.unpark();
            result
        });
        let mut signal = None;
        while !worker.is_finished() {
            py.detach(|| std::thread::park_timeout(SIGNAL_POLL));
            if signal.is_none() && !worker.is_finished() {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::SeqCst);
                    signal = Some(e);
                }
            }
        }
        match py.detach(|| worker.join()) {
            Ok(result) => Ok((result, signal)),
            Err(_) => Err(PyRuntimeError::new_err("penumbra: the render thread panicked")),
        }
    })
}

/// An image as an (H, W, 3) float32 array.
fn image_array<'py>(py: Python<'py>, image: &RgbImage) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let flat: Vec<f32> = image.pixels.iter().flat_map(|p| p.to_array()).collect();
    PyArray1::from_vec(py, flat).reshape([image.height as usize, image.width as usize, 3])
}

/// A film's per-pixel sample counts as an (H, W) uint64 array.
fn counts_array<'py>(py: Python<'py>, film: &Film) -> PyResult<Bound<'py, PyArray2<u64>>> {
    let counts: Vec<u64> = film.pixels.iter().map(|p| p.count).collect();
    PyArray1::from_vec(py, counts).reshape([film.height as usize, film.width as usize])
}

/// An (H, W, 3) array (any float dtype, converted to float32) or the path
/// of an EXR file as an image.
fn image_of(value: &Bound<'_, PyAny>) -> PyResult<RgbImage> {
    let py = value.py();
    if let Ok(path) = value.extract::<PathBuf>() {
        return penumbra::film::read_exr(&path).or_raise(py);
    }
    let numpy = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", numpy.getattr("float32")?)?;
    let array = numpy.call_method("ascontiguousarray", (value,), Some(&kwargs))?;
    let array: PyReadonlyArray3<f32> = array.extract().map_err(|_| {
        PyValueError::new_err(format!("expected an (H, W, 3) image array, got shape {}", shape_of(value)))
    })?;
    let shape = array.shape();
    if shape[2] != 3 {
        return Err(PyValueError::new_err(format!("expected an (H, W, 3) image array, got shape {shape:?}")));
    }
    let (height, width) = (u32::try_from(shape[0]), u32::try_from(shape[1]));
    let (Ok(height), Ok(width)) = (height, width) else {
        return Err(PyValueError::new_err(format!("image of shape {shape:?} is too large")));
    };
    let values = array.as_slice().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let pixels = values.chunks_exact(3).map(|c| Rgb::new(c[0], c[1], c[2])).collect();
    Ok(RgbImage { width, height, pixels })
}

/// `value.shape` as text, for messages.
fn shape_of(value: &Bound<'_, PyAny>) -> String {
    value.getattr("shape").and_then(|s| s.str().map(|s| s.to_string())).unwrap_or_else(|_| "(none)".into())
}

/// Issues a Python `UserWarning`.
fn warn(py: Python<'_>, message: &str) -> PyResult<()> {
    py.import("warnings")?.call_method1("warn", (message, py.get_type::<pyo3::exceptions::PyUserWarning>(), 2))?;
    Ok(())
}

/// Warns about samples that were NaN or infinite (recorded as 0), as the CLI.
fn warn_rejected(py: Python<'_>, film: &Film) -> PyResult<()> {
    match film.rejected_samples {
        0 => Ok(()),
        n => warn(py, &format!("{n} samples were NaN or infinite and were recorded as 0")),
    }
}

/// The `RenderInterrupted` of a render stopped by `signal` with `film`'s
/// samples done (and them as `part`, for a part).
fn interrupted(
    py: Python<'_>,
    message: String,
    film: &Film,
    part: Option<Bound<'_, PyAny>>,
    signal: Option<PyErr>,
) -> PyResult<PyErr> {
    let error = RenderInterrupted::new_err(message);
    let value = error.value(py);
    value.setattr("image", image_array(py, &film.image())?)?;
    let variance = match film.has_variance() {
        true => image_array(py, &film.variance_image())?.into_any(),
        false => py.None().into_bound(py),
    };
    value.setattr("variance", variance)?;
    value.setattr("spp", counts_array(py, film)?)?;
    value.setattr("part", part)?;
    if let Some(signal) = signal {
        error.set_cause(py, Some(signal));
    }
    Ok(error)
}

/// `"independent"` or `"ldsampler"` as the library's sampler.
fn sampler_kind(name: &str) -> PyResult<SamplerKind> {
    [SamplerKind::Independent, SamplerKind::LowDiscrepancy]
        .into_iter()
        .find(|s| s.name() == name)
        .ok_or_else(|| PyValueError::new_err(format!("sampler must be 'independent' or 'ldsampler', got '{name}'")))
}

/// Seconds as a duration: positive and finite.
fn seconds(name: &str, value: Option<f64>) -> PyResult<Option<Duration>> {
    match value {
        None => Ok(None),
        Some(t) if t.is_finite() && t > 0.0 => Ok(Some(Duration::from_secs_f64(t))),
        Some(t) => Err(PyValueError::new_err(format!("{name} must be a positive number of seconds, got {t}"))),
    }
}

/// A scene loaded from a Mitsuba 3 XML file (`load_file`): render it any
/// number of times, from any threads, without loading it again.
#[pyclass(frozen, module = "penumbra")]
struct Scene {
    loaded: Arc<LoadedScene>,
    path: PathBuf,
    overrides: Vec<(String, String)>,
}

impl Scene {
    /// The scene with `integrator` (default parameters) instead of its own,
    /// as the CLI's `--integrator`: the file is loaded again unless the
    /// scene's integrator is of that type.
    fn with_integrator(&self, py: Python<'_>, integrator: Option<&str>) -> PyResult<Arc<LoadedScene>> {
        match integrator {
            Some(name) if name != self.loaded.integrator.name() => {
                let (path, overrides) = (&self.path, &self.overrides);
                let loaded = py.detach(|| {
                    let mut loaded = penumbra::loader::load_file(path, overrides)?;
                    switch_integrator(&mut loaded, name).map(|_| loaded)
                });
                Ok(Arc::new(loaded.or_raise(py)?))
            }
            _ => Ok(self.loaded.clone()),
        }
    }
}

#[pymethods]
impl Scene {
    /// The scene file.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// The parameters it was loaded with (`load_file`'s keywords, as text).
    #[getter]
    fn defaults(&self) -> Vec<(String, String)> {
        self.overrides.clone()
    }

    /// Image width in pixels.
    #[getter]
    fn width(&self) -> u32 {
        self.loaded.scene.camera.width()
    }

    /// Image height in pixels.
    #[getter]
    fn height(&self) -> u32 {
        self.loaded.scene.camera.height()
    }

    /// The sampler's `sample_count`.
    #[getter]
    fn spp(&self) -> u32 {
        self.loaded.spp
    }

    /// The sampler's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.loaded.seed
    }

    /// The sampler: 'independent' or 'ldsampler'.
    #[getter]
    fn sampler(&self) -> &'static str {
        self.loaded.sampler.name()
    }

    /// The integrator's plugin name.
    #[getter]
    fn integrator(&self) -> &'static str {
        self.loaded.integrator.name()
    }

    /// The loader's warnings, as the CLI prints them.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.loaded.warnings.iter().map(|w| w.to_string()).collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "<penumbra.Scene {} {}×{}, {} spp, integrator {}, sampler {}>",
            self.path.display(),
            self.width(),
            self.height(),
            self.spp(),
            self.integrator(),
            self.sampler()
        )
    }
}

/// A scene parameter's value as `-D name=value` text: booleans as
/// `true`/`false` (as Mitsuba's XML writes them), anything else `str()`.
fn define_value(value: &Bound<'_, PyAny>) -> PyResult<String> {
    match value.extract::<bool>() {
        Ok(b) if value.is_instance_of::<pyo3::types::PyBool>() => Ok(b.to_string()),
        _ => Ok(value.str()?.to_string()),
    }
}

/// Loads a Mitsuba 3 XML scene, as `penumbra render` does.
///
/// Parameters:
///     path (str | os.PathLike): the scene file.
///     **defaults: scene parameters declared with `<default name=...>`,
///         like `mi.load_file(path, name=value)` or the CLI's
///         `-D name=value` (values as text: `str(value)`, booleans
///         `true`/`false`).
///
/// Returns:
///     Scene: the scene, ready to render any number of times.
///
/// Raises:
///     SceneError: the CLI's error, with `.file`, `.line`, `.column` and
///         `.message`. The loader's warnings are issued as UserWarnings
///         (and kept in `Scene.warnings`).
#[pyfunction]
#[pyo3(signature = (path, **defaults))]
fn load_file(py: Python<'_>, path: PathBuf, defaults: Option<&Bound<'_, PyDict>>) -> PyResult<Scene> {
    let mut overrides = Vec::new();
    for (name, value) in defaults.into_iter().flat_map(|d| d.iter()) {
        overrides.push((name.extract::<String>()?, define_value(&value)?));
    }
    let loaded = py.detach(|| penumbra::loader::load_file(&path, &overrides)).or_raise(py)?;
    for w in &loaded.warnings {
        warn(py, &w.to_string())?;
    }
    Ok(Scene { loaded: Arc::new(loaded), path, overrides })
}

/// A part of a render: the samples `samples` of the pixels `crop` with their
/// exact statistics, as `penumbra render --samples A..B --crop ...` writes
/// it. Parts of one render merge (`merge`) into its image bit for bit.
#[pyclass(frozen, module = "penumbra")]
struct Part {
    film: Film,
    info: PartInfo,
}

#[pymethods]
impl Part {
    /// The (H, W, 3) float32 image of the part's pixels (the crop's size).
    #[getter]
    fn image<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        image_array(py, &self.film.image())
    }

    /// The per-pixel variance of one sample, (H, W, 3) float32.
    #[getter]
    fn variance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        image_array(py, &self.film.variance_image())
    }

    /// Samples per pixel, (H, W) uint64.
    #[getter]
    fn spp<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u64>>> {
        counts_array(py, &self.film)
    }

    /// The sample indices it holds, e.g. '0..64'.
    #[getter]
    fn samples(&self) -> String {
        self.info.samples.to_string()
    }

    /// The pixels it holds: (x0, y0, x1, y1) of the sensor image.
    #[getter]
    fn crop(&self) -> (u32, u32, u32, u32) {
        let r = self.film.rect();
        (r.x0, r.y0, r.x1, r.y1)
    }

    /// Its seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.info.seed
    }

    /// Writes the part as `penumbra render --samples` does (an EXR with its
    /// exact statistics, for `merge` or `penumbra merge`).
    ///
    /// Parameters:
    ///     path (str | os.PathLike): the file.
    fn write(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| penumbra::film::write_part(&path, &self.film, &self.info)).or_raise(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "<penumbra.Part samples {} of pixels {}, seed {}>",
            self.info.samples,
            self.film.rect().span(),
            self.info.seed
        )
    }
}

/// Renders a scene as `penumbra render` does: the same image bit for bit
/// for the same scene, seed and spp. The GIL is released while rendering.
///
/// Parameters:
///     scene (Scene): from `load_file`.
///     spp (int | None): samples per pixel (default: the scene's
///         `sample_count`; unlimited under `time_budget`).
///     seed (int | None): sampler seed (default: the scene's).
///     sampler (str | None): 'independent' or 'ldsampler' (default: the
///         scene's).
///     integrator (str | None): 'path', 'direct', 'opengl', 'radiosity'
///         with default parameters instead of the scene's (kept if of the
///         same type; the file is loaded again otherwise).
///     threads (int | None): worker threads (default: all cores); the
///         image does not depend on it.
///     time_budget (float | None): stop after this many seconds of render
///         time (up to `spp` if given as well).
///     variance (bool): also return the per-pixel variance of one sample
///         (the CLI's `--aov variance`; divide by spp for the mean's).
///     samples (tuple[int, int] | None): render only the sample indices
///         a..b-1 of every pixel and return a `Part` (`--samples a..b`).
///     crop (tuple[int, int, int, int] | None): render only the pixels
///         x0..x1-1 × y0..y1-1 and return a `Part` (`--crop`).
///
/// Returns:
///     numpy.ndarray: the (H, W, 3) float32 linear RGB image; with
///     `variance=True` the tuple (image, variance); with `samples` or
///     `crop` a `Part`.
///
/// Raises:
///     SceneError: bad options, as the CLI reports them.
///     RenderInterrupted: Ctrl-C (a KeyboardInterrupt): the render stopped
///         within a second, after the tiles in flight; the exception holds
///         the image of the samples done.
#[pyfunction]
#[pyo3(signature = (scene, spp=None, seed=None, sampler=None, integrator=None, threads=None, time_budget=None, variance=false, samples=None, crop=None))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    scene: &Scene,
    spp: Option<u32>,
    seed: Option<u64>,
    sampler: Option<&str>,
    integrator: Option<&str>,
    threads: Option<usize>,
    time_budget: Option<f64>,
    variance: bool,
    samples: Option<(u64, u64)>,
    crop: Option<(u32, u32, u32, u32)>,
) -> PyResult<Bound<'py, PyAny>> {
    if let Some((a, b)) = samples {
        if a >= b || b - a > MAX_SAMPLES_PER_PIXEL {
            return Err(PyValueError::new_err(format!(
                "samples=(a, b) needs a < b and at most {MAX_SAMPLES_PER_PIXEL} samples, got ({a}, {b})"
            )));
        }
    }
    let options = SessionOptions {
        scene_file: scene.path.clone(),
        overrides: scene.overrides.clone(),
        spp,
        seed,
        sampler: sampler.map(sampler_kind).transpose()?,
        threads,
        time_budget: seconds("time_budget", time_budget)?,
        samples: samples.map(|(a, b)| a..b),
        crop: crop.map(|(x0, y0, x1, y1)| PixelRect { x0, y0, x1, y1 }),
        variance,
        ..Default::default()
    };
    let loaded = scene.with_integrator(py, integrator)?;
    let session = RenderSession::shared(loaded, options).or_raise(py)?;
    let cancel = AtomicBool::new(false);
    let (outcome, signal) = run_watched(py, &cancel, || session.run(None, &(), &cancel))?;
    let outcome = outcome.or_raise(py)?;
    let film = outcome.film;
    warn_rejected(py, &film)?;
    let part = || Part { info: session.part_info(&film), film: film.clone() };
    if outcome.interrupted {
        let done: u64 = film.pixels.iter().map(|p| p.count).sum();
        let message =
            format!("render interrupted: {done} of {} pixel samples done (kept in .image)", session.pixel_samples());
        let part = session.is_part().then(part).map(|p| Bound::new(py, p)).transpose()?;
        return Err(interrupted(py, message, &film, part.map(Bound::into_any), signal)?);
    }
    if let Some(signal) = signal {
        // A signal handler raised after the last tile had started: the
        // render is complete, the exception is the handler's.
        return Err(signal);
    }
    if session.is_part() {
        return Ok(Bound::new(py, part())?.into_any());
    }
    let image = image_array(py, &film.image())?.into_any();
    match variance {
        false => Ok(image),
        true => Ok(PyTuple::new(py, [image, image_array(py, &film.variance_image())?.into_any()])?.into_any()),
    }
}

/// The iterator of `render_progressive`.
#[pyclass(module = "penumbra")]
struct ProgressiveRender {
    loaded: Arc<LoadedScene>,
    film: Film,
    pool: rayon::ThreadPool,
    sampler: SamplerKind,
    seed: u64,
    max_spp: u64,
    time_budget: Option<Duration>,
    seconds: f64,
    variance: bool,
}

#[pymethods]
impl ProgressiveRender {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyTuple>>> {
        let done = self.film.min_samples();
        let spent = self.time_budget.is_some_and(|budget| self.seconds >= budget.as_secs_f64());
        if done >= self.max_spp || spent {
            return Ok(None);
        }
        let target = (2 * done).clamp(1, self.max_spp);
        let cancel = AtomicBool::new(false);
        let (loaded, film, pool) = (&self.loaded, &mut self.film, &self.pool);
        let (sampler, seed) = (self.sampler, self.seed);
        let control = Control { cancel: &cancel, ..Control::default() };
        let (stats, signal) = run_watched(py, &cancel, || {
            pool.install(|| render_pass(&loaded.scene, &loaded.integrator, sampler, seed, film, target, control))
        })?;
        self.seconds += stats.time.as_secs_f64();
        warn_rejected(py, &self.film)?;
        if let Some(signal) = signal {
            if stats.cancelled {
                let message = format!(
                    "render interrupted on the way from {done} to {target} spp (the samples done are in .image)"
                );
                return Err(interrupted(py, message, &self.film, None, Some(signal))?);
            }
            return Err(signal);
        }
        let image = image_array(py, &self.film.image())?.into_any();
        let image = match self.variance {
            false => image,
            true => PyTuple::new(py, [image, image_array(py, &self.film.variance_image())?.into_any()])?.into_any(),
        };
        let step = (image, target.into_pyobject(py)?.into_any(), self.seconds.into_pyobject(py)?.into_any());
        Ok(Some(PyTuple::new(py, [step.0, step.1, step.2])?))
    }
}

/// Renders in passes that add samples to one image (never restarting) and
/// yields it after 1, 2, 4, … spp (up to `spp`): the image after n spp is
/// `render(scene, spp=n, seed=seed)` bit for bit.
///
/// Parameters:
///     scene (Scene): from `load_file`.
///     spp (int | None): the last step's samples per pixel (default: the
///         scene's `sample_count`; unlimited under `time_budget`).
///     seed, sampler, integrator, threads: as for `render`.
///     time_budget (float | None): yield no further step once this many
///         seconds of render time are spent (each step doubles the spp:
///         the last may end past the budget).
///     variance (bool): yield (image, variance) in place of the image.
///
/// Yields:
///     tuple: (image, spp, seconds): the (H, W, 3) float32 image, its
///     samples per pixel and the render time so far (passes only).
///
/// Raises:
///     RenderInterrupted: Ctrl-C during a step, with the samples done.
#[pyfunction]
#[pyo3(signature = (scene, spp=None, seed=None, sampler=None, integrator=None, threads=None, time_budget=None, variance=false))]
#[allow(clippy::too_many_arguments)]
fn render_progressive(
    py: Python<'_>,
    scene: &Scene,
    spp: Option<u32>,
    seed: Option<u64>,
    sampler: Option<&str>,
    integrator: Option<&str>,
    threads: Option<usize>,
    time_budget: Option<f64>,
    variance: bool,
) -> PyResult<ProgressiveRender> {
    let time_budget = seconds("time_budget", time_budget)?;
    let loaded = scene.with_integrator(py, integrator)?;
    let max_spp = match (spp, time_budget) {
        (Some(0), _) => return Err(scene_error(py, Diagnostic::new("--spp must be at least 1"))),
        (Some(n), _) => n as u64,
        (None, budget) => budget.map_or(loaded.spp as u64, |_| u32::MAX as u64),
    };
    let camera = &loaded.scene.camera;
    let film =
        loaded.film(PixelRect::full(camera.width(), camera.height()), 0).with_aovs(loaded.integrator.aov_names());
    // Sums of squares only when the variance is asked for (the film's 56
    // bytes per pixel otherwise).
    let film = if variance { film.with_variance() } else { film };
    Ok(ProgressiveRender {
        film,
        pool: penumbra::render::thread_pool(threads).or_raise(py)?,
        sampler: sampler.map(sampler_kind).transpose()?.unwrap_or(loaded.sampler),
        seed: seed.unwrap_or(loaded.seed),
        loaded,
        max_spp,
        time_budget,
        seconds: 0.0,
        variance,
    })
}

/// Merges the parts of a render (`Part`s, or the files `Part.write` and
/// `penumbra render --samples` write) exactly, as `penumbra merge`: the
/// parts of a render merge into the one-machine image bit for bit.
///
/// Parameters:
///     parts (list[Part | str | os.PathLike]): the parts.
///     spp (int | None): samples per pixel of the whole render: samples
///         0..spp of every pixel must be present (default: up to the
///         largest index a part holds).
///     allow_gaps (bool): merge even if samples or pixels are missing (each
///         pixel the mean of the samples it has, black without any).
///
/// Returns:
///     Part: the merged part (`.image`, `.variance`, `.spp`, `.write`).
///
/// Raises:
///     SceneError: parts of different renders, overlapping samples, or
///         (without `allow_gaps`) missing ones.
#[pyfunction]
#[pyo3(signature = (parts, spp=None, allow_gaps=false))]
fn merge(py: Python<'_>, parts: Vec<Bound<'_, PyAny>>, spp: Option<u64>, allow_gaps: bool) -> PyResult<Part> {
    let mut loaded = Vec::new();
    for (i, part) in parts.iter().enumerate() {
        if let Ok(part) = part.cast::<Part>() {
            let part = part.get();
            loaded.push(LoadedPart {
                path: format!("<part {i}>").into(),
                film: part.film.clone(),
                info: part.info.clone(),
            });
        } else {
            let path: PathBuf = part.extract()?;
            let (film, info) = py.detach(|| penumbra::film::read_part(&path)).or_raise(py)?;
            loaded.push(LoadedPart { path, film, info });
        }
    }
    if spp == Some(0) {
        return Err(scene_error(py, Diagnostic::new("--spp must be at least 1")));
    }
    let merged = py.detach(|| penumbra::film::merge_parts(&loaded, spp)).or_raise(py)?;
    if !merged.gaps.is_empty() && !allow_gaps {
        let listed: Vec<String> = merged.gaps.iter().take(8).map(|g| format!("  {g}")).collect();
        return Err(scene_error(
            py,
            Diagnostic::new(format!(
                "the parts do not hold every sample of every pixel ({} gaps):\n{}\nrender the missing parts, or \
                 pass allow_gaps=True to merge the samples present",
                merged.gaps.len(),
                listed.join("\n")
            )),
        ));
    }
    Ok(Part { film: merged.film, info: merged.info })
}

/// Error metrics of an image against a reference and, when both variances
/// are known, the block z-test: what `penumbra compare` prints.
///
/// Parameters:
///     test (numpy.ndarray | str | os.PathLike): the image under test,
///         (H, W, 3), or an EXR file.
///     reference (numpy.ndarray | str | os.PathLike): the reference; given
///         as a file NAME.exr with NAME.var.exr and NAME.json (with "spp")
///         beside it (reference/render.py's files), those are its variance
///         and spp unless given below.
///     test_variance (numpy.ndarray | str | None): per-pixel variance of
///         one sample of the test image (`render(..., variance=True)`).
///     test_spp (float | None): samples per pixel of the test image.
///     reference_variance (numpy.ndarray | str | None): the reference's.
///     reference_spp (float | None): the reference's samples per pixel.
///     block (int): block edge in pixels for the z-test.
///
/// Returns:
///     dict: mse, rel_mse (ε = 0.01), smape, max_abs, mean_test,
///     mean_reference, differing_values (bit for bit), identical; with the
///     variances and spps of both: block_z (max_abs_z, worst (bx, by,
///     channel), tests, critical (α = 1e-3, Šidák), z_variance, z_mean,
///     exact), image_z (per channel) and consistent (the CLI's verdict:
///     max |z| below critical and every |image z| < 4.5); else consistent
///     is None.
#[pyfunction]
#[pyo3(signature = (test, reference, test_variance=None, test_spp=None, reference_variance=None, reference_spp=None, block=16))]
#[allow(clippy::too_many_arguments)]
fn compare<'py>(
    py: Python<'py>,
    test: &Bound<'py, PyAny>,
    reference: &Bound<'py, PyAny>,
    test_variance: Option<&Bound<'py, PyAny>>,
    test_spp: Option<f64>,
    reference_variance: Option<&Bound<'py, PyAny>>,
    reference_spp: Option<f64>,
    block: u32,
) -> PyResult<Bound<'py, PyDict>> {
    let test_image = image_of(test)?;
    let reference_image = image_of(reference)?;
    let m = stats::metrics(&test_image, &reference_image).or_raise(py)?;
    let differing = stats::differing_values(&test_image, &reference_image).or_raise(py)?;
    let out = PyDict::new(py);
    out.set_item("mse", m.mse)?;
    out.set_item("rel_mse", m.rel_mse)?;
    out.set_item("smape", m.smape)?;
    out.set_item("max_abs", m.max_abs)?;
    out.set_item("mean_test", m.mean_a)?;
    out.set_item("mean_reference", m.mean_b)?;
    out.set_item("differing_values", differing)?;
    out.set_item("identical", differing == 0)?;
    // The reference's files beside it, as the CLI reads them.
    let beside = match reference.extract::<PathBuf>() {
        Ok(path) => stats::Reference::load(&path).ok(),
        Err(_) => None,
    };
    let reference_variance = match reference_variance {
        Some(v) => Some(image_of(v)?),
        None => beside.as_ref().map(|r| r.variance.clone()),
    };
    let reference_spp = reference_spp.or(beside.as_ref().map(|r| r.spp));
    let test_variance = test_variance.map(image_of).transpose()?;
    let (Some(tv), Some(ts), Some(rv), Some(rs)) = (&test_variance, test_spp, &reference_variance, reference_spp)
    else {
        out.set_item("consistent", py.None())?;
        return Ok(out);
    };
    let ours = stats::Estimate { mean: &test_image, variance: tv, spp: ts };
    let theirs = stats::Estimate { mean: &reference_image, variance: rv, spp: rs };
    let blocks = stats::block_z_test(ours, theirs, block.max(1)).or_raise(py)?;
    let critical = stats::sidak_z(1e-3, blocks.tests);
    let global = stats::image_z(ours, theirs).or_raise(py)?;
    let z = PyDict::new(py);
    z.set_item("max_abs_z", blocks.max_abs_z)?;
    z.set_item("worst", blocks.worst)?;
    z.set_item("tests", blocks.tests)?;
    z.set_item("critical", critical)?;
    z.set_item("z_variance", blocks.z_variance)?;
    z.set_item("z_mean", blocks.z_mean)?;
    z.set_item("exact", blocks.exact)?;
    out.set_item("block_z", z)?;
    out.set_item("image_z", global)?;
    out.set_item("consistent", blocks.max_abs_z < critical && global.iter().all(|z| z.abs() < 4.5))?;
    Ok(out)
}

/// Writes a linear RGB float32 EXR (ZIP), as penumbra writes its images.
///
/// Parameters:
///     path (str | os.PathLike): the file (written atomically).
///     image (numpy.ndarray): (H, W, 3), converted to float32.
///     attributes (dict[str, str] | None): string header attributes.
#[pyfunction]
#[pyo3(signature = (path, image, attributes=None))]
fn write_exr(
    py: Python<'_>,
    path: PathBuf,
    image: &Bound<'_, PyAny>,
    attributes: Option<std::collections::BTreeMap<String, String>>,
) -> PyResult<()> {
    if image.is_instance_of::<PyString>() {
        return Err(PyValueError::new_err("write_exr(path, image): image must be an array, not a path"));
    }
    let image = image_of(image)?;
    let attributes = attributes.unwrap_or_default();
    let attributes: Vec<(&str, String)> = attributes.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    py.detach(|| penumbra::film::write_exr(&path, &image, &attributes)).or_raise(py)
}

/// Reads the first RGB(A) layer of an EXR file.
///
/// Parameters:
///     path (str | os.PathLike): the file.
///
/// Returns:
///     numpy.ndarray: the (H, W, 3) float32 linear RGB image.
#[pyfunction]
fn read_exr<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let image = py.detach(|| penumbra::film::read_exr(&path)).or_raise(py)?;
    image_array(py, &image)
}

#[pymodule]
fn _penumbra(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("RenderInterrupted", py.get_type::<RenderInterrupted>())?;
    m.add_class::<Scene>()?;
    m.add_class::<Part>()?;
    m.add_class::<ProgressiveRender>()?;
    m.add_function(wrap_pyfunction!(load_file, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(render_progressive, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(write_exr, m)?)?;
    m.add_function(wrap_pyfunction!(read_exr, m)?)?;
    Ok(())
}
