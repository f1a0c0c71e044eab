//! `penumbra radiosity`: the flags of a radiosity study and its report (the
//! study itself is `penumbra::render::radiosity_session`).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use penumbra::diagnostic::Diagnostic;
use penumbra::integrator::RadiosityDisplay;
use penumbra::loader::load_file_unprepared;
use penumbra::radiosity::SolverKind;
use penumbra::render::radiosity_session::{output_plan, FormFactorKind, RadiosityOptions, RadiositySession};

use super::{parse_defines, positive_seconds, print_radiosity_summary};

/// `--form-factors`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum FormFactorsArg {
    Hemicube,
    Rays,
}

/// `--solver`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum SolverArg {
    Progressive,
    Jacobi,
    #[value(name = "gauss_seidel")]
    GaussSeidel,
}

/// `--display`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum DisplayArg {
    Flat,
    Gouraud,
    #[value(name = "final_gather")]
    FinalGather,
}

#[derive(clap::Args)]
pub struct RadiosityArgs {
    /// The scene file (Mitsuba 3 XML). Its `<integrator type="radiosity">`
    /// settings are the defaults of the flags below.
    scene: PathBuf,
    /// Write the meshed scene with per-vertex radiosity (binary PLY: sRGB
    /// colors of L = B/π and linear B as float properties).
    #[arg(long, value_name = "MESH.ply")]
    save: Option<PathBuf>,
    /// Set a scene parameter declared with <default name=.../>. Repeatable.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    define: Vec<String>,
    /// Longest patch edge (scene units).
    #[arg(long, conflicts_with = "patch_count")]
    patch_size: Option<f32>,
    /// About this many patches.
    #[arg(long)]
    patch_count: Option<u32>,
    /// Elements per patch edge (patches shoot, elements receive).
    #[arg(long)]
    subdivision: Option<u32>,
    /// Form factors by hemicube or by rays.
    #[arg(long, value_enum)]
    form_factors: Option<FormFactorsArg>,
    /// Hemicube cells per edge.
    #[arg(long)]
    hemicube_resolution: Option<u32>,
    /// Visibility rays per (element, patch) pair.
    #[arg(long)]
    rays: Option<u32>,
    /// Trace all --rays for every pair (no 4-ray pilot).
    #[arg(long)]
    no_adaptive_rays: bool,
    /// The solver.
    #[arg(long, value_enum)]
    solver: Option<SolverArg>,
    /// Stop when the unshot fraction of the emitted power falls below this.
    #[arg(long)]
    tolerance: Option<f64>,
    /// At most this many shots (progressive) or sweeps.
    #[arg(long)]
    max_iterations: Option<u64>,
    /// Solve for at most this many seconds.
    #[arg(long, value_name = "SECONDS", value_parser = solve_seconds)]
    time_budget: Option<Duration>,
    /// Mitsuba's max_depth for the light the solution carries (−1: unlimited).
    #[arg(long, allow_hyphen_values = true)]
    max_depth: Option<i64>,
    /// No ambient term for the unshot remainder.
    #[arg(long)]
    no_ambient: bool,
    /// Render the camera view to this EXR (with several --display values:
    /// OUT.DISPLAY.exr each), plus PNG previews.
    #[arg(long, value_name = "OUT.exr")]
    render: Option<PathBuf>,
    /// Displays to render (repeatable). Default: the scene's, or final_gather.
    #[arg(long, value_enum)]
    display: Vec<DisplayArg>,
    /// Samples per pixel of the renders (default: the scene's).
    #[arg(long)]
    spp: Option<u32>,
    /// Samples per pixel of the final_gather render (default: --spp).
    /// Repeatable: one render per value (OUT.final_gather.sppN.exr).
    #[arg(long)]
    gather_spp: Vec<u32>,
    /// Sampler seed (default: the scene's).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// A reference EXR: report the renders' error against it.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Progressive solver: after 1, 2, 4, … shots render the first display
    /// at --convergence-spp and write shots, solve seconds, unshot fraction
    /// and the error against --reference to this CSV.
    #[arg(long, requires = "reference")]
    convergence: Option<PathBuf>,
    /// Samples per pixel of the convergence renders.
    #[arg(long, default_value_t = 4)]
    convergence_spp: u32,
    /// Write every number of the run to this JSON file.
    #[arg(long, value_name = "OUT.json")]
    summary: Option<PathBuf>,
    /// No summary on stdout.
    #[arg(short, long)]
    quiet: bool,
}

