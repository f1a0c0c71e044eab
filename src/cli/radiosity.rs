//! `penumbra radiosity`: solve, export, render views, report.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use penumbra::diagnostic::Diagnostic;
use penumbra::film::{read_exr, write_exr, write_png, RgbImage};
use penumbra::integrator::{Integrator, IntegratorSettings, RadiosityDisplay, RadiosityIntegrator};
use penumbra::loader::load_file_unprepared;
use penumbra::radiosity::{solve, FormFactorMethod, Resolution, Solution, SolverKind};
use penumbra::render::render_with;
use penumbra::stats::compare::metrics;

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
    #[arg(long, value_parser = ["hemicube", "rays"])]
    form_factors: Option<String>,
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
    #[arg(long, value_parser = ["progressive", "jacobi", "gauss_seidel"])]
    solver: Option<String>,
    /// Stop when the unshot fraction of the emitted power falls below this.
    #[arg(long)]
    tolerance: Option<f64>,
    /// At most this many shots (progressive) or sweeps.
    #[arg(long)]
    max_iterations: Option<u64>,
    /// Solve for at most this many seconds.
    #[arg(long, value_name = "SECONDS")]
    time_budget: Option<f64>,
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
    #[arg(long, value_parser = ["flat", "gouraud", "final_gather"])]
    display: Vec<String>,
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

fn output_for(base: &Path, display: RadiosityDisplay, several: bool, spp: Option<u32>) -> PathBuf {
    if !several && spp.is_none() {
        return base.to_path_buf();
    }
    let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    match spp {
        Some(n) => base.with_file_name(format!("{stem}.{}.spp{n}.exr", display.name())),
        None => base.with_file_name(format!("{stem}.{}.exr", display.name())),
    }
}

