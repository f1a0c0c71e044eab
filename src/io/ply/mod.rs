//! PLY meshes: reading (ASCII, binary little and big endian) into
//! [`MeshData`], and writing binary little-endian files ([`PlyWriter`]).
//! One parser, this one: the header is read once (`header.rs`), a plan says
//! where each property goes, and the body is decoded by that plan
//! (`body.rs`) without allocating per element.
//!
//! # Conventions, matched to Mitsuba 3 (`src/shapes/ply.cpp`)
//!
//! * **Texture coordinates** are looked up under the same names and in the
//!   same order as Mitsuba's `ply.cpp`: `(u, v)`, then `(texture_u, texture_v)`,
//!   then `(s, t)`; `(texture_s, texture_t)` is also accepted, last (Mitsuba
//!   does not know it; pbrt-v4 writes it). The first pair that is fully present
//!   wins. PLY uvs are **not** flipped, as in Mitsuba.
//! * **Normals** are used only when all of `nx`, `ny`, `nz` are present,
//!   as in Mitsuba; they are stored as written (not normalized).
//! * **Faces** use the list `vertex_index`, else `vertex_indices`
//!   (Mitsuba's order). Unlike Mitsuba, which only takes triangles, polygons are
//!   fan-triangulated `(0,1,2), (0,2,3), …` (the same fan as Mitsuba's OBJ
//!   loader).
//! * Integer-typed vertex properties are converted to `f32` by value
//!   (Mitsuba would normalize integer fields to `[0, 1]`, meant for colours).
//! * **Mesh attributes** (read only when asked for, [`load_ply_with_attributes`]):
//!   the other properties of the `vertex` and `face` elements, grouped and
//!   named as Mitsuba's `ply.cpp` does (`r, g, b` → `vertex_color`,
//!   `foo_x` → `vertex_foo`, …; see `attributes.rs`), integer fields
//!   converted as Mitsuba converts them. A polygon's face attributes are
//!   repeated for each triangle of its fan.
//!
//! # Robustness
//!
//! No input makes these functions panic. ASCII numbers are read as Rust
//! parses them (`1E5`, `.5`, `nan` and `inf` included). Element counts are
//! checked against the number of bytes in the file before anything is
//! allocated. As in Mitsuba, data left after the last element is an error
//! (the header's counts are wrong). In messages, element and face numbers
//! count from 0; lines and columns from 1; binary data is located by byte
//! offset.

mod attributes;
mod body;
mod header;

use std::path::Path;

use crate::diagnostic::Result;

use super::mesh::{at_file, at_line, read_mesh_file, MeshAttribute, MeshData};
use body::{decode_body, AsciiValueReader, BinaryValueReader};
pub use header::{header_text, ElementDef, Encoding, PropertyDef, PropertyKind, Scalar};
use header::{parse_header, Header};

/// Loads a PLY file (ASCII, binary little endian or binary big endian).
///
/// Reads `x, y, z` (any numeric type), optional `nx, ny, nz`, optional
/// texture coordinates (see the module documentation for the accepted names)
/// and the `face` element's `vertex_index`/`vertex_indices` list. Other
/// properties and elements are ignored.
pub fn load_ply(path: &Path) -> Result<MeshData> {
    let bytes = read_mesh_file(path)?;
    load_ply_from_bytes(&bytes, path)
}

/// Parses PLY data held in memory; `path_for_messages` names it in errors.
pub fn load_ply_from_bytes(bytes: &[u8], path_for_messages: &Path) -> Result<MeshData> {
    Ok(load_ply_from_bytes_with_attributes(bytes, path_for_messages, &[])?.mesh)
}

/// A PLY mesh with the attributes asked for.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlyMesh {
    /// The mesh.
    pub mesh: MeshData,
    /// The attributes asked for that the file has (Mitsuba's names), in the
    /// order asked.
    pub attributes: Vec<MeshAttribute>,
    /// Every attribute the file has, with its channel count (empty when
    /// none was asked for).
    pub available: Vec<(String, usize)>,
    /// Mitsuba's warnings about the properties it ignores (when attributes
    /// were asked for).
    pub warnings: Vec<String>,
}

