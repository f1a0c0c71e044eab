//! Meshing: every surface of the scene is split into **patches** (the
//! shooters of progressive refinement, at most `patch_size` on an edge) and
//! each patch into m×m **elements** (the receivers whose radiosity is
//! stored and displayed; Cohen et al. 1986, "An efficient radiosity
//! approach for realistic image synthesis"). With m = 1 (the default)
//! patches and elements coincide.
//!
//! # Base triangles and their grids
//! Each shape is first described by planar **base triangles** A, B, C:
//! - meshes (`obj`, `ply`, `rectangle`, `cube`): their own triangles;
//! - spheres: the 20 faces of an inscribed icosahedron, whose grid points are
//!   projected radially onto the sphere (central projection maps great
//!   circles to straight lines, so a point of the sphere lies in the element
//!   whose radial cone contains it, found from its central projection onto
//!   the face: an O(1) lookup);
//! - disks: 12 sectors (a regular 12-gon around the center).
//!
//! A base triangle is subdivided regularly: with N = n·m, the grid points
//! are A + (i/N)(B − A) + (j/N)(C − A), i + j ≤ N, and the N² sub-triangles
//! are the "up" triangles (i, j), (i+1, j), (i, j+1) and the "down" triangles
//! (i+1, j), (i+1, j+1), (i, j+1). n = ⌈longest edge / patch_size⌉, so no
//! patch edge exceeds `patch_size`. Cell (i, j, up/down) of row i has the
//! index 2iN − i² + 2j (+1 for down), which gives the element a ray hit
//! lands in directly from the hit's barycentrics ([`RadiosityMesh::locate`]).
//!
//! Tessellated spheres and disks are scaled so their polyhedral area equals
//! the analytic shape's (4πr², π·|M e_x × M e_y|): flux is conserved.
//!
//! # Adjacency
//! Grid points on a base triangle's edge are computed from the edge's two
//! corners in a canonical (lexicographic) order, so neighboring base
//! triangles with the same subdivision produce bit-identical points, and
//! vertices are welded by (shape, side, position) when their normals differ
//! by less than the crease angle (60°) from a face already on the vertex
//! (spheres: always): the two triangles of a rectangle or the faces of a
//! tessellated sphere share vertices, the faces of a cube do not. Vertex radiosity (Gouraud display) is the area-weighted mean of the
//! elements around a welded vertex. Neighboring base triangles with
//! different subdivisions meet at T-junctions (no welding there).
//!
//! # Materials
//! A patch's reflectance ρ is its BSDF's diffuse reflectance (Phong: kd,
//! with a warning: radiosity is diffuse-only); its emitted radiosity is
//! E = π·L_e for the front side of a shape with an `area` emitter (Mitsuba's
//! area lights emit from the front only). One-sided materials get patches on
//! the front side only (their back is black, as in the path tracer);
//! `twosided` ones get a second set of patches facing the other way.

use std::collections::HashMap;
use std::ops::Range;

use glam::{Vec2, Vec3};

use crate::bsdf::{Bsdf, Material};
use crate::geometry::{Disk, Shape, ShapeGeometry, SurfaceInteraction};
use crate::light::Emitter;
use crate::math::{Rgb, PI};

/// Sectors of a tessellated disk.
pub const DISK_SECTORS: u32 = 12;

/// Vertices are welded by (shape, back side, position bits).
type WeldKey = (u32, bool, [u32; 3]);

/// Vertices whose normals differ by more than this (cos 60°) are not welded.
const CREASE_COS: f32 = 0.5;

/// An element: a planar triangle receiving and storing radiosity.
#[derive(Clone, Copy, Debug)]
pub struct Element {
    /// Indices into [`RadiosityMesh::positions`].
    pub vertices: [u32; 3],
    /// The patch it belongs to.
    pub patch: u32,
    /// Area.
    pub area: f32,
    /// Unit normal of the side that receives and reflects.
    pub normal: Vec3,
    /// Centroid.
    pub centroid: Vec3,
}

/// A patch: a group of elements that shoots as one.
#[derive(Clone, Debug)]
pub struct Patch {
    /// Its elements (contiguous).
    pub elements: Range<u32>,
    /// Area Σ A_e.
    pub area: f32,
    /// Area-weighted centroid of its elements.
    pub centroid: Vec3,
    /// Area-weighted mean normal (unit).
    pub normal: Vec3,
    /// Diffuse reflectance ρ.
    pub reflectance: Rgb,
    /// Emitted radiosity E = π·L_e (W/m²).
    pub emission: Rgb,
    /// The scene shape it lies on.
    pub shape: u32,
}

/// How a shape's surface is parametrized by base triangles.
#[derive(Clone, Copy, Debug)]
enum ShapeKind {
    /// One base per mesh triangle.
    Mesh,
    /// Icosahedron faces projected onto the sphere.
    Sphere { center: Vec3 },
    /// 12 sectors of the local unit disk, scaled by `scale`.
    Disk { disk: Disk, scale: f32 },
}

