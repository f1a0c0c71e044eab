//! Solving the radiosity equation.
//!
//! For Lambertian surfaces split into elements e (grouped into patches p),
//!
//! B_e = E_e + ρ_e Σ_p F_{e→p} B_p,    B_p = Σ_{e∈p} A_e B_e / A_p,
//!
//! with B the radiosity (W/m², leaving power per area), E the emitted
//! radiosity (π·L_e) and F_{e→p} = F_{p→e} A_p / A_e by reciprocity. With
//! elements = patches this is the classical B_i = E_i + ρ_i Σ_j F_ij B_j.
//! The radiance leaving a Lambertian surface in every direction is
//! L = B/π.
//!
//! Three solvers, one system:
//! - **Progressive refinement** (Cohen, Chen, Wallace & Greenberg 1988):
//!   keep an unshot radiosity ΔB_p per patch (initially E_p). Repeatedly
//!   pick the patch with the most unshot power ΔB_p·A_p, compute its row
//!   F_{p→e} (one hemicube or one ray-cast sweep), and shoot:
//!   for every element e, B_e += ρ_e ΔB_p F_{p→e} A_p / A_e, and its patch
//!   gains the same in unshot radiosity (area-weighted); then ΔB_p = 0.
//!   The image is usable after the first shots and converges to the
//!   solution; the unshot power decreases monotonically (each shot replaces
//!   ΔB_p A_p by ρ Σ_e F_{p→e} ΔB_p A_p ≤ ρ_max ΔB_p A_p). Stop when the
//!   unshot fraction (unshot power / emitted power) falls below the
//!   tolerance, or at an iteration or time budget. `batch` patches shoot
//!   at once, in parallel (each with the unshot value it had when picked;
//!   the result is the same for any thread count).
//! - **Jacobi** by generations (matrix-free): generation 0 is E; generation
//!   g+1 is what generation g's shots deliver. After k sweeps
//!   B = Σ_{g=0}^{k} (ρF)^g E exactly, i.e. light that bounced at most k
//!   times: the radiosity analog of the path tracer's max_depth = k + 1.
//! - **Gauss–Seidel** on the assembled matrix (memory ∝ Σ row lengths: for
//!   small scenes, to verify the others): sweep the elements in order,
//!   B_e ← E_e + ρ_e Σ_p F_{e→p} B_p, updating B_p at once.
//!
//! **Ambient term** (Cohen et al. 1988), for display only: the unshot
//! remainder, spread uniformly and reflected as if by an average surface,
//! B_amb = Σ_p ΔB_p A_p / Σ A_p · 1/(1 − ρ_avg), ρ_avg = Σ ρ_p A_p / Σ A_p;
//! an element then displays B_e + ρ_e B_amb.
//!
//! Emitters that are not area lights (point, spot, directional, constant)
//! have no patches: their direct light is gathered once at every element
//! centroid by light sampling (shadow rays through the elements' BVH; a
//! constant environment by cosine-weighted rays, each unblocked one worth
//! E = πL) and enters as first-bounce radiosity B_e = ρ_e E_irr, which then
//! shoots.

use std::time::{Duration, Instant};

use glam::Vec2;
use rayon::prelude::*;

use crate::accel::Accel;
use crate::diagnostic::{Diagnostic, Result};
use crate::geometry::{Shape, ShapeGeometry, SurfaceInteraction};
use crate::light::Emitter;
use crate::math::{Frame, Ray, Rgb};
use crate::sampling::{hash_combine, Pcg32};

use super::form_factor::FormFactors;
use super::meshing::RadiosityMesh;

/// Which solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolverKind {
    /// Progressive refinement (shooting).
    Progressive,
    /// Jacobi iteration by generations of shots.
    Jacobi,
    /// Gauss–Seidel on the assembled matrix.
    GaussSeidel,
}

/// When to stop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopCriteria {
    /// Unshot (progressive, Jacobi) or change (Gauss–Seidel) fraction of the
    /// emitted power below which to stop.
    pub tolerance: f64,
    /// Shots (progressive) or sweeps (Jacobi, Gauss–Seidel).
    pub max_iterations: Option<u64>,
    /// Wall-time budget of the solve (excluding checkpoints).
    pub time_budget: Option<Duration>,
}