/// Loads a PLY file as [`load_ply`] does, with the mesh attributes named
/// `wanted` (Mitsuba's `vertex_NAME` / `face_NAME`, see the module
/// documentation); only those are stored.
pub fn load_ply_with_attributes(path: &Path, wanted: &[String]) -> Result<PlyMesh> {
    let bytes = read_mesh_file(path)?;
    load_ply_from_bytes_with_attributes(&bytes, path, wanted)
}

/// [`load_ply_with_attributes`] of PLY data held in memory.
pub fn load_ply_from_bytes_with_attributes(
    bytes: &[u8],
    path_for_messages: &Path,
    wanted: &[String],
) -> Result<PlyMesh> {
    let path = path_for_messages;
    let header = parse_header(bytes, path)?;
    let plan = plan_ply(&header, path, wanted)?;
    let body = &bytes[header.len..];
    let ascii = header.encoding == Encoding::Ascii;
    check_ply_counts(&plan, body.len(), ascii, path)?;
    if u32::try_from(plan.vertex_count).is_err() {
        return Err(at_file(
            path,
            format!("too many vertices ({}; at most 2^32 - 1 are supported)", plan.vertex_count),
        ));
    }

    let out = if ascii {
        let text = std::str::from_utf8(body).map_err(|e| {
            let line = header.lines + 1 + body[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            at_line(path, line, 0, "invalid (non-UTF-8) byte in ASCII PLY data")
        })?;
        decode_body(&mut AsciiValueReader::new(text, header.lines), &plan, body.len(), path)?
    } else {
        let big_endian = header.encoding == Encoding::BinaryBigEndian;
        decode_body(&mut BinaryValueReader::new(body, big_endian, header.len), &plan, body.len(), path)?
    };

    let attributes = plan
        .attributes
        .iter()
        .zip(out.attributes)
        .map(|(a, values)| MeshAttribute { name: a.name.clone(), channels: a.channels, values })
        .collect();
    Ok(PlyMesh {
        mesh: MeshData {
            positions: out.positions,
            normals: plan.has_normals.then_some(out.normals),
            uvs: plan.has_uvs.then_some(out.uvs),
            triangles: out.triangles,
        },
        attributes,
        available: plan.available,
        warnings: plan.warnings,
    })
}

/// A binary little-endian PLY file being written: the header, then each
/// element's values in the order the header declares them (the writer does
/// not check that order; the reader of the file will).
pub struct PlyWriter {
    bytes: Vec<u8>,
}

impl PlyWriter {
    /// Starts a file with these comments and elements (capacity is reserved
    /// for the elements' data, lists taken as triangles).
    pub fn new(comments: &[String], elements: &[ElementDef]) -> Self {
        let mut bytes = header_text(Encoding::BinaryLittleEndian, comments, elements).into_bytes();
        let data: usize = elements
            .iter()
            .map(|e| {
                let size = |p: &PropertyDef| match p.kind {
                    PropertyKind::Scalar(s) => s.size(),
                    PropertyKind::List { len, item } => len.size() + 3 * item.size(),
                };
                e.count.saturating_mul(e.properties.iter().map(size).sum())
            })
            .fold(0, usize::saturating_add);
        bytes.reserve(data);
        PlyWriter { bytes }
    }

    /// Appends a `float`.
    pub fn f32(&mut self, v: f32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// Appends a `uchar`.
    pub fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }

    /// Appends an `int`.
    pub fn i32(&mut self, v: i32) {
        self.bytes.extend_from_slice(&v.to_le_bytes());
    }

    /// The file's bytes.
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}

// ---------------------------------------------------------------------------
// Decoding plan
// ---------------------------------------------------------------------------

/// Where a decoded property goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Slot {
    Skip,
    /// Index into the per-vertex value array: x y z nx ny nz u v.
    Value(usize),
    Indices,
    /// Index into the element's attribute values
    /// ([`PlannedAttribute::offset`]).
    Attribute(usize),
}