/// The bases of one shape, per side.
#[derive(Clone, Copy, Debug)]
struct ShapePatches {
    kind: ShapeKind,
    /// First base of the front side, if it has patches.
    front: Option<u32>,
    /// First base of the back side (two-sided materials).
    back: Option<u32>,
}

/// What a base triangle's grid points are mapped by.
#[derive(Clone, Copy, Debug)]
enum Surface {
    Flat,
    /// Radial projection onto the sphere of radius `radius` around `center`.
    Sphere {
        center: Vec3,
        radius: f32,
    },
}

/// A base triangle before subdivision.
#[derive(Clone, Copy, Debug)]
struct BaseSpec {
    corners: [Vec3; 3],
    surface: Surface,
    shape: u32,
    back: bool,
    /// Unit normal of the receiving side.
    normal: Vec3,
    reflectance: Rgb,
    emission: Rgb,
    /// Longest edge of the mapped triangle (for the subdivision count).
    longest_edge: f32,
}

/// A subdivided base triangle.
#[derive(Clone, Copy, Debug)]
struct Base {
    corners: [Vec3; 3],
    /// Element grid size N = n·m.
    grid: u32,
    /// Offset of its N² cells in [`RadiosityMesh::cell_elements`].
    first_cell: u32,
}

/// How finely to mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Resolution {
    /// Longest patch edge.
    PatchSize(f32),
    /// About this many patches (the largest patch size that gives at least
    /// as many, found by bisection; exact counts are not always reachable).
    PatchCount(u32),
}

/// The meshed scene: patches, elements, welded vertices, and the lookup from
/// scene hits to elements.
#[derive(Clone, Debug)]
pub struct RadiosityMesh {
    /// Welded vertex positions.
    pub positions: Vec<Vec3>,
    /// Elements, grouped by patch.
    pub elements: Vec<Element>,
    /// Patches.
    pub patches: Vec<Patch>,
    /// The patch size used.
    pub patch_size: f32,
    /// Element subdivision m per patch edge.
    pub subdivision: u32,
    /// Warnings (approximated BSDFs, ...).
    pub warnings: Vec<String>,
    shapes: Vec<ShapePatches>,
    bases: Vec<Base>,
    cell_elements: Vec<u32>,
}

/// Index of cell (i, j) (up or down) in a grid of size n.
#[inline]
fn cell_index(i: u32, j: u32, up: bool, n: u32) -> u32 {
    2 * i * n - i * i + 2 * j + (!up) as u32
}

/// The cell of a grid of size n containing the point with base barycentrics
/// (b1, b2) (weights of corners B and C), and the barycentrics in that cell
/// (weights of its three vertices in the order the elements store them).
fn grid_cell(b1: f32, b2: f32, n: u32) -> (u32, [f32; 3]) {
    let nf = n as f32;
    let u = (b1.clamp(0.0, 1.0) * nf).min(nf);
    let v = (b2.clamp(0.0, 1.0) * nf).min(nf);
    let i = (u.floor() as u32).min(n - 1);
    let j = (v.floor() as u32).min(n - 1 - i);
    let fu = (u - i as f32).clamp(0.0, 1.0);
    let fv = (v - j as f32).clamp(0.0, 1.0);
    if fu + fv <= 1.0 || i + j == n - 1 {
        let s = fu + fv;
        let (fu, fv) = if s > 1.0 { (fu / s, fv / s) } else { (fu, fv) };
        (cell_index(i, j, true, n), [1.0 - fu - fv, fu, fv])
    } else {
        (cell_index(i, j, false, n), [1.0 - fv, fu + fv - 1.0, 1.0 - fu])
    }
}

fn lexicographic_less(a: Vec3, b: Vec3) -> bool {
    (a.x, a.y, a.z) < (b.x, b.y, b.z)
}

/// Point at fraction k/n from `p` to `q`, computed the same way whichever
/// end is given first.
fn edge_point(p: Vec3, q: Vec3, k: u32, n: u32) -> Vec3 {
    if k == 0 {
        return p;
    }
    if k == n {
        return q;
    }
    if lexicographic_less(p, q) {
        p + (q - p) * (k as f32 / n as f32)
    } else {
        q + (p - q) * ((n - k) as f32 / n as f32)
    }
}

/// Planar grid point (i, j) of a base triangle.
fn grid_point(c: &[Vec3; 3], i: u32, j: u32, n: u32) -> Vec3 {
    if j == 0 {
        edge_point(c[0], c[1], i, n)
    } else if i == 0 {
        edge_point(c[0], c[2], j, n)
    } else if i + j == n {
        edge_point(c[1], c[2], j, n)
    } else {
        c[0] + (c[1] - c[0]) * (i as f32 / n as f32) + (c[2] - c[0]) * (j as f32 / n as f32)
    }
}

fn map_point(surface: Surface, p: Vec3) -> Vec3 {
    match surface {
        Surface::Flat => p,
        Surface::Sphere { center, radius } => center + (p - center).normalize() * radius,
    }
}

