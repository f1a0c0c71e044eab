//! Triangle meshes in world space, with area sampling for emissive meshes,
//! and Mitsuba's mesh shapes: `obj`, `ply` and `serialized` (a mesh file:
//! [`crate::io::serialized`] for Mitsuba's compressed format), `rectangle`
//! (the square [−1, 1]² at z = 0, normal +z) and `cube` ([−1, 1]³, normals
//! outward), each placed by `to_world` (moved to render space by the loader).
//!
//! | Parameter         | Type      | Default  | Meaning                                          |
//! |-------------------|-----------|----------|--------------------------------------------------|
//! | `filename`        | string    | —        | `obj`, `ply`, `serialized`: the mesh file (required) |
//! | `shape_index`     | integer   | 0        | `serialized` only: which mesh of the file (from 0) |
//! | `face_normals`    | boolean   | false    | `obj`, `ply`, `serialized`: flat shading (ignore or skip vertex normals) |
//! | `flip_tex_coords` | boolean   | true     | `obj` only: v ↦ 1 − v, Mitsuba's default         |
//! | `flip_normals`    | boolean   | false    | normals point the other way (geometric and shading) |
//! | `to_world`        | transform | identity | object → world                                   |
//!
//! Normals are set up as Mitsuba does: the file's vertex normals if present
//! (transformed by the inverse transpose of `to_world`), else angle-weighted
//! vertex normals unless `face_normals`; `rectangle` and `cube` are flat.
//! Triangles with zero area or non-finite vertices are dropped with a
//! warning; a shape without triangles left is ignored with a warning.
//!
//! **Mesh attributes** (Mitsuba's `Mesh::eval_attribute`, for the
//! `mesh_attribute` texture): a `ply` mesh keeps the attributes its
//! textures ask for ([`AttributeRequest`]), and only those; a vertex
//! attribute is interpolated with the hit's barycentrics,
//! v₀·b₀ + (v₁·b₁ + v₂·b₂) (Mitsuba's order: exact at the vertices), a face
//! attribute is constant per triangle. As in Mitsuba, a name the mesh does
//! not have, a float parameter (`eval_attribute_1`) given an attribute of
//! other than 1 channel, and a colour (`eval_attribute`) given one of other
//! than 1 or 3 are errors (at load time here, naming the texture's file and
//! line); `obj`, `serialized`, `rectangle` and `cube` have no attributes.

use glam::{DMat3, DMat4, Vec2, Vec3};

use crate::diagnostic::Location;
use crate::diagnostic::{Diagnostic, Result};
use crate::geometry::builtin_mesh::{compute_vertex_normals, cube, rectangle};
use crate::io::obj::load_obj;
use crate::io::ply::{load_ply, load_ply_with_attributes, PlyMesh};
use crate::io::serialized::SerializedFile;
use crate::io::{MeshAttribute, MeshData};
use crate::properties::Props;
use crate::properties::SceneObject;
use crate::sampling::{warp, Distribution1D};

use super::sphere::PositionSample;
use super::spherical_rectangle::SphericalRectangle;
use super::triangle::barycentric_point_error;
use super::{area_to_solid_angle, EmitterPoint};

/// Memory while loading and rendering a mesh, per byte of its file (a binary
/// PLY spends ~25 bytes per triangle on disk and ~200 in memory: positions,
/// normals, indices, BVH nodes and the BVH-ordered copy); of a `serialized`
/// mesh, per byte of its decompressed data.
const MESH_BYTES_PER_FILE_BYTE: u64 = 8;
/// `face_normals`' default.
const DEFAULT_FACE_NORMALS: bool = false;
/// `flip_tex_coords`' default (`obj`).
const DEFAULT_FLIP_TEX_COORDS: bool = true;
/// `shape_index`'s default (`serialized`).
const DEFAULT_SHAPE_INDEX: i64 = 0;

/// The attributes a mesh keeps, by the scene's attribute id.
type KeptAttributes = Vec<(u32, MeshAttribute)>;

