//! Radiosity: the finite-element method for diffuse global illumination,
//! beside the path tracer.
//!
//! Prior to rendering, every surface is split into patches and elements
//! ([`meshing`]), the form factors between them are computed by hemicube or
//! by rays ([`form_factor`]), and the radiosity equation
//!
//! B_i = E_i + ρ_i Σ_j F_ij B_j
//!
//! is solved by progressive refinement, Jacobi or Gauss–Seidel
//! ([`solver`]). The solution is view-independent and diffuse-only; the
//! [`crate::integrator`] `radiosity` renders views of it, and
//! [`ply`] exports it as a colored mesh.
//!
//! # Units: radiosity and radiance
//! B is a **radiosity** (exitance): power leaving a surface per unit area,
//! W/m². A Lambertian surface leaving radiosity B has the same **radiance**
//! L = B/π (W/(m²·sr)) in every direction, which is what a camera pixel
//! measures and what the path tracer computes. So an area light of radiance
//! L_e has E = π·L_e, the displays show L = B/π, and in a closed white
//! sphere of albedo ρ emitting L_e every patch has B = π L_e/(1 − ρ), seen
//! as L_e/(1 − ρ) (the path tracer's value at max_depth = −1).

pub mod form_factor;
pub mod incremental;
pub mod meshing;
pub mod parameters;
pub mod ply;
pub mod solver;

use std::sync::Arc;
use std::time::{Duration, Instant};

pub use form_factor::{FormFactorMethod, FormFactors};
pub use meshing::{MeshSize, RadiosityMesh, Resolution};
pub use solver::{ProgressPoint, RadiosityState, SolverKind, StopCriteria};

use crate::bsdf::Material;
use crate::diagnostic::Result;
use crate::geometry::Shape;
use crate::light::Emitter;
use crate::math::Rgb;

/// `patch_count`'s default (the default resolution).
pub const DEFAULT_PATCH_COUNT: u32 = 1000;
/// `hemicube_resolution`'s default (the default form-factor method).
pub const DEFAULT_HEMICUBE_RESOLUTION: u32 = 128;
/// `rays`' default for the `rays` form-factor method.
pub const DEFAULT_RAYS: u32 = 16;
/// `adaptive_rays`' default for the `rays` form-factor method.
pub const DEFAULT_ADAPTIVE_RAYS: bool = true;

/// Everything that decides a radiosity solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiositySettings {
    /// Patch size or count.
    pub resolution: Resolution,
    /// Elements per patch edge (m; m² elements per patch).
    pub subdivision: u32,
    /// Hemicube or rays.
    pub form_factors: FormFactorMethod,
    /// Progressive, Jacobi or Gauss–Seidel.
    pub solver: SolverKind,
    /// When to stop.
    pub stop: StopCriteria,
    /// Mitsuba's max_depth for the light the solution carries (None:
    /// unlimited). Set, it implies Jacobi by generations (see
    /// [`bounce_limit`]).
    pub max_depth: Option<u32>,
    /// Add the ambient term of the unshot remainder for display.
    pub ambient: bool,
    /// Patches shot at once (in parallel).
    pub batch: usize,
    /// Light samples per element for the direct light of non-area emitters.
    pub direct_samples: u32,
}

impl Default for RadiositySettings {
    fn default() -> Self {
        Self {
            resolution: Resolution::PatchCount(DEFAULT_PATCH_COUNT),
            subdivision: 1,
            form_factors: FormFactorMethod::Hemicube { resolution: DEFAULT_HEMICUBE_RESOLUTION },
            solver: SolverKind::Progressive,
            stop: StopCriteria { tolerance: 1e-3, max_iterations: None, time_budget: None },
            max_depth: None,
            ambient: true,
            batch: 4,
            direct_samples: 16,
        }
    }
}

/// The number of Jacobi generations (bounces) that gives paths of at most
/// `max_depth` segments when the solution is seen directly (`gathered` =
/// false: k = D − 1) or through one final-gather bounce (k = D − 2).
pub fn bounce_limit(max_depth: Option<u32>, gathered: bool) -> Option<u64> {
    max_depth.map(|d| (d as u64).saturating_sub(if gathered { 2 } else { 1 }))
}