/// The 20 faces of the unit icosahedron, counter-clockwise seen from outside.
fn icosahedron() -> Vec<[Vec3; 3]> {
    let phi = (1.0 + 5.0f32.sqrt()) / 2.0;
    let mut v = Vec::new();
    for a in [-1.0f32, 1.0] {
        for b in [-phi, phi] {
            v.push(Vec3::new(0.0, a, b));
            v.push(Vec3::new(a, b, 0.0));
            v.push(Vec3::new(b, 0.0, a));
        }
    }
    let v: Vec<Vec3> = v.into_iter().map(|p| p.normalize()).collect();
    let edge = icosahedron_edge();
    let close = |a: Vec3, b: Vec3| ((a - b).length() - edge).abs() < 1e-3;
    let mut faces = Vec::new();
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                if close(v[i], v[j]) && close(v[j], v[k]) && close(v[i], v[k]) {
                    let (a, mut b, mut c) = (v[i], v[j], v[k]);
                    if (b - a).cross(c - a).dot(a + b + c) < 0.0 {
                        std::mem::swap(&mut b, &mut c);
                    }
                    faces.push([a, b, c]);
                }
            }
        }
    }
    debug_assert_eq!(faces.len(), 20);
    faces
}

/// Icosahedron edge length for the unit circumscribed sphere.
fn icosahedron_edge() -> f32 {
    4.0 / (10.0 + 2.0 * 5.0f32.sqrt()).sqrt()
}

struct Description {
    specs: Vec<BaseSpec>,
    shapes: Vec<ShapePatches>,
    warnings: Vec<String>,
    /// Spheres, whose polyhedral area is scaled to the analytic one:
    /// (first spec, number of specs, target area of one side).
    rescale: Vec<(usize, usize, f32)>,
}

fn describe(shapes: &[Shape], materials: &[Material], emitters: &[Emitter]) -> Description {
    let mut specs = Vec::new();
    let mut out_shapes = Vec::new();
    let mut warnings = Vec::new();
    let mut rescale = Vec::new();
    let mut warned_materials = vec![false; materials.len()];
    for (s, shape) in shapes.iter().enumerate() {
        let material = &materials[shape.material as usize];
        let reflectance = material.bsdf.diffuse_reflectance();
        if let Bsdf::Phong(_) = material.bsdf {
            if !warned_materials[shape.material as usize] {
                warned_materials[shape.material as usize] = true;
                warnings.push(format!(
                    "radiosity: material {} is Phong; approximated by its diffuse part kd = {reflectance} (radiosity is diffuse-only)",
                    shape.material
                ));
            }
        }
        let emission = match shape.emitter.map(|e| &emitters[e as usize]) {
            Some(Emitter::Area(l)) => l.radiance * PI,
            _ => Rgb::ZERO,
        };
        // The front side's corners (counter-clockwise about its normal) and normal.
        let mut front: Vec<([Vec3; 3], Vec3, Surface)> = Vec::new();
        let kind = match &shape.geometry {
            ShapeGeometry::Mesh(mesh) => {
                for t in 0..mesh.triangles.len() {
                    let c = mesh.vertices(t);
                    let n = mesh.face_normal(t);
                    if n != Vec3::ZERO {
                        front.push((c, n, Surface::Flat));
                    }
                }
                ShapeKind::Mesh
            }
            ShapeGeometry::Sphere(sphere) => {
                for f in icosahedron() {
                    let c = f.map(|p| sphere.center + p * sphere.radius);
                    let outward = (c[1] - c[0]).cross(c[2] - c[0]).normalize();
                    let n = if sphere.flip_normals { -outward } else { outward };
                    front.push((c, n, Surface::Sphere { center: sphere.center, radius: sphere.radius }));
                }
                ShapeKind::Sphere { center: sphere.center }
            }
            ShapeGeometry::Disk(disk) => {
                let m = DISK_SECTORS;
                let angle = 2.0 * PI / m as f32;
                // The 12-gon's area is (m/2) sin(2π/m) r²: scale it to πr².
                let scale = (PI / (0.5 * m as f32 * angle.sin())).sqrt();
                for k in 0..m {
                    let (a0, a1) = (k as f32 * angle, (k + 1) as f32 * angle);
                    let local =
                        [Vec2::ZERO, Vec2::new(a0.cos(), a0.sin()) * scale, Vec2::new(a1.cos(), a1.sin()) * scale];
                    let c = local.map(|l| disk.point(l));
                    front.push((c, disk.normal, Surface::Flat));
                }
                ShapeKind::Disk { disk: *disk, scale }
            }
            ShapeGeometry::Cylinder(_) => {
                warnings.push(format!(
                    "radiosity: shape {s} is a cylinder, which radiosity does not mesh; it is left out (it neither \
                     reflects, emits nor occludes)"
                ));
                ShapeKind::Mesh
            }
            ShapeGeometry::Implicit(_) | ShapeGeometry::Parametric(_) | ShapeGeometry::Revolved(_) => {
                warnings.push(format!(
                    "radiosity: shape {s} is an implicit, parametric or revolved surface, which radiosity does not mesh; \
                     it is left out (it neither reflects, emits nor occludes)"
                ));
                ShapeKind::Mesh
            }
        };
        let first_spec = specs.len();
        let mut entry = ShapePatches { kind, front: None, back: None };
        for back in [false, true] {
            if back && !material.two_sided {
                continue;
            }
            let first = specs.len() as u32;
            for &(c, n, surface) in &front {
                let longest_edge = match surface {
                    Surface::Flat => (c[1] - c[0]).length().max((c[2] - c[1]).length()).max((c[0] - c[2]).length()),
                    // Central projection stretches face-center edges by up to 1.26.
                    Surface::Sphere { radius, .. } => icosahedron_edge() * radius * 1.26,
                };
                specs.push(BaseSpec {
                    corners: c,
                    surface,
                    shape: s as u32,
                    back,
                    normal: if back { -n } else { n },
                    reflectance,
                    emission: if back { Rgb::ZERO } else { emission },
                    longest_edge,
                });
            }
            if !front.is_empty() {
                if back {
                    entry.back = Some(first);
                } else {
                    entry.front = Some(first);
                }
            }
        }
        // (Disks: the 12-gon was already scaled to the disk's area.)
        if let ShapeGeometry::Sphere(sp) = &shape.geometry {
            rescale.push((first_spec, specs.len() - first_spec, sp.area()));
        }
        out_shapes.push(entry);
    }
    Description { specs, shapes: out_shapes, warnings, rescale }
}

