//! A radiosity study: solve a scene by radiosity with settings that override
//! the scene's `<integrator type="radiosity">`, optionally logging the error
//! of a render after 1, 2, 4, … shots, export the solution as PLY, render
//! views of it (flat, Gouraud, final gather) and write every number as JSON.
//!
//! In steps, so a caller can report between them: [`RadiositySession::new`]
//! (settings, displays, threads, reference), [`RadiositySession::solve`],
//! [`RadiositySession::render_view`] for each of
//! [`RadiositySession::jobs`], [`RadiositySession::write_summary`].

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use crate::diagnostic::{Diagnostic, Result};
use crate::film::{write_exr, write_png, RgbImage};
use crate::integrator::{Integrator, IntegratorSettings, RadiosityDisplay, RadiosityIntegrator};
use crate::io::output_plan::{FileKind, OutputPlan};
use crate::loader::LoadedScene;
use crate::radiosity::{parameters, solve, FormFactorMethod, Resolution, Solution, SolverKind};
use crate::render::render_with;
use crate::render::session::FinalWrites;
use crate::sampling::SamplerKind;
use crate::stats::compare::{metrics, ImageMetrics};

/// How form factors are computed (their parameters come from the scene or
/// from [`RadiosityOptions`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FormFactorKind {
    /// Hemicube rasterization.
    Hemicube,
    /// Visibility rays.
    Rays,
}

/// What to solve and render; `None` fields take the scene's values.
#[derive(Clone, Debug, Default)]
pub struct RadiosityOptions {
    /// The scene file (named in the outputs).
    pub scene_file: PathBuf,
    /// Write the meshed scene with per-vertex radiosity here (binary PLY).
    pub save: Option<PathBuf>,
    /// Longest patch edge (scene units).
    pub patch_size: Option<f32>,
    /// About this many patches.
    pub patch_count: Option<u32>,
    /// Elements per patch edge.
    pub subdivision: Option<u32>,
    /// Form factors by hemicube or by rays.
    pub form_factors: Option<FormFactorKind>,
    /// Hemicube cells per edge.
    pub hemicube_resolution: Option<u32>,
    /// Visibility rays per (element, patch) pair.
    pub rays: Option<u32>,
    /// Trace all rays for every pair (no 4-ray pilot).
    pub no_adaptive_rays: bool,
    /// The solver.
    pub solver: Option<SolverKind>,
    /// Stop when the unshot fraction of the emitted power falls below this.
    pub tolerance: Option<f64>,
    /// At most this many shots (progressive) or sweeps.
    pub max_iterations: Option<u64>,
    /// Solve for at most this long.
    pub time_budget: Option<Duration>,
    /// Mitsuba's max_depth for the light the solution carries (−1: unlimited).
    pub max_depth: Option<i64>,
    /// No ambient term for the unshot remainder.
    pub no_ambient: bool,
    /// Render the camera view to this EXR (with several displays:
    /// OUT.DISPLAY.exr each), plus PNG previews.
    pub render: Option<PathBuf>,
    /// Displays to render (default: the scene's).
    pub displays: Vec<RadiosityDisplay>,
    /// Samples per pixel of the renders (default: the scene's).
    pub spp: Option<u32>,
    /// Samples per pixel of the final_gather renders, one render each
    /// (default: `spp`).
    pub gather_spp: Vec<u32>,
    /// Sampler seed.
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// A reference EXR to measure the renders' error against.
    pub reference: Option<PathBuf>,
    /// Progressive solver: after 1, 2, 4, … shots render the first display
    /// at `convergence_spp` and write shots, solve seconds, unshot fraction
    /// and the error against the reference to this CSV.
    pub convergence: Option<PathBuf>,
    /// Samples per pixel of the convergence renders.
    pub convergence_spp: u32,
    /// Where the JSON summary will be written (by the caller, with
    /// [`RadiositySession::write_summary`]): checked with the other outputs.
    pub summary: Option<PathBuf>,
}