/// What a solve did.
#[derive(Clone, Debug, Default)]
pub struct SolveStats {
    /// Patches.
    pub patches: usize,
    /// Elements.
    pub elements: usize,
    /// Welded vertices.
    pub vertices: usize,
    /// Patch size used.
    pub patch_size: f32,
    /// Shots (rows computed while solving).
    pub shots: u64,
    /// Sweeps (Jacobi, Gauss–Seidel).
    pub sweeps: u64,
    /// Unshot fraction at the end (Gauss–Seidel: last relative change).
    pub unshot_fraction: f64,
    /// Meshing time.
    pub meshing: Duration,
    /// Form-factor set-up (BVH) and the direct light of non-area emitters.
    pub setup: Duration,
    /// Solve time (form factors computed while solving included;
    /// checkpoints excluded).
    pub solve: Duration,
    /// Meshing + set-up + solve.
    pub total: Duration,
    /// Unshot fraction against shots and time.
    pub history: Vec<ProgressPoint>,
    /// Stopped by Ctrl-C ([`crate::interrupt`]): the solution so far.
    pub interrupted: bool,
}

/// A radiosity solution: per-element and per-vertex radiosity.
#[derive(Clone, Debug)]
pub struct Solution {
    /// The mesh.
    pub mesh: Arc<RadiosityMesh>,
    /// B per element (W/m²), without the ambient term.
    pub radiosity: Vec<Rgb>,
    /// Unshot radiosity per patch.
    pub unshot: Vec<Rgb>,
    /// The ambient radiosity B_amb added for display (0 when off).
    pub ambient: Rgb,
    /// Area-weighted mean of the displayed element values around each
    /// vertex (ambient included).
    pub vertex_radiosity: Vec<Rgb>,
    /// Statistics.
    pub stats: SolveStats,
}

impl Solution {
    /// The solution for `state` on `mesh`.
    pub fn from_state(mesh: Arc<RadiosityMesh>, state: &RadiosityState, ambient: bool, stats: SolveStats) -> Self {
        let ambient = if ambient { state.ambient(&mesh) } else { Rgb::ZERO };
        let mut sum = vec![Rgb::ZERO; mesh.positions.len()];
        let mut weight = vec![0.0f32; mesh.positions.len()];
        for (e, element) in mesh.elements.iter().enumerate() {
            let b = state.radiosity[e] + mesh.patches[element.patch as usize].reflectance * ambient;
            for v in element.vertices {
                sum[v as usize] += b * element.area;
                weight[v as usize] += element.area;
            }
        }
        let vertex_radiosity =
            sum.into_iter().zip(weight).map(|(s, w)| if w > 0.0 { s / w } else { Rgb::ZERO }).collect();
        Self {
            radiosity: state.radiosity.clone(),
            unshot: state.unshot.clone(),
            ambient,
            vertex_radiosity,
            stats,
            mesh,
        }
    }

    /// Displayed radiosity of element e (ambient included).
    #[inline]
    pub fn element(&self, e: u32) -> Rgb {
        let element = &self.mesh.elements[e as usize];
        self.radiosity[e as usize] + self.mesh.patches[element.patch as usize].reflectance * self.ambient
    }

    /// Radiosity interpolated from element e's vertices with barycentric weights `w`.
    #[inline]
    pub fn interpolated(&self, e: u32, w: [f32; 3]) -> Rgb {
        let v = self.mesh.elements[e as usize].vertices;
        self.vertex_radiosity[v[0] as usize] * w[0]
            + self.vertex_radiosity[v[1] as usize] * w[1]
            + self.vertex_radiosity[v[2] as usize] * w[2]
    }

    /// Emitted radiosity E of element e.
    #[inline]
    pub fn emission(&self, e: u32) -> Rgb {
        self.mesh.patches[self.mesh.elements[e as usize].patch as usize].emission
    }

    /// Total power leaving all surfaces, Σ B_e A_e (W, per channel).
    pub fn power(&self) -> Rgb {
        let mut s = glam::DVec3::ZERO;
        for (e, element) in self.mesh.elements.iter().enumerate() {
            s += (self.element(e as u32) * element.area).as_dvec3();
        }
        s.as_vec3()
    }
}

/// One warning per textured material that a shape uses: the solve gives
/// each patch one reflectance, the texture's mean (the final gather looks
/// the texture up at its first hit).
pub fn texture_warnings(scene: &crate::scene::Scene) -> Vec<String> {
    if scene.material_textures.is_empty() {
        return Vec::new();
    }
    let mut used = vec![false; scene.materials.len()];
    scene.shapes.iter().for_each(|s| used[s.material as usize] = true);
    (0..scene.materials.len())
        .filter(|&m| used[m] && scene.material_textures[m].is_some())
        .map(|m| {
            format!(
                "radiosity: material {m} is textured; its patches use the texture's mean reflectance {} (the final gather looks the texture up)",
                scene.materials[m].bsdf.diffuse_reflectance()
            )
        })
        .collect()
}