pub fn run(args: RadiosityArgs) -> Result<(), Diagnostic> {
    let process_start = Instant::now();
    let overrides = super::parse_defines(&args.define)?;
    let loaded = load_file_unprepared(&args.scene, &overrides)?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let mut integrator = match &loaded.integrator {
        IntegratorSettings::Radiosity(r) => r.clone(),
        _ => RadiosityIntegrator::default(),
    };
    let s = &mut integrator.settings;
    if let Some(size) = args.patch_size {
        s.resolution = Resolution::PatchSize(size);
    }
    if let Some(count) = args.patch_count {
        s.resolution = Resolution::PatchCount(count.max(1));
    }
    if let Some(m) = args.subdivision {
        s.subdivision = m.max(1);
    }
    let (mut resolution, mut rays, mut adaptive) = match s.form_factors {
        FormFactorMethod::Hemicube { resolution } => (resolution, 16, true),
        FormFactorMethod::Rays { rays, adaptive } => (128, rays, adaptive),
    };
    if args.no_adaptive_rays {
        adaptive = false;
    }
    resolution = args.hemicube_resolution.map_or(resolution, |r| r.max(2) & !1);
    rays = args.rays.unwrap_or(rays);
    let method = args.form_factors.as_deref().unwrap_or(match s.form_factors {
        FormFactorMethod::Hemicube { .. } => "hemicube",
        FormFactorMethod::Rays { .. } => "rays",
    });
    s.form_factors = if method == "rays" {
        FormFactorMethod::Rays { rays, adaptive }
    } else {
        FormFactorMethod::Hemicube { resolution }
    };
    if let Some(solver) = &args.solver {
        s.solver = match solver.as_str() {
            "jacobi" => SolverKind::Jacobi,
            "gauss_seidel" => SolverKind::GaussSeidel,
            _ => SolverKind::Progressive,
        };
    }
    if let Some(t) = args.tolerance {
        s.stop.tolerance = t.max(0.0);
    }
    if let Some(m) = args.max_iterations {
        s.stop.max_iterations = Some(m);
    }
    if let Some(t) = args.time_budget {
        if !(t > 0.0 && t.is_finite()) {
            return Err(Diagnostic::new(format!("--time-budget must be positive, got {t}")));
        }
        s.stop.time_budget = Some(Duration::from_secs_f64(t));
    }
    if let Some(d) = args.max_depth {
        s.max_depth = (d >= 0).then_some(d as u32);
    }
    if args.no_ambient {
        s.ambient = false;
    }
    let displays: Vec<RadiosityDisplay> = if args.display.is_empty() {
        vec![integrator.display]
    } else {
        args.display.iter().filter_map(|d| RadiosityDisplay::from_name(d)).collect()
    };
    // The solution must carry enough bounces for every display.
    integrator.display = if displays.contains(&RadiosityDisplay::Flat) || displays.contains(&RadiosityDisplay::Gouraud)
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

    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build().map_err(|e| Diagnostic::new(format!("cannot start worker threads: {e}")))?;
    let scene = &loaded.scene;
    let reference = match &args.reference {
        Some(path) => Some(read_exr(path)?),
        None => None,
    };
    if let Some(r) = &reference {
        if (r.width, r.height) != (scene.camera.width, scene.camera.height) {
            return Err(Diagnostic::new(format!(
                "the reference is {}×{}, the render {}×{}",
                r.width, r.height, scene.camera.width, scene.camera.height
            )));
        }
    }
    let seed = args.seed.unwrap_or(loaded.seed);
    let sampler = loaded.sampler;
    let spp = args.spp.unwrap_or(loaded.spp).max(1);

    // Solve (with convergence checkpoints).
    let mut curve = String::from("shots,seconds,unshot_fraction,rel_mse,mse,smape\n");
    let mut checkpoints = 0usize;
    let first_display = displays[0];
    let solution = pool.install(|| {
        let mut checkpoint = |snapshot: &Solution| {
            let (Some(_), Some(reference)) = (&args.convergence, &reference) else { return };
            let mut view = integrator.with_solution(Arc::new(snapshot.clone()));
            view.settings.display = first_display;
            let (film, _) =
                render_with(scene, &Integrator::Radiosity(view), sampler, seed, args.convergence_spp.max(1));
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
    for w in solution.mesh.warnings.iter().chain(&penumbra::radiosity::texture_warnings(&loaded.scene)) {
        eprintln!("warning: {w}");
    }
    if let Some(path) = &args.convergence {
        std::fs::write(path, &curve).map_err(|e| Diagnostic::new(format!("cannot write {}: {e}", path.display())))?;
    }
    let solution = Arc::new(solution);
    if let Some(path) = &args.save {
        penumbra::radiosity::ply::write_ply(path, &solution, loaded.world_offset)?;
    }
    let stats = &solution.stats;
    let mut json = format!(
        "{{\n  \"scene\": {:?},\n  \"patches\": {},\n  \"elements\": {},\n  \"vertices\": {},\n  \"patch_size\": {},\n  \
         \"subdivision\": {},\n  \"form_factors\": {:?},\n  \"solver\": {:?},\n  \"max_depth\": {},\n  \"shots\": {},\n  \
         \"sweeps\": {},\n  \"unshot_fraction\": {:e},\n  \"meshing_s\": {:.6},\n  \"setup_s\": {:.6},\n  \"solve_s\": {:.6},\n  \
         \"preprocess_s\": {:.6},\n  \"load_s\": {:.6},\n  \"renders\": [",
        args.scene.display().to_string(),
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
        (loaded.load_time + loaded.bvh_time).as_secs_f64(),
    );
    if !args.quiet {
        outln!("scene       {}", args.scene.display());
        super::print_radiosity_summary(&solution, stats.total.as_secs_f64());
        if let Some(path) = &args.save {
            outln!("wrote       {}", path.display());
        }
    }

    // Renders.
    if let Some(base) = &args.render {
        let mut jobs: Vec<(RadiosityDisplay, u32, Option<u32>)> = Vec::new();
        for &display in &displays {
            match display {
                RadiosityDisplay::FinalGather if args.gather_spp.len() > 1 => {
                    jobs.extend(args.gather_spp.iter().map(|&n| (display, n.max(1), Some(n.max(1)))))
                }
                RadiosityDisplay::FinalGather => {
                    jobs.push((display, args.gather_spp.first().copied().unwrap_or(spp).max(1), None))
                }
                _ => jobs.push((display, spp, None)),
            }
        }
        for (k, &(display, spp, suffix)) in jobs.iter().enumerate() {
            let mut view = integrator.with_solution(solution.clone());
            view.settings.display = display;
            let view = Integrator::Radiosity(view);
            let (film, pass) = pool.install(|| render_with(scene, &view, sampler, seed, spp));
            let image: RgbImage = film.image();
            let path = output_for(base, display, displays.len() > 1, suffix);
            let attributes = [
                ("penumbra:spp", spp.to_string()),
                ("penumbra:seed", seed.to_string()),
                ("penumbra:scene", args.scene.display().to_string()),
                ("penumbra:integrator", format!("radiosity/{}", display.name())),
            ];
            write_exr(&path, &image, &attributes)?;
            write_png(&path.with_extension("png"), &image)?;
            let error = reference.as_ref().and_then(|r| metrics(&image, r).ok());
            let _ = write!(
                json,
                "{}\n    {{\"display\": {:?}, \"spp\": {}, \"render_s\": {:.6}, \"file\": {:?}, \"rel_mse\": {}, \"mse\": {}, \"smape\": {}}}",
                if k == 0 { "" } else { "," },
                display.name(),
                spp,
                pass.time.as_secs_f64(),
                path.display().to_string(),
                error.as_ref().map_or("null".into(), |m| format!("{:e}", m.rel_mse)),
                error.as_ref().map_or("null".into(), |m| format!("{:e}", m.mse)),
                error.as_ref().map_or("null".into(), |m| format!("{:e}", m.smape)),
            );
            if !args.quiet {
                out!(
                    "render      {} {spp} spp: {:.3} s, wrote {}",
                    display.name(),
                    pass.time.as_secs_f64(),
                    path.display()
                );
                match &error {
                    Some(m) => outln!("; relMSE {:.4e}, MSE {:.4e}, SMAPE {:.4e}", m.rel_mse, m.mse, m.smape),
                    None => outln!(),
                }
            }
        }
    }
    json += "\n  ]\n}\n";
    if let Some(path) = &args.summary {
        std::fs::write(path, json).map_err(|e| Diagnostic::new(format!("cannot write {}: {e}", path.display())))?;
    }
    if !args.quiet {
        if let Some(path) = &args.convergence {
            outln!("curve       {} ({checkpoints} checkpoints)", path.display());
        }
        outln!("total       {:.3} s", process_start.elapsed().as_secs_f64());
    }
    Ok(())
}