fn subdivisions(spec: &BaseSpec, patch_size: f32) -> u32 {
    let n = (spec.longest_edge / patch_size).ceil();
    if n.is_finite() {
        (n as u32).clamp(1, 1 << 12)
    } else {
        1
    }
}

fn patch_count(specs: &[BaseSpec], patch_size: f32) -> u64 {
    specs.iter().map(|s| (subdivisions(s, patch_size) as u64).pow(2)).sum()
}

/// The patch size giving about `target` patches: the largest size with at
/// least that many (bisection on the monotone count).
fn size_for_count(specs: &[BaseSpec], target: u32) -> f32 {
    let longest = specs.iter().map(|s| s.longest_edge).fold(0.0f32, f32::max);
    if longest <= 0.0 {
        return 1.0;
    }
    let (mut lo, mut hi) = (longest * 1e-4, longest * 1.0001);
    if patch_count(specs, hi) >= target as u64 {
        return hi;
    }
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if patch_count(specs, mid) >= target as u64 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The size of the mesh [`RadiosityMesh::build`] makes, known from the base
/// triangles before anything is allocated per patch or element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshSize {
    /// The patch size used.
    pub patch_size: f32,
    /// Patches.
    pub patches: u64,
    /// Elements (m² per patch).
    pub elements: u64,
}

/// The patch size of `resolution` on these bases.
fn resolved_patch_size(specs: &[BaseSpec], resolution: Resolution) -> f32 {
    match resolution {
        Resolution::PatchSize(s) => s,
        Resolution::PatchCount(n) => size_for_count(specs, n.max(1)),
    }
}

impl RadiosityMesh {
    /// The size [`Self::build`] would mesh the shapes to, without meshing.
    pub fn planned_size(
        shapes: &[Shape],
        materials: &[Material],
        emitters: &[Emitter],
        resolution: Resolution,
        subdivision: u32,
    ) -> MeshSize {
        let specs = describe(shapes, materials, emitters).specs;
        let patch_size = resolved_patch_size(&specs, resolution);
        let patches = patch_count(&specs, patch_size);
        let m = subdivision.max(1) as u64;
        MeshSize { patch_size, patches, elements: patches.saturating_mul(m * m) }
    }

