//! Triangle meshes from PLY and OBJ files, and Mitsuba 3's built-in `cube`
//! and `rectangle` meshes.
//!
//! Everything is returned in the file's own coordinates; the scene builder
//! applies `to_world`, decides what to do with non-finite positions, and
//! computes missing normals (see [`compute_vertex_normals`]).
//!
//! # Conventions, matched to Mitsuba 3 (`src/shapes/{ply,obj,cube,rectangle}.cpp`)
//!
//! * **PLY texture coordinates** are looked up under the same names and in the
//!   same order as Mitsuba's `ply.cpp`: `(u, v)`, then `(texture_u, texture_v)`,
//!   then `(s, t)`; `(texture_s, texture_t)` is also accepted, last (Mitsuba
//!   does not know it; pbrt-v4 writes it). The first pair that is fully present
//!   wins. PLY uvs are **not** flipped, as in Mitsuba.
//! * **PLY normals** are used only when all of `nx`, `ny`, `nz` are present,
//!   as in Mitsuba.
//! * **PLY faces** use the list `vertex_index`, else `vertex_indices`
//!   (Mitsuba's order). Unlike Mitsuba, which only takes triangles, polygons are
//!   fan-triangulated `(0,1,2), (0,2,3), …` (the same fan as Mitsuba's OBJ
//!   loader).
//! * **OBJ texture coordinates are flipped**: `v ← 1 − v`, as Mitsuba's
//!   `obj.cpp` does with its default `flip_tex_coords = true` ("for consistence
//!   with the Mitsuba 1 behavior").
//! * Normals from files are stored as written (Mitsuba normalizes them after
//!   applying `to_world`; that is left to the scene builder).
//! * Integer-typed PLY vertex properties are converted to `f32` by value
//!   (Mitsuba would normalize integer fields to `[0, 1]`, meant for colours).
//!
//! # Robustness
//!
//! No input makes these functions panic. ply-rs 0.1.3 panics on header numbers
//! that overflow `u64` (`n.parse().unwrap()` in its grammar) and silently
//! merges elements or properties with duplicate names, so the PLY header is
//! first checked here line by line; ply-rs then parses it. The PLY body is
//! decoded here rather than by ply-rs: its element reader allocates a `String`
//! per property per element (and a `Vec` per list), its ASCII grammar rejects
//! `1E5`, `.5`, `nan` and `inf`, and its error positions are relative to the
//! element rather than the file. Element counts are checked against the number
//! of bytes in the file before anything is allocated. As in Mitsuba, data
//! left after the last element is an error (the header's counts are wrong).
//! In messages, element and face numbers count from 0; lines and columns
//! from 1.
//!
//! tobj 4.0.5 can overflow (a panic in debug builds) on huge relative
//! texture/normal indices, and never says on which line a problem is, so OBJ
//! text is checked here first: every `v`/`vt`/`vn` line must start with enough
//! numbers and every face index must exist. MTL files are never read (tobj's
//! MTL parser can panic on short `Kd` lines, and materials come from the scene).

use std::path::Path;

use glam::{Vec2, Vec3};
use ply_rs::parser::Parser;
use ply_rs::ply::{DefaultElement, Encoding, Header, PropertyType, ScalarType};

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

/// Loads a PLY file (ASCII, binary little endian or binary big endian).
///
/// Reads `x, y, z` (any numeric type), optional `nx, ny, nz`, optional
/// texture coordinates (see the module documentation for the accepted names)
/// and the `face` element's `vertex_index`/`vertex_indices` list. Other
/// properties and elements are ignored.
pub fn load_ply(path: &Path) -> Result<MeshData> {
    let bytes = read_file(path)?;
    load_ply_from_bytes(&bytes, path)
}

/// Loads a Wavefront OBJ file: all objects and groups become one mesh,
/// polygons are triangulated and uvs are flipped (`v ← 1 − v`) as in Mitsuba.
///
/// The file is read as UTF-8, invalid bytes being replaced (they can only
/// matter in names and comments).
pub fn load_obj(path: &Path) -> Result<MeshData> {
    let bytes = read_file(path)?;
    load_obj_from_str(&String::from_utf8_lossy(&bytes), path)
}

/// Parses PLY data held in memory; `path_for_messages` names it in errors.
pub fn load_ply_from_bytes(bytes: &[u8], path_for_messages: &Path) -> Result<MeshData> {
    let path = path_for_messages;
    let scan = scan_ply_header(bytes, path)?;
    let header = parse_ply_header(&bytes[..scan.header_len], &scan, path)?;
    let plan = plan_ply(&header, &scan, path)?;
    let body = &bytes[scan.header_len..];
    check_ply_counts(&plan, body.len(), header.encoding == Encoding::Ascii, path)?;
    if u32::try_from(plan.vertex_count).is_err() {
        return Err(at_file(
            path,
            format!("too many vertices ({}; at most 2^32 - 1 are supported)", plan.vertex_count),
        ));
    }

    let out = match header.encoding {
        Encoding::Ascii => {
            let text = std::str::from_utf8(body).map_err(|e| {
                let line = scan.header_lines + 1 + count_newlines(&body[..e.valid_up_to()]);
                at_line(path, line, 0, "invalid (non-UTF-8) byte in ASCII PLY data")
            })?;
            let mut source = AsciiSource::new(text, scan.header_lines);
            decode_ply(&mut source, &plan, body.len(), path)?
        }
        Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
            let mut source = BinarySource {
                data: body,
                pos: 0,
                big_endian: header.encoding == Encoding::BinaryBigEndian,
                base: scan.header_len,
            };
            decode_ply(&mut source, &plan, body.len(), path)?
        }
    };

    if out.triangles.is_empty() {
        return Err(at_file(path, "mesh has no faces"));
    }
    Ok(MeshData {
        positions: out.positions,
        normals: plan.has_normals.then_some(out.normals),
        uvs: plan.has_uvs.then_some(out.uvs),
        triangles: out.triangles,
    })
}

/// Parses OBJ text held in memory; `path_for_messages` names it in errors.
///
/// `mtllib` lines are ignored (materials come from the scene). When some
/// vertices have no normal, `normals` is `None` (so the caller recomputes all
/// of them); when some objects or groups have uvs and others do not, the
/// vertices of those without get `(0, 0)`. An object or group whose faces
/// only partly have uvs gets `(0, 0)` for all its vertices, since tobj does
/// not say which vertices lack them (`uvs` is `None` if no object or group
/// has uvs for all its vertices).
pub fn load_obj_from_str(text: &str, path_for_messages: &Path) -> Result<MeshData> {
    let path = path_for_messages;
    check_obj(text, path)?;

    let mut reader = text.as_bytes();
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &tobj::GPU_LOAD_OPTIONS, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| at_file(path, format!("invalid OBJ file: {e}")))?;

    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    let mut uvs: Vec<Vec2> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut all_normals = true;
    let mut any_uvs = false;

    for model in &models {
        let mesh = &model.mesh;
        let base = positions.len();
        let count = mesh.positions.len() / 3;
        positions.extend(mesh.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        if all_normals && mesh.normals.len() == 3 * count {
            normals.extend(mesh.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
        } else {
            all_normals = false;
        }
        if count > 0 && mesh.texcoords.len() == 2 * count {
            any_uvs = true;
            // Mitsuba's obj.cpp: `if (flip_tex_coords) uv.y() = 1.f - uv.y();`
            // with flip_tex_coords defaulting to true.
            uvs.extend(mesh.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], 1.0 - t[1])));
        } else {
            uvs.resize(positions.len(), Vec2::ZERO);
        }
        for tri in mesh.indices.chunks_exact(3) {
            let mut out = [0u32; 3];
            for (o, &i) in out.iter_mut().zip(tri) {
                let global = base + i as usize;
                if i as usize >= count {
                    return Err(at_file(path, format!("invalid OBJ file: vertex index {i} out of range")));
                }
                *o = u32::try_from(global).map_err(|_| at_file(path, "mesh has too many vertices (more than 2^32)"))?;
            }
            triangles.push(out);
        }
    }

    if triangles.is_empty() {
        return Err(at_file(path, "mesh has no faces"));
    }
    Ok(MeshData { positions, normals: all_normals.then_some(normals), uvs: any_uvs.then_some(uvs), triangles })
}

/// Mitsuba's `recompute_vertex_normals`: angle-weighted average of face
/// normals (Thürmer & Wüthrich 1998).
///
/// For each triangle with nonzero area, `n = normalize(cross(p1 − p0, p2 − p0))`
/// is added, weighted by the interior angle at each of its vertices; the sums
/// are then normalized. Vertices whose sum is zero get `(1, 0, 0)`; those a
/// triangle uses (only zero-area ones, then) are counted. Replaces any
/// existing normals and returns that count. Triangles with
/// out-of-range indices or non-finite positions are skipped.
pub fn compute_vertex_normals(mesh: &mut MeshData) -> usize {
    let mut sums = vec![Vec3::ZERO; mesh.positions.len()];
    for tri in &mesh.triangles {
        let [Some(&p0), Some(&p1), Some(&p2)] = tri.map(|i| mesh.positions.get(i as usize)) else {
            continue;
        };
        let side0 = p1 - p0;
        let side1 = p2 - p0;
        let normal = side0.cross(side1);
        let length_sqr = normal.length_squared();
        if !(length_sqr.is_finite() && length_sqr > 0.0) {
            continue;
        }
        let normal = normal / length_sqr.sqrt();
        // The same edge pairs as Mitsuba's mesh.cpp.
        let first = [side0, p2 - p1, p0 - p2];
        let second = [side1, p0 - p1, p1 - p2];
        for ((a, b), &vertex) in first.iter().zip(&second).zip(tri) {
            sums[vertex as usize] += normal * unit_angle(a.normalize(), b.normalize());
        }
    }
    let mut referenced = vec![false; mesh.positions.len()];
    for tri in &mesh.triangles {
        for &v in tri {
            if let Some(r) = referenced.get_mut(v as usize) {
                *r = true;
            }
        }
    }
    let mut invalid = 0;
    let normals = sums
        .into_iter()
        .zip(referenced)
        .map(|(n, used)| {
            let length = n.length();
            if length > 0.0 {
                n / length
            } else {
                // Vertices no face uses need no normal and are not counted.
                invalid += used as usize;
                Vec3::X
            }
        })
        .collect();
    mesh.normals = Some(normals);
    invalid
}