/// A mesh attribute to read: which element holds it, and where its
/// channels go among that element's attribute values.
pub(super) struct PlannedAttribute {
    pub name: String,
    /// Index into [`Plan::elements`].
    pub element: usize,
    pub channels: usize,
    /// First of its channels among the element's attribute values.
    pub offset: usize,
}

/// A property and where its values go.
pub(super) struct PropPlan<'a> {
    pub name: &'a str,
    pub kind: PropertyKind,
    pub slot: Slot,
}

/// An element and where its properties go.
pub(super) struct ElementPlan<'a> {
    pub name: &'a str,
    pub count: usize,
    pub is_vertex: bool,
    pub props: Vec<PropPlan<'a>>,
    /// Header line of the `element` declaration.
    pub line: usize,
}

/// What to read from a PLY body, and where it goes.
pub(super) struct Plan<'a> {
    pub elements: Vec<ElementPlan<'a>>,
    pub vertex_count: usize,
    pub face_count: usize,
    pub has_normals: bool,
    pub has_uvs: bool,
    /// The attributes asked for that the file has.
    pub attributes: Vec<PlannedAttribute>,
    /// Every attribute the file has and its channels (when some were asked for).
    pub available: Vec<(String, usize)>,
    /// Mitsuba's warnings about ignored properties.
    pub warnings: Vec<String>,
}

/// Texture coordinate property names, in the order they are looked for.
const UV_NAMES: [(&str, &str); 4] = [("u", "v"), ("texture_u", "texture_v"), ("s", "t"), ("texture_s", "texture_t")];

fn plan_ply<'a>(header: &'a Header, path: &Path, wanted: &[String]) -> Result<Plan<'a>> {
    let mut elements = Vec::with_capacity(header.elements.len());
    for (def, &line) in header.elements.iter().zip(&header.element_lines) {
        let mut props = Vec::with_capacity(def.properties.len());
        for prop in &def.properties {
            if let PropertyKind::List { len, .. } = prop.kind {
                if len.is_float() {
                    return Err(at_line(
                        path,
                        line,
                        0,
                        format!(
                            "PLY list property '{}' of element '{}' has a \
                             non-integer length type '{}'",
                            prop.name,
                            def.name,
                            len.name()
                        ),
                    ));
                }
            }
            props.push(PropPlan { name: &prop.name, kind: prop.kind, slot: Slot::Skip });
        }
        elements.push(ElementPlan { name: &def.name, count: def.count, is_vertex: def.name == "vertex", props, line });
    }

    let find = |props: &[PropPlan], name: &str| props.iter().position(|p| p.name == name);
    let is_scalar = |p: &PropPlan| matches!(p.kind, PropertyKind::Scalar(_));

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
        PropertyKind::Scalar(_) => {
            return Err(at_line(
                path,
                face.line,
                0,
                format!("the PLY 'face' property '{}' must be a list", face.props[i].name),
            ));
        }
        PropertyKind::List { item, .. } if item.is_float() => {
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
        PropertyKind::List { .. } => face.props[i].slot = Slot::Indices,
    }
    // A 'face' element of count 0 is an empty mesh, which the shape skips
    // with a warning (Mitsuba 3.9.1 loads it with a warning).
    let face_count = face.count;

    let mut plan = Plan {
        elements,
        vertex_count,
        face_count,
        has_normals,
        has_uvs,
        attributes: Vec::new(),
        available: Vec::new(),
        warnings: Vec::new(),
    };
    if !wanted.is_empty() {
        plan_attributes(&mut plan, wanted, path)?;
    }
    Ok(plan)
}