/// Meshes and solves. `bounce_limit` (see [`bounce_limit`]) forces Jacobi
/// with that many generations. `checkpoint` sees intermediate solutions of
/// the progressive solver after 1, 2, 4, … shots (its time is excluded).
pub fn solve(
    shapes: &[Shape],
    materials: &[Material],
    emitters: &[Emitter],
    settings: &RadiositySettings,
    bounce_limit: Option<u64>,
    checkpoint: &mut dyn FnMut(&Solution),
) -> Result<Solution> {
    let _solving = crate::interrupt::enter(crate::interrupt::Phase::Solving);
    let start = Instant::now();
    let workers = rayon::current_num_threads();
    parameters::check_memory(shapes, materials, emitters, settings, workers, &|name| format!("'{name}'"))
        .map_err(|m| crate::diagnostic::Diagnostic::new(format!("radiosity: {m}")))?;
    let mesh = Arc::new(RadiosityMesh::build(shapes, materials, emitters, settings.resolution, settings.subdivision));
    let meshing = start.elapsed();
    let setup_start = Instant::now();
    let ff = FormFactors::new(&mesh, settings.form_factors);
    let direct = if emitters.iter().any(|e| !matches!(e, Emitter::Area(_))) {
        let accel = solver::element_accel(&mesh);
        solver::direct_from_other_emitters(&mesh, shapes, emitters, &accel, settings.direct_samples)
    } else {
        None
    };
    let setup = setup_start.elapsed();
    let mut history = Vec::new();
    let stats_of = |state: &RadiosityState, history: &[ProgressPoint]| SolveStats {
        patches: mesh.patches.len(),
        elements: mesh.elements.len(),
        vertices: mesh.positions.len(),
        patch_size: mesh.patch_size,
        shots: state.shots,
        sweeps: state.sweeps,
        unshot_fraction: history.last().map_or(state.unshot_fraction(&mesh), |h| h.unshot_fraction),
        meshing,
        setup,
        solve: Duration::from_secs_f64(state.seconds),
        total: meshing + setup + Duration::from_secs_f64(state.seconds),
        history: history.to_vec(),
        interrupted: crate::interrupt::requested(),
    };
    let mut state = RadiosityState::initial(&mesh);
    match (bounce_limit, settings.solver) {
        (Some(k), _) => {
            if k > 0 {
                solver::jacobi(&mesh, &ff, &mut state, &settings.stop, Some(1), settings.batch, &mut history);
                // The direct light of other emitters is first-bounce light.
                if let Some(direct) = &direct {
                    state.add_direct(&mesh, direct);
                }
                solver::jacobi(&mesh, &ff, &mut state, &settings.stop, Some(k - 1), settings.batch, &mut history);
            }
        }
        (None, solver_kind) => {
            if let Some(direct) = &direct {
                state.add_direct(&mesh, direct);
            }
            match solver_kind {
                SolverKind::Progressive => {
                    let mut forward = |s: &RadiosityState| {
                        let point = [ProgressPoint {
                            shots: s.shots,
                            seconds: s.seconds,
                            unshot_fraction: s.unshot_fraction(&mesh),
                        }];
                        checkpoint(&Solution::from_state(mesh.clone(), s, settings.ambient, stats_of(s, &point)));
                    };
                    let (stop, batch) = (&settings.stop, settings.batch);
                    solver::progressive(&mesh, &ff, &mut state, stop, batch, &mut history, &mut forward, None);
                }
                SolverKind::Jacobi => {
                    let sweeps = settings.stop.max_iterations;
                    solver::jacobi(&mesh, &ff, &mut state, &settings.stop, sweeps, settings.batch, &mut history);
                }
                SolverKind::GaussSeidel => {
                    let clock = Instant::now();
                    if let Some(matrix) = solver::GatherMatrix::assemble(&mesh, &ff)? {
                        state.shots = mesh.patches.len() as u64;
                        state.seconds = clock.elapsed().as_secs_f64();
                        let source = state.radiosity.clone();
                        solver::gauss_seidel(&mesh, &matrix, &mut state, &source, &settings.stop, &mut history);
                    }
                }
            }
        }
    }
    let mut stats = stats_of(&state, &history);
    // The request is honoured by stopping here: what follows (the views,
    // the render) displays the solution so far.
    stats.interrupted = crate::interrupt::take();
    Ok(Solution::from_state(mesh.clone(), &state, settings.ambient && bounce_limit.is_none(), stats))
}
