//! The valid values of the radiosity settings, and the memory a solve with
//! them needs: one validation for the `<integrator type="radiosity">`
//! parameters ([`crate::integrator::RadiosityIntegrator::from_props`]) and
//! the `radiosity` command's flags
//! ([`crate::render::radiosity_session::RadiositySession::new`]), each
//! message naming the parameter or flag it is about.
//!
//! | setting               | valid values                | why |
//! |-----------------------|-----------------------------|-----|
//! | `patch_size`          | > 0, finite (as f32)        | a length |
//! | `patch_count`         | 1 … 50 000 000              | at least one patch |
//! | `subdivision`         | 1 … 64                      | m² elements per patch |
//! | `hemicube_resolution` | 2 … 8192 (rounded down to even) | a hemicube has a centre line |
//! | `rays`                | 1 … 65 536                  | 0 rays would see no occluder: a solution without shadows, too bright |
//! | `tolerance`           | ≥ 0 (not NaN)               | a fraction of the emitted power |
//!
//! Within those ranges the memory is estimated before meshing
//! ([`check_memory`]): patches and elements from the base triangles
//! ([`RadiosityMesh::planned_size`]), the hemicube buffers of every worker
//! thread, and the Gauss–Seidel matrix (up to patches × elements form
//! factors), against [`crate::io::limits`]'s budget.

use crate::bsdf::Material;
use crate::geometry::Shape;
use crate::io::limits::check_memory as check_budget;
use crate::light::Emitter;

use super::solver::MAX_MATRIX_ENTRIES;
use super::{FormFactorMethod, RadiosityMesh, RadiositySettings, SolverKind};

/// An integer setting's name and inclusive range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IntegerRange {
    /// The XML parameter's name (the flag is `--` with `-` for `_`).
    pub name: &'static str,
    /// Smallest valid value.
    pub min: i64,
    /// Largest valid value.
    pub max: i64,
}

/// `patch_count`.
pub const PATCH_COUNT: IntegerRange = IntegerRange { name: "patch_count", min: 1, max: 50_000_000 };
/// `subdivision`.
pub const SUBDIVISION: IntegerRange = IntegerRange { name: "subdivision", min: 1, max: 64 };
/// `hemicube_resolution`.
pub const HEMICUBE_RESOLUTION: IntegerRange = IntegerRange { name: "hemicube_resolution", min: 2, max: 8192 };
/// `rays`.
pub const RAYS: IntegerRange = IntegerRange { name: "rays", min: 1, max: 1 << 16 };

impl IntegerRange {
    /// `value` if in range, else "must be in [min, max], got value".
    pub fn check(&self, value: i64) -> Result<i64, String> {
        match (self.min..=self.max).contains(&value) {
            true => Ok(value),
            false => Err(format!("must be in [{}, {}], got {value}", self.min, self.max)),
        }
    }
}

/// The flag of the setting `name`: `patch_size` → `--patch-size`.
pub fn flag(name: &str) -> String {
    format!("--{}", name.replace('_', "-"))
}

/// `patch_size`: a positive, finite length (as f32).
pub fn check_patch_size(value: f64) -> Result<f32, String> {
    match value as f32 {
        v if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("must be a positive, finite length, got {value}")),
    }
}

/// `tolerance`: a fraction ≥ 0 (NaN refused).
pub fn check_tolerance(value: f64) -> Result<f64, String> {
    match value >= 0.0 {
        true => Ok(value),
        false => Err(format!("must be ≥ 0, got {value}")),
    }
}

/// Bytes per element a solve and its display hold: the element (44), its
/// cell index (4), its share of the welded vertices and welding table (about
/// 64), radiosity in the state and solution (24), the display's triangle and
/// BVH node (about 100), and slack for the transient cell list (20).
const ELEMENT_BYTES: u64 = 256;
/// Bytes per patch: the patch (64), its unshot power (12), slack.
///
/// Measured (peak resident memory of `radiosity` on
/// scenes/cornell-box-radiosity.xml, 2 threads, one shot and a flat render):
/// 202 394 patches peak at 71 MB (estimate 73 MB), with `--subdivision 3`
/// (1.8 M elements) at 238 MB (estimate 505 MB): the estimate is not below
/// what a solve holds.
const PATCH_BYTES: u64 = 96;
/// Bytes per hemicube cell of a worker's buffers (depth and item, 4 each).
const HEMICUBE_CELL_BYTES: u64 = 8;