    /// Meshes every shape. `subdivision` m ≥ 1 splits each patch into m²
    /// elements.
    pub fn build(
        shapes: &[Shape],
        materials: &[Material],
        emitters: &[Emitter],
        resolution: Resolution,
        subdivision: u32,
    ) -> Self {
        let description = describe(shapes, materials, emitters);
        let patch_size = resolved_patch_size(&description.specs, resolution);
        let m = subdivision.max(1);
        let mut mesh = RadiosityMesh {
            positions: Vec::new(),
            elements: Vec::new(),
            patches: Vec::new(),
            patch_size,
            subdivision: m,
            warnings: description.warnings,
            shapes: description.shapes,
            bases: Vec::with_capacity(description.specs.len()),
            cell_elements: Vec::new(),
        };
        // Sphere tessellations: radius scale that gives the analytic area.
        let mut radius_scale = vec![1.0f32; description.specs.len()];
        for &(first, count, target) in &description.rescale {
            let mut area = 0.0f64;
            let mut sides = 0;
            for spec in &description.specs[first..first + count] {
                if spec.back {
                    continue;
                }
                sides += 1;
                let n = subdivisions(spec, patch_size) * m;
                area += base_area(spec, n) as f64;
            }
            if sides > 0 && area > 0.0 {
                let s = (target as f64 / area).sqrt() as f32;
                radius_scale[first..first + count].iter_mut().for_each(|r| *r = s);
            }
        }
        let mut welder: HashMap<WeldKey, Vec<(Vec3, u32)>> = HashMap::new();
        for (b, spec) in description.specs.iter().enumerate() {
            let n = subdivisions(spec, patch_size);
            let grid = n * m;
            let surface = match spec.surface {
                Surface::Sphere { center, radius } => Surface::Sphere { center, radius: radius * radius_scale[b] },
                s => s,
            };
            // Welded vertex ids of the grid points.
            let mut ids = Vec::with_capacity(((grid + 1) * (grid + 2) / 2) as usize);
            for i in 0..=grid {
                for j in 0..=grid - i {
                    let p = map_point(surface, grid_point(&spec.corners, i, j, grid));
                    let key = (spec.shape, spec.back, p.to_array().map(f32::to_bits));
                    let bucket = welder.entry(key).or_default();
                    // A sphere is smooth everywhere; mesh faces join a vertex when
                    // their normal is within the crease angle of a face already on it.
                    let smooth = matches!(spec.surface, Surface::Sphere { .. });
                    let id = match bucket.iter().find(|(n, _)| smooth || n.dot(spec.normal) > CREASE_COS) {
                        Some(&(_, id)) => id,
                        None => {
                            let id = mesh.positions.len() as u32;
                            mesh.positions.push(p);
                            id
                        }
                    };
                    bucket.push((spec.normal, id));
                    ids.push(id);
                }
            }
            // Index of grid point (i, j) in `ids`: rows of length grid + 1 − i.
            let point = |i: u32, j: u32| ids[(i * (grid + 1) - i * (i.saturating_sub(1)) / 2 + j) as usize];
            // Elements with their patch (cell of the coarse grid n).
            let mut cells: Vec<(u32, u32, [u32; 3])> = Vec::with_capacity((grid * grid) as usize);
            for i in 0..grid {
                for j in 0..grid - i {
                    let (ci, cj, a, bb) = (i / m, j / m, i % m, j % m);
                    let up_patch = cell_index(ci, cj, a + bb < m, n);
                    cells.push((
                        up_patch,
                        cell_index(i, j, true, grid),
                        [point(i, j), point(i + 1, j), point(i, j + 1)],
                    ));
                    if i + j + 1 < grid {
                        let down_patch = cell_index(ci, cj, a + bb + 2 <= m, n);
                        cells.push((
                            down_patch,
                            cell_index(i, j, false, grid),
                            [point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)],
                        ));
                    }
                }
            }
            cells.sort_unstable_by_key(|&(patch, cell, _)| (patch, cell));
            let first_cell = mesh.cell_elements.len() as u32;
            mesh.cell_elements.resize(mesh.cell_elements.len() + (grid * grid) as usize, u32::MAX);
            let patch_base = mesh.patches.len() as u32;
            let mut current: Option<u32> = None;
            for &(patch_local, cell, vertices) in &cells {
                if current != Some(patch_local) {
                    current = Some(patch_local);
                    let e = mesh.elements.len() as u32;
                    mesh.patches.push(Patch {
                        elements: e..e,
                        area: 0.0,
                        centroid: Vec3::ZERO,
                        normal: Vec3::ZERO,
                        reflectance: spec.reflectance,
                        emission: spec.emission,
                        shape: spec.shape,
                    });
                }
                let patch = mesh.patches.len() as u32 - 1;
                let [p0, p1, p2] = vertices.map(|v| mesh.positions[v as usize]);
                let cross = (p1 - p0).cross(p2 - p0);
                let area = 0.5 * cross.length();
                let normal = match surface {
                    Surface::Flat => spec.normal,
                    Surface::Sphere { .. } => {
                        let n = cross.normalize_or_zero();
                        if n.dot(spec.normal) < 0.0 {
                            -n
                        } else {
                            n
                        }
                    }
                };
                let e = mesh.elements.len() as u32;
                mesh.cell_elements[(first_cell + cell) as usize] = e;
                mesh.elements.push(Element { vertices, patch, area, normal, centroid: (p0 + p1 + p2) / 3.0 });
                mesh.patches[patch as usize].elements.end = e + 1;
            }
            debug_assert_eq!(mesh.patches.len() as u32 - patch_base, n * n);
            mesh.bases.push(Base { corners: spec.corners, grid, first_cell });
        }
        for patch in &mut mesh.patches {
            let (mut area, mut centroid, mut normal) = (0.0f64, glam::DVec3::ZERO, glam::DVec3::ZERO);
            for e in &mesh.elements[patch.elements.start as usize..patch.elements.end as usize] {
                area += e.area as f64;
                centroid += e.centroid.as_dvec3() * e.area as f64;
                normal += e.normal.as_dvec3() * e.area as f64;
            }
            patch.area = area as f32;
            patch.centroid = if area > 0.0 { (centroid / area).as_vec3() } else { Vec3::ZERO };
            patch.normal = normal.normalize_or_zero().as_vec3();
        }
        mesh
    }

    /// Total area of all elements.
    pub fn total_area(&self) -> f64 {
        self.elements.iter().map(|e| e.area as f64).sum()
    }

    /// The three vertex positions of element `e`.
    #[inline]
    pub fn element_vertices(&self, e: u32) -> [Vec3; 3] {
        self.elements[e as usize].vertices.map(|v| self.positions[v as usize])
    }

    /// The element a scene hit lies in (None on the back of a one-sided
    /// surface), with the hit's barycentric weights of the element's three
    /// vertices.
    pub fn locate(&self, si: &SurfaceInteraction) -> Option<(u32, [f32; 3])> {
        let shape = self.shapes.get(si.shape as usize)?;
        let front = si.n.dot(si.wi) > 0.0;
        let first = if front { shape.front? } else { shape.back? };
        let (local, b1, b2) = match shape.kind {
            ShapeKind::Mesh => (si.triangle, si.barycentric.x, si.barycentric.y),
            ShapeKind::Sphere { center } => {
                let d = si.p - center;
                let mut best = (0u32, f32::NEG_INFINITY);
                for f in 0..20u32 {
                    let c = &self.bases[(first + f) as usize].corners;
                    let face_dir = c[0] + c[1] + c[2] - 3.0 * center;
                    let score = face_dir.dot(d);
                    if score > best.1 {
                        best = (f, score);
                    }
                }
                let c = &self.bases[(first + best.0) as usize].corners;
                let (b1, b2) = ray_plane_barycentrics(center, d, c);
                (best.0, b1, b2)
            }
            ShapeKind::Disk { disk, scale } => {
                let l = disk.local_xy(si.p);
                let angle = 2.0 * PI / DISK_SECTORS as f32;
                let mut phi = l.y.atan2(l.x);
                if phi < 0.0 {
                    phi += 2.0 * PI;
                }
                let k = ((phi / angle) as u32).min(DISK_SECTORS - 1);
                let (a0, a1) = (k as f32 * angle, (k + 1) as f32 * angle);
                let b = Vec2::new(a0.cos(), a0.sin()) * scale;
                let c = Vec2::new(a1.cos(), a1.sin()) * scale;
                let det = b.x * c.y - b.y * c.x;
                let b1 = (l.x * c.y - l.y * c.x) / det;
                let b2 = (b.x * l.y - b.y * l.x) / det;
                let s = b1 + b2;
                let (b1, b2) = if s > 1.0 { (b1 / s, b2 / s) } else { (b1, b2) };
                (k, b1, b2)
            }
        };
        let base = self.bases.get((first + local) as usize)?;
        let (cell, weights) = grid_cell(b1, b2, base.grid);
        let e = self.cell_elements[(base.first_cell + cell) as usize];
        if e == u32::MAX {
            return None;
        }
        if let ShapeKind::Sphere { center } = shape.kind {
            // The element is the flat triangle between projected grid points:
            // weights where the radial ray meets it.
            let (w1, w2) = ray_plane_barycentrics(center, si.p - center, &self.element_vertices(e));
            let (w1, w2) = (w1.max(0.0), w2.max(0.0));
            let s = (w1 + w2).max(1.0);
            let (w1, w2) = (w1 / s, w2 / s);
            return Some((e, [1.0 - w1 - w2, w1, w2]));
        }
        Some((e, weights))
    }

    /// The mesh as one triangle soup (for visibility rays through a BVH).
    pub fn triangle_soup(&self) -> crate::geometry::TriangleMesh {
        let triangles = self.elements.iter().map(|e| e.vertices).collect();
        crate::geometry::TriangleMesh::new(self.positions.clone(), None, None, triangles, false)
    }
}