/// The angle between unit vectors `a` and `b`, computed like Mitsuba's
/// `unit_angle` (accurate for small and nearly opposite angles).
fn unit_angle(a: Vec3, b: Vec3) -> f32 {
    let half_angle_sin = |v: Vec3| (0.5 * v.length()).min(1.0).asin();
    if a.dot(b) < 0.0 {
        std::f32::consts::PI - 2.0 * half_angle_sin(a + b)
    } else {
        2.0 * half_angle_sin(b - a)
    }
}

/// Mitsuba 3's `cube` shape mesh: `[-1, 1]^3`, 24 vertices (4 per face, each
/// with the face normal and uvs), 12 triangles, outward normals, with exactly
/// the vertex, uv and triangle layout of Mitsuba 3's `src/shapes/cube.cpp`.
///
/// Faces in order: −y, +y, +x, +z, −x, −z; each face's uvs are
/// `(0,1), (1,1), (1,0), (0,0)` and its triangles `(a, a+1, a+2), (a+3, a, a+2)`.
pub fn cube() -> MeshData {
    const POSITIONS: [[f32; 3]; 24] = [
        [1.0, -1.0, -1.0],
        [1.0, -1.0, 1.0],
        [-1.0, -1.0, 1.0],
        [-1.0, -1.0, -1.0],
        [1.0, 1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, 1.0, 1.0],
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [1.0, 1.0, -1.0],
        [1.0, 1.0, 1.0],
        [1.0, -1.0, 1.0],
        [1.0, -1.0, 1.0],
        [1.0, 1.0, 1.0],
        [-1.0, 1.0, 1.0],
        [-1.0, -1.0, 1.0],
        [-1.0, -1.0, 1.0],
        [-1.0, 1.0, 1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, -1.0],
        [1.0, 1.0, -1.0],
        [1.0, -1.0, -1.0],
        [-1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
    ];
    const FACE_NORMALS: [[f32; 3]; 6] =
        [[0.0, -1.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
    const FACE_UVS: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];

    let positions = POSITIONS.iter().map(|&p| Vec3::from(p)).collect();
    let normals = (0..24).map(|i| Vec3::from(FACE_NORMALS[i / 4])).collect();
    let uvs = (0..24).map(|i| Vec2::from(FACE_UVS[i % 4])).collect();
    let triangles = (0..6u32)
        .flat_map(|f| {
            let a = 4 * f;
            [[a, a + 1, a + 2], [a + 3, a, a + 2]]
        })
        .collect();
    MeshData { positions, normals: Some(normals), uvs: Some(uvs), triangles }
}

/// Mitsuba's `rectangle` as 2 triangles: `[-1, 1]^2` in `z = 0`, normal `+z`,
/// `uv = ((x + 1) / 2, (y + 1) / 2)` as in Mitsuba's `rectangle.cpp`
/// (`si.uv = (fmadd(local.x, .5, .5), fmadd(local.y, .5, .5))`).
pub fn rectangle() -> MeshData {
    let corners = [Vec2::new(-1.0, -1.0), Vec2::new(1.0, -1.0), Vec2::new(1.0, 1.0), Vec2::new(-1.0, 1.0)];
    MeshData {
        positions: corners.iter().map(|c| c.extend(0.0)).collect(),
        normals: Some(vec![Vec3::Z; 4]),
        uvs: Some(corners.iter().map(|&c| (c + Vec2::ONE) * 0.5).collect()),
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    }
}

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

fn location(path: &Path, line: usize, column: usize) -> Location {
    Location {
        file: path.to_path_buf(),
        line: u32::try_from(line).unwrap_or(u32::MAX),
        column: u32::try_from(column).unwrap_or(u32::MAX),
    }
}

/// An error about the file as a whole (displayed as `file: message`).
fn at_file(path: &Path, message: impl Into<String>) -> Diagnostic {
    Diagnostic::at(location(path, 0, 0), message)
}

/// An error at a 1-based line and column (0 = unknown).
fn at_line(path: &Path, line: usize, column: usize, message: impl Into<String>) -> Diagnostic {
    Diagnostic::at(location(path, line, column), message)
}

fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| at_file(path, format!("cannot open mesh file: {e}")))
}

fn count_newlines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

/// 1-based column of `part` within `line`, 0 if it is not a subslice of it.
fn column_of(line: &str, part: &str) -> usize {
    column_of_bytes(line.as_bytes(), part.as_bytes())
}

// ---------------------------------------------------------------------------
// PLY header
// ---------------------------------------------------------------------------

/// What the line-by-line check of the PLY header found.
struct HeaderScan {
    /// Bytes up to and including the `end_header` line.
    header_len: usize,
    /// Number of lines in the header, `end_header` included.
    header_lines: usize,
    /// Line number and property count of each `element` line, in order.
    elements: Vec<(usize, usize)>,
}

/// Checks the PLY header before ply-rs sees it: magic number, termination,
/// numbers that would overflow ply-rs's `u64` parsing (it panics), duplicate
/// element or property names (ply-rs silently merges them) and the version.
fn scan_ply_header(bytes: &[u8], path: &Path) -> Result<HeaderScan> {
    if bytes.is_empty() {
        return Err(at_file(path, "empty file (expected a PLY header)"));
    }
    let mut pos = 0;
    let mut line_no = 0;
    let mut element_names: Vec<&[u8]> = Vec::new();
    let mut property_names: Vec<&[u8]> = Vec::new();
    let mut elements = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(at_line(path, line_no, 0, "truncated PLY header: no 'end_header' line"));
        }
        let end = bytes[pos..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |i| pos + i);
        let next = (end + 1).min(bytes.len());
        let raw = &bytes[pos..end];
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        line_no += 1;
        pos = next;

        if line_no == 1 {
            if line.trim_ascii() != b"ply" {
                return Err(at_line(path, 1, 1, "not a PLY file (the first line is not 'ply')"));
            }
            continue;
        }
        if line.starts_with(b"end_header") {
            break;
        }
        let is_element = line.starts_with(b"element");
        let is_format = line.starts_with(b"format");
        if is_element || is_format {
            if let Some(number) = oversized_number(line) {
                return Err(at_line(
                    path,
                    line_no,
                    column_of_bytes(line, number),
                    format!("number too large in PLY header: {}", String::from_utf8_lossy(number)),
                ));
            }
        }
        let tokens: Vec<&[u8]> = line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty()).collect();
        match tokens.first().copied() {
            Some(b"format") if is_format && tokens.len() >= 3 && tokens[2] != b"1.0" => {
                return Err(at_line(
                    path,
                    line_no,
                    column_of_bytes(line, tokens[2]),
                    format!("unsupported PLY version '{}' (only 1.0 is supported)", String::from_utf8_lossy(tokens[2])),
                ));
            }
            Some(b"element") => {
                let name = tokens.get(1).copied().unwrap_or_default();
                if element_names.contains(&name) {
                    return Err(at_line(
                        path,
                        line_no,
                        column_of_bytes(line, name),
                        format!("duplicate PLY element '{}'", String::from_utf8_lossy(name)),
                    ));
                }
                element_names.push(name);
                property_names.clear();
                elements.push((line_no, 0));
            }
            Some(b"property") => {
                let name = tokens.last().copied().unwrap_or_default();
                if property_names.contains(&name) {
                    return Err(at_line(
                        path,
                        line_no,
                        column_of_bytes(line, name),
                        format!("duplicate PLY property '{}'", String::from_utf8_lossy(name)),
                    ));
                }
                property_names.push(name);
                if let Some(last) = elements.last_mut() {
                    last.1 += 1;
                }
            }
            _ => {}
        }
    }
    Ok(HeaderScan { header_len: pos, header_lines: line_no, elements })
}

/// The first run of decimal digits in `line` whose value exceeds `u64::MAX`.
fn oversized_number(line: &[u8]) -> Option<&[u8]> {
    let mut i = 0;
    while i < line.len() {
        if line[i].is_ascii_digit() {
            let start = i;
            while i < line.len() && line[i].is_ascii_digit() {
                i += 1;
            }
            let run = &line[start..i];
            let fits = std::str::from_utf8(run).ok().and_then(|s| s.parse::<u64>().ok()).is_some();
            if !fits {
                return Some(run);
            }
        } else {
            i += 1;
        }
    }
    None
}

