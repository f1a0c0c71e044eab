//! Decoding a PLY body by the plan made from its header: ASCII text
//! (tokens parsed in place, lines and columns in messages) or binary data
//! of either byte order (byte offsets in messages). Nothing is allocated
//! per element: values go straight into the output arrays, and list values
//! that are not vertex indices are read and dropped.

use std::path::Path;

use glam::{Vec2, Vec3};

use crate::diagnostic::{Diagnostic, Result};

use super::super::mesh::{at_file, at_line, column_of};
use super::attributes::attribute_value;
use super::header::{PropertyKind, Scalar};
use super::{ElementPlan, Plan, Slot};

/// Why a value could not be read.
pub(super) enum ReadError {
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

/// The values of a PLY body in order, from ASCII text or binary data.
pub(super) trait PlyValueReader {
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

/// Binary values of either byte order.
pub(super) struct BinaryValueReader<'a> {
    data: &'a [u8],
    pos: usize,
    big_endian: bool,
    /// File offset of `data[0]`, for messages.
    base: usize,
}

impl<'a> BinaryValueReader<'a> {
    /// Reads `data`, which starts at byte `base` of the file.
    pub(super) fn new(data: &'a [u8], big_endian: bool, base: usize) -> Self {
        BinaryValueReader { data, pos: 0, big_endian, base }
    }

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

impl PlyValueReader for BinaryValueReader<'_> {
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

/// ASCII values, one element per non-blank line.
pub(super) struct AsciiValueReader<'a> {
    lines: std::str::Lines<'a>,
    line: &'a str,
    line_no: usize,
    tokens: std::str::SplitAsciiWhitespace<'a>,
    column: usize,
}

impl<'a> AsciiValueReader<'a> {
    /// Reads `text`, the body after a header of `header_lines` lines.
    pub(super) fn new(text: &'a str, header_lines: usize) -> Self {
        AsciiValueReader {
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
                self.column = column_of(self.line.as_bytes(), token.as_bytes());
                Ok(token)
            }
            None => {
                self.column = self.line.len() + 1;
                Err(ReadError::MissingValue)
            }
        }
    }
}

impl PlyValueReader for AsciiValueReader<'_> {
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
                self.column = column_of(self.line.as_bytes(), token.as_bytes());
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
                self.column = column_of(line.as_bytes(), token.as_bytes());
                return Err(ReadError::Trailing);
            }
        }
        Ok(())
    }

    fn fail(&self, path: &Path, message: String) -> Diagnostic {
        at_line(path, self.line_no, self.column, message)
    }
}

impl AsciiValueReader<'_> {
    fn integer_token(&self, token: &str, s: Scalar) -> std::result::Result<i64, ReadError> {
        token
            .parse::<i64>()
            .ok()
            .filter(|&v| !s.is_float() && s.holds(v))
            .ok_or_else(|| ReadError::Invalid(token.to_owned(), s))
    }
}

/// Decoded PLY data.
pub(super) struct Decoded {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub triangles: Vec<[u32; 3]>,
    /// The values of each planned attribute ([`Plan::attributes`]).
    pub attributes: Vec<Vec<f32>>,
}

fn describe(error: ReadError, el: &ElementPlan<'_>, index: usize, prop: &str) -> String {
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

pub(super) fn decode_body<S: PlyValueReader>(
    src: &mut S,
    plan: &Plan,
    body_len: usize,
    path: &Path,
) -> Result<Decoded> {
    let mut out = Decoded {
        positions: Vec::with_capacity(plan.vertex_count),
        normals: Vec::with_capacity(if plan.has_normals { plan.vertex_count } else { 0 }),
        uvs: Vec::with_capacity(if plan.has_uvs { plan.vertex_count } else { 0 }),
        // A triangle takes at least 4 bytes of data (a length and 3 indices),
        // however few bytes the header's face record needs.
        triangles: Vec::with_capacity(plan.face_count.min(body_len / 4)),
        attributes: plan.attributes.iter().map(|_| Vec::new()).collect(),
    };
    for (e, el) in plan.elements.iter().enumerate() {
        if el.props.is_empty() {
            continue;
        }
        // This element's attribute values (none without attributes).
        let planned: Vec<usize> = (0..plan.attributes.len()).filter(|&a| plan.attributes[a].element == e).collect();
        let mut attribute_values = vec![0.0f32; planned.iter().map(|&a| plan.attributes[a].channels).sum()];
        for index in 0..el.count {
            let triangles_before = out.triangles.len();
            src.start_element().map_err(|e| src.fail(path, describe(e, el, index, "")))?;
            let mut values = [0.0f64; 8];
            for prop in &el.props {
                let fail = |src: &S, e| src.fail(path, describe(e, el, index, prop.name));
                match prop.kind {
                    PropertyKind::Scalar(s) => {
                        let v = src.number(s).map_err(|e| fail(src, e))?;
                        match prop.slot {
                            Slot::Value(k) => values[k] = v,
                            Slot::Attribute(k) => attribute_values[k] = attribute_value(v, s),
                            Slot::Skip | Slot::Indices => {}
                        }
                    }
                    PropertyKind::List { len, item } => {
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
            // A vertex's values once, a face's once per triangle of its fan.
            let rows = if el.is_vertex { 1 } else { out.triangles.len() - triangles_before };
            for &a in &planned {
                let attribute = &plan.attributes[a];
                let row = &attribute_values[attribute.offset..attribute.offset + attribute.channels];
                for _ in 0..rows {
                    out.attributes[a].extend_from_slice(row);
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
