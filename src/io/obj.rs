//! Wavefront OBJ meshes, read by tobj into [`MeshData`]: all objects and
//! groups become one mesh, polygons are fan-triangulated and uvs are
//! flipped (`v ← 1 − v`) as Mitsuba 3's `obj.cpp` does with its default
//! `flip_tex_coords = true` ("for consistence with the Mitsuba 1
//! behavior"). Normals are stored as written (the scene builder normalizes
//! them after `to_world`).
//!
//! # What tobj 4.0.5 loses, and the pre-pass that recovers it
//!
//! tobj parses every number; this module does not parse them again. But
//! tobj loses two things the loader needs:
//!
//! * **where** a problem is: its errors name no line or column;
//! * **face indices it cannot represent**: a texture coordinate or normal
//!   index 0 becomes "no index" (silently), and a huge relative index
//!   overflows (a panic in debug builds, a wrong vertex in release builds).
//!
//! So before tobj runs, one pre-pass reads only the first word of each line
//! (counting `v`, `vt`, `vn` lines) and the indices of `f` lines, checking
//! that each exists, with line and column in its error. When tobj rejects
//! the file, the same check, this time also parsing the numbers of `v`,
//! `vt` and `vn` lines (3, 2 and 3 of them), runs once more to say on which
//! line; only the error path pays for it. MTL files are never read (tobj's
//! MTL parser can panic on short `Kd` lines, and materials come from the
//! scene).

use std::path::Path;

use glam::{Vec2, Vec3};

use crate::diagnostic::Result;

use super::mesh::{at_file, at_line, column_of, read_mesh_file, MeshData};

/// Loads a Wavefront OBJ file (see the module documentation).
///
/// The file is read as UTF-8, invalid bytes being replaced (they can only
/// matter in names and comments).
pub fn load_obj(path: &Path) -> Result<MeshData> {
    let bytes = read_mesh_file(path)?;
    load_obj_from_str(&String::from_utf8_lossy(&bytes), path)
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
    // The first problem in the file, with its line: the full check, numbers
    // included (run only on the error path).
    let locate = || check_obj(text, path, Numbers::Check).err();
    // The pre-pass checks the face indices only; tobj parses the numbers.
    if let Err(e) = check_obj(text, path, Numbers::Skip) {
        return Err(locate().unwrap_or(e));
    }
    let mut reader = text.as_bytes();
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &tobj::GPU_LOAD_OPTIONS, |_| Err(tobj::LoadError::OpenFileFailed))
            .map_err(|e| locate().unwrap_or_else(|| at_file(path, format!("invalid OBJ file: {e}"))))?;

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

    // No faces: an empty mesh, which the shape skips with a warning.
    Ok(MeshData { positions, normals: all_normals.then_some(normals), uvs: any_uvs.then_some(uvs), triangles })
}

/// Whether [`check_obj`] parses the numbers of `v`, `vt` and `vn` lines.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Numbers {
    /// Only count the lines (tobj parses the numbers).
    Skip,
    /// Check them too, to locate an error tobj reported.
    Check,
}

/// Checks OBJ text with line and column in its errors: every index of every
/// face must exist (positive indices count from the start of the file,
/// negative ones back from the line) and, with [`Numbers::Check`], `v`,
/// `vt` and `vn` lines must start with 3, 2 and 3 numbers.
fn check_obj(text: &str, path: &Path, numbers_too: Numbers) -> Result<()> {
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
        if numbers_too == Numbers::Skip {
            seen[kind] += 1;
            continue;
        }
        let mut found = 0;
        for word in words.by_ref().take(numbers) {
            if word.parse::<f32>().is_err() {
                return Err(at_line(
                    path,
                    line_no,
                    column_of(line.as_bytes(), word.as_bytes()),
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
    let err =
        |part: &str, message: String| Err(at_line(path, line_no, column_of(line.as_bytes(), part.as_bytes()), message));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::mesh::{area, assert_err, fuzz, shared_mesh};

    fn obj(text: &str) -> Result<MeshData> {
        load_obj_from_str(text, Path::new("test.obj"))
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

    #[test]
    fn obj_bad_indices() {
        let base = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let cases: [(&str, &str, &[&str]); 9] = [
            ("f 1 2 4\n", "test.obj:4:7", &["vertex 4", "only 3 vertices"]),
            ("f 1 2 0\n", "test.obj:4:7", &["index 0"]),
            ("f -1 -2 -4\n", "test.obj:4:9", &["vertex -4", "only 3"]),
            ("f 1/1 2/1 3/1\n", "test.obj:4:5", &["texture coordinate 1", "only 0"]),
            ("vn 0 0 1\nf 1//1 2//-9223372036854775807 3//1\n", "test.obj:5:11", &["normal -9223372036854775807"]),
            ("vt 0 0\nf 1/-9223372036854775808 2/1 3/1\n", "test.obj:5:5", &["texture coordinate"]),
            ("f 1 2 x\n", "test.obj:4:7", &["invalid index 'x'"]),
            ("f 1 2 3/1/1/1\n", "test.obj:4:7", &["invalid OBJ face vertex"]),
            ("f 1 2 /1\n", "test.obj:4:7", &["no vertex index"]),
        ];
        for (faces, at, parts) in cases {
            assert_err(obj(&format!("{base}{faces}")), at, parts);
        }
        assert_err(obj("v 0 0\nf 1 1 1\n"), "test.obj:1:6", &["'v' line has 2 numbers, expected 3"]);
        assert_err(obj("v 0 0 zero\n"), "test.obj:1:7", &["invalid number 'zero'"]);
    }

    #[test]
    fn missing_empty_and_faceless_files() {
        let err = load_obj(Path::new("/nonexistent/dir/missing.obj"));
        assert_err(err, "missing.obj", &["cannot open mesh file"]);
        // Faceless files are empty meshes (the shape skips them with a warning).
        assert!(obj("").unwrap().triangles.is_empty());
        assert!(obj("v 0 0 0\nv 1 0 0\nl 1 2\n").unwrap().triangles.is_empty());
    }

    /// Errors tobj finds (it parses the numbers) are located by the check
    /// that runs after it; those the check does not know keep tobj's words.
    #[test]
    fn errors_found_by_tobj() {
        // A bad number after a bad index: the first problem in the file wins.
        let err = obj("v 0 0 0\nv 1 0 x\nv 0 1 0\nf 1 2 9\n");
        assert_err(err, "test.obj:2:7", &["invalid number 'x'"]);
        let err = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5\nf 1 2 3\n");
        assert_err(err, "test.obj:4:", &["'vt' line has 1 numbers, expected 2"]);
        let err = obj("v 0 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        assert_err(err, "test.obj", &["invalid OBJ file: scaling (w) by zero"]);
    }

    /// Every prefix of a valid file, and many files with random bytes
    /// changed, load or fail without panicking.
    #[test]
    fn fuzz_no_panics() {
        let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf -1 -2 -3\n".to_vec();
        fuzz(&[text], |bytes| {
            let _ = load_obj_from_str(&String::from_utf8_lossy(bytes), Path::new("fuzz.obj"));
        });
    }
}
