//! Mitsuba's `.serialized` meshes, format versions 3 and 4: what Mitsuba
//! 3.9.1's `serialized` shape reads (src/shapes/serialized.cpp), into
//! [`MeshData`].
//!
//! # Layout (little endian)
//!
//! A file is one or more meshes back to back, then a dictionary:
//!
//! | bytes | content |
//! |---|---|
//! | `u16` | format identifier `0x041C` |
//! | `u16` | version, 3 or 4 |
//! | … | a zlib stream (DEFLATE with zlib's header and Adler-32) holding the mesh below |
//! | (repeated) | the next mesh: identifier, version, zlib stream |
//! | `u64` × n (version 4), `u32` × n (version 3) | file offset of each mesh (the first is 0) |
//! | `u32` | n, the number of meshes |
//!
//! Inside a mesh's zlib stream:
//!
//! | bytes | content |
//! |---|---|
//! | `u32` | flags: `0x0001` vertex normals, `0x0002` texture coordinates, `0x0008` vertex colors, `0x0010` face normals, `0x1000` single, `0x2000` double precision |
//! | bytes up to a NUL | the shape's name (version 4 only) |
//! | `u64`, `u64` | V vertices, F triangles |
//! | 3V floats | positions (`f32`, or `f64` with `0x2000`) |
//! | 3V floats | normals (with `0x0001`) |
//! | 2V floats | texture coordinates (with `0x0002`) |
//! | 3V floats | colors (with `0x0008`; skipped, as Mitsuba does) |
//! | 3F `u32` | vertex indices of each triangle |
//!
//! As in Mitsuba: the dictionary is read only for a `shape_index` other than
//! 0 (mesh 0 starts at byte 0); the name and the stored face-normals flag
//! are not used (Mitsuba 3.9.1 takes `face_normals` from the scene only);
//! normals and uvs are returned as stored (the shape normalizes and
//! transforms them; uvs are not flipped).
//!
//! # Robustness
//!
//! No input makes this reader panic or allocate without bound. The counts V
//! and F are checked before any allocation against what the compressed bytes
//! after the header can decompress to (DEFLATE expands at most
//! [`MAX_DEFLATE_RATIO`]:1), so the decompressed length is bounded by the
//! file's size; [`SerializedFile::payload_bytes`] gives it to the caller for a
//! memory check before [`SerializedFile::read`]. Vertex indices are checked
//! (Mitsuba does not), and the stream's Adler-32 checksum is verified after
//! the last index. Unlike Mitsuba, a `shape_index` equal to the number of
//! meshes is an error (3.9.1 checks `>` and reads garbage).

use std::io::{self, Read};
use std::path::{Path, PathBuf};

use flate2::read::ZlibDecoder;
use glam::{Vec2, Vec3};

use crate::diagnostic::{Diagnostic, Result};

use super::mesh::{at_file, read_mesh_file, MeshData};

/// The file format identifier, the first `u16` of every mesh.
pub const FORMAT_ID: u16 = 0x041C;
/// The format versions read (Mitsuba 3.9.1 reads these two).
const VERSIONS: [u16; 2] = [3, 4];
const HAS_NORMALS: u32 = 0x0001;
const HAS_TEXCOORDS: u32 = 0x0002;
const HAS_COLORS: u32 = 0x0008;
const DOUBLE_PRECISION: u32 = 0x2000;
/// DEFLATE's largest expansion: one compressed byte yields at most this many
/// bytes (zlib's technical details: "the maximum compression factor").
pub const MAX_DEFLATE_RATIO: u64 = 1032;
/// Longest shape name read (version 4), in bytes.
const MAX_NAME_BYTES: usize = 1 << 16;
/// Bytes decoded per read of the stream.
const CHUNK_BYTES: usize = 1 << 16;

/// One mesh of a `.serialized` file, its header read and checked, ready to
/// be decoded by [`Self::read`].
#[derive(Debug)]
pub struct SerializedFile {
    path: PathBuf,
    bytes: Vec<u8>,
    /// Which mesh of the file.
    shape_index: u32,
    /// Where its zlib stream starts.
    stream_start: usize,
    version: u16,
    flags: u32,
    /// V.
    pub vertex_count: u64,
    /// F.
    pub triangle_count: u64,
}