/// Refuses settings whose solve would not fit in the memory budget (or the
/// Gauss–Seidel matrix limit), before meshing. `name` turns a setting's XML
/// name into how the user gave it (`'patch_size'`, or `--patch-size`);
/// `workers` is the number of threads that each hold form-factor buffers.
pub fn check_memory(
    shapes: &[Shape],
    materials: &[Material],
    emitters: &[Emitter],
    settings: &RadiositySettings,
    workers: usize,
    name: &dyn Fn(&'static str) -> String,
) -> Result<(), String> {
    let size = RadiosityMesh::planned_size(shapes, materials, emitters, settings.resolution, settings.subdivision);
    let resolution = match settings.resolution {
        super::Resolution::PatchSize(s) => format!("{} {s}", name("patch_size")),
        super::Resolution::PatchCount(n) => format!("{} {n}", name("patch_count")),
    };
    let meshing = match settings.subdivision {
        1 => format!("{resolution} ({} patches)", size.patches),
        m => format!(
            "{resolution} with {} {m} ({} patches, {} elements)",
            name("subdivision"),
            size.patches,
            size.elements
        ),
    };
    let workers = workers.max(1) as u64;
    // Every worker's accumulator has one value per element.
    let per_element = ELEMENT_BYTES + 4 * workers;
    let mesh_bytes = size.elements.saturating_mul(per_element).saturating_add(size.patches.saturating_mul(PATCH_BYTES));
    check_budget(&meshing, mesh_bytes)?;
    if let FormFactorMethod::Hemicube { resolution } = settings.form_factors {
        let cells = 3 * (resolution as u64).pow(2);
        let bytes = cells * HEMICUBE_CELL_BYTES * workers;
        check_budget(&format!("{} {resolution} ({workers} threads' hemicubes)", name("hemicube_resolution")), bytes)?;
        check_budget(&format!("{meshing} with its hemicubes"), mesh_bytes.saturating_add(bytes))?;
    }
    if settings.solver == SolverKind::GaussSeidel && settings.max_depth.is_none() {
        let entries = size.patches.saturating_mul(size.elements);
        if entries > MAX_MATRIX_ENTRIES as u64 {
            return Err(format!(
                "{} gauss_seidel: {meshing} makes a matrix of up to {entries} form factors, more than the \
                 {MAX_MATRIX_ENTRIES} it assembles; use the progressive or jacobi solver, or fewer patches",
                name("solver")
            ));
        }
        let bytes = entries.saturating_mul(8).saturating_add(mesh_bytes);
        check_budget(&format!("{} gauss_seidel's matrix ({meshing})", name("solver")), bytes)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_values_are_checked_with_their_range_in_the_message() {
        assert_eq!(RAYS.check(1), Ok(1));
        assert_eq!(RAYS.check(0), Err("must be in [1, 65536], got 0".to_string()));
        assert_eq!(PATCH_COUNT.check(50_000_001), Err("must be in [1, 50000000], got 50000001".to_string()));
        assert!(SUBDIVISION.check(64).is_ok() && SUBDIVISION.check(65).is_err());
        assert!(HEMICUBE_RESOLUTION.check(2).is_ok() && HEMICUBE_RESOLUTION.check(1).is_err());
        assert_eq!(flag(HEMICUBE_RESOLUTION.name), "--hemicube-resolution");
        assert_eq!(check_patch_size(0.25), Ok(0.25));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-300] {
            assert!(check_patch_size(bad).is_err(), "{bad}");
        }
        assert_eq!(check_tolerance(0.0), Ok(0.0));
        assert!(check_tolerance(f64::NAN).is_err() && check_tolerance(-1e-9).is_err());
    }

    #[test]
    fn every_default_is_valid() {
        let d = RadiositySettings::default();
        assert!(SUBDIVISION.check(d.subdivision as i64).is_ok());
        assert!(PATCH_COUNT.check(super::super::DEFAULT_PATCH_COUNT as i64).is_ok());
        assert!(HEMICUBE_RESOLUTION.check(super::super::DEFAULT_HEMICUBE_RESOLUTION as i64).is_ok());
        assert!(RAYS.check(super::super::DEFAULT_RAYS as i64).is_ok());
        assert!(check_tolerance(d.stop.tolerance).is_ok());
    }
}