/// A scene with its radiosity settings decided.
pub struct RadiositySession {
    loaded: LoadedScene<IntegratorSettings>,
    options: RadiosityOptions,
    integrator: RadiosityIntegrator,
    displays: Vec<RadiosityDisplay>,
    reference: Option<RgbImage>,
    seed: u64,
    sampler: SamplerKind,
    spp: u32,
    pool: rayon::ThreadPool,
}

/// A solved scene, and the JSON summary so far.
pub struct Solved {
    /// The solution.
    pub solution: Arc<Solution>,
    /// Warnings of the meshing and about textures the solution ignores.
    pub warnings: Vec<String>,
    /// Convergence renders written to the CSV.
    pub checkpoints: usize,
    json: String,
    renders: usize,
}

/// One render of the solution: a display at a sample count.
#[derive(Clone, Copy, Debug)]
pub struct ViewJob {
    /// The display.
    pub display: RadiosityDisplay,
    /// Samples per pixel.
    pub spp: u32,
    /// Name the file after the sample count (several final_gather renders).
    spp_in_name: bool,
}

/// A written render of the solution.
pub struct ViewRender {
    /// Render wall time.
    pub seconds: f64,
    /// The EXR written (the PNG is beside it).
    pub path: PathBuf,
    /// The error against the reference.
    pub error: Option<ImageMetrics>,
}

