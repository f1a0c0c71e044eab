//! The PLY header: its grammar, read in one pass over its lines, and its
//! text when writing.
//!
//! ```text
//! ply
//! format (ascii | binary_little_endian | binary_big_endian) 1.0
//! comment TEXT            (any number, anywhere; also obj_info TEXT)
//! element NAME COUNT
//! property TYPE NAME                  (a scalar)
//! property list LENGTH_TYPE TYPE NAME (a list)
//! end_header
//! ```
//!
//! TYPE is `char uchar short ushort int uint float double` or an alias
//! `int8 uint8 int16 uint16 int32 uint32 float32 float64`; names are
//! `[A-Za-z_][A-Za-z0-9_-]*`; words are separated by spaces or tabs and a
//! line may end in `\r\n`. The grammar is the one ply-rs 0.1.3 accepted
//! (penumbra used it before), with its checks made first: a number that does
//! not fit `u64`, an unsupported version, and duplicate element or property
//! names (ply-rs would silently merge them) are reported wherever they are,
//! before a line the grammar rejects.

use std::path::Path;

use crate::diagnostic::{Diagnostic, Result};

use super::super::mesh::{at_file, at_line, column_of};

/// How the body is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// Text, one element per line.
    Ascii,
    /// Binary, little endian.
    BinaryLittleEndian,
    /// Binary, big endian.
    BinaryBigEndian,
}

impl Encoding {
    fn name(self) -> &'static str {
        match self {
            Encoding::Ascii => "ascii",
            Encoding::BinaryLittleEndian => "binary_little_endian",
            Encoding::BinaryBigEndian => "binary_big_endian",
        }
    }
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scalar {
    /// `char`, `int8`.
    I8,
    /// `uchar`, `uint8`.
    U8,
    /// `short`, `int16`.
    I16,
    /// `ushort`, `uint16`.
    U16,
    /// `int`, `int32`.
    I32,
    /// `uint`, `uint32`.
    U32,
    /// `float`, `float32`.
    F32,
    /// `double`, `float64`.
    F64,
}

impl Scalar {
    fn from_name(name: &[u8]) -> Option<Self> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Bytes in binary data.
    pub(super) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    pub(super) fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The type's name in headers.
    pub(super) fn name(self) -> &'static str {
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
    pub(super) fn holds(self, v: i64) -> bool {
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

/// A property's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PropertyKind {
    /// One value.
    Scalar(Scalar),
    /// A length of type `len`, then that many values of type `item`.
    List {
        /// Type of the length.
        len: Scalar,
        /// Type of the values.
        item: Scalar,
    },
}

/// A `property` line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PropertyDef {
    /// The property's name.
    pub name: String,
    /// Its type.
    pub kind: PropertyKind,
}

/// An `element` line and its properties.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ElementDef {
    /// The element's name (`vertex`, `face`, ...).
    pub name: String,
    /// How many there are.
    pub count: usize,
    /// Its properties, in the order of the data.
    pub properties: Vec<PropertyDef>,
}

/// A parsed header.
pub(super) struct Header {
    pub encoding: Encoding,
    pub elements: Vec<ElementDef>,
    /// The line of each element's `element` declaration.
    pub element_lines: Vec<usize>,
    /// Bytes up to and including the `end_header` line.
    pub len: usize,
    /// Number of lines in the header, `end_header` included.
    pub lines: usize,
}

/// The header text of a PLY file with these comments and elements.
pub fn header_text(encoding: Encoding, comments: &[String], elements: &[ElementDef]) -> String {
    let mut text = format!("ply\nformat {} 1.0\n", encoding.name());
    for comment in comments {
        text += &format!("comment {comment}\n");
    }
    for element in elements {
        text += &format!("element {} {}\n", element.name, element.count);
        for p in &element.properties {
            match p.kind {
                PropertyKind::Scalar(s) => text += &format!("property {} {}\n", s.name(), p.name),
                PropertyKind::List { len, item } => {
                    text += &format!("property list {} {} {}\n", len.name(), item.name(), p.name)
                }
            }
        }
    }
    text + "end_header\n"
}