/// Largest matrix (Σ row lengths) the Gauss–Seidel solver assembles.
pub const MAX_MATRIX_ENTRIES: usize = 50_000_000;

/// The state of a solve.
#[derive(Clone, Debug)]
pub struct RadiosityState {
    /// Radiosity per element (W/m²).
    pub radiosity: Vec<Rgb>,
    /// Unshot radiosity per patch.
    pub unshot: Vec<Rgb>,
    /// Power emitted by area emitters plus direct light from other emitters
    /// (the denominator of the unshot fraction), Σ over RGB.
    pub emitted_power: f64,
    /// Shots so far.
    pub shots: u64,
    /// Sweeps so far (Jacobi, Gauss–Seidel).
    pub sweeps: u64,
    /// Solve time so far (checkpoints excluded).
    pub seconds: f64,
}

/// One point of the solver's progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProgressPoint {
    /// Shots so far.
    pub shots: u64,
    /// Solve seconds so far.
    pub seconds: f64,
    /// Unshot power / emitted power.
    pub unshot_fraction: f64,
}

impl RadiosityState {
    /// B_e = E_e, ΔB_p = E_p.
    pub fn initial(mesh: &RadiosityMesh) -> Self {
        let radiosity: Vec<Rgb> = mesh.elements.iter().map(|e| mesh.patches[e.patch as usize].emission).collect();
        let unshot: Vec<Rgb> = mesh.patches.iter().map(|p| p.emission).collect();
        let emitted_power = unshot.iter().zip(&mesh.patches).map(|(u, p)| (u.element_sum() * p.area) as f64).sum();
        Self { radiosity, unshot, emitted_power, shots: 0, sweeps: 0, seconds: 0.0 }
    }

    /// Adds received radiosity `direct` per element (the direct light of
    /// non-area emitters) to B, to the patches' unshot radiosity and to the
    /// emitted power.
    pub fn add_direct(&mut self, mesh: &RadiosityMesh, direct: &[Rgb]) {
        for (e, (element, d)) in mesh.elements.iter().zip(direct).enumerate() {
            self.radiosity[e] += *d;
            let patch = &mesh.patches[element.patch as usize];
            self.unshot[element.patch as usize] += *d * (element.area / patch.area);
            self.emitted_power += (d.element_sum() * element.area) as f64;
        }
    }

    /// Unshot power / emitted power (0 when nothing emits).
    pub fn unshot_fraction(&self, mesh: &RadiosityMesh) -> f64 {
        if !(self.emitted_power > 0.0) {
            return 0.0;
        }
        let unshot: f64 =
            self.unshot.iter().zip(&mesh.patches).map(|(u, p)| (u.abs().element_sum() * p.area) as f64).sum();
        unshot / self.emitted_power
    }

    /// The ambient radiosity B_amb of the unshot remainder.
    pub fn ambient(&self, mesh: &RadiosityMesh) -> Rgb {
        let (mut unshot, mut reflect, mut area) = (glam::DVec3::ZERO, glam::DVec3::ZERO, 0.0f64);
        for (u, p) in self.unshot.iter().zip(&mesh.patches) {
            unshot += (*u * p.area).as_dvec3();
            reflect += (p.reflectance * p.area).as_dvec3();
            area += p.area as f64;
        }
        if !(area > 0.0) {
            return Rgb::ZERO;
        }
        let rho = (reflect / area).min(glam::DVec3::splat(0.999));
        (unshot / area / (glam::DVec3::ONE - rho)).as_vec3()
    }

    /// Shoots patch p's unshot radiosity `delta` along its row F_{p→e}.
    fn shoot(&mut self, mesh: &RadiosityMesh, p: u32, delta: Rgb, row: &[(u32, f32)], into_unshot: &mut [Rgb]) {
        let source_area = mesh.patches[p as usize].area;
        for &(e, f) in row {
            let element = &mesh.elements[e as usize];
            let patch = &mesh.patches[element.patch as usize];
            let received = patch.reflectance * delta * (f * source_area / element.area);
            self.radiosity[e as usize] += received;
            into_unshot[element.patch as usize] += received * (element.area / patch.area);
        }
        self.shots += 1;
    }
}

