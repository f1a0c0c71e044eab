//! Export of a solution as a PLY mesh with per-vertex colors, viewable in
//! any mesh viewer (MeshLab, Blender, ...).
//!
//! Binary little-endian PLY 1.0. Per vertex: `x y z` (float, world space:
//! the solution's render-space positions plus the loader's offset), `red
//! green blue` (uchar: the displayed radiance L = B/π, sRGB-encoded and
//! clipped to [0, 1] as in the PNG previews), and the linear values
//! `radiosity_r radiosity_g radiosity_b` (float, B in W/m², ambient term
//! included). Per face: `vertex_indices` (uchar count, int indices), the
//! elements. Vertex values are the area-weighted means of the elements
//! around each welded vertex (what the Gouraud display interpolates).

use std::io::Write;
use std::path::Path;

use crate::diagnostic::Result;
use crate::film::srgb_encode;
use crate::io::atomic::write_file;
use crate::io::ply::{ElementDef, PlyWriter, PropertyDef, PropertyKind, Scalar};
use crate::math::INV_PI;

use super::Solution;

/// The PLY file's bytes; `offset` is added to every position (render →
/// world space).
pub fn ply_bytes(solution: &Solution, offset: glam::DVec3) -> Vec<u8> {
    let mesh = &solution.mesh;
    let scalar = |name: &str, s: Scalar| PropertyDef { name: name.into(), kind: PropertyKind::Scalar(s) };
    let vertex_properties = [
        ("x", Scalar::F32),
        ("y", Scalar::F32),
        ("z", Scalar::F32),
        ("red", Scalar::U8),
        ("green", Scalar::U8),
        ("blue", Scalar::U8),
        ("radiosity_r", Scalar::F32),
        ("radiosity_g", Scalar::F32),
        ("radiosity_b", Scalar::F32),
    ];
    let elements = [
        ElementDef {
            name: "vertex".into(),
            count: mesh.positions.len(),
            properties: vertex_properties.iter().map(|&(name, s)| scalar(name, s)).collect(),
        },
        ElementDef {
            name: "face".into(),
            count: mesh.elements.len(),
            properties: vec![PropertyDef {
                name: "vertex_indices".into(),
                kind: PropertyKind::List { len: Scalar::U8, item: Scalar::I32 },
            }],
        },
    ];
    let comments = [
        format!("penumbra radiosity solution: {} patches, {} elements", mesh.patches.len(), mesh.elements.len()),
        "red/green/blue: sRGB of radiance L = B/pi; radiosity_*: B in W/m^2".to_string(),
    ];
    let mut out = PlyWriter::new(&comments, &elements);
    for (p, b) in mesh.positions.iter().zip(&solution.vertex_radiosity) {
        for c in (p.as_dvec3() + offset).as_vec3().to_array() {
            out.f32(c);
        }
        for c in (*b * INV_PI).to_array() {
            let v = if c.is_finite() { srgb_encode(c.clamp(0.0, 1.0)) } else { 0.0 };
            out.u8((v * 255.0 + 0.5) as u8);
        }
        for c in b.to_array() {
            out.f32(c);
        }
    }
    for e in &mesh.elements {
        out.u8(3);
        for v in e.vertices {
            out.i32(v as i32);
        }
    }
    out.into_bytes()
}

/// Writes the PLY file (atomically, see [`crate::io::atomic`]).
pub fn write_ply(path: &Path, solution: &Solution, offset: glam::DVec3) -> Result<()> {
    let bytes = ply_bytes(solution, offset);
    write_file(path, |w| w.write_all(&bytes))
}