/// A texture's request for an attribute of the mesh it is on, checked when
/// the mesh is loaded.
#[derive(Clone, Debug, PartialEq)]
pub struct AttributeRequest {
    /// The scene's id of the attribute's name (what the texture looks up).
    pub id: u32,
    /// Mitsuba's name, `vertex_…` or `face_…`.
    pub name: String,
    /// Read as a float (Mitsuba's `eval_attribute_1`: 1 channel), else as
    /// a colour (`eval_attribute`: 1 or 3 channels).
    pub scalar: bool,
    /// Where the texture is given.
    pub location: Location,
}

impl AttributeRequest {
    /// Mitsuba's error for this request, `message` saying why, at the
    /// texture's location.
    pub fn error(&self, message: impl std::fmt::Display) -> Diagnostic {
        Diagnostic::at(
            self.location.clone(),
            format!("<texture type=\"mesh_attribute\">: invalid attribute requested '{}': {message}", self.name),
        )
    }

    /// The attribute as stored, checked against this request: its
    /// channel count must fit the use (Mitsuba's `eval_attribute_1` and
    /// `eval_attribute` messages).
    fn check(&self, attribute: &MeshAttribute) -> Result<()> {
        let channels = attribute.channels;
        let fits = if self.scalar { channels == 1 } else { channels == 1 || channels == 3 };
        if fits {
            return Ok(());
        }
        let (call, want) = if self.scalar {
            ("eval_attribute_1()", "a float parameter needs a 1-channel attribute")
        } else {
            ("eval_attribute()", "a colour needs a 1- or 3-channel attribute")
        };
        Err(Diagnostic::at(
            self.location.clone(),
            format!(
                "<texture type=\"mesh_attribute\">: {call}: attribute \"{}\" requested but had size {channels} ({want})",
                self.name
            ),
        ))
    }
}

/// An indexed triangle mesh in world coordinates. Degenerate triangles have
/// been removed by the scene builder, so every triangle has positive area.
#[derive(Clone, Debug)]
pub struct TriangleMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Unit shading normals per vertex (already flipped with `flip_normals`).
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinates per vertex.
    pub uvs: Option<Vec<Vec2>>,
    /// Vertex indices per triangle.
    pub triangles: Vec<[u32; 3]>,
    /// Geometric normals point against the winding's right-hand normal.
    pub flip_normals: bool,
    /// Unit geometric normal per triangle (flipped with `flip_normals`).
    face_normals: Vec<Vec3>,
    /// Triangle choice ∝ area (built only for emissive meshes).
    area_distribution: Option<Distribution1D>,
    /// For an emissive two-triangle rectangle: solid-angle sampling.
    rectangle: Option<SphericalRectangle>,
    total_area: f32,
    /// The attributes its textures read, by the scene's attribute id (face
    /// attributes per triangle); empty without `mesh_attribute` textures.
    pub attributes: KeptAttributes,
}

impl TriangleMesh {
    /// The `obj`, `ply`, `serialized`, `rectangle` or `cube` shape (`object.plugin_type`);
    /// `to_world` is in render space. None (with a warning) when no valid
    /// triangle is left.
    ///
    /// It keeps the attributes `requests` ask for, each checked (the
    /// module documentation).
    pub fn from_props(
        props: &Props,
        object: &SceneObject,
        to_world: DMat4,
        flip_normals: bool,
        requests: &[AttributeRequest],
        warnings: &mut Vec<Diagnostic>,
    ) -> Result<Option<Self>> {
        let (data, face_normals, compute_normals, attributes, file) = match object.plugin_type.as_str() {
            "rectangle" => (rectangle(), true, false, Vec::new(), None),
            "cube" => (cube(), true, false, Vec::new(), None),
            _ => {
                let (data, face_normals, attributes, path) = Self::read_file(props, object, requests, warnings)?;
                (data, face_normals, true, attributes, Some(path))
            }
        };
        if let Some(r) = requests.iter().find(|r| !attributes.iter().any(|(id, _)| *id == r.id)) {
            // Only a ply file has attributes; it reported the ones it lacks.
            return Err(
                r.error(format!("a <shape type=\"{}\"> has no attributes (only ply meshes do)", object.plugin_type))
            );
        }
        let normals = (face_normals, compute_normals, flip_normals);
        Self::from_mesh_data(props, file.as_deref(), data, attributes, to_world, normals, warnings)
    }