/// Finds the mesh attributes of the `vertex` and `face` elements as
/// Mitsuba does (its field names after its renames, its reserved names)
/// and plans where the `wanted` ones go.
fn plan_attributes(plan: &mut Plan<'_>, wanted: &[String], path: &Path) -> Result<()> {
    for (kind, element_name) in [("vertex_", "vertex"), ("face_", "face")] {
        let Some(e) = plan.elements.iter().position(|el| el.name == element_name) else { continue };
        let el = &mut plan.elements[e];
        let mut names: Vec<String> = el
            .props
            .iter()
            .map(|p| match p.kind {
                PropertyKind::Scalar(_) => p.name.to_owned(),
                PropertyKind::List { .. } => format!("{}.count", p.name),
            })
            .collect();
        let has = |names: &[String], n: &str| names.iter().any(|x| x == n);
        let rename = |names: &mut [String], pairs: &[(&str, &str)]| {
            for name in names.iter_mut() {
                if let Some((_, to)) = pairs.iter().find(|(from, _)| from == name) {
                    *name = (*to).to_owned();
                }
            }
        };
        let reserved: &[&str] = if kind == "vertex_" {
            if !(has(&names, "u") && has(&names, "v")) {
                if has(&names, "texture_u") && has(&names, "texture_v") {
                    rename(&mut names, &[("texture_u", "u"), ("texture_v", "v")]);
                } else if has(&names, "s") && has(&names, "t") {
                    rename(&mut names, &[("s", "u"), ("t", "v")]);
                }
            }
            &["x", "y", "z", "nx", "ny", "nz", "u", "v"]
        } else {
            &["vertex_index.count", "vertex_indices.count", "i0", "i1", "i2"]
        };
        let rgb = |names: &[String], [r, g, b]: [&str; 3]| has(names, r) && has(names, g) && has(names, b);
        if !rgb(&names, ["r", "g", "b"]) && rgb(&names, ["red", "green", "blue"]) {
            rename(&mut names, &[("red", "r"), ("green", "g"), ("blue", "b"), ("alpha", "a")]);
        }
        let groups = attributes::group_attributes(kind, &names, reserved, &mut plan.warnings);
        let mut offset = 0;
        for group in groups {
            if plan.available.iter().any(|(n, _)| *n == group.name) {
                return Err(at_line(path, el.line, 0, format!("attribute \"{}\" already exists", group.name)));
            }
            plan.available.push((group.name.clone(), group.fields.len()));
            if wanted.contains(&group.name) {
                for (k, &field) in group.fields.iter().enumerate() {
                    el.props[field].slot = Slot::Attribute(offset + k);
                }
                let channels = group.fields.len();
                plan.attributes.push(PlannedAttribute { name: group.name, element: e, channels, offset });
                offset += channels;
            }
        }
    }
    // In the order asked.
    plan.attributes.sort_by_key(|a| wanted.iter().position(|w| *w == a.name));
    Ok(())
}