/// 1-based column of `part` within `line`, 0 if it is not a subslice of it.
fn column_of_bytes(line: &[u8], part: &[u8]) -> usize {
    let (start, at) = (line.as_ptr() as usize, part.as_ptr() as usize);
    if at >= start && at - start <= line.len() {
        at - start + 1
    } else {
        0
    }
}

/// Parses the (already checked) header with ply-rs.
fn parse_ply_header(header_bytes: &[u8], scan: &HeaderScan, path: &Path) -> Result<Header> {
    // ply-rs reads lines as UTF-8; a stray Latin-1 byte in a comment should not
    // make the file unreadable.
    let text = String::from_utf8_lossy(header_bytes);
    let parser = Parser::<DefaultElement>::new();
    let header = parser.read_header(&mut text.as_bytes()).map_err(|e| {
        let message = e.to_string();
        // ply-rs says "Line N: <what>\n\tString: '<line>'\n\tError: <peg error>".
        let (line, rest) = match message.strip_prefix("Line ") {
            Some(rest) => {
                let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
                let line = rest[..digits].parse().unwrap_or(0);
                let rest = rest[digits..].trim_start_matches(':');
                (line, rest)
            }
            None => (0, message.as_str()),
        };
        let column = rest
            .find("column: ")
            .map(|i| &rest[i + 8..])
            .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
            .and_then(|s| s.parse().ok())
            .unwrap_or(0);
        let flat = rest.split_whitespace().collect::<Vec<_>>().join(" ");
        at_line(path, line, column, format!("invalid PLY header: {flat}"))
    })?;
    // Defence in depth: ply-rs keeps elements and properties in maps, so a
    // name clash the scan missed would silently shift the data.
    let consistent = header.elements.len() == scan.elements.len()
        && header.elements.values().zip(&scan.elements).all(|(def, &(_, props))| def.properties.len() == props);
    if !consistent {
        return Err(at_file(path, "invalid PLY header: element or property names are not unique"));
    }
    Ok(header)
}

// ---------------------------------------------------------------------------
// PLY decoding plan
// ---------------------------------------------------------------------------

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_ply(t: &ScalarType) -> Self {
        match t {
            ScalarType::Char => Scalar::I8,
            ScalarType::UChar => Scalar::U8,
            ScalarType::Short => Scalar::I16,
            ScalarType::UShort => Scalar::U16,
            ScalarType::Int => Scalar::I32,
            ScalarType::UInt => Scalar::U32,
            ScalarType::Float => Scalar::F32,
            ScalarType::Double => Scalar::F64,
        }
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    fn name(self) -> &'static str {
        match self {
            Scalar::I8 => "char",
            Scalar::U8 => "uchar",
            Scalar::I16 => "short",
            Scalar::U16 => "ushort",
            Scalar::I32 => "int",
            Scalar::U32 => "uint",
            Scalar::F32 => "float",
            Scalar::F64 => "double",
        }
    }

    /// Whether an integer value is representable in this (integer) type.
    fn holds(self, v: i64) -> bool {
        let (lo, hi) = match self {
            Scalar::I8 => (i8::MIN.into(), i8::MAX.into()),
            Scalar::U8 => (0, u8::MAX.into()),
            Scalar::I16 => (i16::MIN.into(), i16::MAX.into()),
            Scalar::U16 => (0, u16::MAX.into()),
            Scalar::I32 => (i32::MIN.into(), i32::MAX.into()),
            Scalar::U32 => (0, u32::MAX.into()),
            Scalar::F32 | Scalar::F64 => (i64::MIN, i64::MAX),
        };
        (lo..=hi).contains(&v)
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Scalar(Scalar),
    List { len: Scalar, item: Scalar },
}

/// Where a decoded property goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    Skip,
    /// Index into the per-vertex value array: x y z nx ny nz u v.
    Value(usize),
    Indices,
}

struct PropPlan {
    name: String,
    kind: Kind,
    slot: Slot,
}

struct ElementPlan {
    name: String,
    count: usize,
    is_vertex: bool,
    props: Vec<PropPlan>,
    /// Header line of the `element` declaration.
    line: usize,
}

struct Plan {
    elements: Vec<ElementPlan>,
    vertex_count: usize,
    face_count: usize,
    has_normals: bool,
    has_uvs: bool,
}

/// Texture coordinate property names, in the order they are looked for.
const UV_NAMES: [(&str, &str); 4] = [("u", "v"), ("texture_u", "texture_v"), ("s", "t"), ("texture_s", "texture_t")];

fn plan_ply(header: &Header, scan: &HeaderScan, path: &Path) -> Result<Plan> {
    let mut elements = Vec::with_capacity(header.elements.len());
    for ((name, def), &(line, _)) in header.elements.iter().zip(&scan.elements) {
        let mut props = Vec::with_capacity(def.properties.len());
        for (prop_name, prop) in &def.properties {
            let kind = match &prop.data_type {
                PropertyType::Scalar(s) => Kind::Scalar(Scalar::from_ply(s)),
                PropertyType::List(len, item) => {
                    let len = Scalar::from_ply(len);
                    if len.is_float() {
                        return Err(at_line(
                            path,
                            line,
                            0,
                            format!(
                                "PLY list property '{prop_name}' of element '{name}' has a \
                                 non-integer length type '{}'",
                                len.name()
                            ),
                        ));
                    }
                    Kind::List { len, item: Scalar::from_ply(item) }
                }
            };
            props.push(PropPlan { name: prop_name.clone(), kind, slot: Slot::Skip });
        }
        elements.push(ElementPlan { name: name.clone(), count: def.count, is_vertex: name == "vertex", props, line });
    }

    let find = |props: &[PropPlan], name: &str| props.iter().position(|p| p.name == name);
    let is_scalar = |p: &PropPlan| matches!(p.kind, Kind::Scalar(_));

    // Vertices.
    let vertex =
        elements.iter_mut().find(|e| e.is_vertex).ok_or_else(|| at_file(path, "PLY file has no 'vertex' element"))?;
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        let i = find(&vertex.props, axis).ok_or_else(|| {
            at_line(path, vertex.line, 0, format!("the PLY 'vertex' element has no '{axis}' property"))
        })?;
        if !is_scalar(&vertex.props[i]) {
            return Err(at_line(
                path,
                vertex.line,
                0,
                format!("the PLY 'vertex' property '{axis}' is a list, not a number"),
            ));
        }
        vertex.props[i].slot = Slot::Value(k);
    }
    let mut has_normals = false;
    if let [Some(a), Some(b), Some(c)] = ["nx", "ny", "nz"].map(|n| find(&vertex.props, n)) {
        if [a, b, c].iter().all(|&i| is_scalar(&vertex.props[i])) {
            for (k, i) in [a, b, c].into_iter().enumerate() {
                vertex.props[i].slot = Slot::Value(3 + k);
            }
            has_normals = true;
        }
    }
    let mut has_uvs = false;
    for (u, v) in UV_NAMES {
        if let (Some(a), Some(b)) = (find(&vertex.props, u), find(&vertex.props, v)) {
            if is_scalar(&vertex.props[a]) && is_scalar(&vertex.props[b]) {
                vertex.props[a].slot = Slot::Value(6);
                vertex.props[b].slot = Slot::Value(7);
                has_uvs = true;
                break;
            }
        }
    }
    let vertex_count = vertex.count;

    // Faces.
    let face = elements
        .iter_mut()
        .find(|e| e.name == "face")
        .ok_or_else(|| at_file(path, "mesh has no faces (the PLY file has no 'face' element)"))?;
    let i = find(&face.props, "vertex_index").or_else(|| find(&face.props, "vertex_indices")).ok_or_else(|| {
        at_line(path, face.line, 0, "the PLY 'face' element has no 'vertex_indices' or 'vertex_index' list property")
    })?;
    match face.props[i].kind {
        Kind::Scalar(_) => {
            return Err(at_line(
                path,
                face.line,
                0,
                format!("the PLY 'face' property '{}' must be a list", face.props[i].name),
            ));
        }
        Kind::List { item, .. } if item.is_float() => {
            return Err(at_line(
                path,
                face.line,
                0,
                format!(
                    "the PLY 'face' property '{}' holds '{}' values; vertex indices must be \
                     integers",
                    face.props[i].name,
                    item.name()
                ),
            ));
        }
        Kind::List { .. } => face.props[i].slot = Slot::Indices,
    }
    if face.count == 0 {
        return Err(at_line(path, face.line, 0, "mesh has no faces (the PLY 'face' element has count 0)"));
    }
    let face_count = face.count;

    Ok(Plan { elements, vertex_count, face_count, has_normals, has_uvs })
}