/// Patches to shoot next: the `batch` ones with the most unshot power
/// |ΔB_p| A_p (descending; ties by index), skipping those with none. The
/// absolute value matters only to an incremental update
/// ([`super::incremental`]), whose unshot radiosity can be negative.
fn pick(mesh: &RadiosityMesh, unshot: &[Rgb], batch: usize) -> Vec<u32> {
    let mut best: Vec<(f32, u32)> = Vec::with_capacity(batch + 1);
    for (p, (u, patch)) in unshot.iter().zip(&mesh.patches).enumerate() {
        let power = u.abs().element_sum() * patch.area;
        if !(power > 0.0) {
            continue;
        }
        if best.len() < batch || power > best[best.len() - 1].0 {
            let at = best.partition_point(|&(q, _)| q >= power);
            best.insert(at, (power, p as u32));
            best.truncate(batch);
        }
    }
    best.into_iter().map(|(_, p)| p).collect()
}

/// Computes the rows of `patches` in parallel (deterministic order).
fn rows(ff: &FormFactors, patches: &[u32]) -> Vec<Vec<(u32, f32)>> {
    patches.par_iter().map_init(|| ff.workspace(), |ws, &p| ff.row(p, ws)).collect()
}

/// One patch's form factors to the elements it reaches, shared.
type SharedRow = std::sync::Arc<Vec<(u32, f32)>>;

/// Form-factor rows kept for later shots of the same patches: the
/// incremental updates of a sequence ([`super::incremental`]) shoot the
/// patches of the solve before again, on the same mesh. A row is a pure
/// function of the mesh and the form-factor method, so a kept row is the
/// row computed again, and a solve with a cache is bit for bit one
/// without. Rows are kept up to a memory budget (a quarter of
/// [`crate::io::limits::memory_budget`], at most 1 GiB); beyond it they
/// are computed as usual.
pub struct RowCache {
    rows: Vec<Option<SharedRow>>,
    bytes: usize,
    budget: usize,
    /// Rows computed (not found in the cache).
    pub computed: u64,
}

impl RowCache {
    /// An empty cache for the patches of `mesh`.
    pub fn new(mesh: &RadiosityMesh) -> Self {
        const MAX_BYTES: u64 = 1 << 30;
        let budget = crate::io::limits::memory_budget().map_or(MAX_BYTES, |b| (b.bytes / 4).min(MAX_BYTES));
        Self { rows: vec![None; mesh.patches.len()], bytes: 0, budget: budget as usize, computed: 0 }
    }

    /// The rows of `patches`: kept ones, the others computed (in parallel)
    /// and kept while the budget lasts.
    fn rows(&mut self, ff: &FormFactors, patches: &[u32]) -> Vec<SharedRow> {
        let missing: Vec<u32> =
            patches.iter().copied().filter(|&p| self.rows.get(p as usize).is_none_or(|r| r.is_none())).collect();
        let mut fresh = std::collections::HashMap::new();
        for (p, row) in missing.iter().zip(rows(ff, &missing)) {
            self.computed += 1;
            let row = std::sync::Arc::new(row);
            let bytes = row.len() * std::mem::size_of::<(u32, f32)>();
            if let Some(slot) = self.rows.get_mut(*p as usize).filter(|_| self.bytes + bytes <= self.budget) {
                *slot = Some(row.clone());
                self.bytes += bytes;
            }
            fresh.insert(*p, row);
        }
        patches
            .iter()
            .map(|p| match self.rows.get(*p as usize).and_then(|r| r.clone()) {
                Some(row) => row,
                None => fresh.get(p).cloned().unwrap_or_default(),
            })
            .collect()
    }
}

/// A clock that leaves out the time spent in checkpoints.
struct SolveClock {
    start: Instant,
    excluded: Duration,
}