impl SerializedFile {
    /// Reads the file and the header of mesh `shape_index`; checks the format
    /// identifier, the version, the dictionary (for a `shape_index` other than
    /// 0) and that the counts fit in what the compressed stream can hold.
    pub fn open(path: &Path, shape_index: u32) -> Result<Self> {
        Self::from_bytes(read_mesh_file(path)?, path, shape_index)
    }

    /// Like [`Self::open`], for a file's bytes held in memory; `path` names it
    /// in errors.
    pub fn from_bytes(bytes: Vec<u8>, path: &Path, shape_index: u32) -> Result<Self> {
        let version = check_header(&bytes, 0, path)?;
        let start = if shape_index == 0 { 0 } else { mesh_offset(&bytes, version, shape_index, path)? };
        let mut file = SerializedFile {
            path: path.to_path_buf(),
            bytes,
            shape_index,
            stream_start: start + 4,
            version,
            flags: 0,
            vertex_count: 0,
            triangle_count: 0,
        };
        let header_bytes;
        (file.flags, file.vertex_count, file.triangle_count, header_bytes) = {
            let mut stream = file.stream();
            let flags = stream.u32("the flags")?;
            if version == 4 {
                stream.skip_name()?;
            }
            let vertex_count = stream.u64("the vertex count")?;
            let triangle_count = stream.u64("the triangle count")?;
            (flags, vertex_count, triangle_count, stream.decoded)
        };
        file.check_counts(header_bytes)?;
        Ok(file)
    }

    /// The mesh's decompressed size in bytes (header excluded).
    pub fn payload_bytes(&self) -> u64 {
        let float = if self.flags & DOUBLE_PRECISION != 0 { 8 } else { 4 };
        let mut per_vertex = 3;
        for (flag, floats) in [(HAS_NORMALS, 3), (HAS_TEXCOORDS, 2), (HAS_COLORS, 3)] {
            if self.flags & flag != 0 {
                per_vertex += floats;
            }
        }
        self.vertex_count.saturating_mul(per_vertex * float).saturating_add(self.triangle_count.saturating_mul(12))
    }

    /// Refuses counts the file cannot hold: more than 2³² − 1 vertices or
    /// triangles (indices are `u32`), or more data than the compressed bytes
    /// after the header decompress to.
    fn check_counts(&self, header_bytes: u64) -> Result<()> {
        let (v, f) = (self.vertex_count, self.triangle_count);
        if v > u32::MAX as u64 || f > u32::MAX as u64 {
            return Err(self.error(format!(
                "declares {v} vertices and {f} triangles; at most 2^32 - 1 of each are supported (corrupt file?)"
            )));
        }
        let compressed = (self.bytes.len() - self.stream_start) as u64;
        let at_most = compressed.saturating_mul(MAX_DEFLATE_RATIO);
        let payload = self.payload_bytes();
        if payload.saturating_add(header_bytes) > at_most {
            return Err(self.error(format!(
                "truncated file: it declares {v} vertices and {f} triangles ({payload} bytes), more than \
                 the {compressed} compressed bytes after the mesh's header can hold"
            )));
        }
        Ok(())
    }