/// Refuses element counts that the file is too short to hold, before any
/// allocation: each binary element needs at least its scalars and list
/// lengths; each ASCII value at least one character and a separator.
fn check_ply_counts(plan: &Plan, body_len: usize, ascii: bool, path: &Path) -> Result<()> {
    let mut needed: u128 = 0;
    for el in &plan.elements {
        let per_element: u128 = if ascii {
            2 * el.props.len() as u128
        } else {
            el.props
                .iter()
                .map(|p| match p.kind {
                    Kind::Scalar(s) => s.size() as u128,
                    Kind::List { len, .. } => len.size() as u128,
                })
                .sum()
        };
        needed += per_element * el.count as u128;
        // The last ASCII value needs no separator after it.
        let available = body_len as u128 + u128::from(ascii);
        if needed > available {
            return Err(at_line(
                path,
                el.line,
                0,
                format!(
                    "the PLY header declares {} '{}' elements, which need at least {} bytes, \
                     but only {} bytes follow the header (truncated file or corrupt header)",
                    el.count, el.name, needed, body_len
                ),
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// PLY body
// ---------------------------------------------------------------------------

/// Why a value could not be read.
enum ReadError {
    /// The data ends (binary) or there are no more lines (ASCII).
    Eof,
    /// An ASCII line has fewer values than the header declares.
    MissingValue,
    /// An ASCII value does not parse as its declared type.
    Invalid(String, Scalar),
    /// An ASCII line has more values than the header declares.
    ExtraValues,
    /// Data remains after the last element.
    Trailing,
}

/// A stream of PLY values: ASCII text or binary data.
trait Source {
    /// Starts the next element (ASCII: moves to the next non-blank line).
    fn start_element(&mut self) -> std::result::Result<(), ReadError>;
    /// Ends an element (ASCII: the line must have no values left).
    fn end_element(&mut self) -> std::result::Result<(), ReadError>;
    /// Reads a value of type `s` as `f64`.
    fn number(&mut self, s: Scalar) -> std::result::Result<f64, ReadError>;
    /// Reads a value of integer type `s`.
    fn integer(&mut self, s: Scalar) -> std::result::Result<i64, ReadError>;
    /// Checks that nothing but whitespace (ASCII) or nothing (binary) remains.
    fn finish(&mut self) -> std::result::Result<(), ReadError>;
    /// An error at the current position.
    fn fail(&self, path: &Path, message: String) -> Diagnostic;
}

struct BinarySource<'a> {
    data: &'a [u8],
    pos: usize,
    big_endian: bool,
    /// File offset of `data[0]`, for messages.
    base: usize,
}

impl BinarySource<'_> {
    #[inline]
    fn take<const N: usize>(&mut self) -> std::result::Result<[u8; N], ReadError> {
        let end = self.pos.checked_add(N).ok_or(ReadError::Eof)?;
        let bytes = self.data.get(self.pos..end).ok_or(ReadError::Eof)?;
        self.pos = end;
        bytes.try_into().map_err(|_| ReadError::Eof)
    }
}

macro_rules! read_binary {
    ($self:ident, $t:ty) => {{
        let bytes = $self.take::<{ std::mem::size_of::<$t>() }>()?;
        if $self.big_endian {
            <$t>::from_be_bytes(bytes)
        } else {
            <$t>::from_le_bytes(bytes)
        }
    }};
}

impl Source for BinarySource<'_> {
    fn start_element(&mut self) -> std::result::Result<(), ReadError> {
        Ok(())
    }

    fn end_element(&mut self) -> std::result::Result<(), ReadError> {
        Ok(())
    }

    #[inline]
    fn number(&mut self, s: Scalar) -> std::result::Result<f64, ReadError> {
        Ok(match s {
            Scalar::F32 => f64::from(read_binary!(self, f32)),
            Scalar::F64 => read_binary!(self, f64),
            _ => self.integer(s)? as f64,
        })
    }

    #[inline]
    fn integer(&mut self, s: Scalar) -> std::result::Result<i64, ReadError> {
        Ok(match s {
            Scalar::I8 => read_binary!(self, i8).into(),
            Scalar::U8 => read_binary!(self, u8).into(),
            Scalar::I16 => read_binary!(self, i16).into(),
            Scalar::U16 => read_binary!(self, u16).into(),
            Scalar::I32 => read_binary!(self, i32).into(),
            Scalar::U32 => read_binary!(self, u32).into(),
            Scalar::F32 | Scalar::F64 => return Err(ReadError::Invalid("<floating-point>".into(), s)),
        })
    }

    fn finish(&mut self) -> std::result::Result<(), ReadError> {
        if self.pos < self.data.len() {
            Err(ReadError::Trailing)
        } else {
            Ok(())
        }
    }

    fn fail(&self, path: &Path, message: String) -> Diagnostic {
        at_file(path, format!("{message} (at byte offset {})", self.base + self.pos))
    }
}

struct AsciiSource<'a> {
    lines: std::str::Lines<'a>,
    line: &'a str,
    line_no: usize,
    tokens: std::str::SplitAsciiWhitespace<'a>,
    column: usize,
}

impl<'a> AsciiSource<'a> {
    fn new(text: &'a str, header_lines: usize) -> Self {
        AsciiSource {
            lines: text.lines(),
            line: "",
            line_no: header_lines,
            tokens: "".split_ascii_whitespace(),
            column: 0,
        }
    }

    fn token(&mut self) -> std::result::Result<&'a str, ReadError> {
        match self.tokens.next() {
            Some(token) => {
                self.column = column_of(self.line, token);
                Ok(token)
            }
            None => {
                self.column = self.line.len() + 1;
                Err(ReadError::MissingValue)
            }
        }
    }
}

impl Source for AsciiSource<'_> {
    fn start_element(&mut self) -> std::result::Result<(), ReadError> {
        loop {
            let line = self.lines.next().ok_or(ReadError::Eof)?;
            self.line_no += 1;
            if !line.trim_ascii().is_empty() {
                self.line = line;
                self.tokens = line.split_ascii_whitespace();
                self.column = 1;
                return Ok(());
            }
        }
    }

    fn end_element(&mut self) -> std::result::Result<(), ReadError> {
        match self.tokens.next() {
            Some(token) => {
                self.column = column_of(self.line, token);
                Err(ReadError::ExtraValues)
            }
            None => Ok(()),
        }
    }

    fn number(&mut self, s: Scalar) -> std::result::Result<f64, ReadError> {
        let token = self.token()?;
        let value = match s {
            Scalar::F32 => token.parse::<f32>().ok().map(f64::from),
            Scalar::F64 => token.parse::<f64>().ok(),
            _ => return self.integer_token(token, s).map(|v| v as f64),
        };
        value.ok_or_else(|| ReadError::Invalid(token.to_owned(), s))
    }

    fn integer(&mut self, s: Scalar) -> std::result::Result<i64, ReadError> {
        let token = self.token()?;
        self.integer_token(token, s)
    }

    fn finish(&mut self) -> std::result::Result<(), ReadError> {
        for line in self.lines.by_ref() {
            self.line_no += 1;
            if let Some(token) = line.split_ascii_whitespace().next() {
                self.line = line;
                self.column = column_of(line, token);
                return Err(ReadError::Trailing);
            }
        }
        Ok(())
    }

    fn fail(&self, path: &Path, message: String) -> Diagnostic {
        at_line(path, self.line_no, self.column, message)
    }
}

impl AsciiSource<'_> {
    fn integer_token(&self, token: &str, s: Scalar) -> std::result::Result<i64, ReadError> {
        token
            .parse::<i64>()
            .ok()
            .filter(|&v| !s.is_float() && s.holds(v))
            .ok_or_else(|| ReadError::Invalid(token.to_owned(), s))
    }
}

/// Decoded PLY data.
struct Decoded {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    triangles: Vec<[u32; 3]>,
}

fn describe(error: ReadError, el: &ElementPlan, index: usize, prop: &str) -> String {
    let what = format!("'{}' element {index} (of {})", el.name, el.count);
    match error {
        ReadError::Eof if prop.is_empty() => format!(
            "unexpected end of file: the header declares {} '{}' elements, but the data ends \
             after {index}",
            el.count, el.name
        ),
        ReadError::Eof => format!("unexpected end of file (truncated data) while reading property '{prop}' of {what}"),
        ReadError::MissingValue => {
            format!("{what}: the line ends before property '{prop}' (too few values)")
        }
        ReadError::Invalid(token, s) => format!("{what}: invalid {} value '{token}' for property '{prop}'", s.name()),
        ReadError::ExtraValues => {
            format!("{what}: the line has more values than the header declares")
        }
        ReadError::Trailing => "unexpected data after the last element".to_owned(),
    }
}