impl SolveClock {
    fn new() -> Self {
        Self { start: Instant::now(), excluded: Duration::ZERO }
    }
    fn elapsed(&self) -> Duration {
        self.start.elapsed().saturating_sub(self.excluded)
    }
    fn exclude<T>(&mut self, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let out = f();
        self.excluded += t.elapsed();
        out
    }
}

/// Whether to stop: iterations or time spent, or Ctrl-C
/// ([`crate::interrupt`]: the solution so far is kept).
fn out_of_budget(stop: &StopCriteria, clock: &SolveClock, iterations: u64) -> bool {
    stop.max_iterations.is_some_and(|m| iterations >= m)
        || stop.time_budget.is_some_and(|b| clock.elapsed() >= b)
        || crate::interrupt::requested()
}

/// Progressive refinement. `checkpoint` is called after 1, 2, 4, … shots
/// and at the end with the state (its time is not counted). Rows are taken
/// from and kept in `cache` when given (the same solve: see [`RowCache`]).
#[allow(clippy::too_many_arguments)]
pub fn progressive(
    mesh: &RadiosityMesh,
    ff: &FormFactors,
    state: &mut RadiosityState,
    stop: &StopCriteria,
    batch: usize,
    history: &mut Vec<ProgressPoint>,
    checkpoint: &mut dyn FnMut(&RadiosityState),
    mut cache: Option<&mut RowCache>,
) {
    let mut clock = SolveClock::new();
    let mut next_checkpoint = 1u64;
    let batch = batch.max(1);
    let record = |state: &RadiosityState, clock: &SolveClock, history: &mut Vec<ProgressPoint>| {
        history.push(ProgressPoint {
            shots: state.shots,
            seconds: state.seconds + clock.elapsed().as_secs_f64(),
            unshot_fraction: state.unshot_fraction(mesh),
        });
    };
    let base_seconds = state.seconds;
    record(state, &clock, history);
    loop {
        if state.unshot_fraction(mesh) <= stop.tolerance || out_of_budget(stop, &clock, state.shots) {
            break;
        }
        let mut chosen = pick(mesh, &state.unshot, batch);
        if let Some(m) = stop.max_iterations {
            chosen.truncate((m - state.shots) as usize);
        }
        if chosen.is_empty() {
            break;
        }
        let computed: Vec<SharedRow> = match cache.as_deref_mut() {
            Some(cache) => cache.rows(ff, &chosen),
            None => rows(ff, &chosen).into_iter().map(std::sync::Arc::new).collect(),
        };
        let deltas: Vec<Rgb> = chosen.iter().map(|&p| std::mem::take(&mut state.unshot[p as usize])).collect();
        let mut unshot = std::mem::take(&mut state.unshot);
        for ((&p, delta), row) in chosen.iter().zip(deltas).zip(&computed) {
            state.shoot(mesh, p, delta, row, &mut unshot);
        }
        state.unshot = unshot;
        state.seconds = base_seconds + clock.elapsed().as_secs_f64();
        record(state, &clock, history);
        if state.shots >= next_checkpoint {
            next_checkpoint = (next_checkpoint * 2).max(state.shots + 1);
            clock.exclude(|| checkpoint(state));
        }
    }
    state.seconds = base_seconds + clock.elapsed().as_secs_f64();
    clock.exclude(|| checkpoint(state));
}