/// What the grammar found on a header line.
enum Line<'a> {
    Ignored,
    Magic,
    Format(Encoding),
    Element(&'a [u8], usize),
    Property(&'a [u8], PropertyKind),
}

fn is_blank(b: &u8) -> bool {
    *b == b' ' || *b == b'\t'
}

fn is_name(word: &[u8]) -> bool {
    matches!(word.first(), Some(b'A'..=b'Z' | b'a'..=b'z' | b'_'))
        && word.iter().all(|&b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

fn uint(word: &[u8]) -> Option<u64> {
    if word.is_empty() || !word.iter().all(u8::is_ascii_digit) {
        return None;
    }
    std::str::from_utf8(word).ok()?.parse().ok()
}

/// Parses one header line (without its line break) by the grammar; the
/// error is a column and what was expected there.
fn parse_line(line: &[u8]) -> std::result::Result<Line<'_>, (usize, &'static str)> {
    if let Some(at) = line.iter().position(|&b| b == b'\r') {
        return Err((at + 1, "a line break"));
    }
    if line.first().is_some_and(is_blank) {
        return Err((1, "a keyword at the start of the line"));
    }
    let words: Vec<&[u8]> = line.split(is_blank).filter(|w| !w.is_empty()).collect();
    let col = |k: usize| words.get(k).map_or(line.len() + 1, |w| column_of(line, w));
    let count = words.len();
    match words.first().copied().unwrap_or_default() {
        b"ply" if count == 1 => Ok(Line::Magic),
        b"comment" | b"obj_info" => Ok(Line::Ignored),
        b"format" => {
            let encoding = match words.get(1).copied() {
                Some(b"ascii") => Encoding::Ascii,
                Some(b"binary_little_endian") => Encoding::BinaryLittleEndian,
                Some(b"binary_big_endian") => Encoding::BinaryBigEndian,
                _ => return Err((col(1), "ascii, binary_little_endian or binary_big_endian")),
            };
            let version = words.get(2).copied().unwrap_or_default();
            let mut parts = version.splitn(2, |&b| b == b'.');
            let (major, minor) = (parts.next().unwrap_or_default(), parts.next().unwrap_or_default());
            if uint(major).is_none() || uint(minor).is_none() {
                return Err((col(2), "a version number"));
            }
            if count > 3 {
                return Err((col(3), "the end of the line"));
            }
            Ok(Line::Format(encoding))
        }
        b"element" => {
            let name = words.get(1).copied().filter(|w| is_name(w)).ok_or((col(1), "an element name"))?;
            let count_word = words.get(2).copied().unwrap_or_default();
            let n = uint(count_word).and_then(|n| usize::try_from(n).ok()).ok_or((col(2), "an element count"))?;
            if count > 3 {
                return Err((col(3), "the end of the line"));
            }
            Ok(Line::Element(name, n))
        }
        b"property" => {
            let scalar = |k: usize| words.get(k).and_then(|w| Scalar::from_name(w)).ok_or((col(k), "a PLY type"));
            let (kind, at) = if words.get(1).copied() == Some(b"list".as_slice()) {
                (PropertyKind::List { len: scalar(2)?, item: scalar(3)? }, 4)
            } else {
                (PropertyKind::Scalar(scalar(1)?), 2)
            };
            let name = words.get(at).copied().filter(|w| is_name(w)).ok_or((col(at), "a property name"))?;
            if count > at + 1 {
                return Err((col(at + 1), "the end of the line"));
            }
            Ok(Line::Property(name, kind))
        }
        _ => Err((1, "ply, format, comment, obj_info, element, property or end_header")),
    }
}

/// The first run of decimal digits in `line` whose value exceeds `u64::MAX`.
fn oversized_number(line: &[u8]) -> Option<&[u8]> {
    line.split(|b| !b.is_ascii_digit()).find(|run| !run.is_empty() && uint(run).is_none())
}

/// Reads and checks the header at the start of `bytes`.
pub(super) fn parse_header(bytes: &[u8], path: &Path) -> Result<Header> {
    if bytes.is_empty() {
        return Err(at_file(path, "empty file (expected a PLY header)"));
    }
    let mut pos = 0;
    let mut line_no = 0;
    let mut elements: Vec<ElementDef> = Vec::new();
    let mut element_lines = Vec::new();
    let mut encoding: Option<Encoding> = None;
    // The first line the grammar rejects; reported once the whole header
    // has passed the checks above (as the checks came first with ply-rs).
    let mut invalid: Option<Diagnostic> = None;
    // Names as words, for the duplicate checks, whatever the grammar says.
    let mut element_names: Vec<&[u8]> = Vec::new();
    let mut property_names: Vec<&[u8]> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(at_line(path, line_no, 0, "truncated PLY header: no 'end_header' line"));
        }
        let end = bytes[pos..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |i| pos + i);
        let raw = &bytes[pos..end];
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        line_no += 1;
        pos = (end + 1).min(bytes.len());
        let syntax_error = |column: usize, expected: &str| {
            let text = String::from_utf8_lossy(line);
            at_line(path, line_no, column, format!("invalid PLY header: cannot parse '{text}' (expected {expected})"))
        };

        if line_no == 1 {
            if line.trim_ascii() != b"ply" {
                return Err(at_line(path, 1, 1, "not a PLY file (the first line is not 'ply')"));
            }
            if !matches!(parse_line(line), Ok(Line::Magic)) {
                invalid = Some(syntax_error(1, "'ply'"));
            }
            continue;
        }
        if line.starts_with(b"end_header") {
            if invalid.is_none() && !line[10..].iter().all(is_blank) {
                invalid = Some(syntax_error(11, "the end of the line"));
            }
            break;
        }

        // The checks made before the grammar.
        let is_element = line.starts_with(b"element");
        if is_element || line.starts_with(b"format") {
            if let Some(number) = oversized_number(line) {
                return Err(at_line(
                    path,
                    line_no,
                    column_of(line, number),
                    format!("number too large in PLY header: {}", String::from_utf8_lossy(number)),
                ));
            }
        }
        let tokens: Vec<&[u8]> = line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty()).collect();
        match tokens.first().copied() {
            Some(b"format") if line.starts_with(b"format") && tokens.len() >= 3 && tokens[2] != b"1.0" => {
                return Err(at_line(
                    path,
                    line_no,
                    column_of(line, tokens[2]),
                    format!("unsupported PLY version '{}' (only 1.0 is supported)", String::from_utf8_lossy(tokens[2])),
                ));
            }
            Some(keyword @ (b"element" | b"property")) => {
                let is_element = keyword == b"element";
                // An element's name is its second word, a property's its last.
                let name = if is_element { tokens.get(1) } else { tokens.last() }.copied().unwrap_or_default();
                let names = if is_element { &mut element_names } else { &mut property_names };
                if names.contains(&name) {
                    let what = if is_element { "element" } else { "property" };
                    return Err(at_line(
                        path,
                        line_no,
                        column_of(line, name),
                        format!("duplicate PLY {what} '{}'", String::from_utf8_lossy(name)),
                    ));
                }
                names.push(name);
                if is_element {
                    property_names.clear();
                }
            }
            _ => {}
        }

        // The grammar.
        if invalid.is_some() {
            continue;
        }
        let mut semantic_error = |message: String| invalid = Some(at_line(path, line_no, 0, message));
        match parse_line(line) {
            Err((column, expected)) => invalid = Some(syntax_error(column, expected)),
            Ok(Line::Ignored) => {}
            Ok(Line::Magic) => semantic_error("invalid PLY header: unexpected 'ply' line".into()),
            Ok(Line::Format(e)) => match encoding {
                Some(previous) if previous != e => semantic_error(format!(
                    "invalid PLY header: format {} contradicts the earlier format {}",
                    e.name(),
                    previous.name()
                )),
                _ => encoding = Some(e),
            },
            Ok(Line::Element(name, count)) => {
                let name = String::from_utf8_lossy(name).into_owned();
                elements.push(ElementDef { name, count, properties: Vec::new() });
                element_lines.push(line_no);
            }
            Ok(Line::Property(name, kind)) => {
                let name = String::from_utf8_lossy(name).into_owned();
                match elements.last_mut() {
                    Some(element) => element.properties.push(PropertyDef { name, kind }),
                    None => semantic_error(format!("invalid PLY header: property '{name}' before any element")),
                }
            }
        }
    }
    if let Some(error) = invalid {
        return Err(error);
    }
    let encoding = encoding.ok_or_else(|| at_file(path, "invalid PLY header: No format line found."))?;
    Ok(Header { encoding, elements, element_lines, len: pos, lines: line_no })
}