    /// Decodes the mesh: positions, normals and uvs if stored (colors are
    /// skipped), triangles with every index checked against V.
    pub fn read(self) -> Result<MeshData> {
        let mut stream = self.stream();
        stream.u32("the flags")?;
        if self.version == 4 {
            stream.skip_name()?;
        }
        stream.u64("the vertex count")?;
        stream.u64("the triangle count")?;
        let vertices = self.vertex_count as usize;
        let double = self.flags & DOUBLE_PRECISION != 0;
        let positions = stream.vec3s(vertices, double, "the vertex positions")?;
        let normals =
            if self.flags & HAS_NORMALS != 0 { Some(stream.vec3s(vertices, double, "the normals")?) } else { None };
        let uvs = if self.flags & HAS_TEXCOORDS != 0 {
            let mut uvs = Vec::with_capacity(vertices);
            stream.floats(2 * vertices, double, "the texture coordinates", |f| uvs.push(f))?;
            Some(uvs.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect())
        } else {
            None
        };
        if self.flags & HAS_COLORS != 0 {
            stream.skip(3 * vertices as u64 * if double { 8 } else { 4 }, "the vertex colors")?;
        }
        let mut indices = Vec::with_capacity(3 * self.triangle_count as usize);
        stream.read_chunks(12 * self.triangle_count, 4, "the triangles", |b| {
            indices.push(u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        })?;
        if let Some(at) = indices.iter().position(|&i| i as u64 >= self.vertex_count) {
            return Err(self.error(format!(
                "triangle {}: vertex index {} is out of range (the mesh has {} vertices)",
                at / 3,
                indices[at],
                self.vertex_count
            )));
        }
        stream.check_end()?;
        let triangles = indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        Ok(MeshData { positions, normals, uvs, triangles })
    }

    /// The mesh's zlib stream, from its start.
    fn stream(&self) -> MeshStream<'_> {
        MeshStream { decoder: ZlibDecoder::new(&self.bytes[self.stream_start..]), file: self, decoded: 0 }
    }

    /// An error about this mesh of the file.
    fn error(&self, message: impl AsRef<str>) -> Diagnostic {
        at_file(&self.path, format!("shape_index {}: {}", self.shape_index, message.as_ref()))
    }
}

/// Loads mesh `shape_index` of a `.serialized` file (without a memory check:
/// see [`SerializedFile::payload_bytes`]).
pub fn load_serialized(path: &Path, shape_index: u32) -> Result<MeshData> {
    SerializedFile::open(path, shape_index)?.read()
}

/// Checks the format identifier and version at byte `at`; the version.
fn check_header(bytes: &[u8], at: usize, path: &Path) -> Result<u16> {
    let Some(header) = bytes.get(at..at + 4) else {
        return Err(at_file(
            path,
            format!("truncated file: no serialized mesh header at byte {at} (the file has {} bytes)", bytes.len()),
        ));
    };
    let format = u16::from_le_bytes([header[0], header[1]]);
    let version = u16::from_le_bytes([header[2], header[3]]);
    if format != FORMAT_ID {
        return Err(at_file(
            path,
            format!("not a Mitsuba serialized mesh: format identifier 0x{format:04X} at byte {at}, expected 0x041C"),
        ));
    }
    if !VERSIONS.contains(&version) {
        return Err(at_file(
            path,
            format!("unsupported serialized format version {version} at byte {at} (supported: 3, 4)"),
        ));
    }
    Ok(version)
}

/// The byte offset of mesh `shape_index` from the end-of-file dictionary
/// (`u64` offsets in version 4, `u32` in version 3, then the `u32` count),
/// with the mesh's own header checked.
fn mesh_offset(bytes: &[u8], version: u16, shape_index: u32, path: &Path) -> Result<usize> {
    let len = bytes.len();
    let no_dictionary = || at_file(path, format!("truncated file: no end-of-file dictionary ({len} bytes)"));
    let count_bytes = bytes.get(len.saturating_sub(4)..).filter(|b| b.len() == 4).ok_or_else(no_dictionary)?;
    let count = u32::from_le_bytes([count_bytes[0], count_bytes[1], count_bytes[2], count_bytes[3]]);
    if shape_index >= count {
        return Err(at_file(
            path,
            format!(
                "shape_index {shape_index} is out of range: the file has {count} meshes (shape_index 0 to {})",
                count as i64 - 1
            ),
        ));
    }
    let entry = if version == 4 { 8 } else { 4 };
    let table = (count as usize).checked_mul(entry).filter(|&t| t + 4 <= len).ok_or_else(|| {
        at_file(path, format!("truncated file: its dictionary of {count} meshes does not fit in {len} bytes"))
    })?;
    let at = len - 4 - table + shape_index as usize * entry;
    let raw = &bytes[at..at + entry];
    let offset = if version == 4 {
        u64::from_le_bytes([raw[0], raw[1], raw[2], raw[3], raw[4], raw[5], raw[6], raw[7]])
    } else {
        u32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]]) as u64
    };
    let offset = usize::try_from(offset).ok().filter(|&o| o < len - 4 - table).ok_or_else(|| {
        at_file(
            path,
            format!("shape_index {shape_index}: the offset of its mesh, {offset}, lies outside the file ({len} bytes)"),
        )
    })?;
    let mesh_version = check_header(bytes, offset, path)?;
    if mesh_version != version {
        return Err(at_file(
            path,
            format!("shape_index {shape_index}: the mesh has version {mesh_version}, the file {version}"),
        ));
    }
    Ok(offset)
}