fn solve_seconds(text: &str) -> Result<Duration, String> {
    positive_seconds(text, "--time-budget must be positive")
}

pub fn run(args: RadiosityArgs) -> Result<(), Diagnostic> {
    let process_start = Instant::now();
    let overrides = parse_defines(&args.define)?;
    let options = RadiosityOptions {
        scene_file: args.scene.clone(),
        save: args.save.clone(),
        patch_size: args.patch_size,
        patch_count: args.patch_count,
        subdivision: args.subdivision,
        form_factors: args.form_factors.map(|f| match f {
            FormFactorsArg::Hemicube => FormFactorKind::Hemicube,
            FormFactorsArg::Rays => FormFactorKind::Rays,
        }),
        hemicube_resolution: args.hemicube_resolution,
        rays: args.rays,
        no_adaptive_rays: args.no_adaptive_rays,
        solver: args.solver.map(|s| match s {
            SolverArg::Progressive => SolverKind::Progressive,
            SolverArg::Jacobi => SolverKind::Jacobi,
            SolverArg::GaussSeidel => SolverKind::GaussSeidel,
        }),
        tolerance: args.tolerance,
        max_iterations: args.max_iterations,
        time_budget: args.time_budget,
        max_depth: args.max_depth,
        no_ambient: args.no_ambient,
        render: args.render.clone(),
        displays: (args.display.iter())
            .map(|d| match d {
                DisplayArg::Flat => RadiosityDisplay::Flat,
                DisplayArg::Gouraud => RadiosityDisplay::Gouraud,
                DisplayArg::FinalGather => RadiosityDisplay::FinalGather,
            })
            .collect(),
        spp: args.spp,
        gather_spp: args.gather_spp.clone(),
        seed: args.seed,
        threads: args.threads,
        reference: args.reference.clone(),
        convergence: args.convergence.clone(),
        convergence_spp: args.convergence_spp,
        summary: args.summary.clone(),
    };
    // The outputs named on the command line, before the scene is loaded
    // (the session checks them all again with the scene's files and views).
    let views: Vec<PathBuf> = args.render.iter().cloned().collect();
    for note in output_plan(&options, &views, &[]).check()? {
        eprintln!("note: {note}");
    }
    let loaded = load_file_unprepared(&args.scene, &overrides)?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(w) = penumbra::render::thread_cap_warning(args.threads) {
        eprintln!("warning: {w}");
    }
    let session = RadiositySession::new(loaded, options)?;
    let mut solved = session.solve()?;
    super::report_interrupted_solve(&solved.solution);
    for w in &solved.warnings {
        eprintln!("warning: {w}");
    }
    if !args.quiet {
        outln!("scene       {}", args.scene.display());
        print_radiosity_summary(&solved.solution, solved.solution.stats.total.as_secs_f64());
        if let Some(path) = &args.save {
            outln!("wrote       {}", path.display());
        }
    }
    for job in session.jobs() {
        let view = session.render_view(&mut solved, job)?;
        if !args.quiet {
            out!(
                "render      {} {} spp: {:.3} s, wrote {}",
                job.display.name(),
                job.spp,
                view.seconds,
                view.path.display()
            );
            match &view.error {
                Some(m) => outln!("; relMSE {:.4e}, MSE {:.4e}, SMAPE {:.4e}", m.rel_mse, m.mse, m.smape),
                None => outln!(),
            }
        }
    }
    let checkpoints = solved.checkpoints;
    if let Some(path) = &args.summary {
        session.write_summary(solved, path)?;
    }
    if !args.quiet {
        if let Some(path) = &args.convergence {
            outln!("curve       {} ({checkpoints} checkpoints)", path.display());
        }
        outln!("total       {:.3} s", process_start.elapsed().as_secs_f64());
    }
    Ok(())
}
