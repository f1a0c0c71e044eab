//! What the mesh readers ([`super::ply`], [`super::obj`]) return, and the
//! helpers they share to name a file, line and column in their errors.
//!
//! In messages, element and face numbers count from 0; lines and columns
//! from 1 (0 = unknown, and the location shows only what is known).

use std::path::Path;

use glam::{Vec2, Vec3};

use crate::diagnostic::{Diagnostic, Location, Result};

/// An indexed triangle mesh in the file's own coordinates (no transform applied).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshData {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Per-vertex normals, as in the file (not normalized here); `None` when
    /// the file has none (or, for OBJ, when some vertices lack one).
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates; `None` when the file has none.
    pub uvs: Option<Vec<Vec2>>,
    /// Triangles as indices into `positions` (polygons fan-triangulated).
    pub triangles: Vec<[u32; 3]>,
}

/// A mesh attribute as Mitsuba names and stores it (`vertex_NAME`: values
/// per vertex; `face_NAME`: per face, here per triangle, a polygon's values
/// repeated for each triangle of its fan): `channels` values per row.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshAttribute {
    /// `vertex_…` or `face_…`.
    pub name: String,
    /// Values per vertex or triangle.
    pub channels: usize,
    /// Row-major values, `channels` per row.
    pub values: Vec<f32>,
}

impl MeshAttribute {
    /// True for a per-vertex attribute (`vertex_…`), false for a per-face one.
    pub fn per_vertex(&self) -> bool {
        self.name.starts_with("vertex_")
    }
}

fn location(path: &Path, line: usize, column: usize) -> Location {
    Location {
        file: path.to_path_buf(),
        line: u32::try_from(line).unwrap_or(u32::MAX),
        column: u32::try_from(column).unwrap_or(u32::MAX),
    }
}

/// An error about the file as a whole (displayed as `file: message`).
pub(super) fn at_file(path: &Path, message: impl Into<String>) -> Diagnostic {
    Diagnostic::at(location(path, 0, 0), message)
}

/// An error at a 1-based line and column (0 = unknown).
pub(super) fn at_line(path: &Path, line: usize, column: usize, message: impl Into<String>) -> Diagnostic {
    Diagnostic::at(location(path, line, column), message)
}

/// The bytes of a mesh file (a regular file, within the memory budget:
/// [`super::limits::read_input`]).
pub(super) fn read_mesh_file(path: &Path) -> Result<Vec<u8>> {
    super::limits::read_input(path, None).map_err(|e| at_file(path, format!("cannot open mesh file: {e}")))
}

/// 1-based column of `part` within `line`, 0 if it is not a subslice of it.
pub(super) fn column_of(line: &[u8], part: &[u8]) -> usize {
    let (start, at) = (line.as_ptr() as usize, part.as_ptr() as usize);
    if at >= start && at - start <= line.len() {
        at - start + 1
    } else {
        0
    }
}

/// Asserts that loading failed, the message names the file and contains
/// every one of `parts`; returns the full message.
#[cfg(test)]
#[track_caller]
pub(crate) fn assert_err(result: Result<MeshData>, file: &str, parts: &[&str]) -> String {
    let message = match result {
        Ok(mesh) => panic!("expected an error, got a mesh with {} triangles", mesh.triangles.len()),
        Err(e) => e.to_string(),
    };
    assert!(message.contains(file), "'{message}' does not name {file}");
    for part in parts {
        assert!(message.contains(part), "'{message}' does not contain '{part}'");
    }
    message
}

/// The total area of the mesh's triangles.
#[cfg(test)]
pub(crate) fn area(mesh: &MeshData) -> f32 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            0.5 * (b - a).cross(c - a).length()
        })
        .sum()
}

/// A shared test mesh: `../shared/meshes` beside the crate (penumbra's
/// layout), else `/work/shared/meshes`; `None` (with a note) if neither.
#[cfg(test)]
pub(crate) fn shared_mesh(name: &str) -> Option<std::path::PathBuf> {
    shared_file(&format!("meshes/{name}"))
}

/// A shared test file, `relative` to `../shared` beside the crate, else to
/// `/work/shared`; `None` (with a note) if neither has it.
#[cfg(test)]
pub(crate) fn shared_file(relative: &str) -> Option<std::path::PathBuf> {
    let beside = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared").join(relative);
    let path = if beside.exists() { beside } else { Path::new("/work/shared").join(relative) };
    if path.is_file() {
        Some(path)
    } else {
        println!("note: skipping, {} is not available", path.display());
        None
    }
}

/// Runs `load` on every prefix of each input and on 3000 copies of each
/// with 1 to 4 random bytes changed (a fixed xorshift sequence): a test
/// that no input makes a reader panic.
#[cfg(test)]
pub(crate) fn fuzz(inputs: &[Vec<u8>], load: impl Fn(&[u8])) {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut random = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let specials = [b'0', b'9', b'-', b'\n', b' ', b'/', 0, 0xFF, 0x7F, b'e'];
    for input in inputs {
        for len in 0..input.len() {
            load(&input[..len]);
        }
        for _ in 0..3000 {
            let mut bytes = input.clone();
            for _ in 0..1 + random() % 4 {
                let at = (random() % bytes.len() as u64) as usize;
                let r = random();
                bytes[at] =
                    if r % 2 == 0 { specials[(r / 2 % specials.len() as u64) as usize] } else { (r >> 8) as u8 };
            }
            load(&bytes);
        }
    }
}