/// Barycentrics (of corners 1 and 2) where the ray center + t·d meets the
/// plane of the triangle `c`.
fn ray_plane_barycentrics(center: Vec3, d: Vec3, c: &[Vec3; 3]) -> (f32, f32) {
    let e1 = c[1] - c[0];
    let e2 = c[2] - c[0];
    let n = e1.cross(e2);
    let denom = n.dot(d);
    let t = if denom != 0.0 { n.dot(c[0] - center) / denom } else { 0.0 };
    let q = center + d * t - c[0];
    // Solve q = b1 e1 + b2 e2 by the normal equations.
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (q1, q2) = (q.dot(e1), q.dot(e2));
    let det = d11 * d22 - d12 * d12;
    ((q1 * d22 - q2 * d12) / det, (q2 * d11 - q1 * d12) / det)
}

/// Area of a base triangle subdivided n times after its surface mapping.
fn base_area(spec: &BaseSpec, n: u32) -> f32 {
    match spec.surface {
        Surface::Flat => 0.5 * (spec.corners[1] - spec.corners[0]).cross(spec.corners[2] - spec.corners[0]).length(),
        Surface::Sphere { .. } => {
            let mut area = 0.0f32;
            let p = |i, j| map_point(spec.surface, grid_point(&spec.corners, i, j, n));
            for i in 0..n {
                for j in 0..n - i {
                    area += 0.5 * (p(i + 1, j) - p(i, j)).cross(p(i, j + 1) - p(i, j)).length();
                    if i + j + 1 < n {
                        area += 0.5 * (p(i + 1, j + 1) - p(i + 1, j)).cross(p(i, j + 1) - p(i + 1, j)).length();
                    }
                }
            }
            area
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::Diffuse;
    use crate::geometry::{Sphere, TriangleMesh};
    use crate::math::Frame;

    fn square(flip: bool) -> Shape {
        let positions = vec![
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0),
        ];
        let mesh = TriangleMesh::new(positions, None, None, vec![[0, 1, 2], [2, 3, 0]], flip);
        Shape { geometry: ShapeGeometry::Mesh(mesh), material: 0, emitter: None }
    }

    fn white(two_sided: bool) -> Vec<Material> {
        vec![Material::new(Bsdf::Diffuse(Diffuse { reflectance: Rgb::splat(0.5) }), two_sided)]
    }

    #[test]
    fn grid_cells_are_indexed_compactly() {
        for n in 1..7 {
            let mut seen = vec![false; (n * n) as usize];
            for i in 0..n {
                for j in 0..n - i {
                    seen[cell_index(i, j, true, n) as usize] = true;
                    if i + j + 1 < n {
                        seen[cell_index(i, j, false, n) as usize] = true;
                    }
                }
            }
            assert!(seen.iter().all(|&s| s), "n = {n}");
        }
    }

    #[test]
    fn square_meshes_with_welded_diagonal_and_bounded_edges() {
        let mesh = RadiosityMesh::build(&[square(false)], &white(false), &[], Resolution::PatchSize(0.5), 1);
        // Diagonal 2√2 / 0.5 → n = 6 per triangle: 2·36 patches, a 7×7 grid of vertices.
        assert_eq!(mesh.patches.len(), 72);
        assert_eq!(mesh.positions.len(), 49);
        assert!((mesh.total_area() - 4.0).abs() < 1e-5);
        for e in 0..mesh.elements.len() as u32 {
            let [a, b, c] = mesh.element_vertices(e);
            for len in [(b - a).length(), (c - b).length(), (a - c).length()] {
                assert!(len <= 0.5 + 1e-6);
            }
        }
    }

    #[test]
    fn elements_group_into_patches() {
        let mesh = RadiosityMesh::build(&[square(false)], &white(false), &[], Resolution::PatchSize(1.0), 3);
        let n = 3; // ⌈2√2⌉
        assert_eq!(mesh.patches.len(), 2 * n * n);
        assert_eq!(mesh.elements.len(), 2 * n * n * 9);
        for (p, patch) in mesh.patches.iter().enumerate() {
            assert_eq!(patch.elements.len(), 9);
            for e in patch.elements.clone() {
                assert_eq!(mesh.elements[e as usize].patch, p as u32);
            }
            let expected = 4.0 / mesh.patches.len() as f32;
            assert!((patch.area - expected).abs() < 1e-5 * expected.max(1.0));
        }
    }

    #[test]
    fn planned_size_is_the_built_size() {
        for (resolution, m) in
            [(Resolution::PatchSize(1.0), 3), (Resolution::PatchCount(500), 2), (Resolution::PatchSize(0.1), 1)]
        {
            let (shapes, materials) = ([square(false)], white(false));
            let planned = RadiosityMesh::planned_size(&shapes, &materials, &[], resolution, m);
            let mesh = RadiosityMesh::build(&shapes, &materials, &[], resolution, m);
            let built = MeshSize {
                patch_size: mesh.patch_size,
                patches: mesh.patches.len() as u64,
                elements: mesh.elements.len() as u64,
            };
            assert_eq!(planned, built, "{resolution:?}, subdivision {m}");
        }
    }

    #[test]
    fn patch_count_is_reached() {
        for target in [100, 1000, 5000] {
            let mesh = RadiosityMesh::build(&[square(false)], &white(false), &[], Resolution::PatchCount(target), 1);
            let count = mesh.patches.len() as f64;
            assert!(count >= target as f64 && count < 1.3 * target as f64 + 10.0, "{target}: {count}");
        }
    }

    fn hit_at(shape: u32, p: Vec3, n: Vec3, from: Vec3, triangle: u32, bary: Vec2) -> SurfaceInteraction {
        SurfaceInteraction {
            t: 1.0,
            p,
            p_error: Vec3::ZERO,
            n,
            shading: Frame::from_normal(n),
            wi: (from - p).normalize(),
            shape,
            triangle,
            barycentric: bary,
        }
    }

    #[test]
    fn mesh_hits_locate_the_element_that_contains_them() {
        let shapes = [square(false)];
        let mesh = RadiosityMesh::build(&shapes, &white(true), &[], Resolution::PatchSize(0.3), 2);
        let ShapeGeometry::Mesh(m) = &shapes[0].geometry else { unreachable!() };
        let mut rng = crate::sampling::Pcg32::new(1, 2);
        for _ in 0..500 {
            let t = (rng.next_u32() % 2) as usize;
            let (b1, b2) = (rng.next_f32(), rng.next_f32());
            let (b1, b2) = if b1 + b2 > 1.0 { (1.0 - b1, 1.0 - b2) } else { (b1, b2) };
            let [p0, p1, p2] = m.vertices(t);
            let p = p0 * (1.0 - b1 - b2) + p1 * b1 + p2 * b2;
            for side in [1.0f32, -1.0] {
                let si = hit_at(0, p, Vec3::Z, p + Vec3::new(0.1, 0.2, side), t as u32, Vec2::new(b1, b2));
                let (e, w) = mesh.locate(&si).unwrap();
                let [a, b, c] = mesh.element_vertices(e);
                let q = a * w[0] + b * w[1] + c * w[2];
                assert!((q - p).length() < 1e-5, "{q} vs {p}");
                assert!(w.iter().all(|&x| x >= -1e-5));
                assert!((mesh.elements[e as usize].normal.z - side).abs() < 1e-6, "side");
            }
        }
    }

    #[test]
    fn sphere_hits_locate_their_element_and_area_is_conserved() {
        let sphere = Sphere {
            center: Vec3::new(0.5, -0.2, 0.1),
            radius: 2.0,
            flip_normals: true,
            to_object: glam::Mat3::IDENTITY,
        };
        let shapes = [Shape { geometry: ShapeGeometry::Sphere(sphere), material: 0, emitter: None }];
        let mesh = RadiosityMesh::build(&shapes, &white(false), &[], Resolution::PatchSize(0.8), 1);
        assert!((mesh.total_area() - sphere.area() as f64).abs() < 1e-4 * sphere.area() as f64);
        let mut rng = crate::sampling::Pcg32::new(3, 4);
        for _ in 0..500 {
            let d = crate::sampling::warp::sample_uniform_sphere(Vec2::new(rng.next_f32(), rng.next_f32()));
            let p = sphere.center + d * sphere.radius;
            let si = hit_at(0, p, -d, sphere.center, 0, Vec2::ZERO);
            let (e, w) = mesh.locate(&si).unwrap();
            let [a, b, c] = mesh.element_vertices(e);
            // The element's radial cone contains the direction.
            let q = a * w[0] + b * w[1] + c * w[2];
            assert!((q - sphere.center).normalize().dot(d) > 1.0 - 1e-6);
            assert!(w.iter().all(|&x| x >= -1e-3), "{w:?}");
            assert!(mesh.elements[e as usize].normal.dot(d) < 0.0, "inward normals");
            // Back side (outside) has no patches on a one-sided sphere.
            let outside = hit_at(0, p, -d, p + d, 0, Vec2::ZERO);
            assert!(mesh.locate(&outside).is_none());
        }
        // Every vertex of a tessellated sphere is shared by ≥ 4 elements (closed surface, welded).
        let mut valence = vec![0; mesh.positions.len()];
        for e in &mesh.elements {
            for v in e.vertices {
                valence[v as usize] += 1;
            }
        }
        let low: Vec<_> =
            valence.iter().enumerate().filter(|(_, &v)| v < 4).map(|(i, v)| (mesh.positions[i], *v)).collect();
        assert!(
            low.is_empty(),
            "welded closed surface: {} of {} vertices: {:?}",
            low.len(),
            valence.len(),
            &low[..low.len().min(5)]
        );
    }

    #[test]
    fn disk_hits_locate_their_element() {
        let m = glam::DAffine3::from_scale_rotation_translation(
            glam::DVec3::new(2.0, 1.0, 1.0),
            glam::DQuat::from_rotation_x(0.3),
            glam::DVec3::new(0.0, 1.0, -2.0),
        );
        let disk = Disk::new(m, false).unwrap();
        let shapes = [Shape { geometry: ShapeGeometry::Disk(disk), material: 0, emitter: None }];
        let mesh = RadiosityMesh::build(&shapes, &white(false), &[], Resolution::PatchSize(0.25), 1);
        assert!((mesh.total_area() - disk.area as f64).abs() < 1e-4 * disk.area as f64);
        let mut rng = crate::sampling::Pcg32::new(5, 6);
        for _ in 0..300 {
            let l = crate::sampling::warp::sample_concentric_disk(Vec2::new(rng.next_f32(), rng.next_f32())) * 0.95;
            let p = disk.point(l);
            let si = hit_at(0, p, disk.normal, p + disk.normal, 0, Vec2::ZERO);
            let (e, w) = mesh.locate(&si).unwrap();
            let [a, b, c] = mesh.element_vertices(e);
            assert!((a * w[0] + b * w[1] + c * w[2] - p).length() < 1e-4);
        }
    }
}