impl RadiositySession {
    /// Applies `options` to the scene's radiosity settings (or the
    /// defaults, when the scene's integrator is another), starts the worker
    /// threads and reads the reference. `loaded` is unprepared
    /// ([`crate::loader::load_file_unprepared`]).
    pub fn new(loaded: LoadedScene<IntegratorSettings>, options: RadiosityOptions) -> Result<Self> {
        let mut integrator = match &loaded.integrator {
            IntegratorSettings::Radiosity(r) => r.clone(),
            _ => RadiosityIntegrator::default(),
        };
        let s = &mut integrator.settings;
        // The flags are checked as the scene's parameters are (one table:
        // `radiosity::parameters`), the message naming the flag.
        let flag_error = |name: &str, m: String| Diagnostic::new(format!("{} {m}", parameters::flag(name)));
        let integer = |range: &parameters::IntegerRange, value: u32| {
            range.check(value as i64).map(|v| v as u32).map_err(|m| flag_error(range.name, m))
        };
        if let Some(size) = options.patch_size {
            let size = parameters::check_patch_size(size as f64).map_err(|m| flag_error("patch_size", m))?;
            s.resolution = Resolution::PatchSize(size);
        }
        if let Some(count) = options.patch_count {
            s.resolution = Resolution::PatchCount(integer(&parameters::PATCH_COUNT, count)?);
        }
        if let Some(m) = options.subdivision {
            s.subdivision = integer(&parameters::SUBDIVISION, m)?;
        }
        let (mut resolution, mut rays, mut adaptive) = match s.form_factors {
            FormFactorMethod::Hemicube { resolution } => (resolution, 16, true),
            FormFactorMethod::Rays { rays, adaptive } => (128, rays, adaptive),
        };
        if options.no_adaptive_rays {
            adaptive = false;
        }
        if let Some(r) = options.hemicube_resolution {
            resolution = integer(&parameters::HEMICUBE_RESOLUTION, r)? & !1;
        }
        if let Some(r) = options.rays {
            rays = integer(&parameters::RAYS, r)?;
        }
        let method = options.form_factors.unwrap_or(match s.form_factors {
            FormFactorMethod::Hemicube { .. } => FormFactorKind::Hemicube,
            FormFactorMethod::Rays { .. } => FormFactorKind::Rays,
        });
        s.form_factors = match method {
            FormFactorKind::Rays => FormFactorMethod::Rays { rays, adaptive },
            FormFactorKind::Hemicube => FormFactorMethod::Hemicube { resolution },
        };
        if let Some(solver) = options.solver {
            s.solver = solver;
        }
        if let Some(t) = options.tolerance {
            s.stop.tolerance = parameters::check_tolerance(t).map_err(|m| flag_error("tolerance", m))?;
        }
        if let Some(m) = options.max_iterations {
            s.stop.max_iterations = Some(m);
        }
        if let Some(t) = options.time_budget {
            s.stop.time_budget = Some(t);
        }
        if let Some(d) = options.max_depth {
            s.max_depth = (d >= 0).then_some(d as u32);
        }
        if options.no_ambient {
            s.ambient = false;
        }
        let displays = match options.displays.is_empty() {
            true => vec![integrator.display],
            false => options.displays.clone(),
        };
        // The solution must carry enough bounces for every display.
        integrator.display = if displays.contains(&RadiosityDisplay::Flat)
            || displays.contains(&RadiosityDisplay::Gouraud)
        {
            displays.iter().copied().find(|d| *d != RadiosityDisplay::FinalGather).unwrap_or(RadiosityDisplay::Gouraud)
        } else {
            RadiosityDisplay::FinalGather
        };
        if integrator.settings.max_depth.is_some() && displays.len() > 1 {
            let gathered = displays.contains(&RadiosityDisplay::FinalGather);
            let direct = displays.iter().any(|d| *d != RadiosityDisplay::FinalGather);
            if gathered && direct {
                return Err(Diagnostic::new(
                    "with --max-depth, final_gather and flat/gouraud need different solutions: render them in separate runs",
                ));
            }
        }
        let pool = crate::render::thread_pool(options.threads)?;
        // The memory of the solve, before meshing: a setting the flags gave
        // is named as a flag, else as the scene's parameter.
        let given = |name: &'static str| match name {
            "patch_size" => options.patch_size.is_some(),
            "patch_count" => options.patch_count.is_some(),
            "subdivision" => options.subdivision.is_some(),
            "hemicube_resolution" => options.hemicube_resolution.is_some(),
            "solver" => options.solver.is_some(),
            _ => false,
        };
        let name = |n: &'static str| if given(n) { parameters::flag(n) } else { format!("the scene's '{n}'") };
        let scene = &loaded.scene;
        parameters::check_memory(
            &scene.shapes,
            &scene.materials,
            &scene.emitters,
            &integrator.settings,
            pool.current_num_threads(),
            &name,
        )
        .map_err(|m| Diagnostic::new(format!("radiosity: {m}")))?;
        let camera = &loaded.scene.camera;
        let reference = match &options.reference {
            Some(path) => {
                let r = crate::film::read_exr(path)?;
                crate::render::check_reference_size(&r, camera.width(), camera.height())?;
                Some(r)
            }
            None => None,
        };
        Ok(RadiositySession {
            seed: options.seed.unwrap_or(loaded.seed),
            sampler: loaded.sampler,
            spp: options.spp.unwrap_or(loaded.spp).max(1),
            loaded,
            options,
            integrator,
            displays,
            reference,
            pool,
        })
    }

    /// The settings solved with.
    pub fn integrator(&self) -> &RadiosityIntegrator {
        &self.integrator
    }

    /// The files the study writes and reads (see [`output_plan`]), with
    /// the views of [`Self::jobs`].
    pub fn output_plan(&self) -> OutputPlan {
        let views: Vec<PathBuf> = (self.options.render.iter())
            .flat_map(|base| self.jobs().into_iter().map(move |job| self.view_path(base, job)))
            .collect();
        output_plan(&self.options, &views, &self.loaded.inputs)
    }

    /// The EXR of the render `job` with output `base`.
    fn view_path(&self, base: &Path, job: ViewJob) -> PathBuf {
        view_path(base, job.display, self.displays.len() > 1, job.spp_in_name.then_some(job.spp))
    }

    /// Solves (rendering the convergence log if asked), writes the CSV and
    /// the PLY export. Checks the outputs first ([`Self::output_plan`]):
    /// its notes are among the warnings.
    pub fn solve(&self) -> Result<Solved> {
        let notes = self.output_plan().check()?;
        let (scene, integrator, options) = (&self.loaded.scene, &self.integrator, &self.options);
        let mut curve = String::from("shots,seconds,unshot_fraction,rel_mse,mse,smape\n");
        let mut checkpoints = 0usize;
        let first_display = self.displays[0];
        let solution = self.pool.install(|| {
            let mut checkpoint = |snapshot: &Solution| {
                let (Some(_), Some(reference)) = (&options.convergence, &self.reference) else { return };
                let mut view = integrator.with_solution(Arc::new(snapshot.clone()));
                view.settings.display = first_display;
                let (film, _) = render_with(
                    scene,
                    &Integrator::Radiosity(view),
                    self.sampler,
                    self.seed,
                    options.convergence_spp.max(1),
                );
                if let Ok(m) = metrics(&film.image(), reference) {
                    let _ = writeln!(
                        curve,
                        "{},{:.6},{:.6e},{:.6e},{:.6e},{:.6e}",
                        snapshot.stats.shots,
                        snapshot.stats.solve.as_secs_f64(),
                        snapshot.stats.unshot_fraction,
                        m.rel_mse,
                        m.mse,
                        m.smape
                    );
                    checkpoints += 1;
                }
            };
            solve(
                &scene.shapes,
                &scene.materials,
                &scene.emitters,
                &integrator.settings,
                integrator.bounce_limit(),
                &mut checkpoint,
            )
        })?;
        let mut warnings = notes;
        warnings.extend(solution.mesh.warnings.iter().cloned());
        warnings.extend(crate::radiosity::texture_warnings(scene));
        // Both files are tried: one that cannot be written loses not the other.
        let mut writes = FinalWrites::default();
        if let Some(path) = &options.convergence {
            let written = crate::io::atomic::write_file(path, |w| w.write_all(curve.as_bytes()));
            writes.attempt(vec![path.clone()], written);
        }
        let solution = Arc::new(solution);
        if let Some(path) = &options.save {
            let written = crate::radiosity::ply::write_ply(path, &solution, self.loaded.world_offset);
            writes.attempt(vec![path.clone()], written);
        }
        writes.finish()?;
        let stats = &solution.stats;
        let json = format!(
            "{{\n  \"scene\": {:?},\n  \"patches\": {},\n  \"elements\": {},\n  \"vertices\": {},\n  \"patch_size\": {},\n  \
             \"subdivision\": {},\n  \"form_factors\": {:?},\n  \"solver\": {:?},\n  \"max_depth\": {},\n  \"shots\": {},\n  \
             \"sweeps\": {},\n  \"unshot_fraction\": {:e},\n  \"meshing_s\": {:.6},\n  \"setup_s\": {:.6},\n  \"solve_s\": {:.6},\n  \
             \"preprocess_s\": {:.6},\n  \"load_s\": {:.6},\n  \"renders\": [",
            options.scene_file.display().to_string(),
            stats.patches,
            stats.elements,
            stats.vertices,
            stats.patch_size,
            solution.mesh.subdivision,
            format!("{:?}", integrator.settings.form_factors),
            format!("{:?}", integrator.settings.solver),
            integrator.settings.max_depth.map_or(-1, |d| d as i64),
            stats.shots,
            stats.sweeps,
            stats.unshot_fraction,
            stats.meshing.as_secs_f64(),
            stats.setup.as_secs_f64(),
            stats.solve.as_secs_f64(),
            stats.total.as_secs_f64(),
            (self.loaded.load_time + self.loaded.bvh_time).as_secs_f64(),
        );
        Ok(Solved { solution, warnings, checkpoints, json, renders: 0 })
    }

    /// The renders asked for (none without `render`): each display at
    /// `spp`, final_gather at each `gather_spp`.
    pub fn jobs(&self) -> Vec<ViewJob> {
        let mut jobs = Vec::new();
        if self.options.render.is_none() {
            return jobs;
        }
        let gather_spp = &self.options.gather_spp;
        for &display in &self.displays {
            match display {
                RadiosityDisplay::FinalGather if gather_spp.len() > 1 => {
                    jobs.extend(gather_spp.iter().map(|&n| ViewJob { display, spp: n.max(1), spp_in_name: true }))
                }
                RadiosityDisplay::FinalGather => jobs.push(ViewJob {
                    display,
                    spp: gather_spp.first().copied().unwrap_or(self.spp).max(1),
                    spp_in_name: false,
                }),
                _ => jobs.push(ViewJob { display, spp: self.spp, spp_in_name: false }),
            }
        }
        jobs
    }

    /// Renders `job` from the solution, writes its EXR and PNG and adds it
    /// to the summary.
    pub fn render_view(&self, solved: &mut Solved, job: ViewJob) -> Result<ViewRender> {
        let Some(base) = &self.options.render else { return Err(Diagnostic::new("no render output given")) };
        let ViewJob { display, spp, .. } = job;
        let mut view = self.integrator.with_solution(solved.solution.clone());
        view.settings.display = display;
        let view = Integrator::Radiosity(view);
        let (film, pass) = self.pool.install(|| render_with(&self.loaded.scene, &view, self.sampler, self.seed, spp));
        let image: RgbImage = film.image();
        let path = self.view_path(base, job);
        let attributes = [
            ("penumbra:spp", spp.to_string()),
            ("penumbra:seed", self.seed.to_string()),
            ("penumbra:scene", self.options.scene_file.display().to_string()),
            ("penumbra:integrator", format!("radiosity/{}", display.name())),
        ];
        write_exr(&path, &image, &attributes)?;
        write_png(&path.with_extension("png"), &image)?;
        let error = self.reference.as_ref().and_then(|r| metrics(&image, r).ok());
        let _ = write!(
            solved.json,
            "{}\n    {{\"display\": {:?}, \"spp\": {}, \"render_s\": {:.6}, \"file\": {:?}, \"rel_mse\": {}, \"mse\": {}, \"smape\": {}}}",
            if solved.renders == 0 { "" } else { "," },
            display.name(),
            spp,
            pass.time.as_secs_f64(),
            path.display().to_string(),
            error.as_ref().map_or("null".into(), |m| format!("{:e}", m.rel_mse)),
            error.as_ref().map_or("null".into(), |m| format!("{:e}", m.mse)),
            error.as_ref().map_or("null".into(), |m| format!("{:e}", m.smape)),
        );
        solved.renders += 1;
        Ok(ViewRender { seconds: pass.time.as_secs_f64(), path, error })
    }

    /// Writes the JSON summary to `path`.
    pub fn write_summary(&self, solved: Solved, path: &Path) -> Result<()> {
        let json = solved.json + "\n  ]\n}\n";
        crate::io::atomic::write_file(path, |w| w.write_all(json.as_bytes()))
    }
}