    /// The attributes of a `ply` file that `requests` ask for, each
    /// checked, by id; its warnings about ignored properties to `warnings`.
    fn requested_attributes(
        ply: &PlyMesh,
        path: &std::path::Path,
        props: &Props,
        requests: &[AttributeRequest],
        warnings: &mut Vec<Diagnostic>,
    ) -> Result<KeptAttributes> {
        warnings.extend(ply.warnings.iter().map(|w| props.error(format!("{}: {w}", path.display()))));
        let mut attributes: KeptAttributes = Vec::new();
        for r in requests {
            let Some(attribute) = ply.attributes.iter().find(|a| a.name == r.name) else {
                let has: Vec<String> = ply
                    .available
                    .iter()
                    .map(|(n, c)| format!("{n} ({c} channel{})", if *c == 1 { "" } else { "s" }))
                    .collect();
                let has = if has.is_empty() { "none".to_owned() } else { has.join(", ") };
                return Err(r.error(format!("'{}' has no such attribute (it has: {has})", path.display())));
            };
            r.check(attribute)?;
            if !attributes.iter().any(|(id, _)| *id == r.id) {
                attributes.push((r.id, attribute.clone()));
            }
        }
        Ok(attributes)
    }

    /// The mesh data of an `obj`, `ply` or `serialized` shape, its
    /// `face_normals`, and the attributes `requests` ask for (`ply` only).
    fn read_file(
        props: &Props,
        object: &SceneObject,
        requests: &[AttributeRequest],
        warnings: &mut Vec<Diagnostic>,
    ) -> Result<(MeshData, bool, KeptAttributes, std::path::PathBuf)> {
        let is_obj = object.plugin_type == "obj";
        let filename = props
            .string_opt("filename")?
            .ok_or_else(|| props.error("missing required parameter 'filename' (<string>)"))?;
        let face_normals = props.boolean("face_normals", DEFAULT_FACE_NORMALS)?;
        let flip_tex_coords = if is_obj { props.boolean("flip_tex_coords", DEFAULT_FLIP_TEX_COORDS)? } else { false };
        let path = object.resolve_file(&filename).ok_or_else(|| {
            props.error(format!(
                "mesh file '{filename}' not found (searched: {})",
                object.search_paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
            ))
        })?;
        let file_bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        props.check_memory(&format!("mesh '{filename}'"), file_bytes * MESH_BYTES_PER_FILE_BYTE)?;
        let in_shape = |e: Diagnostic| {
            Diagnostic::new(format!("{}: {e}", props.describe())).with_location(object.location.clone())
        };
        let mut attributes = Vec::new();
        let mut data = match object.plugin_type.as_str() {
            "ply" if !requests.is_empty() => {
                let mut names: Vec<String> = requests.iter().map(|r| r.name.clone()).collect();
                names.dedup();
                let ply = load_ply_with_attributes(&path, &names).map_err(in_shape)?;
                attributes = Self::requested_attributes(&ply, &path, props, requests, warnings)?;
                Ok(ply.mesh)
            }
            "obj" => load_obj(&path),
            "serialized" => {
                let index = props.integer_in("shape_index", DEFAULT_SHAPE_INDEX, 0, u32::MAX as i64)? as u32;
                let file = SerializedFile::open(&path, index).map_err(in_shape)?;
                props.check_memory(
                    &format!("mesh {index} of '{filename}'"),
                    file.payload_bytes().saturating_mul(MESH_BYTES_PER_FILE_BYTE),
                )?;
                file.read()
            }
            _ => load_ply(&path),
        }
        .map_err(in_shape)?;
        // load_obj already flips v as Mitsuba's default does
        // (checked against Mitsuba: tests/data/mitsuba-probes.txt);
        // `flip_tex_coords = false` undoes it.
        if !flip_tex_coords && is_obj {
            if let Some(uvs) = &mut data.uvs {
                for uv in uvs.iter_mut() {
                    uv.y = 1.0 - uv.y;
                }
            }
        }
        Ok((data, face_normals, attributes, path))
    }

