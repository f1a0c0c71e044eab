//! Meshes penumbra makes itself: Mitsuba 3's built-in `cube` and
//! `rectangle` (`src/shapes/{cube,rectangle}.cpp`), and vertex normals for
//! meshes whose files have none ([`compute_vertex_normals`]). Meshes from
//! files are read by [`crate::io::ply`] and [`crate::io::obj`].

use glam::{Vec2, Vec3};

pub use crate::io::MeshData;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::mesh::{area, shared_mesh};

    #[test]
    fn bunny_normals() {
        let Some(path) = shared_mesh("bunny.ply") else {
            return;
        };
        let mut mesh = crate::io::ply::load_ply(&path).unwrap();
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