fn decode_ply<S: Source>(src: &mut S, plan: &Plan, body_len: usize, path: &Path) -> Result<Decoded> {
    let mut out = Decoded {
        positions: Vec::with_capacity(plan.vertex_count),
        normals: Vec::with_capacity(if plan.has_normals { plan.vertex_count } else { 0 }),
        uvs: Vec::with_capacity(if plan.has_uvs { plan.vertex_count } else { 0 }),
        // A triangle takes at least 4 bytes of data (a length and 3 indices),
        // however few bytes the header's face record needs.
        triangles: Vec::with_capacity(plan.face_count.min(body_len / 4)),
    };
    for el in &plan.elements {
        if el.props.is_empty() {
            continue;
        }
        for index in 0..el.count {
            src.start_element().map_err(|e| src.fail(path, describe(e, el, index, "")))?;
            let mut values = [0.0f64; 8];
            for prop in &el.props {
                let fail = |src: &S, e| src.fail(path, describe(e, el, index, &prop.name));
                match prop.kind {
                    Kind::Scalar(s) => {
                        let v = src.number(s).map_err(|e| fail(src, e))?;
                        if let Slot::Value(k) = prop.slot {
                            values[k] = v;
                        }
                    }
                    Kind::List { len, item } => {
                        let n = src.integer(len).map_err(|e| fail(src, e))?;
                        if n < 0 {
                            return Err(src.fail(
                                path,
                                format!(
                                    "'{}' element {index}: negative list length {n} for \
                                     property '{}'",
                                    el.name, prop.name
                                ),
                            ));
                        }
                        if prop.slot == Slot::Indices {
                            if n < 3 {
                                return Err(
                                    src.fail(path, format!("face {index} has {n} vertices (at least 3 are required)"))
                                );
                            }
                            let read = |src: &mut S| -> Result<u32> {
                                let i = src.integer(item).map_err(|e| fail(src, e))?;
                                match u32::try_from(i) {
                                    Ok(v) if (v as usize) < plan.vertex_count => Ok(v),
                                    _ => Err(src.fail(
                                        path,
                                        format!(
                                            "face {index}: vertex index {i} is out of range \
                                             (the mesh has {} vertices)",
                                            plan.vertex_count
                                        ),
                                    )),
                                }
                            };
                            let first = read(src)?;
                            let mut prev = read(src)?;
                            for _ in 2..n {
                                let next = read(src)?;
                                out.triangles.push([first, prev, next]);
                                prev = next;
                            }
                        } else {
                            for _ in 0..n {
                                src.number(item).map_err(|e| fail(src, e))?;
                            }
                        }
                    }
                }
            }
            src.end_element().map_err(|e| src.fail(path, describe(e, el, index, "")))?;
            if el.is_vertex {
                let f = values.map(|v| v as f32);
                out.positions.push(Vec3::new(f[0], f[1], f[2]));
                if plan.has_normals {
                    out.normals.push(Vec3::new(f[3], f[4], f[5]));
                }
                if plan.has_uvs {
                    out.uvs.push(Vec2::new(f[6], f[7]));
                }
            }
        }
    }
    src.finish().map_err(|_| {
        src.fail(
            path,
            "unexpected data after the last element (the header's element counts do not match \
             the data)"
                .to_owned(),
        )
    })?;
    Ok(out)
}

// ---------------------------------------------------------------------------
// OBJ
// ---------------------------------------------------------------------------

/// Checks OBJ text before tobj sees it, so that errors have a line and
/// column, and so that no index can make tobj overflow: `v`, `vt` and `vn`
/// lines must start with 3, 2 and 3 numbers, and every index of every face
/// must exist (positive indices count from the start of the file, negative
/// ones back from the line).
fn check_obj(text: &str, path: &Path) -> Result<()> {
    let mut totals = [0usize; 3];
    for line in text.lines() {
        match line.split_whitespace().next() {
            Some("v") => totals[0] += 1,
            Some("vt") => totals[1] += 1,
            Some("vn") => totals[2] += 1,
            _ => {}
        }
    }

    let mut seen = [0usize; 3];
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let mut words = line.split_whitespace();
        let Some(first) = words.next() else {
            continue;
        };
        let (kind, numbers) = match first {
            "v" => (0, 3),
            "vt" => (1, 2),
            "vn" => (2, 3),
            "f" => {
                for word in words {
                    check_obj_face_vertex(word, line, line_no, &totals, &seen, path)?;
                }
                continue;
            }
            _ => continue,
        };
        let mut found = 0;
        for word in words.by_ref().take(numbers) {
            if word.parse::<f32>().is_err() {
                return Err(at_line(
                    path,
                    line_no,
                    column_of(line, word),
                    format!("invalid number '{word}' in OBJ '{first}' line"),
                ));
            }
            found += 1;
        }
        if found < numbers {
            return Err(at_line(
                path,
                line_no,
                line.len() + 1,
                format!("OBJ '{first}' line has {found} numbers, expected {numbers}"),
            ));
        }
        seen[kind] += 1;
    }
    Ok(())
}