    /// Moves mesh data to render space, drops degenerate triangles (with a
    /// warning that counts them), and sets up normals the way Mitsuba does:
    /// file normals if present, else angle-weighted vertex normals unless
    /// `face_normals` (computed only with `compute_normals`). None when no
    /// triangle survives.
    /// `file` is the mesh file, named in the warning that the shape is
    /// ignored; `normals` are (face_normals, compute_normals, flip_normals).
    fn from_mesh_data(
        props: &Props,
        file: Option<&std::path::Path>,
        mut data: MeshData,
        mut attributes: KeptAttributes,
        to_world: DMat4,
        (face_normals, compute_normals, flip_normals): (bool, bool, bool),
        warnings: &mut Vec<Diagnostic>,
    ) -> Result<Option<Self>> {
        for p in data.positions.iter_mut() {
            *p = to_world.transform_point3(p.as_dvec3()).as_vec3();
        }
        let normal_matrix = DMat3::from_mat4(to_world).inverse().transpose();
        let vertex_count = data.positions.len();
        let mut non_finite = 0usize;
        let mut zero_area = 0usize;
        // Which triangles are kept, recorded only for face attributes.
        let face_attributes = attributes.iter().any(|(_, a)| !a.per_vertex());
        let mut kept = Vec::new();
        data.triangles.retain(|t| {
            let [a, b, c] = t.map(|i| data.positions[i as usize]);
            let keep = if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                non_finite += 1;
                false
            } else {
                let area2 = (b - a).cross(c - a).length_squared();
                let valid = area2 > 0.0 && area2.is_finite();
                zero_area += usize::from(!valid);
                valid
            };
            if face_attributes {
                kept.push(keep);
            }
            keep
        });
        if face_attributes && kept.contains(&false) {
            for (_, a) in attributes.iter_mut().filter(|(_, a)| !a.per_vertex()) {
                let c = a.channels;
                a.values =
                    a.values.chunks_exact(c).zip(&kept).filter(|(_, &k)| k).flat_map(|(row, _)| row).copied().collect();
            }
        }
        if non_finite + zero_area > 0 {
            warnings.push(props.error(format!(
                "skipped {} degenerate triangles ({zero_area} with zero area, {non_finite} with non-finite vertices)",
                non_finite + zero_area
            )));
        }
        if data.triangles.is_empty() {
            let why = if non_finite + zero_area > 0 { "no valid triangles left" } else { "the mesh has no faces" };
            let file = file.map(|f| format!("{}: ", f.display())).unwrap_or_default();
            warnings.push(props.error(format!("{file}{why}: the shape is ignored")));
            return Ok(None);
        }
        if face_normals {
            data.normals = None;
        } else if let Some(normals) = &mut data.normals {
            let mut invalid = 0usize;
            for n in normals.iter_mut() {
                let t = (normal_matrix * n.as_dvec3()).as_vec3();
                let len = t.length();
                *n = if len > 0.0 && len.is_finite() {
                    t / len
                } else {
                    invalid += 1;
                    Vec3::ZERO
                };
            }
            if invalid > 0 {
                warnings.push(
                    props.error(format!("{invalid} zero or non-finite vertex normals: the face normal is used there")),
                );
            }
        } else if compute_normals {
            let invalid = compute_vertex_normals(&mut data);
            if invalid > 0 {
                warnings.push(props.error(format!("{invalid} vertices without a valid computed normal")));
            }
        }
        if let (true, Some(normals)) = (flip_normals, &mut data.normals) {
            for n in normals.iter_mut() {
                *n = -*n;
            }
        }
        debug_assert!(data.positions.len() == vertex_count);
        let mut mesh = Self::new(data.positions, data.normals, data.uvs, data.triangles, flip_normals);
        mesh.attributes = attributes;
        Ok(Some(mesh))
    }

    /// A mesh (area sampling is prepared separately, for emitters only).
    pub fn new(
        positions: Vec<Vec3>,
        normals: Option<Vec<Vec3>>,
        uvs: Option<Vec<Vec2>>,
        triangles: Vec<[u32; 3]>,
        flip_normals: bool,
    ) -> Self {
        let mut mesh = Self {
            positions,
            normals,
            uvs,
            triangles,
            flip_normals,
            face_normals: Vec::new(),
            area_distribution: None,
            rectangle: None,
            total_area: 0.0,
            attributes: Vec::new(),
        };
        let sign = if flip_normals { -1.0 } else { 1.0 };
        mesh.face_normals = (0..mesh.triangles.len())
            .map(|i| {
                let [p0, p1, p2] = mesh.vertices(i);
                (p1 - p0).cross(p2 - p0).normalize_or_zero() * sign
            })
            .collect();
        let total: f64 = (0..mesh.triangles.len()).map(|i| mesh.triangle_area(i) as f64).sum();
        mesh.total_area = total as f32;
        mesh
    }

    /// Builds the per-triangle area distribution used by
    /// [`Self::sample_direction`], and recognizes rectangles, which are then
    /// sampled by solid angle.
    pub fn prepare_sampling(&mut self) -> bool {
        let areas: Vec<f32> = (0..self.triangles.len()).map(|i| self.triangle_area(i)).collect();
        self.area_distribution = Distribution1D::new(&areas);
        self.rectangle = SphericalRectangle::from_triangles(&self.positions, &self.triangles);
        self.area_distribution.is_some()
    }

    /// The three vertex positions of triangle `i`.
    #[inline]
    pub fn vertices(&self, i: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[i];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Area of triangle `i`.
    pub fn triangle_area(&self, i: usize) -> f32 {
        let [p0, p1, p2] = self.vertices(i);
        0.5 * (p1 - p0).cross(p2 - p0).length()
    }

    /// Total surface area.
    pub fn area(&self) -> f32 {
        self.total_area
    }

    /// Mitsuba's `eval_attribute` of the attribute with scene id `id` at a
    /// hit on `triangle` with barycentrics (b₁, b₂): a vertex attribute
    /// v₀·b₀ + (v₁·b₁ + v₂·b₂) with b₀ = 1 − b₁ − b₂, a face attribute the
    /// triangle's value; one channel is repeated in all three, a fourth is
    /// dropped. None when the mesh does not keep the attribute.
    #[inline]
    pub fn eval_attribute(&self, id: u32, triangle: u32, barycentric: Vec2) -> Option<Vec3> {
        let (_, attribute) = self.attributes.iter().find(|(i, _)| *i == id)?;
        let c = attribute.channels;
        let row = |i: usize| -> Vec3 {
            let v = &attribute.values[i * c..(i + 1) * c];
            if c < 3 {
                Vec3::splat(v[0])
            } else {
                Vec3::new(v[0], v[1], v[2])
            }
        };
        Some(if attribute.per_vertex() {
            let [i0, i1, i2] = self.triangles[triangle as usize].map(|v| row(v as usize));
            let (b1, b2) = (barycentric.x, barycentric.y);
            let b0 = 1.0 - b1 - b2;
            i0 * b0 + (i1 * b1 + i2 * b2)
        } else {
            row(triangle as usize)
        })
    }

    /// Unit geometric normal of triangle `i`, (p1−p0)×(p2−p0) normalized,
    /// negated with `flip_normals` (Mitsuba's convention).
    #[inline]
    pub fn face_normal(&self, i: usize) -> Vec3 {
        self.face_normals[i]
    }

    /// Mitsuba's surface derivatives (dp/du, dp/dv) on triangle `i`
    /// (`Mesh::compute_surface_interaction`): with vertex uvs, the solution of
    /// dp₁ = dp/du·Δu₁ + dp/dv·Δv₁, dp₂ = dp/du·Δu₂ + dp/dv·Δv₂ over the edges
    /// from vertex 0 (dp_k = p_k − p₀, Δuv_k = uv_k − uv₀), or Mitsuba's
    /// `coordinate_system` of the unflipped face normal where the uvs are
    /// degenerate (determinant 0); without uvs, the barycentric
    /// parameterization: (p₁ − p₀, p₂ − p₀).
    pub fn dp_duv(&self, i: usize) -> (Vec3, Vec3) {
        let [p0, p1, p2] = self.vertices(i);
        let (dp0, dp1) = (p1 - p0, p2 - p0);
        let Some(uvs) = &self.uvs else { return (dp0, dp1) };
        let [i0, i1, i2] = self.triangles[i].map(|v| v as usize);
        let (duv0, duv1) = (uvs[i1] - uvs[i0], uvs[i2] - uvs[i0]);
        let det = duv0.x * duv1.y - duv0.y * duv1.x;
        if det == 0.0 {
            let n = if self.flip_normals { -self.face_normals[i] } else { self.face_normals[i] };
            let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
            let (s, t) = crate::math::orthonormal_basis(n.to_array(), sign);
            return (Vec3::from_array(s), Vec3::from_array(t));
        }
        let inv_det = 1.0 / det;
        ((dp0 * duv1.y - dp1 * duv0.y) * inv_det, (dp1 * duv0.x - dp0 * duv1.x) * inv_det)
    }

    /// Samples a point as seen from `reference`: uniformly in solid angle for
    /// a rectangle (where [`SphericalRectangle`] applies), else uniformly by
    /// area (triangle ∝ area, then uniform in it) with the density converted
    /// to solid angle.
    pub fn sample_direction(&self, reference: Vec3, u: Vec2) -> Option<PositionSample> {
        if let Some(sample) = self.rectangle.as_ref().and_then(|r| r.sample(reference, u)) {
            let pdf = (1.0 / sample.solid_angle) as f32;
            let n = self.face_normal(0);
            return Some(PositionSample { p: sample.p, p_error: sample.p_error, n, pdf_solid_angle: pdf, triangle: 0 });
        }
        let dist = self.area_distribution.as_ref()?;
        let (i, _, ux) = dist.sample(u.x);
        let b = warp::sample_uniform_triangle(Vec2::new(ux, u.y));
        let [p0, p1, p2] = self.vertices(i);
        let b0 = 1.0 - b.x - b.y;
        let p = p0 * b0 + p1 * b.x + p2 * b.y;
        let n = self.face_normal(i);
        let pdf = area_to_solid_angle(1.0 / self.total_area, &EmitterPoint::between(reference, p, n));
        let p_error = barycentric_point_error(b0, b.x, b.y, p0, p1, p2);
        (pdf > 0.0 && pdf.is_finite()).then_some(PositionSample {
            p,
            p_error,
            n,
            pdf_solid_angle: pdf,
            triangle: i as u32,
        })
    }

    /// Mitsuba's texture coordinates at barycentrics b = (b1, b2) of
    /// triangle `i`: the interpolated vertex uvs, or b itself when the mesh
    /// has none.
    #[inline]
    pub fn uv(&self, i: usize, b: Vec2) -> Vec2 {
        match &self.uvs {
            Some(uvs) => {
                let [i0, i1, i2] = self.triangles[i].map(|v| v as usize);
                uvs[i0] * (1.0 - b.x - b.y) + uvs[i1] * b.x + uvs[i2] * b.y
            }
            None => b,
        }
    }

    /// The triangle holding the surface point `p` and its barycentrics
    /// (b1, b2) there: triangle `hint` when `p` lies in it, else (a
    /// rectangle's solid-angle sample, which may lie on either triangle) the
    /// triangle in whose plane `p` is least outside.
    pub fn locate(&self, p: Vec3, hint: usize) -> (usize, Vec2) {
        let inside = |b: Vec2| b.x.min(b.y).min(1.0 - b.x - b.y);
        let b = self.barycentric(hint, p);
        if inside(b) >= -1e-4 {
            return (hint, b);
        }
        (0..self.triangles.len()).map(|i| (i, self.barycentric(i, p))).fold((hint, b), |best, c| {
            if inside(c.1) > inside(best.1) {
                c
            } else {
                best
            }
        })
    }

    /// Barycentrics (b1, b2) of `p` projected onto the plane of triangle `i`
    /// (p ≈ p0 + b1·(p1 − p0) + b2·(p2 − p0)), by least squares in f64.
    fn barycentric(&self, i: usize, p: Vec3) -> Vec2 {
        let [p0, p1, p2] = self.vertices(i).map(|v| v.as_dvec3());
        let (e1, e2, d) = (p1 - p0, p2 - p0, p.as_dvec3() - p0);
        let (a, b, c) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let (r1, r2) = (d.dot(e1), d.dot(e2));
        let det = a * c - b * b;
        if !(det > 0.0) {
            return Vec2::ZERO;
        }
        Vec2::new(((c * r1 - b * r2) / det) as f32, ((a * r2 - b * r1) / det) as f32)
    }

    /// Density per steradian of [`Self::sample_direction`] from `reference`
    /// choosing `point`.
    pub fn pdf_direction(&self, reference: Vec3, point: &EmitterPoint) -> f32 {
        if let Some(solid_angle) = self.rectangle.as_ref().and_then(|r| r.solid_angle(reference)) {
            return (1.0 / solid_angle) as f32;
        }
        area_to_solid_angle(1.0 / self.total_area, point)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// `TriangleMesh::from_props` of the first object of `xml`, and the warnings.
    fn read(xml: &str, to_world: DMat4) -> (Result<Option<TriangleMesh>>, Vec<Diagnostic>) {
        let text = format!(r#"<scene version="3.0.0">{xml}</scene>"#);
        let tree = crate::loader::xml::parse_str(&text, std::path::Path::new("test.xml"), &[]).unwrap();
        let object = &tree.root.children[0].object;
        let mut warnings = Vec::new();
        (TriangleMesh::from_props(&Props::new(object), object, to_world, false, &[], &mut warnings), warnings)
    }

    fn shape(plugin: &str, to_world: DMat4) -> (Option<TriangleMesh>, Vec<Diagnostic>) {
        let (mesh, warnings) = read(&format!(r#"<shape type="{plugin}"/>"#), to_world);
        (mesh.unwrap(), warnings)
    }

    #[test]
    fn primitives_are_placed_and_flat() {
        let (rectangle, warnings) = shape("rectangle", DMat4::from_scale(DVec3::splat(2.0)));
        let rectangle = rectangle.unwrap();
        assert!(warnings.is_empty());
        assert!((rectangle.area() - 16.0).abs() < 1e-5, "[−2, 2]²: {}", rectangle.area());
        assert!(rectangle.normals.is_none());
        assert_eq!(rectangle.face_normal(0), Vec3::Z);
        let (cube, _) = shape("cube", DMat4::IDENTITY);
        assert!((cube.unwrap().area() - 24.0).abs() < 1e-5);
    }

    #[test]
    fn a_collapsed_shape_is_ignored_with_warnings() {
        let (mesh, warnings) = shape("rectangle", DMat4::from_scale(DVec3::new(1.0, 0.0, 1.0)));
        assert!(mesh.is_none());
        assert!(warnings[0].to_string().contains("skipped 2 degenerate triangles (2 with zero area"), "{warnings:?}");
        assert!(warnings[1].to_string().contains("no valid triangles left"), "{warnings:?}");
    }

    #[test]
    fn a_missing_file_is_an_error() {
        let xml = r#"<shape type="obj"><string name="filename" value="nowhere.obj"/></shape>"#;
        let e = read(xml, DMat4::IDENTITY).0.unwrap_err();
        assert!(e.to_string().contains("mesh file 'nowhere.obj' not found"), "{e}");
    }
}
