//! Analytic cone (pbrt-v3's `cone`, issue 19): x² + y² = (r/h)²(z − h)²,
//! 0 ≤ z ≤ h, φ ≤ φ_max, apex at (0, 0, h). It is the segment
//! (r, 0, 0) → (0, 0, h) swept about z, so its intersection, normal, uv,
//! dp/du, dp/dv and area sampling are the [`hyperboloid`](super::hyperboloid)'s
//! of that segment, and coincide with pbrt-v3's: u = φ/φ_max with
//! φ = atan2(y, x) in [0, 2π), v = z/h, dp/du = φ_max(−y, x, 0),
//! dp/dv = (−x/(1 − v), −y/(1 − v), h), normal dp/du × dp/dv normalized
//! (outward, away from the axis), area φ_max r√(r² + h²)/2. Sampling: the
//! exact marginal of v, ∝ 1 − v (the swept segment's formula with m = 0),
//! φ = φ_max u₂; the pdf is exactly 1/area.
//!
//! | Parameter      | Type      | Default  | Meaning                                      |
//! |----------------|-----------|----------|----------------------------------------------|
//! | `radius`       | float     | 1        | radius of the base circle at z = 0 (> 0)     |
//! | `height`       | float     | 1        | height h of the apex (≠ 0)                   |
//! | `phimax`       | float     | 360      | sweep angle in degrees, clamped to [0, 360]  |
//! | `flip_normals` | boolean   | false    | normals reversed                             |
//! | `to_world`     | transform | identity | object → world; a similarity                 |

use glam::{DMat4, DVec3};

use crate::diagnostic::Result;
use crate::properties::Props;

use super::hyperboloid::place;
use super::revolved::SurfaceOfRevolution;

/// pbrt-v3's cone (a [`super::Profile::Hyperboloid`] once placed).
pub struct Cone;

impl Cone {
    /// The `cone` shape: reads `radius`, `height` and `phimax` and places them
    /// by `to_world` (render space, read by the loader with `flip_normals`).
    pub fn from_props(props: &Props, to_world: DMat4, flip_normals: bool) -> Result<SurfaceOfRevolution> {
        let radius = props.float("radius", 1.0)?;
        let height = props.float("height", 1.0)?;
        let phimax = props.float("phimax", 360.0)?;
        if !(radius > 0.0) {
            return Err(props.error(format!("'radius' must be positive, got {radius}")));
        }
        if !(height.abs() > 0.0) {
            return Err(props.error(format!("'height' must be nonzero, got {height}")));
        }
        let segment = (DVec3::new(radius, 0.0, 0.0), DVec3::new(0.0, 0.0, height), phimax);
        place(props, segment, to_world, flip_normals, "cone")
    }
}