/// The files a radiosity study with `options` writes, its render views
/// being `views` (EXRs, each with a PNG preview; before the scene is
/// loaded, give `--render` itself), and reads (`scene_inputs`: the files
/// the scene reads, once loaded).
pub fn output_plan(options: &RadiosityOptions, views: &[PathBuf], scene_inputs: &[PathBuf]) -> OutputPlan {
    let mut plan = OutputPlan::new();
    plan.output_opt(options.save.as_ref(), "--save", FileKind::Ply);
    for view in views {
        plan.output(view, "--render", FileKind::Exr);
        plan.derived_output(view.with_extension("png"), "--render", FileKind::Png, "the preview");
    }
    plan.output_opt(options.convergence.as_ref(), "--convergence", FileKind::Csv)
        .output_opt(options.summary.as_ref(), "--summary", FileKind::Json)
        .scene_inputs(&options.scene_file, scene_inputs, options.reference.as_ref());
    plan
}

/// The EXR of a view: `base`, or with several displays BASE.DISPLAY.exr,
/// and with a sample count in the name BASE.DISPLAY.sppN.exr.
fn view_path(base: &Path, display: RadiosityDisplay, several: bool, spp: Option<u32>) -> PathBuf {
    if !several && spp.is_none() {
        return base.to_path_buf();
    }
    let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    match spp {
        Some(n) => base.with_file_name(format!("{stem}.{}.spp{n}.exr", display.name())),
        None => base.with_file_name(format!("{stem}.{}.exr", display.name())),
    }
}