/// A mesh's decompressed stream, read in order; errors say what was being
/// read.
struct MeshStream<'a> {
    decoder: ZlibDecoder<&'a [u8]>,
    file: &'a SerializedFile,
    /// Bytes decoded so far.
    decoded: u64,
}

impl MeshStream<'_> {
    /// The error for a failed read of `what`: a truncated stream or a bad one.
    fn failed(&self, e: io::Error, what: &str) -> Diagnostic {
        if e.kind() == io::ErrorKind::UnexpectedEof {
            self.file.error(format!(
                "truncated file: the compressed data ends while reading {what} (after {} decompressed bytes)",
                self.decoded
            ))
        } else {
            self.file.error(format!("bad zlib stream while reading {what}: {e}"))
        }
    }

    fn exact<const N: usize>(&mut self, what: &str) -> Result<[u8; N]> {
        let mut b = [0u8; N];
        self.decoder.read_exact(&mut b).map_err(|e| self.failed(e, what))?;
        self.decoded += N as u64;
        Ok(b)
    }

    fn u32(&mut self, what: &str) -> Result<u32> {
        self.exact(what).map(u32::from_le_bytes)
    }

    fn u64(&mut self, what: &str) -> Result<u64> {
        self.exact(what).map(u64::from_le_bytes)
    }

    /// The NUL-terminated shape name of version 4, skipped.
    fn skip_name(&mut self) -> Result<()> {
        for _ in 0..MAX_NAME_BYTES {
            if self.exact::<1>("the shape name")? == [0] {
                return Ok(());
            }
        }
        Err(self.file.error(format!("the shape name has no terminating NUL within {MAX_NAME_BYTES} bytes")))
    }

    /// `total` bytes in pieces of `size` bytes, each given to `each`
    /// (`total` is a multiple of `size`, and at most the checked payload).
    fn read_chunks(&mut self, total: u64, size: usize, what: &str, mut each: impl FnMut(&[u8])) -> Result<()> {
        let mut buffer = vec![0u8; CHUNK_BYTES.min(total as usize)];
        let mut left = total as usize;
        while left > 0 {
            let n = left.min(buffer.len());
            self.decoder.read_exact(&mut buffer[..n]).map_err(|e| self.failed(e, what))?;
            self.decoded += n as u64;
            buffer[..n].chunks_exact(size).for_each(&mut each);
            left -= n;
        }
        Ok(())
    }

    /// `count` floats, `f64` narrowed to `f32` (as Mitsuba does) if `double`.
    fn floats(&mut self, count: usize, double: bool, what: &str, mut each: impl FnMut(f32)) -> Result<()> {
        let size = if double { 8 } else { 4 };
        self.read_chunks((count * size) as u64, size, what, |b| {
            each(if double {
                f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]) as f32
            } else {
                f32::from_le_bytes([b[0], b[1], b[2], b[3]])
            })
        })
    }

    fn vec3s(&mut self, count: usize, double: bool, what: &str) -> Result<Vec<Vec3>> {
        let mut values = Vec::with_capacity(3 * count);
        self.floats(3 * count, double, what, |f| values.push(f))?;
        Ok(values.chunks_exact(3).map(Vec3::from_slice).collect())
    }

    fn skip(&mut self, bytes: u64, what: &str) -> Result<()> {
        let copied =
            io::copy(&mut (&mut self.decoder).take(bytes), &mut io::sink()).map_err(|e| self.failed(e, what))?;
        self.decoded += copied;
        if copied < bytes {
            return Err(self.failed(io::ErrorKind::UnexpectedEof.into(), what));
        }
        Ok(())
    }

    /// Checks the stream's end (its Adler-32 checksum) after the last index.
    fn check_end(&mut self) -> Result<()> {
        let mut rest = [0u8; 1];
        self.decoder.read(&mut rest).map(|_| ()).map_err(|e| self.failed(e, "the end of the stream"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::mesh::{assert_err, fuzz, shared_file};
    use flate2::write::ZlibEncoder;
    use std::io::Write;

    /// A mesh to write: positions, optional normals and uvs, triangles.
    struct TestMesh {
        positions: Vec<[f64; 3]>,
        normals: Option<Vec<[f64; 3]>>,
        uvs: Option<Vec<[f64; 2]>>,
        colors: bool,
        triangles: Vec<[u32; 3]>,
    }

    fn quad(normals: bool, uvs: bool) -> TestMesh {
        TestMesh {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.25]],
            normals: normals.then(|| vec![[0.0, 0.0, 2.0], [0.0, 0.0, 1.0], [0.0, 0.1, 1.0], [0.0, 0.0, 1.0]]),
            uvs: uvs.then(|| vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.1]]),
            colors: false,
            triangles: vec![[0, 1, 2], [0, 2, 3]],
        }
    }

    /// The zlib-compressed body of one mesh, as Mitsuba writes it.
    fn mesh_stream(mesh: &TestMesh, version: u16, double: bool) -> Vec<u8> {
        let mut body = Vec::new();
        let mut flags = if double { DOUBLE_PRECISION } else { 0x1000 };
        flags |= if mesh.normals.is_some() { HAS_NORMALS } else { 0 };
        flags |= if mesh.uvs.is_some() { HAS_TEXCOORDS } else { 0 };
        flags |= if mesh.colors { HAS_COLORS } else { 0 };
        body.extend(flags.to_le_bytes());
        if version == 4 {
            body.extend(b"test mesh\0");
        }
        body.extend((mesh.positions.len() as u64).to_le_bytes());
        body.extend((mesh.triangles.len() as u64).to_le_bytes());
        let mut put = |values: &mut dyn Iterator<Item = f64>| {
            for v in values {
                if double {
                    body.extend(v.to_le_bytes());
                } else {
                    body.extend((v as f32).to_le_bytes());
                }
            }
        };
        put(&mut mesh.positions.iter().flatten().copied());
        if let Some(n) = &mesh.normals {
            put(&mut n.iter().flatten().copied());
        }
        if let Some(uv) = &mesh.uvs {
            put(&mut uv.iter().flatten().copied());
        }
        if mesh.colors {
            put(&mut mesh.positions.iter().flatten().map(|v| v * 0.5));
        }
        for i in mesh.triangles.iter().flatten() {
            body.extend(i.to_le_bytes());
        }
        let mut encoder = ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        encoder.write_all(&body).unwrap();
        encoder.finish().unwrap()
    }

    /// A whole file: each mesh with its header, then the dictionary.
    fn file(meshes: &[TestMesh], version: u16, double: bool) -> Vec<u8> {
        let mut out = Vec::new();
        let mut offsets = Vec::new();
        for mesh in meshes {
            offsets.push(out.len() as u64);
            out.extend(FORMAT_ID.to_le_bytes());
            out.extend(version.to_le_bytes());
            out.extend(mesh_stream(mesh, version, double));
        }
        for o in &offsets {
            if version == 4 {
                out.extend(o.to_le_bytes());
            } else {
                out.extend((*o as u32).to_le_bytes());
            }
        }
        out.extend((meshes.len() as u32).to_le_bytes());
        out
    }

    /// Loads mesh `index` of the file `bytes` (named test.serialized).
    fn load_bytes(bytes: &[u8], index: u32) -> Result<MeshData> {
        SerializedFile::from_bytes(bytes.to_vec(), Path::new("test.serialized"), index)?.read()
    }

    fn vec3(v: [f64; 3]) -> Vec3 {
        Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)
    }

    fn assert_same(read: &MeshData, written: &TestMesh) {
        assert_eq!(read.positions, written.positions.iter().map(|&p| vec3(p)).collect::<Vec<_>>());
        assert_eq!(read.normals, written.normals.as_ref().map(|n| n.iter().map(|&v| vec3(v)).collect()));
        assert_eq!(
            read.uvs,
            written.uvs.as_ref().map(|u| u.iter().map(|v| Vec2::new(v[0] as f32, v[1] as f32)).collect())
        );
        assert_eq!(read.triangles, written.triangles);
    }

    #[test]
    fn versions_precisions_and_attributes_round_trip() {
        for version in VERSIONS {
            for double in [false, true] {
                for (normals, uvs) in [(false, false), (true, false), (false, true), (true, true)] {
                    let mesh = quad(normals, uvs);
                    let read = load_bytes(&file(&[mesh], version, double), 0).unwrap();
                    assert_same(&read, &quad(normals, uvs));
                }
            }
        }
    }

    #[test]
    fn double_precision_is_narrowed_to_f32() {
        let mut mesh = quad(false, false);
        mesh.positions[1][0] = 1.0 + 1e-12;
        let read = load_bytes(&file(&[mesh], 4, true), 0).unwrap();
        assert_eq!(read.positions[1].x, 1.0);
    }

    #[test]
    fn colors_are_skipped() {
        let mut mesh = quad(true, true);
        mesh.colors = true;
        let read = load_bytes(&file(&[mesh], 3, false), 0).unwrap();
        let mut expected = quad(true, true);
        expected.colors = true;
        assert_same(&read, &expected);
    }

    #[test]
    fn shape_index_selects_the_mesh_from_the_dictionary() {
        for version in VERSIONS {
            let mut second = quad(false, true);
            second.positions.push([5.0, 6.0, 7.0]);
            second.uvs.as_mut().unwrap().push([0.5, 0.5]);
            second.triangles.push([1, 4, 2]);
            let bytes = file(&[quad(true, false), second, quad(false, false)], version, false);
            let mut expected = quad(false, true);
            expected.positions.push([5.0, 6.0, 7.0]);
            expected.uvs.as_mut().unwrap().push([0.5, 0.5]);
            expected.triangles.push([1, 4, 2]);
            assert_same(&load_bytes(&bytes, 1).unwrap(), &expected);
            assert_same(&load_bytes(&bytes, 0).unwrap(), &quad(true, false));
            assert_same(&load_bytes(&bytes, 2).unwrap(), &quad(false, false));
            let e = assert_err(load_bytes(&bytes, 3), "test.serialized", &["shape_index 3 is out of range"]);
            assert!(e.contains("the file has 3 meshes (shape_index 0 to 2)"), "{e}");
        }
    }

    #[test]
    fn wrong_identifier_and_version_are_refused() {
        let mut bytes = file(&[quad(false, false)], 4, false);
        bytes[0] = 0x1D;
        assert_err(load_bytes(&bytes, 0), "test.serialized", &["format identifier 0x041D", "expected 0x041C"]);
        let mut bytes = file(&[quad(false, false)], 4, false);
        bytes[2] = 5;
        assert_err(load_bytes(&bytes, 0), "test.serialized", &["unsupported serialized format version 5"]);
        assert_err(load_bytes(&[0x1C], 0), "test.serialized", &["truncated file", "no serialized mesh header"]);
    }

    #[test]
    fn a_corrupt_stream_is_a_zlib_error() {
        let mut bytes = file(&[quad(true, true)], 4, false);
        bytes[4] ^= 0xFF; // the zlib header
        assert_err(load_bytes(&bytes, 0), "test.serialized", &["bad zlib stream while reading the flags"]);
        // A flipped bit in the Adler-32 checksum (the stream's last 4 bytes,
        // before the 12-byte dictionary): the data decodes, the check fails
        // (when the decoder reaches the end, here at its first read).
        let mut bytes = file(&[quad(true, true)], 4, false);
        let n = bytes.len();
        bytes[n - 13] ^= 0x01;
        assert_err(load_bytes(&bytes, 0), "test.serialized", &["bad zlib stream"]);
    }

    #[test]
    fn a_truncated_stream_is_reported() {
        let bytes = file(&[quad(true, true)], 4, false);
        let stream = mesh_stream(&quad(true, true), 4, false);
        // Mesh 0 without its last compressed bytes (and without a dictionary).
        let cut = &bytes[..4 + stream.len() - 8];
        assert_err(load_bytes(cut, 0), "test.serialized", &["truncated file"]);
        let e = assert_err(load_bytes(&bytes[..bytes.len() - 2], 1), "test.serialized", &[]);
        assert!(e.contains("out of range") || e.contains("truncated"), "{e}");
    }

    #[test]
    fn counts_beyond_what_the_stream_can_hold_are_refused_before_allocating() {
        // A header declaring 2^31 vertices and triangles in a few dozen bytes.
        let mut body = Vec::new();
        body.extend(0x1000u32.to_le_bytes());
        body.extend((1u64 << 31).to_le_bytes());
        body.extend((1u64 << 31).to_le_bytes());
        let mut encoder = ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        encoder.write_all(&body).unwrap();
        let mut bytes = vec![0x1C, 0x04, 3, 0];
        bytes.extend(encoder.finish().unwrap());
        assert_err(load_bytes(&bytes, 0), "test.serialized", &["truncated file", "declares 2147483648 vertices"]);
        let mut body = Vec::new();
        body.extend(0x1000u32.to_le_bytes());
        body.extend(u64::MAX.to_le_bytes());
        body.extend(1u64.to_le_bytes());
        let mut encoder = ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        encoder.write_all(&body).unwrap();
        let mut bytes = vec![0x1C, 0x04, 3, 0];
        bytes.extend(encoder.finish().unwrap());
        assert_err(load_bytes(&bytes, 0), "test.serialized", &["at most 2^32 - 1"]);
    }

    #[test]
    fn indices_out_of_range_are_refused() {
        let mut mesh = quad(false, false);
        mesh.triangles[1] = [0, 2, 4];
        assert_err(
            load_bytes(&file(&[mesh], 3, false), 0),
            "test.serialized",
            &["triangle 1: vertex index 4 is out of range (the mesh has 4 vertices)"],
        );
    }

    #[test]
    fn a_bad_dictionary_is_refused() {
        let mut bytes = file(&[quad(false, false), quad(false, false)], 4, false);
        let n = bytes.len();
        bytes[n - 12..n - 4].copy_from_slice(&(n as u64).to_le_bytes());
        assert_err(load_bytes(&bytes, 1), "test.serialized", &["offset", "outside the file"]);
        let mut bytes = file(&[quad(false, false), quad(false, false)], 4, false);
        let n = bytes.len();
        bytes[n - 4..].copy_from_slice(&u32::MAX.to_le_bytes());
        assert_err(load_bytes(&bytes, 1), "test.serialized", &["dictionary of 4294967295 meshes does not fit"]);
    }

    #[test]
    fn no_input_panics() {
        let inputs = [file(&[quad(true, true), quad(false, false)], 4, false), file(&[quad(false, true)], 3, true)];
        fuzz(&inputs, |bytes| {
            for index in [0, 1] {
                let _ = SerializedFile::from_bytes(bytes.to_vec(), Path::new("fuzz.serialized"), index)
                    .and_then(SerializedFile::read);
            }
        });
    }

    /// Mitsuba 3.9.1's numbers for the gallery's matpreview.serialized
    /// (../shared/mitsuba-gallery/common/meshes), obtained with
    /// `mi.set_variant("scalar_rgb")`, `s = mi.load_dict({'type':
    /// 'serialized', 'filename': ..., 'shape_index': k})`, `s.vertex_count()`,
    /// `s.face_count()`, `s.bbox()` and `mi.traverse(s)['vertex_positions' |
    /// 'vertex_normals' | 'vertex_texcoords' | 'faces']` (normals as Mitsuba
    /// stores them: normalized). The values are Python's printout of
    /// Mitsuba's `f32`s (17 digits), which parse back to the same `f32`s.
    #[test]
    #[allow(clippy::excessive_precision)]
    fn matpreview_matches_mitsuba() {
        let Some(path) = shared_file("mitsuba-gallery/common/meshes/matpreview.serialized") else { return };
        // mesh k: V F, bounding box min, max, last triangle.
        const MESHES: &str = "\
0: 289 512 -1.0024269819259644 -1.0 0.0 1.1313550472259521 0.622808575630188 1.2964400053024292 285 288 286
1: 2078 3936 -0.9272717833518982 -0.927271842956543 -0.031111598014831543 0.9272717833518982 0.927271842956543 1.6868669986724854 1861 2077 1865
2: 29439 57152 -1.2199430465698242 -1.2199430465698242 -1.1764949560165405 1.003021001815796 1.2199430465698242 1.0131640434265137 29438 29380 29428";
        // mesh k, vertex i: position, normal, uv.
        const VERTICES: &str = "\
0 0: -0.5048662424087524 0.5747208595275879 0.7843790054321289 -0.0005493488279171288 -0.9891029000282288 0.1472255140542984 0.6446580290794373 0.8092356324195862
0 144: 0.6249887943267822 0.26395678520202637 0.14002257585525513 0.0 -0.5493148565292358 0.8356154561042786 0.1487674117088318 0.5078742504119873
0 288: 0.921875 -0.921875 0.0 0.0 0.0 1.0 0.03099435567855835 0.030993223190307617
1 0: 0.667028546333313 0.27629226446151733 0.06282293796539307 0.0708649680018425 0.02935922145843506 0.9970538020133972 0.15914541482925415 0.3169771432876587
1 1039: 0.6209399104118347 -0.25720149278640747 1.0582209825515747 0.9196302890777588 -0.38090813159942627 0.0958603024482727 0.37280189990997314 0.7402154207229614
1 2077: 0.1489872932434082 0.22297513484954834 0.28229713439941406 0.5554186105728149 0.8312205076217651 0.024140652269124985 0.33475178480148315 0.470062255859375
2 0: 0.047490596771240234 -0.44950318336486816 -0.9026844501495361 0.0468159019947052 -0.3872535526752472 -0.9207839369773865 0.9039270281791687 0.8643703460693359
2 14719: -1.1186809539794922 0.11017036437988281 -1.167348027229309 0.9951384663581848 -0.09848532825708389 -0.00045778785715810955 0.9020499587059021 0.9319844841957092
2 29438: 0.5059542059898376 0.5110451579093933 0.7096889019012451 0.48666131496429443 0.520568311214447 0.7015479207038879 0.26298636198043823 0.26802271604537964";
        /// The key before ':' and the numbers after it.
        fn row(line: &str) -> (Vec<usize>, Vec<f32>) {
            let (key, values) = line.split_once(':').unwrap();
            (
                key.split(' ').map(|k| k.parse().unwrap()).collect(),
                values.split_whitespace().map(|v| v.parse().unwrap()).collect(),
            )
        }
        let meshes: Vec<MeshData> = (0..3).map(|k| load_serialized(&path, k).unwrap()).collect();
        for line in MESHES.lines() {
            let (key, v) = row(line);
            let mesh = &meshes[key[0]];
            assert_eq!((mesh.positions.len(), mesh.triangles.len()), (v[0] as usize, v[1] as usize), "{line}");
            let lo = mesh.positions.iter().fold(Vec3::INFINITY, |a, &p| a.min(p));
            let hi = mesh.positions.iter().fold(Vec3::NEG_INFINITY, |a, &p| a.max(p));
            assert_eq!((lo, hi), (Vec3::from_slice(&v[2..5]), Vec3::from_slice(&v[5..8])), "bounding box: {line}");
            assert_eq!(mesh.triangles[0], [0, 1, 2]);
            assert_eq!(mesh.triangles.last().unwrap().map(|i| i as f32), [v[8], v[9], v[10]], "{line}");
        }
        for line in VERTICES.lines() {
            let (key, v) = row(line);
            let (mesh, i) = (&meshes[key[0]], key[1]);
            assert_eq!(mesh.positions[i], Vec3::from_slice(&v[0..3]), "{line}");
            let unit = mesh.normals.as_ref().unwrap()[i].normalize();
            assert!((unit - Vec3::from_slice(&v[3..6])).abs().max_element() < 1e-6, "normal {unit}: {line}");
            assert_eq!(mesh.uvs.as_ref().unwrap()[i], Vec2::new(v[6], v[7]), "{line}");
        }
        let e = assert_err(load_serialized(&path, 4), "matpreview.serialized", &["the file has 3 meshes"]);
        println!("{e}");
    }
}