/// Refuses element counts that the file is too short to hold, before any
/// allocation: each binary element needs at least its scalars and list
/// lengths; each ASCII value at least one character and a separator.
fn check_ply_counts(plan: &Plan<'_>, body_len: usize, ascii: bool, path: &Path) -> Result<()> {
    let mut needed: u128 = 0;
    for el in &plan.elements {
        let per_element: u128 = if ascii {
            2 * el.props.len() as u128
        } else {
            el.props
                .iter()
                .map(|p| match p.kind {
                    PropertyKind::Scalar(s) => s.size() as u128,
                    PropertyKind::List { len, .. } => len.size() as u128,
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
// Tests
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::mesh::{area, assert_err, fuzz, shared_mesh};
    use glam::{Vec2, Vec3};

    fn ply(text: &str) -> Result<MeshData> {
        load_ply_from_bytes(text.as_bytes(), Path::new("test.ply"))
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

    /// Methods appending one value each in the writer's byte order.
    macro_rules! put {
        ($($t:ident),*) => {
            $(fn $t(&mut self, v: $t) -> &mut Self {
                let b = if self.big_endian { v.to_be_bytes() } else { v.to_le_bytes() };
                self.bytes.extend_from_slice(&b);
                self
            })*
        };
    }

    impl Writer {
        fn new(big_endian: bool) -> Self {
            Writer { big_endian, bytes: Vec::new() }
        }
        put!(f32, f64, u8, u16, i32, u32);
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

    /// Asserts that each edit of [`SQUARE_ASCII`] (`from` replaced by `to`)
    /// fails at `at` with a message containing `parts`.
    #[track_caller]
    fn assert_edits_fail(cases: &[(&str, &str, &str, &[&str])]) {
        for &(from, to, at, parts) in cases {
            assert_err(ply(&SQUARE_ASCII.replace(from, to)), at, parts);
        }
    }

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
    fn absurd_counts() {
        let bytes = square_binary();
        let at = bytes.windows(8).position(|w| w == b"vertex 4").unwrap();
        let bytes = [&bytes[..at], b"vertex 1000000000000", &bytes[at + 8..]].concat();
        let err = load_ply_from_bytes(&bytes, Path::new("huge.ply"));
        assert_err(err, "huge.ply:3:", &["1000000000000 'vertex' elements"]);
        assert_edits_fail(&[
            (
                "element vertex 4",
                "element vertex 1000000000000",
                "test.ply:3:",
                &["1000000000000 'vertex' elements", "bytes"],
            ),
            // Beyond u64: ply-rs 0.1.3 would panic on these.
            ("element vertex 4", "element vertex 99999999999999999999", "test.ply:3:16", &["number too large"]),
            ("format ascii 1.0", "format ascii 99999999999999999999999.0", "test.ply:2:", &["number too large"]),
            // More vertices than u32 indices can address.
            ("element vertex 4", "element vertex 5000000000", "test.ply:3:", &["5000000000"]),
        ]);
        // An element without properties does not make us loop over its count.
        let text = SQUARE_ASCII.replace("element face 1", "element nothing 18446744073709551615\nelement face 1");
        assert_eq!(ply(&text).unwrap().triangles.len(), 2);
    }

    #[test]
    fn header_oddities() {
        assert_edits_fail(&[
            ("float z\n", "float z\nproperty float y\n", "test.ply:7:", &["duplicate PLY property 'y'"]),
            ("element face 1", "element vertex 1", "test.ply:7:", &["duplicate PLY element 'vertex'"]),
            ("format ascii 1.0", "format ascii 2.0", "test.ply:2:14", &["unsupported PLY version '2.0'"]),
            ("format ascii 1.0", "format binary_middle_endian 1.0", "test.ply:2:", &["invalid PLY header"]),
            ("property float x", "property int64 x", "test.ply:4:", &["invalid PLY header"]),
            ("list uchar int", "list float int", "test.ply:7:", &["non-integer length type"]),
        ]);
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
    fn missing_and_empty_file() {
        let err = load_ply(Path::new("/nonexistent/dir/missing.ply"));
        assert_err(err, "missing.ply", &["cannot open mesh file", "No such file"]);
        assert_err(ply(""), "test.ply", &["empty file"]);
    }

    #[test]
    fn no_faces() {
        let text = SQUARE_ASCII.replace("element face 1", "element face 0").replace("4 0 1 2 3\n", "");
        assert!(ply(&text).unwrap().triangles.is_empty());
        let text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
            property float z\nend_header\n0 0 0\n";
        assert_err(ply(text), "test.ply", &["mesh has no faces"]);
    }

    /// Lines the header grammar rejects, each at its line; the checks made
    /// before the grammar (here a duplicate property on a later line) win.
    #[test]
    fn header_grammar() {
        for (from, to, at) in [
            ("format ascii 1.0", " format ascii 1.0", "test.ply:2:1"),
            ("format ascii 1.0", "format ascii 1.0 extra", "test.ply:2:18"),
            ("element vertex 4", "element 4vertex 4", "test.ply:3:9"),
            ("property float y", "property float 2y", "test.ply:5:16"),
            ("property float y", "property list float", "test.ply:5:"),
            ("property float y", "property float y 7", "test.ply:5:18"),
            ("property float y", "", "test.ply:5:1"),
            ("property float y", "commentary", "test.ply:5:1"),
            ("property float y", "comment a\rb", "test.ply:5:10"),
            ("end_header", "end_header_", "test.ply:9:11"),
        ] {
            let text = SQUARE_ASCII.replacen(from, to, 1);
            assert_err(ply(&text), at, &["invalid PLY header: cannot parse"]);
        }
        let text = SQUARE_ASCII.replace("property float y", "ply");
        assert_err(ply(&text), "test.ply:5", &["unexpected 'ply' line"]);
        let text = SQUARE_ASCII.replace("element vertex 4", "format binary_big_endian 1.0\nelement vertex 4");
        assert_err(ply(&text), "test.ply:3", &["contradicts the earlier format ascii"]);
        let text = SQUARE_ASCII.replace("format ascii 1.0\n", "format ascii 1.0\nformat ascii 1.0\n");
        assert!(ply(&text).is_ok(), "a repeated format is fine");
        let text = SQUARE_ASCII.replace("format ascii 1.0\n", "");
        assert_err(ply(&text), "test.ply", &["No format line found"]);
        let text = SQUARE_ASCII.replace("element vertex 4\n", "property float w\nelement vertex 4\n");
        assert_err(ply(&text), "test.ply:3", &["property 'w' before any element"]);
        let text = SQUARE_ASCII
            .replace("element vertex 4", "element vertex 4 4")
            .replace("property float z\n", "property float z\nproperty float x\n");
        assert_err(ply(&text), "test.ply:7:", &["duplicate PLY property 'x'"]);
        // Aliases, tabs and trailing blanks are accepted.
        let text = SQUARE_ASCII
            .replace("property float x", "property\tfloat32 x  ")
            .replace("list uchar int", "list uint8 int32")
            .replace("ply\n", "ply \ncomment\nobj_info made by hand\n");
        assert_eq!(ply(&text).unwrap(), ply(SQUARE_ASCII).unwrap());
    }

    /// What [`PlyWriter`] writes, the reader reads back.
    #[test]
    fn writer_round_trips() {
        let scalar = |name: &str, s| PropertyDef { name: name.into(), kind: PropertyKind::Scalar(s) };
        let elements = [
            ElementDef {
                name: "vertex".into(),
                count: 3,
                properties: vec![
                    scalar("x", Scalar::F32),
                    scalar("y", Scalar::F32),
                    scalar("z", Scalar::F32),
                    scalar("red", Scalar::U8),
                ],
            },
            ElementDef {
                name: "face".into(),
                count: 1,
                properties: vec![PropertyDef {
                    name: "vertex_indices".into(),
                    kind: PropertyKind::List { len: Scalar::U8, item: Scalar::I32 },
                }],
            },
        ];
        let mut w = PlyWriter::new(&["made by a test".to_string()], &elements);
        for p in [Vec3::ZERO, Vec3::X, Vec3::new(0.0, 0.25, -1e30)] {
            p.to_array().into_iter().for_each(|c| w.f32(c));
            w.u8(200);
        }
        w.u8(3);
        [2, 1, 0].into_iter().for_each(|i| w.i32(i));
        let bytes = w.into_bytes();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with(
            "ply\nformat binary_little_endian 1.0\ncomment made by a test\nelement vertex 3\n\
             property float x\nproperty float y\nproperty float z\nproperty uchar red\nelement face 1\n\
             property list uchar int vertex_indices\nend_header\n"
        ));
        let mesh = load_ply_from_bytes(&bytes, Path::new("written.ply")).unwrap();
        assert_eq!(mesh.positions[2], Vec3::new(0.0, 0.25, -1e30));
        assert_eq!(mesh.triangles, vec![[2, 1, 0]]);
    }

    /// Every prefix of a valid file, and many files with random bytes
    /// changed, load or fail without panicking.
    #[test]
    fn fuzz_no_panics() {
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
        fuzz(&[square_binary(), SQUARE_ASCII.as_bytes().to_vec(), big], |bytes| {
            let _ = load_ply_from_bytes(bytes, Path::new("fuzz.ply"));
        });
    }

    /// A square (one quad: two fan triangles) with colours per vertex, a
    /// one-channel attribute, and face attributes, ASCII or binary.
    const ATTRIBUTES_ASCII: &str = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n\
        property float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
        property float weight_0\nelement face 1\nproperty list uchar int vertex_indices\n\
        property float k_x\nproperty float k_y\nproperty float k_z\nproperty short n_x\nend_header\n\
        0 0 0 255 0 0 0.5\n1 0 0 0 255 0 1.5\n1 1 0 0 0 255 2.5\n0 1 0 1 2 3 3.5\n4 0 1 2 3 0.25 0.5 0.75 -3\n";

    fn with_attributes(bytes: &[u8], wanted: &[&str]) -> PlyMesh {
        let wanted: Vec<String> = wanted.iter().map(|w| w.to_string()).collect();
        load_ply_from_bytes_with_attributes(bytes, Path::new("attributes.ply"), &wanted).unwrap()
    }

    /// Extra properties become Mitsuba's attributes (`red green blue` →
    /// `vertex_color`, `weight_0` → `vertex_weight`, `k_x k_y k_z` →
    /// `face_k`, `n_x` → `face_n`); a quad's face values repeat for both
    /// triangles of its fan; only the attributes asked for are stored, in
    /// the order asked; the mesh itself is the one `load_ply` reads.
    #[test]
    fn reads_the_attributes_asked_for() {
        let ply = with_attributes(ATTRIBUTES_ASCII.as_bytes(), &["face_k", "vertex_color", "vertex_weight", "face_n"]);
        assert_eq!(ply.mesh, load_ply_from_bytes(ATTRIBUTES_ASCII.as_bytes(), Path::new("a.ply")).unwrap());
        let names: Vec<&str> = ply.attributes.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["face_k", "vertex_color", "vertex_weight", "face_n"]);
        let [k, color, weight, n] = [0, 1, 2, 3].map(|i| &ply.attributes[i]);
        assert_eq!((k.channels, &k.values[..]), (3, &[0.25, 0.5, 0.75, 0.25, 0.5, 0.75][..]));
        assert!(!k.per_vertex() && color.per_vertex());
        // uchar colours by value, as Mitsuba stores them.
        assert_eq!(color.values, [255.0, 0.0, 0.0, 0.0, 255.0, 0.0, 0.0, 0.0, 255.0, 1.0, 2.0, 3.0]);
        assert_eq!((weight.channels, &weight.values[..]), (1, &[0.5, 1.5, 2.5, 3.5][..]));
        // A short normalized and decoded from sRGB: −3/32767/12.92.
        assert_eq!(n.values.len(), 2);
        assert!((n.values[0] - (-3.0 / 32767.0 / 12.92)).abs() < 1e-10, "{:?}", n.values);
        let available: Vec<(&str, usize)> = ply.available.iter().map(|(n, c)| (n.as_str(), *c)).collect();
        assert_eq!(available, [("vertex_color", 3), ("vertex_weight", 1), ("face_k", 3), ("face_n", 1)]);

        let only = with_attributes(ATTRIBUTES_ASCII.as_bytes(), &["vertex_weight", "vertex_missing"]);
        assert_eq!(only.attributes.len(), 1);
        assert_eq!(only.attributes[0].values, [0.5, 1.5, 2.5, 3.5]);
        assert!(with_attributes(ATTRIBUTES_ASCII.as_bytes(), &[]).available.is_empty());
    }

    /// The same file in binary gives the same attributes.
    #[test]
    fn reads_binary_attributes() {
        let mut w = Writer::new(true);
        for (i, (x, y)) in [(0.0f32, 0.0f32), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].into_iter().enumerate() {
            w.f32(x).f32(y).f32(0.0).f64(i as f64 * 0.5);
        }
        w.u8(3).i32(0).i32(1).i32(2).f32(7.0);
        w.u8(3).i32(0).i32(2).i32(3).f32(9.0);
        let bytes = binary_ply(
            true,
            "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty double t_1\n\
             element face 2\nproperty list uchar int vertex_index\nproperty float id_0\n",
            &w.bytes,
        );
        let ply = with_attributes(&bytes, &["vertex_t", "face_id"]);
        assert_eq!(ply.attributes[0].values, [0.0, 0.5, 1.0, 1.5]);
        assert_eq!(ply.attributes[1].values, [7.0, 9.0]);
        assert!(ply.warnings.is_empty(), "{:?}", ply.warnings);
    }
}