/// Jacobi by generations: at most `sweeps` generations (None: until the
/// tolerance or budget). Returns the number of sweeps done.
pub fn jacobi(
    mesh: &RadiosityMesh,
    ff: &FormFactors,
    state: &mut RadiosityState,
    stop: &StopCriteria,
    sweeps: Option<u64>,
    batch: usize,
    history: &mut Vec<ProgressPoint>,
) -> u64 {
    let clock = SolveClock::new();
    let base_seconds = state.seconds;
    let batch = batch.max(1);
    let mut done = 0;
    loop {
        if sweeps.is_some_and(|k| done >= k)
            || state.unshot_fraction(mesh) <= stop.tolerance
            || out_of_budget(stop, &clock, done)
        {
            break;
        }
        let shooters: Vec<u32> = (0..mesh.patches.len() as u32)
            .filter(|&p| state.unshot[p as usize].element_sum() * mesh.patches[p as usize].area > 0.0)
            .collect();
        if shooters.is_empty() {
            break;
        }
        let current = std::mem::replace(&mut state.unshot, vec![Rgb::ZERO; mesh.patches.len()]);
        let mut next = std::mem::take(&mut state.unshot);
        let mut reached = 0;
        for chunk in shooters.chunks(batch * 4) {
            if crate::interrupt::requested() {
                break;
            }
            let computed = rows(ff, chunk);
            for (&p, row) in chunk.iter().zip(&computed) {
                state.shoot(mesh, p, current[p as usize], row, &mut next);
            }
            reached += chunk.len();
        }
        // Interrupted within the sweep: the patches not reached keep their
        // unshot radiosity (the solution so far conserves energy).
        for &p in &shooters[reached..] {
            next[p as usize] += current[p as usize];
        }
        state.unshot = next;
        done += 1;
        state.sweeps += 1;
        state.seconds = base_seconds + clock.elapsed().as_secs_f64();
        history.push(ProgressPoint {
            shots: state.shots,
            seconds: state.seconds,
            unshot_fraction: state.unshot_fraction(mesh),
        });
    }
    done
}

/// The matrix F_{e→p} by element (gathering rows), assembled from the
/// patch rows F_{p→e} by reciprocity.
pub struct GatherMatrix {
    /// Per element: (patch, F_{e→p}).
    pub rows: Vec<Vec<(u32, f32)>>,
}

impl GatherMatrix {
    /// Computes every patch row (in parallel) and transposes.
    /// None when interrupted ([`crate::interrupt`]).
    pub fn assemble(mesh: &RadiosityMesh, ff: &FormFactors) -> Result<Option<Self>> {
        let all: Vec<u32> = (0..mesh.patches.len() as u32).collect();
        let mut rows = vec![Vec::new(); mesh.elements.len()];
        let mut entries = 0usize;
        for chunk in all.chunks(256) {
            if crate::interrupt::requested() {
                return Ok(None);
            }
            for (&p, row) in chunk.iter().zip(self::rows(ff, chunk)) {
                entries += row.len();
                if entries > MAX_MATRIX_ENTRIES {
                    return Err(Diagnostic::new(format!(
                        "radiosity: the form factor matrix exceeds {MAX_MATRIX_ENTRIES} entries; use solver = progressive or jacobi"
                    )));
                }
                let area = mesh.patches[p as usize].area;
                for (e, f) in row {
                    rows[e as usize].push((p, f * area / mesh.elements[e as usize].area));
                }
            }
        }
        Ok(Some(Self { rows }))
    }
}

/// Gauss–Seidel sweeps on the assembled matrix until the largest change of
/// a sweep (in power, relative to the emitted power) is below the tolerance.
pub fn gauss_seidel(
    mesh: &RadiosityMesh,
    matrix: &GatherMatrix,
    state: &mut RadiosityState,
    source: &[Rgb],
    stop: &StopCriteria,
    history: &mut Vec<ProgressPoint>,
) {
    let clock = SolveClock::new();
    let base_seconds = state.seconds;
    // Patch radiosities from the element values.
    let mut patch_b: Vec<Rgb> = mesh
        .patches
        .iter()
        .map(|p| {
            let mut s = Rgb::ZERO;
            for e in p.elements.clone() {
                s += state.radiosity[e as usize] * mesh.elements[e as usize].area;
            }
            s / p.area
        })
        .collect();
    loop {
        if out_of_budget(stop, &clock, state.sweeps) {
            break;
        }
        let mut change = 0.0f64;
        for (e, row) in matrix.rows.iter().enumerate() {
            let element = &mesh.elements[e];
            let patch = &mesh.patches[element.patch as usize];
            let mut gathered = Rgb::ZERO;
            for &(p, f) in row {
                gathered += patch_b[p as usize] * f;
            }
            let new = source[e] + patch.reflectance * gathered;
            let delta = new - state.radiosity[e];
            change += (delta.abs().element_sum() * element.area) as f64;
            patch_b[element.patch as usize] += delta * (element.area / patch.area);
            state.radiosity[e] = new;
        }
        state.sweeps += 1;
        state.seconds = base_seconds + clock.elapsed().as_secs_f64();
        let fraction = if state.emitted_power > 0.0 { change / state.emitted_power } else { 0.0 };
        history.push(ProgressPoint { shots: state.shots, seconds: state.seconds, unshot_fraction: fraction });
        if fraction <= stop.tolerance {
            break;
        }
    }
    state.unshot.iter_mut().for_each(|u| *u = Rgb::ZERO);
}