fn check_obj_face_vertex(
    word: &str,
    line: &str,
    line_no: usize,
    totals: &[usize; 3],
    seen: &[usize; 3],
    path: &Path,
) -> Result<()> {
    const KINDS: [(&str, &str); 3] =
        [("vertex", "vertices"), ("texture coordinate", "texture coordinates"), ("normal", "normals")];
    let err = |part: &str, message: String| Err(at_line(path, line_no, column_of(line, part), message));
    if word.split('/').count() > 3 {
        return err(word, format!("invalid OBJ face vertex '{word}' (expected v, v/vt, v//vn or v/vt/vn)"));
    }
    for (k, part) in word.split('/').enumerate() {
        if part.is_empty() {
            if k == 0 {
                return err(word, format!("OBJ face vertex '{word}' has no vertex index"));
            }
            continue;
        }
        let Ok(index) = part.parse::<isize>() else {
            return err(part, format!("invalid index '{part}' in OBJ face vertex '{word}'"));
        };
        let (kind, kinds) = KINDS[k];
        if index == 0 {
            return err(part, format!("invalid {kind} index 0 in OBJ face vertex '{word}' (indices start at 1)"));
        }
        if index > 0 && index.unsigned_abs() > totals[k] {
            return err(
                part,
                format!("OBJ face refers to {kind} {index}, but the file has only {} {kinds}", totals[k]),
            );
        }
        if index < 0 && index.unsigned_abs() > seen[k] {
            return err(
                part,
                format!(
                    "OBJ face refers to {kind} {index} (relative), but only {} {kinds} \
                     precede this line",
                    seen[k]
                ),
            );
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    // ---- helpers -------------------------------------------------------

    /// The shared test meshes: `../shared/meshes` beside the crate (penumbra's
    /// layout), else `/work/shared/meshes`; `None` (with a note) if neither.
    fn shared_mesh(name: &str) -> Option<PathBuf> {
        let beside = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/meshes");
        let dir = if beside.is_dir() { beside } else { PathBuf::from("/work/shared/meshes") };
        let path = dir.join(name);
        if path.is_file() {
            Some(path)
        } else {
            println!("note: skipping, {} is not available", path.display());
            None
        }
    }

    fn ply(text: &str) -> Result<MeshData> {
        load_ply_from_bytes(text.as_bytes(), Path::new("test.ply"))
    }

    fn obj(text: &str) -> Result<MeshData> {
        load_obj_from_str(text, Path::new("test.obj"))
    }

    /// Asserts that loading failed, the message names the file and contains
    /// every one of `parts`; returns the full message.
    #[track_caller]
    fn assert_err(result: Result<MeshData>, file: &str, parts: &[&str]) -> String {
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

    fn area(mesh: &MeshData) -> f32 {
        mesh.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Builds a binary PLY from a header body (the lines between `format` and
    /// `end_header`) and raw data.
    fn binary_ply(big_endian: bool, header: &str, data: &[u8]) -> Vec<u8> {
        let format = if big_endian { "binary_big_endian" } else { "binary_little_endian" };
        let mut bytes = format!("ply\nformat {format} 1.0\n{header}end_header\n").into_bytes();
        bytes.extend_from_slice(data);
        bytes
    }

    /// Little helper to write binary PLY data.
    struct Writer {
        big_endian: bool,
        bytes: Vec<u8>,
    }

    impl Writer {
        fn new(big_endian: bool) -> Self {
            Writer { big_endian, bytes: Vec::new() }
        }
        fn f32(&mut self, v: f32) -> &mut Self {
            let b = if self.big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
            self.bytes.extend_from_slice(&b);
            self
        }
        fn f64(&mut self, v: f64) -> &mut Self {
            let b = if self.big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
            self.bytes.extend_from_slice(&b);
            self
        }
        fn u8(&mut self, v: u8) -> &mut Self {
            self.bytes.push(v);
            self
        }
        fn u16(&mut self, v: u16) -> &mut Self {
            let b = if self.big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
            self.bytes.extend_from_slice(&b);
            self
        }
        fn i32(&mut self, v: i32) -> &mut Self {
            let b = if self.big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
            self.bytes.extend_from_slice(&b);
            self
        }
        fn u32(&mut self, v: u32) -> &mut Self {
            let b = if self.big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
            self.bytes.extend_from_slice(&b);
            self
        }
    }

    /// A unit square as a binary PLY (one quad, float x y z, uchar/int list).
    fn square_binary() -> Vec<u8> {
        let mut w = Writer::new(false);
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            w.f32(x).f32(y).f32(0.0);
        }
        w.u8(4).i32(0).i32(1).i32(2).i32(3);
        binary_ply(
            false,
            "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
             element face 1\nproperty list uchar int vertex_indices\n",
            &w.bytes,
        )
    }

    const SQUARE_ASCII: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n\
        property float y\nproperty float z\nelement face 1\nproperty list uchar int \
        vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";

    // ---- shared meshes --------------------------------------------------

    #[test]
    fn loads_bunny_binary() {
        let Some(path) = shared_mesh("bunny.ply") else {
            return;
        };
        let bytes = std::fs::read(&path).unwrap();
        let mut best = std::time::Duration::MAX;
        let mut mesh = MeshData::default();
        for _ in 0..5 {
            let start = std::time::Instant::now();
            mesh = load_ply_from_bytes(&bytes, &path).unwrap();
            best = best.min(start.elapsed());
        }
        let mut with_read = std::time::Duration::MAX;
        let mut from_file = MeshData::default();
        for _ in 0..5 {
            let start = std::time::Instant::now();
            from_file = load_ply(&path).unwrap();
            with_read = with_read.min(start.elapsed());
        }
        println!(
            "bunny.ply: best of 5 from memory {:.2} ms; load_ply incl. file read {:.2} ms",
            best.as_secs_f64() * 1e3,
            with_read.as_secs_f64() * 1e3
        );
        assert_eq!(mesh, from_file);
        assert_eq!(mesh.positions.len(), 35947);
        assert_eq!(mesh.triangles.len(), 69451);
        assert!(mesh.normals.is_none() && mesh.uvs.is_none());
        assert!(mesh.positions.iter().all(|p| p.is_finite() && p.abs().max_element() < 1.0));
        let a = area(&mesh);
        assert!(a > 0.0 && a.is_finite());
        // bunny.ply has 1113 vertices that no face uses; they are the invalid ones.
        let mut used = vec![false; mesh.positions.len()];
        mesh.triangles.iter().flatten().for_each(|&i| used[i as usize] = true);
        let unused = used.iter().filter(|&&u| !u).count();
        assert_eq!(unused, 1113);
        // Unreferenced vertices need no normal and are not reported.
        assert_eq!(compute_vertex_normals(&mut mesh), 0);
        let normals = mesh.normals.as_ref().unwrap();
        assert!(normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-5));
    }

    #[test]
    fn loads_teapot_and_sphere_ascii() {
        for (name, vertices, faces) in [("teapot.ply", 1177, 2256), ("sphere.ply", 422, 840)] {
            let Some(path) = shared_mesh(name) else {
                return;
            };
            let mesh = load_ply(&path).unwrap();
            assert_eq!(mesh.positions.len(), vertices, "{name}");
            assert!(mesh.triangles.len() >= faces, "{name}");
            assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < vertices));
            assert!(area(&mesh) > 0.0);
        }
    }

    #[test]
    fn loads_veach_obj() {
        let Some(path) = shared_mesh("veach-plate1.obj") else {
            return;
        };
        let mesh = load_obj(&path).unwrap();
        assert_eq!(mesh.triangles.len(), 2);
        assert_eq!(mesh.positions.len(), 6);
        assert!(mesh.normals.is_none() && mesh.uvs.is_none());
        assert_eq!(mesh.positions[0], Vec3::new(4.0, -2.70651, 0.25609));
        if let Some(floor) = shared_mesh("veach-floor.obj") {
            let floor = load_obj(&floor).unwrap();
            assert_eq!(floor.triangles.len(), 4);
            assert!((area(&floor) - 800.0).abs() < 1e-3);
        }
    }

    // ---- well-formed hand-written files ---------------------------------

    #[test]
    fn ascii_quad_and_pentagon_are_fan_triangulated() {
        let mesh = ply(SQUARE_ASCII).unwrap();
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(area(&mesh), 1.0);

        let pentagon = "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\n\
            element vertex 5\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n\
            element face 1\r\nproperty list uchar uint vertex_index\r\nend_header\r\n\
            0 0 0\r\n  2 0 0 \r\n\r\n2 1 0\r\n1 2.5E0 0\r\n0 1 0\r\n5 0 1 2 3 4\r\n\r\n";
        let mesh = ply(pentagon).unwrap();
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
        assert_eq!(mesh.positions[3], Vec3::new(1.0, 2.5, 0.0));
    }

    #[test]
    fn ply_uv_names_and_priority() {
        for (u, v) in UV_NAMES {
            let text = format!(
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                 property float z\nproperty float {u}\nproperty float {v}\nelement face 1\n\
                 property list uchar int vertex_indices\nend_header\n\
                 0 0 0 0.25 0.5\n1 0 0 1 0.5\n0 1 0 0 1\n3 0 1 2\n"
            );
            let mesh = ply(&text).unwrap();
            let uvs = mesh.uvs.expect("uvs");
            assert_eq!(uvs[0], Vec2::new(0.25, 0.5), "{u}, {v}");
            assert_eq!(uvs[2], Vec2::new(0.0, 1.0), "{u}, {v}");
        }
        // (u, v) wins over (s, t), whatever the order in the file; a lone `u`
        // without `v` is not a texture coordinate.
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float s\nproperty float t\n\
            property float x\nproperty float y\nproperty float z\nproperty float u\n\
            property float v\nelement face 1\nproperty list uchar int vertex_indices\n\
            end_header\n9 9 0 0 0 0.1 0.2\n9 9 1 0 0 0.3 0.4\n9 9 0 1 0 0.5 0.6\n3 0 1 2\n";
        let mesh = ply(text).unwrap();
        assert_eq!(mesh.uvs.unwrap()[1], Vec2::new(0.3, 0.4));
        assert_eq!(mesh.positions[1], Vec3::X);
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
            property float z\nproperty float u\nelement face 1\n\
            property list uchar int vertex_indices\nend_header\n0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n";
        assert!(ply(text).unwrap().uvs.is_none());
    }

    #[test]
    fn ply_normals_are_read_as_written() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
            property float z\nproperty float nx\nproperty float ny\nproperty float nz\n\
            element face 1\nproperty list uchar int vertex_indices\nend_header\n\
            0 0 0 0 0 2\n1 0 0 0 0 1\n0 1 0 0 1 1\n3 0 1 2\n";
        let normals = ply(text).unwrap().normals.unwrap();
        assert_eq!(normals, vec![Vec3::new(0.0, 0.0, 2.0), Vec3::Z, Vec3::new(0.0, 1.0, 1.0)]);
        // nx, ny without nz: no normals.
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
            property float z\nproperty float nx\nproperty float ny\nelement face 1\n\
            property list uchar int vertex_indices\nend_header\n\
            0 0 0 0 0\n1 0 0 0 0\n0 1 0 0 1\n3 0 1 2\n";
        assert!(ply(text).unwrap().normals.is_none());
    }

    #[test]
    fn binary_double_precision_both_endiannesses_with_extras() {
        let header = "comment extra properties and elements are ignored\n\
            element vertex 4\nproperty double x\nproperty double y\nproperty double z\n\
            property uchar red\nproperty uchar green\nproperty uchar blue\n\
            property double nx\nproperty double ny\nproperty double nz\n\
            property float texture_u\nproperty float texture_v\n\
            element face 2\nproperty uchar flags\nproperty list ushort uint vertex_indices\n\
            property list uchar float weights\n\
            element edge 1\nproperty int vertex1\nproperty int vertex2\n";
        for big_endian in [false, true] {
            let mut w = Writer::new(big_endian);
            let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
            for (x, y) in corners {
                w.f64(x + 1e-9).f64(y).f64(0.5);
                w.u8(255).u8(128).u8(0);
                w.f64(0.0).f64(0.0).f64(1.0);
                w.f32(x as f32).f32(y as f32);
            }
            w.u8(7).u16(3).u32(0).u32(1).u32(2).u8(2).f32(0.5).f32(0.5);
            w.u8(7).u16(3).u32(0).u32(2).u32(3).u8(0);
            w.i32(0).i32(1);
            let bytes = binary_ply(big_endian, header, &w.bytes);
            let mesh = load_ply_from_bytes(&bytes, Path::new("extras.ply")).unwrap();
            assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
            assert_eq!(mesh.positions[1], Vec3::new(1.0, 0.0, 0.5));
            assert_eq!(mesh.positions[0].x, 1e-9f64 as f32);
            assert_eq!(mesh.normals.as_ref().unwrap()[3], Vec3::Z);
            assert_eq!(mesh.uvs.as_ref().unwrap()[2], Vec2::ONE);
        }
    }

    #[test]
    fn integer_positions_and_faces_before_vertices() {
        let mut w = Writer::new(false);
        w.u8(3).u16(2).u16(1).u16(0);
        for (x, y) in [(0i16, 0i16), (2, 0), (0, 2)] {
            w.bytes.extend_from_slice(&x.to_le_bytes());
            w.bytes.extend_from_slice(&y.to_le_bytes());
            w.bytes.extend_from_slice(&(-3i16).to_le_bytes());
        }
        let bytes = binary_ply(
            false,
            "element face 1\nproperty list uchar ushort vertex_indices\n\
             element vertex 3\nproperty short x\nproperty short y\nproperty short z\n",
            &w.bytes,
        );
        let mesh = load_ply_from_bytes(&bytes, Path::new("int.ply")).unwrap();
        assert_eq!(mesh.triangles, vec![[2, 1, 0]]);
        assert_eq!(mesh.positions[1], Vec3::new(2.0, 0.0, -3.0));
    }

    #[test]
    fn non_finite_positions_are_loaded() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
            property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
            end_header\nnan 0 0\ninf 0 0\n0 -inf 0\n3 0 1 2\n";
        let mesh = ply(text).unwrap();
        assert!(mesh.positions[0].x.is_nan());
        assert_eq!(mesh.positions[2].y, f32::NEG_INFINITY);
        let mut w = Writer::new(false);
        w.f32(f32::NAN).f32(0.0).f32(0.0);
        let bytes = binary_ply(
            false,
            "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n\
             element face 1\nproperty list uchar int vertex_indices\n",
            &[&w.bytes[..], &[3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]].concat(),
        );
        let mesh = load_ply_from_bytes(&bytes, Path::new("nan.ply")).unwrap();
        assert!(mesh.positions[0].x.is_nan());
        assert_eq!(mesh.triangles, vec![[0, 0, 0]]);
    }

    #[test]
    fn obj_groups_are_merged_uvs_flipped_normals_kept() {
        let text = "# two groups\nmtllib missing.mtl\n\
            v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
            vt 0 0\nvt 1 0\nvt 1 1\nvt 0 0.25\nvn 0 0 1\n\
            g first\nusemtl whatever\nf 1/1/1 2/2/1 3/3/1 4/4/1\n\
            o second\nv 0 0 1\nv 1 0 1\nv 1 1 1\nf -3/1/1 -2/2/1 -1/3/1\n";
        let mesh = obj(text).unwrap();
        assert_eq!(mesh.triangles.len(), 3);
        assert_eq!(mesh.positions.len(), 7);
        let uvs = mesh.uvs.as_ref().unwrap();
        assert_eq!(uvs[3], Vec2::new(0.0, 0.75));
        assert_eq!(uvs[0], Vec2::new(0.0, 1.0));
        assert!(mesh.normals.as_ref().unwrap().iter().all(|&n| n == Vec3::Z));
        assert_eq!(area(&mesh), 1.5);
        for t in &mesh.triangles[2..] {
            assert!(t.iter().all(|&i| mesh.positions[i as usize].z == 1.0));
        }
    }

    #[test]
    fn obj_partial_normals_and_uvs() {
        // The first group has uvs and normals, the second neither.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nvn 0 0 1\n\
            g a\nf 1/1/1 2/1/1 3/1/1\ng b\nf 3 2 1\n";
        let mesh = obj(text).unwrap();
        assert_eq!(mesh.positions.len(), 6);
        assert!(mesh.normals.is_none());
        let uvs = mesh.uvs.unwrap();
        assert_eq!(uvs.len(), 6);
        assert_eq!(uvs[0], Vec2::new(0.5, 0.5));
        assert_eq!(uvs[5], Vec2::ZERO);
        // Within one group, some faces with and some without uvs.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nf 1/1 2/1 3/1\nf 3 2 1\n";
        let mesh = obj(text).unwrap();
        assert_eq!(mesh.positions.len(), 6);
        assert!(mesh.uvs.is_none());
    }

    // ---- malformed files ------------------------------------------------

    #[test]
    fn missing_file() {
        let err = load_ply(Path::new("/nonexistent/dir/missing.ply"));
        assert_err(err, "missing.ply", &["cannot open mesh file", "No such file"]);
        let err = load_obj(Path::new("/nonexistent/dir/missing.obj"));
        assert_err(err, "missing.obj", &["cannot open mesh file"]);
    }

    #[test]
    fn empty_file() {
        assert_err(ply(""), "test.ply", &["empty file"]);
        assert_err(obj(""), "test.obj", &["mesh has no faces"]);
    }

    #[test]
    fn garbage_bytes() {
        let garbage: Vec<u8> = (0..1024u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
        let err = load_ply_from_bytes(&garbage, Path::new("garbage.ply"));
        assert_err(err, "garbage.ply:1:1", &["not a PLY file"]);
        let mut almost = b"ply\n".to_vec();
        almost.extend_from_slice(&garbage);
        let err = load_ply_from_bytes(&almost, Path::new("garbage.ply"));
        assert_err(err, "garbage.ply", &["PLY header"]);
    }

    #[test]
    fn truncated_header() {
        let text = &SQUARE_ASCII[..SQUARE_ASCII.find("end_header").unwrap()];
        assert_err(ply(text), "test.ply", &["truncated PLY header", "end_header"]);
        assert_err(ply("ply\nformat ascii 1.0\nelement vertex\nend_header\n"), "test.ply:3:", &["invalid PLY header"]);
    }

    #[test]
    fn truncated_binary_body() {
        let bytes = square_binary();
        let header_len = bytes.len() - 4 * 12 - 17;
        // Cut inside the vertices: caught by the size check before decoding.
        let err = load_ply_from_bytes(&bytes[..header_len + 30], Path::new("cut.ply"));
        assert_err(err, "cut.ply", &["'vertex' elements", "truncated"]);
        // Cut inside the face's index list: caught while decoding.
        let err = load_ply_from_bytes(&bytes[..bytes.len() - 2], Path::new("cut.ply"));
        assert_err(err, "cut.ply", &["unexpected end of file", "'face' element 0", "byte offset"]);
        // Trailing bytes mean the counts do not match the data.
        let mut long = bytes.clone();
        long.push(0);
        let err = load_ply_from_bytes(&long, Path::new("long.ply"));
        assert_err(err, "long.ply", &["after the last element"]);
    }

    #[test]
    fn bad_number() {
        let text = SQUARE_ASCII.replace("1 1 0\n", "1 x1 0\n");
        assert_err(ply(&text), "test.ply:12:3", &["invalid float value 'x1'", "property 'y'"]);
        let text = SQUARE_ASCII.replace("4 0 1 2 3", "4 0 1 2 300000000000");
        assert_err(ply(&text), "test.ply:14:9", &["invalid int value '300000000000'"]);
        let text = SQUARE_ASCII.replace("4 0 1 2 3", "4 0 1 2 3 4");
        assert_err(ply(&text), "test.ply:14:11", &["more values than the header declares"]);
        let text = SQUARE_ASCII.replace("0 1 0\n", "0 1\n");
        assert_err(ply(&text), "test.ply:13:4", &["too few values", "property 'z'"]);
        let text = SQUARE_ASCII.replace("element vertex 4", "element vertex four");
        assert_err(ply(&text), "test.ply:3:", &["invalid PLY header"]);
    }

    #[test]
    fn index_out_of_range() {
        let text = SQUARE_ASCII.replace("4 0 1 2 3", "4 0 1 2 4");
        assert_err(ply(&text), "test.ply:14:9", &["face 0", "vertex index 4", "4 vertices"]);
        let text = SQUARE_ASCII.replace("4 0 1 2 3", "3 0 -1 2");
        assert_err(ply(&text), "test.ply:14:5", &["face 0", "vertex index -1"]);
        let mut bytes = square_binary();
        let n = bytes.len();
        bytes[n - 4..].copy_from_slice(&7i32.to_le_bytes());
        let err = load_ply_from_bytes(&bytes, Path::new("bin.ply"));
        assert_err(err, "bin.ply", &["face 0", "vertex index 7", "4 vertices", "byte offset"]);
    }

    #[test]
    fn missing_vertex_element_or_property() {
        let text = "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\n\
            end_header\n3 0 1 2\n";
        assert_err(ply(text), "test.ply", &["no 'vertex' element"]);
        let text = SQUARE_ASCII.replace("property float z\n", "property float w\n");
        assert_err(ply(&text), "test.ply:3:", &["no 'z' property"]);
        let text = SQUARE_ASCII.replace("vertex_indices", "indices");
        assert_err(ply(&text), "test.ply:7:", &["'vertex_indices' or 'vertex_index'"]);
        let text = SQUARE_ASCII.replace("list uchar int vertex_indices", "list uchar float vertex_indices");
        assert_err(ply(&text), "test.ply", &["must be integers"]);
    }

    #[test]
    fn face_with_two_vertices() {
        let text = SQUARE_ASCII.replace("4 0 1 2 3", "2 0 1");
        assert_err(ply(&text), "test.ply:14:1", &["face 0 has 2 vertices", "at least 3"]);
    }

    #[test]
    fn no_faces() {
        let text = SQUARE_ASCII.replace("element face 1", "element face 0").replace("4 0 1 2 3\n", "");
        assert_err(ply(&text), "test.ply", &["mesh has no faces"]);
        let text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
            property float z\nend_header\n0 0 0\n";
        assert_err(ply(text), "test.ply", &["mesh has no faces"]);
        assert_err(obj("v 0 0 0\nv 1 0 0\nl 1 2\n"), "test.obj", &["mesh has no faces"]);
    }

    #[test]
    fn absurd_counts() {
        let text = SQUARE_ASCII.replace("element vertex 4", "element vertex 1000000000000");
        assert_err(ply(&text), "test.ply:3:", &["1000000000000 'vertex' elements", "bytes"]);
        let bytes = square_binary();
        let at = bytes.windows(8).position(|w| w == b"vertex 4").unwrap();
        let bytes = [&bytes[..at], b"vertex 1000000000000", &bytes[at + 8..]].concat();
        let err = load_ply_from_bytes(&bytes, Path::new("huge.ply"));
        assert_err(err, "huge.ply:3:", &["1000000000000 'vertex' elements"]);
        // Beyond u64: ply-rs 0.1.3 would panic on these.
        let text = SQUARE_ASCII.replace("element vertex 4", "element vertex 123456789012345678901234567890");
        assert_err(ply(&text), "test.ply:3:16", &["number too large"]);
        let text = SQUARE_ASCII.replace("format ascii 1.0", "format ascii 99999999999999999999999.0");
        assert_err(ply(&text), "test.ply:2:", &["number too large"]);
        // More vertices than u32 indices can address.
        let text = SQUARE_ASCII.replace("element vertex 4", "element vertex 5000000000");
        assert_err(ply(&text), "test.ply:3:", &["5000000000"]);
        // An element without properties does not make us loop over its count.
        let text = SQUARE_ASCII.replace("element face 1", "element nothing 18446744073709551615\nelement face 1");
        assert_eq!(ply(&text).unwrap().triangles.len(), 2);
    }

    #[test]
    fn header_oddities() {
        let text = SQUARE_ASCII.replace("property float z\n", "property float z\nproperty float y\n");
        assert_err(ply(&text), "test.ply:7:", &["duplicate PLY property 'y'"]);
        let text = SQUARE_ASCII.replace("element face 1", "element vertex 1");
        assert_err(ply(&text), "test.ply:7:", &["duplicate PLY element 'vertex'"]);
        let text = SQUARE_ASCII.replace("format ascii 1.0", "format ascii 2.0");
        assert_err(ply(&text), "test.ply:2:14", &["unsupported PLY version '2.0'"]);
        let text = SQUARE_ASCII.replace("format ascii 1.0", "format binary_middle_endian 1.0");
        assert_err(ply(&text), "test.ply:2:", &["invalid PLY header"]);
        let text = SQUARE_ASCII.replace("property float x", "property int64 x");
        assert_err(ply(&text), "test.ply:4:", &["invalid PLY header"]);
        let text = SQUARE_ASCII.replace("list uchar int", "list float int");
        assert_err(ply(&text), "test.ply:7:", &["non-integer length type"]);
        // Latin-1 in a comment is fine.
        let mut bytes = SQUARE_ASCII.replace("ply\n", "ply\ncomment caf\u{1}\n").into_bytes();
        let at = bytes.iter().position(|&b| b == 1).unwrap();
        bytes[at] = 0xE9;
        assert!(load_ply_from_bytes(&bytes, Path::new("latin1.ply")).is_ok());
    }

    #[test]
    fn ascii_eof_and_trailing_data() {
        let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n\
            property float y\nproperty float z\nelement face 1\n\
            property list uchar int vertex_indices\nend_header\n\
            0.25 0.25 0.25\n0.5 0.5 0.5\n0.75 0.75 0.75\n";
        assert_err(ply(text), "test.ply:12:", &["unexpected end of file", "4 'vertex' elements", "after 3"]);
        let text = format!("{SQUARE_ASCII}\n\n3 0 1 2\n");
        assert_err(ply(&text), "test.ply:17:1", &["after the last element"]);
        let text = SQUARE_ASCII.replace("1 0 0\n", "1 0 \u{e9}\n");
        assert_err(ply(&text), "test.ply:11:5", &["invalid float value"]);
        let mut bytes = SQUARE_ASCII.as_bytes().to_vec();
        let n = bytes.len();
        bytes[n - 3] = 0xFF;
        let err = load_ply_from_bytes(&bytes, Path::new("utf8.ply"));
        assert_err(err, "utf8.ply:14:", &["non-UTF-8"]);
    }

    #[test]
    fn obj_bad_indices() {
        let base = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let err = obj(&format!("{base}f 1 2 4\n"));
        assert_err(err, "test.obj:4:7", &["vertex 4", "only 3 vertices"]);
        let err = obj(&format!("{base}f 1 2 0\n"));
        assert_err(err, "test.obj:4:7", &["index 0"]);
        let err = obj(&format!("{base}f -1 -2 -4\n"));
        assert_err(err, "test.obj:4:9", &["vertex -4", "only 3"]);
        let err = obj(&format!("{base}f 1/1 2/1 3/1\n"));
        assert_err(err, "test.obj:4:5", &["texture coordinate 1", "only 0"]);
        let err = obj(&format!("{base}vn 0 0 1\nf 1//1 2//-9223372036854775807 3//1\n"));
        assert_err(err, "test.obj:5:11", &["normal -9223372036854775807"]);
        let err = obj(&format!("{base}vt 0 0\nf 1/-9223372036854775808 2/1 3/1\n"));
        assert_err(err, "test.obj:5:5", &["texture coordinate"]);
        let err = obj(&format!("{base}f 1 2 x\n"));
        assert_err(err, "test.obj:4:7", &["invalid index 'x'"]);
        let err = obj(&format!("{base}f 1 2 3/1/1/1\n"));
        assert_err(err, "test.obj:4:7", &["invalid OBJ face vertex"]);
        let err = obj(&format!("{base}f 1 2 /1\n"));
        assert_err(err, "test.obj:4:7", &["no vertex index"]);
        let err = obj("v 0 0\nf 1 1 1\n");
        assert_err(err, "test.obj:1:6", &["'v' line has 2 numbers, expected 3"]);
        let err = obj("v 0 0 zero\n");
        assert_err(err, "test.obj:1:7", &["invalid number 'zero'"]);
    }

    /// Every prefix of a valid file, and many files with random bytes
    /// changed, load or fail without panicking.
    #[test]
    fn fuzz_no_panics() {
        let mut inputs: Vec<(Vec<u8>, bool)> = vec![
            (square_binary(), true),
            (SQUARE_ASCII.as_bytes().to_vec(), true),
            (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf -1 -2 -3\n".to_vec(), false),
        ];
        let big = binary_ply(
            true,
            "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n\
             property float u\nproperty float v\nelement face 1\n\
             property list int uint vertex_index\nelement edge 1\nproperty list char short e\n",
            &{
                let mut w = Writer::new(true);
                for i in 0..3 {
                    w.f64(i as f64).f64(1.0).f64(2.0).f32(0.5).f32(0.5);
                }
                w.i32(3).u32(0).u32(1).u32(2).u8(1).u16(9);
                w.bytes
            },
        );
        assert!(load_ply_from_bytes(&big, Path::new("big.ply")).is_ok());
        inputs.push((big, true));

        let run = |bytes: &[u8], is_ply: bool| {
            if is_ply {
                let _ = load_ply_from_bytes(bytes, Path::new("fuzz.ply"));
            } else {
                let _ = load_obj_from_str(&String::from_utf8_lossy(bytes), Path::new("fuzz.obj"));
            }
        };
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut random = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let specials = [b'0', b'9', b'-', b'\n', b' ', b'/', 0, 0xFF, 0x7F, b'e'];
        for (input, is_ply) in &inputs {
            for len in 0..input.len() {
                run(&input[..len], *is_ply);
            }
            for _ in 0..3000 {
                let mut bytes = input.clone();
                for _ in 0..1 + random() % 4 {
                    let at = (random() % bytes.len() as u64) as usize;
                    let r = random();
                    bytes[at] =
                        if r % 2 == 0 { specials[(r / 2 % specials.len() as u64) as usize] } else { (r >> 8) as u8 };
                }
                run(&bytes, *is_ply);
            }
        }
    }

    // ---- normals and built-in shapes -------------------------------------

    #[test]
    fn vertex_normals_of_a_closed_cube_point_along_diagonals() {
        let positions = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32) * 2.0 - 1.0)
            .collect();
        // Outward-wound quads of the unit cube, corner i = (x, y, z) bits.
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        let mut mesh = MeshData { positions, normals: None, uvs: None, triangles };
        assert_eq!(compute_vertex_normals(&mut mesh), 0);
        let normals = mesh.normals.as_ref().unwrap();
        for (p, n) in mesh.positions.iter().zip(normals) {
            assert!((n.length() - 1.0).abs() < 1e-6);
            assert!((*n - *p / 3f32.sqrt()).length() < 1e-6, "{n} at {p}");
        }
    }

    #[test]
    fn vertex_normals_count_invalid_vertices() {
        let mut mesh = MeshData {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE, Vec3::ONE * 2.0],
            normals: None,
            uvs: None,
            triangles: vec![[0, 1, 2], [0, 4, 5], [0, 1, 99]],
        };
        // Vertex 3 is unused (not counted), 4 and 5 only in a zero-area
        // triangle (counted); the out-of-range triangle is skipped.
        assert_eq!(compute_vertex_normals(&mut mesh), 2);
        let normals = mesh.normals.unwrap();
        assert_eq!(normals[0], Vec3::Z);
        assert_eq!(normals[3], Vec3::X);
        assert_eq!(normals[5], Vec3::X);
    }

    #[test]
    fn cube_matches_mitsuba() {
        let cube = cube();
        assert_eq!(cube.positions.len(), 24);
        assert_eq!(cube.triangles.len(), 12);
        assert!((area(&cube) - 24.0).abs() < 1e-5);
        let normals = cube.normals.as_ref().unwrap();
        let uvs = cube.uvs.as_ref().unwrap();
        for t in &cube.triangles {
            let [a, b, c] = t.map(|i| cube.positions[i as usize]);
            let n = (b - a).cross(c - a).normalize();
            for &i in t {
                assert_eq!(normals[i as usize], n, "triangle {t:?}");
            }
            assert!(n.dot((a + b + c) / 3.0) > 0.0, "outward");
        }
        for (i, p) in cube.positions.iter().enumerate() {
            assert_eq!(p.abs(), Vec3::ONE);
            assert_eq!(p.dot(normals[i]), 1.0, "vertex {i} lies on its face");
            assert!(uvs[i].cmpge(Vec2::ZERO).all() && uvs[i].cmple(Vec2::ONE).all());
        }
        // Spot checks against cube.cpp.
        assert_eq!(cube.positions[5], Vec3::new(-1.0, 1.0, -1.0));
        assert_eq!(cube.triangles[3], [7, 4, 6]);
        assert_eq!(uvs[6], Vec2::new(1.0, 0.0));
        assert_eq!(normals[12], Vec3::Z);
    }

    #[test]
    fn rectangle_matches_mitsuba() {
        let rect = rectangle();
        assert_eq!(area(&rect), 4.0);
        let uvs = rect.uvs.as_ref().unwrap();
        for (i, p) in rect.positions.iter().enumerate() {
            assert_eq!(p.z, 0.0);
            assert_eq!(uvs[i], (p.truncate() + Vec2::ONE) / 2.0);
        }
        for t in &rect.triangles {
            let [a, b, c] = t.map(|i| rect.positions[i as usize]);
            assert_eq!((b - a).cross(c - a).normalize(), Vec3::Z);
        }
        assert!(rect.normals.unwrap().iter().all(|&n| n == Vec3::Z));
    }
}
