//! Parser for Mitsuba 3 XML scene files.
//!
//! [`parse_file`] and [`parse_str`] turn a scene file into a generic tree of
//! [`SceneObject`]s. The parser knows the XML format (objects, properties,
//! `$variables`, `<include>`, `<path>`, `<ref>`, `<alias>`, transforms) but
//! nothing about plugins: which plugin types exist and which properties they
//! take is for the consumer of the tree to decide.
//!
//! # Semantics
//!
//! These follow Mitsuba 3's `src/core/xml.cpp`:
//!
//! * The root element must be `<scene version="x.y.z">`. Versions below 2.0.0
//!   produce a warning, and the in-memory upgrade Mitsuba performs for them is
//!   applied: `name` attributes are converted from camelCase to snake_case
//!   (not on `<default>`), `<lookAt>` is accepted as `<lookat>`, and ids
//!   starting with `_` are renamed to `ID<id>__UPGR`.
//! * Object tags: `integrator sensor film sampler rfilter shape bsdf emitter
//!   texture medium phase volume`. Property tags: `integer float boolean
//!   string rgb point vector spectrum transform`. Other tags: `default
//!   include path ref alias`.
//! * `$name` is substituted in every attribute value, in document order, when
//!   the element is reached. Variables come from the `overrides` (which win,
//!   and need no `<default>`) and from `<default name=".." value=".."/>`
//!   elements seen so far. At each `$` the longest defined name that matches
//!   is used (so `$spp2` is not read as `$spp` followed by `2`). Substituted
//!   text is not substituted again. Any `$` that does not start a defined
//!   variable is an error. An override that is never used gives a warning.
//! * `<include filename=".."/>`: the included file's root `<scene>` is
//!   dropped and its children are spliced in where the `<include>` is (an
//!   included file whose root is a single object adds that object).
//!   Includes nest at most [`MAX_INCLUDE_DEPTH`] deep; a file that includes
//!   itself, directly or indirectly, is an error.
//! * `<path value=".."/>` (only directly inside the root scene) adds a
//!   directory, looked up relative to the current file's directory first and
//!   then along the search paths; it must exist.
//! * Ids are global and unique. `<ref id=".."/>` may refer to an object
//!   declared anywhere in the document, before or after the reference (as
//!   Mitsuba resolves references only after parsing). A reference cycle is an
//!   error. `<alias id="a" as="b"/>` makes `b` another id for the (already
//!   declared) object `a`.
//! * Property names (and named child slots) must be unique within an
//!   object, like Mitsuba's "Property was specified multiple times".
//! * Transforms: operations apply in document order, each one multiplying
//!   from the left (`M = op * M`).
//!
//! # Search paths
//!
//! [`SceneObject::search_paths`] lists, in order:
//!
//! 1. the directory of the file that declares the object;
//! 2. the directories of all `<path>` elements of the document, the latest
//!    declared first (Mitsuba prepends them to its file resolver, and plugins
//!    resolve their files only after the whole scene is parsed, so a `<path>`
//!    applies to objects both before and after it);
//! 3. for objects from included files, the directories of the including
//!    files, innermost first, ending with the main scene file's directory.
//!
//! `<include>` and `<path>` themselves are resolved during parsing with the
//! same order, but only with the `<path>` elements seen before them.
//! Duplicate directories are dropped. All entries are absolute. Unlike
//! Mitsuba, the current working directory is not searched.
//!
//! # Limits
//!
//! To stay safe on hostile input: each file is at most [`MAX_FILE_BYTES`]
//! and all files of one parse (counting repeated includes) at most
//! [`MAX_TOTAL_BYTES`]; elements nest at most [`MAX_NESTING_DEPTH`] deep
//! (counting `<include>`s); object graphs (counting references) are at most
//! [`MAX_OBJECT_DEPTH`] deep; an attribute value after substitution is at
//! most [`MAX_ATTRIBUTE_BYTES`].
//!
//! # Files
//!
//! | file | what |
//! | --- | --- |
//! | `tree.rs` | the result: [`SceneTree`], [`SceneObject`], [`Child`], [`Property`], [`Value`] |
//! | `parser.rs` | the walk over the document: objects, properties, the element dispatch |
//! | `document.rs` | one XML file: roxmltree parsing, locations, attributes and their checks, messages |
//! | `variables.rs` | `$name` variables: overrides, `<default>`, substitution |
//! | `values.rs` | property values (`integer` ... `vector`) and number lists |
//! | `transform.rs` | `<transform>` and its operations (the matrices are [`crate::math::transform`]'s) |
//! | `includes.rs` | reading files, `<include>`, `<path>`, search paths |
//! | `references.rs` | ids, `<ref>`, `<alias>`, resolving references into the tree |
//! | `test_support.rs` | helpers for the unit tests at the bottom of each file |

mod document;
mod includes;
mod parser;
mod references;
#[cfg(test)]
mod test_support;
mod transform;
mod values;
mod variables;

use std::fs;
use std::path::Path;

use crate::diagnostic::{Diagnostic, Location, Result};

pub use crate::properties::tree::{Child, DeclaredDefault, Property, SceneObject, SceneTree, Value};
use includes::{absolute, read_text_file};
use parser::Parser;

/// Maximum nesting of `<include>` elements.
pub const MAX_INCLUDE_DEPTH: usize = 32;
/// Maximum nesting depth of elements, counting `<include>`s as a level.
pub const MAX_NESTING_DEPTH: usize = 128;
/// Maximum depth of the object graph, counting references.
pub const MAX_OBJECT_DEPTH: usize = 256;
/// Maximum size of one XML file, in bytes.
pub const MAX_FILE_BYTES: u64 = 64 * 1024 * 1024;
/// Maximum total size of all XML files read by one parse, in bytes.
pub const MAX_TOTAL_BYTES: u64 = 256 * 1024 * 1024;
/// Maximum length of an attribute value after `$variable` substitution.
pub const MAX_ATTRIBUTE_BYTES: usize = 1024 * 1024;

/// Parses the scene file at `path`.
///
/// `overrides` are `(name, value)` pairs that define `$name`, like
/// `mitsuba -D name=value`; they take precedence over `<default>`s.
pub fn parse_file(path: &Path, overrides: &[(String, String)]) -> Result<SceneTree> {
    let text = read_text_file(path)
        .map_err(|msg| Diagnostic::at(Location::file(path), format!("cannot read scene file: {msg}")))?;
    let canonical = fs::canonicalize(path).unwrap_or_else(|_| absolute(path));
    Parser::new(overrides)?.run(&text, path, canonical)
}

/// Parses scene XML given as a string, as if it were the file
/// `virtual_path`: locations name `virtual_path`, and includes and relative
/// file names resolve against its directory.
pub fn parse_str(text: &str, virtual_path: &Path, overrides: &[(String, String)]) -> Result<SceneTree> {
    let canonical = fs::canonicalize(virtual_path).unwrap_or_else(|_| absolute(virtual_path));
    Parser::new(overrides)?.run(text, virtual_path, canonical)
}