/// Direct radiosity ρ_e·E_irr at every element centroid from the emitters
/// that are not area lights (`samples` light samples each, one for delta
/// lights), with shadow rays through `visibility` (the elements' BVH).
/// None when there are no such emitters.
pub fn direct_from_other_emitters(
    mesh: &RadiosityMesh,
    shapes: &[Shape],
    emitters: &[Emitter],
    visibility: &Accel,
    samples: u32,
) -> Option<Vec<Rgb>> {
    let others: Vec<&Emitter> = emitters.iter().filter(|e| !matches!(e, Emitter::Area(_))).collect();
    if others.is_empty() {
        return None;
    }
    let result = mesh
        .elements
        .par_iter()
        .enumerate()
        .map(|(index, element)| {
            let rho = mesh.patches[element.patch as usize].reflectance;
            let p = element.centroid;
            let n = element.normal;
            let si = SurfaceInteraction {
                t: 0.0,
                p,
                p_error: p.abs() * 1e-6,
                n,
                shading: Frame::from_normal(n),
                wi: n,
                shape: 0,
                triangle: 0,
                barycentric: Vec2::ZERO,
            };
            let offset = 1e-3 * element.area.sqrt();
            let mut irradiance = Rgb::ZERO;
            for (k, emitter) in others.iter().enumerate() {
                let count = if emitter.is_delta() { 1 } else { samples.max(1) };
                let g = (count as f32).sqrt().ceil() as u32;
                let mut rng = Pcg32::new(hash_combine(index as u64, k as u64), 0x6469_7265);
                let mut sum = Rgb::ZERO;
                for s in 0..count {
                    let u = Vec2::new(
                        ((s % g) as f32 + rng.next_f32()) / g as f32,
                        ((s / g) as f32 + rng.next_f32()) / g as f32,
                    )
                    .min(Vec2::splat(1.0 - f32::EPSILON));
                    if let Emitter::Constant(light) = emitter {
                        // Cosine-weighted directions: each unblocked one
                        // contributes E = π L exactly.
                        let d = si.shading.to_world(crate::sampling::warp::sample_cosine_hemisphere(u));
                        if !visibility.occluded(&Ray::new(p + n * offset, d)) {
                            sum += light.radiance * crate::math::PI;
                        }
                        continue;
                    }
                    let Some(ls) = emitter.sample(shapes, &si, u) else { continue };
                    let cos = n.dot(ls.wi);
                    if !(cos > 0.0) || !(ls.pdf > 0.0) {
                        continue;
                    }
                    let mut ray = Ray::new(p + n * offset, ls.wi);
                    ray.tmax = if ls.shadow_ray.tmax.is_finite() { ls.shadow_ray.tmax } else { f32::INFINITY };
                    if !visibility.occluded(&ray) {
                        sum += ls.radiance * (cos / ls.pdf);
                    }
                }
                irradiance += sum / count as f32;
            }
            rho * irradiance
        })
        .collect();
    Some(result)
}

/// The elements' BVH (for shadow rays of the direct-light pass).
pub fn element_accel(mesh: &RadiosityMesh) -> Accel {
    Accel::build(&[Shape { geometry: ShapeGeometry::Mesh(mesh.triangle_soup()), material: 0, emitter: None }])
}
