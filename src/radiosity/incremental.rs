//! Incremental progressive radiosity: the solution of the frame before,
//! updated for emitters that changed (a light that moved, dimmed or
//! changed color) on unchanged geometry and materials, rather than solved
//! from nothing.
//!
//! # The update
//! Progressive refinement ([`super::solver::progressive`]) keeps, per
//! element, the radiosity B gathered so far and, per patch, the unshot
//! radiosity ΔB not yet distributed. Starting from B = ΔB = E it shoots
//! the patch with the most unshot power, ΔB_p A_p, into every element e:
//!
//! B_e += ρ_e ΔB_p F_pe A_p / A_e,  ΔB_e += the same,  ΔB_p = 0.
//!
//! Every shot keeps the invariant
//!
//! B* = B − ΔB + (I − ρF)⁻¹ ΔB,
//!
//! where B* = (I − ρF)⁻¹ E is the exact solution (at the start B − ΔB = 0;
//! a shot moves ΔB_p out of ΔB and its first bounce ρFΔB_p into both B
//! and ΔB). The invariant is linear in E: when the emission changes by
//! ΔE = E_new − E_old (area emitters per patch, and the direct light of
//! point, spot and directional lights per element, which the solver treats
//! as emission), adding ΔE to both B and ΔB of the old state gives a state
//! whose invariant holds for E_new. Shooting it on ("the old light
//! negatively, the new one positively": ΔE is negative where the old light
//! shone and positive where the new one shines) converges to
//! (I − ρF)⁻¹ E_new. Patches are picked by |ΔB_p| A_p (the same order as
//! before where nothing is negative), and the update stops by the fresh
//! solve's rule: Σ |ΔB_p| A_p ≤ tolerance · (power emitted under E_new),
//! so its remaining error is bounded as a fresh solve's is.
//!
//! What is left unshot from the old solve (at most the tolerance) is kept,
//! not lost; the shots needed scale with the change |ΔE|, not with E: a
//! light that moves a little costs a few shots where a fresh solve costs
//! hundreds.
//!
//! The form-factor rows the updates compute are kept
//! ([`solver::RowCache`]) for the next updates, which shoot mostly the same
//! patches: on an unchanged mesh a row is the same, so later frames pay for
//! the shots' arithmetic, not for their hemicubes.
//!
//! The form factors, the meshing and the reflectances must be those of the
//! old solve: [`update`] refuses (`None`: solve afresh) when the new mesh
//! has other geometry or reflectances, or the solver is not progressive
//! (Jacobi by generations for a bounce limit, Gauss–Seidel).

use std::sync::Arc;
use std::time::Instant;

use crate::accel::Accel;
use crate::bsdf::Material;
use crate::geometry::Shape;
use crate::light::Emitter;
use crate::math::Rgb;

use super::meshing::RadiosityMesh;
use super::solver::{self, RadiosityState, RowCache, SolverKind};
use super::{FormFactors, RadiositySettings, Solution, SolveStats};

/// A solve and what the next frame's update needs from it.
pub struct SolvedFrame {
    /// The solution.
    pub solution: Arc<Solution>,
    /// The direct light of the non-area emitters per element (`None`
    /// without such emitters).
    pub direct: Option<Vec<Rgb>>,
    /// The element BVH the direct light is traced against.
    visibility: Option<Accel>,
    /// The form-factor rows of the updates so far (the mesh's geometry is
    /// the same from update to update).
    rows: Option<RowCache>,
}

impl SolvedFrame {
    /// A solve made elsewhere (a fresh [`super::solve`]) on `shapes` lit by
    /// `emitters`: its direct light is computed again (deterministically,
    /// as the solve did) when an update needs it.
    pub fn fresh(
        solution: Arc<Solution>,
        shapes: &[Shape],
        emitters: &[Emitter],
        settings: &RadiositySettings,
    ) -> Self {
        let (direct, visibility) = direct_light(&solution.mesh, shapes, emitters, settings, None);
        Self { solution, direct, visibility, rows: None }
    }
}

/// What [`update`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpdateKind {
    /// Nothing the solve reads changed: the old solution is the new one
    /// (bit for bit what a fresh solve gives).
    Reused,
    /// The emission changed: this many shots updated the old solution.
    Incremental {
        /// Shots of the update.
        shots: u64,
    },
}

/// The direct light of the non-area emitters per element, and the element
/// BVH (`visibility`, built unless given) it was traced against.
fn direct_light(
    mesh: &RadiosityMesh,
    shapes: &[Shape],
    emitters: &[Emitter],
    settings: &RadiositySettings,
    visibility: Option<Accel>,
) -> (Option<Vec<Rgb>>, Option<Accel>) {
    if emitters.iter().all(|e| matches!(e, Emitter::Area(_))) {
        return (None, visibility);
    }
    let accel = visibility.unwrap_or_else(|| solver::element_accel(mesh));
    let direct = solver::direct_from_other_emitters(mesh, shapes, emitters, &accel, settings.direct_samples);
    (direct, Some(accel))
}

fn bits(v: glam::Vec3) -> [u32; 3] {
    v.to_array().map(f32::to_bits)
}

/// Same vertices, elements and patches (areas, normals, reflectances), bit
/// for bit; emissions compared too when `emission`.
fn same_mesh(a: &RadiosityMesh, b: &RadiosityMesh, emission: bool) -> bool {
    let positions = a.positions.len() == b.positions.len()
        && a.positions.iter().zip(&b.positions).all(|(p, q)| bits(*p) == bits(*q));
    let elements = a.elements.len() == b.elements.len()
        && a.elements.iter().zip(&b.elements).all(|(x, y)| {
            x.vertices == y.vertices
                && x.patch == y.patch
                && x.area.to_bits() == y.area.to_bits()
                && bits(x.normal) == bits(y.normal)
        });
    let patches = a.patches.len() == b.patches.len()
        && a.patches.iter().zip(&b.patches).all(|(p, q)| {
            p.elements == q.elements
                && p.area.to_bits() == q.area.to_bits()
                && bits(p.reflectance) == bits(q.reflectance)
                && (!emission || bits(p.emission) == bits(q.emission))
        });
    positions && elements && patches && a.patch_size.to_bits() == b.patch_size.to_bits()
}

/// The solution for `emitters` on `shapes` with `materials`, from the
/// frame before (solved with the same `settings` on the same shapes and
/// materials; the caller checks the shapes, this checks the mesh):
/// reused when nothing it reads changed, else updated incrementally (see
/// the module documentation). `None`: solve afresh (the mesh changed, or
/// the solver is not progressive).
pub fn update(
    previous: SolvedFrame,
    shapes: &[Shape],
    materials: &[Material],
    emitters: &[Emitter],
    settings: &RadiositySettings,
    bounce_limit: Option<u64>,
) -> Option<(SolvedFrame, UpdateKind)> {
    let _solving = crate::interrupt::enter(crate::interrupt::Phase::Solving);
    if settings.solver != SolverKind::Progressive || bounce_limit.is_some() || previous.solution.stats.interrupted {
        return None;
    }
    let start = Instant::now();
    let old = &previous.solution.mesh;
    let mesh = RadiosityMesh::build(shapes, materials, emitters, settings.resolution, settings.subdivision);
    if !same_mesh(old, &mesh, false) {
        return None;
    }
    let meshing = start.elapsed();
    let setup_start = Instant::now();
    let (direct, visibility) = direct_light(&mesh, shapes, emitters, settings, previous.visibility);
    let same_direct = match (&direct, &previous.direct) {
        (None, None) => true,
        (Some(d), Some(e)) => d.iter().zip(e).all(|(x, y)| bits(*x) == bits(*y)),
        _ => false,
    };
    if same_direct && same_mesh(old, &mesh, true) {
        let kept = SolvedFrame { solution: previous.solution, direct, visibility, rows: previous.rows };
        return Some((kept, UpdateKind::Reused));
    }
    let mut state = RadiosityState::initial(&mesh);
    // B and ΔB of the old solve, plus ΔE.
    state.radiosity.clone_from(&previous.solution.radiosity);
    state.unshot.clone_from(&previous.solution.unshot);
    for (p, (new, before)) in mesh.patches.iter().zip(&old.patches).enumerate() {
        let change = new.emission - before.emission;
        if change != Rgb::ZERO {
            state.unshot[p] += change;
            for e in new.elements.clone() {
                state.radiosity[e as usize] += change;
            }
        }
    }
    if let Some(d) = &direct {
        let zero = vec![Rgb::ZERO; d.len()];
        let before = previous.direct.as_deref().unwrap_or(&zero);
        let change: Vec<Rgb> = d.iter().zip(before).map(|(n, o)| *n - *o).collect();
        let emitted = state.emitted_power;
        state.add_direct(&mesh, &change);
        // The denominator is the power emitted under E_new (add_direct
        // added the change's).
        state.emitted_power =
            emitted + d.iter().zip(&mesh.elements).map(|(x, el)| (x.element_sum() * el.area) as f64).sum::<f64>();
    } else if let Some(before) = &previous.direct {
        let change: Vec<Rgb> = before.iter().map(|o| -*o).collect();
        let emitted = state.emitted_power;
        state.add_direct(&mesh, &change);
        state.emitted_power = emitted;
    }
    let setup = setup_start.elapsed();
    let ff = FormFactors::new(&mesh, settings.form_factors);
    let mut history = Vec::new();
    let mut rows = previous.rows.unwrap_or_else(|| RowCache::new(&mesh));
    let (stop, batch) = (&settings.stop, settings.batch);
    solver::progressive(&mesh, &ff, &mut state, stop, batch, &mut history, &mut |_| {}, Some(&mut rows));
    let stats = SolveStats {
        patches: mesh.patches.len(),
        elements: mesh.elements.len(),
        vertices: mesh.positions.len(),
        patch_size: mesh.patch_size,
        shots: state.shots,
        sweeps: 0,
        unshot_fraction: state.unshot_fraction(&mesh),
        meshing,
        setup,
        solve: std::time::Duration::from_secs_f64(state.seconds),
        total: start.elapsed(),
        history,
        interrupted: crate::interrupt::take(),
    };
    let shots = state.shots;
    let solution = Arc::new(Solution::from_state(Arc::new(mesh), &state, settings.ambient, stats));
    Some((SolvedFrame { solution, direct, visibility, rows: Some(rows) }, UpdateKind::Incremental { shots }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::Integrator;

    /// A Cornell-like closed box of 6 walls lit by a point light at x.
    fn scene(x: f64) -> String {
        let wall = |m: &str| {
            format!(
                r#"<shape type="rectangle"><transform name="to_world"><matrix value="{m}"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.5"/></bsdf></shape>"#
            )
        };
        let walls: String = [
            "1 0 0 0  0 0 1 -1  0 -1 0 0  0 0 0 1",
            "1 0 0 0  0 0 -1 1  0 1 0 0  0 0 0 1",
            "1 0 0 0  0 1 0 0  0 0 1 -1  0 0 0 1",
            "-1 0 0 0  0 1 0 0  0 0 -1 1  0 0 0 1",
            "0 0 -1 1  0 1 0 0  1 0 0 0  0 0 0 1",
            "0 0 1 -1  0 1 0 0  -1 0 0 0  0 0 0 1",
        ]
        .iter()
        .map(|m| wall(m))
        .collect();
        format!(
            r#"<scene version="3.0.0"><integrator type="radiosity"><integer name="patch_count" value="150"/>
            <float name="tolerance" value="0.001"/></integrator>
            <sensor type="perspective"><transform name="to_world"><lookat origin="0,0,0.5" target="0,0,0" up="0,1,0"/></transform>
            <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
            <emitter type="point"><point name="position" x="{x}" y="0.3" z="0"/><rgb name="intensity" value="1, 1, 1"/></emitter>
            {walls}</scene>"#
        )
    }

    fn solved(x: f64) -> (crate::loader::LoadedScene, Arc<Solution>) {
        let loaded = crate::loader::load_str(&scene(x), std::path::Path::new("box.xml"), &[]).unwrap();
        let Integrator::Radiosity(r) = &loaded.integrator else { panic!("not radiosity") };
        let solution = r.solution().clone();
        (loaded, solution)
    }

    /// The light moves from x = −0.5 to 0.3: the update of the old solution
    /// matches the fresh solve of the new scene to the tolerance (the total
    /// power and every element within a few tolerances of the emitted
    /// power's scale) in fewer shots. Deterministic (no random numbers but
    /// the fixed-seed direct light).
    #[test]
    fn incremental_update_matches_a_fresh_solve_in_fewer_shots() {
        let (old_scene, old) = solved(-0.5);
        let (new_scene, fresh) = solved(0.3);
        let Integrator::Radiosity(r) = &new_scene.integrator else { panic!("not radiosity") };
        let settings = r.settings.settings;
        let s = &old_scene.scene;
        let previous = SolvedFrame::fresh(old.clone(), &s.shapes, &s.emitters, &settings);
        let s = &new_scene.scene;
        let (updated, kind) =
            update(previous, &s.shapes, &s.materials, &s.emitters, &settings, r.settings.bounce_limit()).unwrap();
        let UpdateKind::Incremental { shots } = kind else { panic!("{kind:?}") };
        let updated = updated.solution;
        eprintln!("fresh solve: {} shots; incremental update: {shots} shots", fresh.stats.shots);
        assert!(shots < fresh.stats.shots, "{shots} ≥ {}", fresh.stats.shots);
        assert!(updated.stats.unshot_fraction <= settings.stop.tolerance);
        // Both stop with at most `tolerance` of the emitted power unshot,
        // so their total powers agree to the tolerance (measured: 6e-8
        // relative), and each element to 2 tolerances of the largest
        // radiosity (measured: 5.6e-4 of it, against 2e-3 allowed).
        let (p, q) = (updated.power().element_sum() as f64, fresh.power().element_sum() as f64);
        eprintln!("power: updated {p}, fresh {q}");
        assert!((p - q).abs() <= settings.stop.tolerance * q, "{p} vs {q}");
        let scale = fresh.radiosity.iter().map(|b| b.max_element()).fold(0.0f32, f32::max);
        let worst = updated
            .radiosity
            .iter()
            .zip(&fresh.radiosity)
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0f32, f32::max);
        eprintln!("largest element difference {worst} of {scale}");
        assert!(worst <= 2.0 * settings.stop.tolerance as f32 * scale, "largest element difference {worst} of {scale}");
    }

    /// Unchanged inputs reuse the solution as it is.
    #[test]
    fn unchanged_inputs_reuse_the_solution() {
        let (loaded, old) = solved(0.1);
        let Integrator::Radiosity(r) = &loaded.integrator else { panic!("not radiosity") };
        let s = &loaded.scene;
        let previous = SolvedFrame::fresh(old.clone(), &s.shapes, &s.emitters, &r.settings.settings);
        let (kept, kind) = update(previous, &s.shapes, &s.materials, &s.emitters, &r.settings.settings, None).unwrap();
        assert_eq!(kind, UpdateKind::Reused);
        assert!(Arc::ptr_eq(&kept.solution, &old));
    }
}
