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

use std::collections::HashMap;
use std::fmt::{self, Display};
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DMat3, DMat4, DVec3, DVec4};
use roxmltree::{Document, Node, NodeType, ParsingOptions};

use crate::diagnostic::{Diagnostic, Location, Result};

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

const OBJECT_TAGS: [&str; 12] = [
    "integrator",
    "sensor",
    "film",
    "sampler",
    "rfilter",
    "shape",
    "bsdf",
    "emitter",
    "texture",
    "medium",
    "phase",
    "volume",
];
const PROPERTY_TAGS: [&str; 9] =
    ["integer", "float", "boolean", "string", "rgb", "point", "vector", "spectrum", "transform"];
const OTHER_TAGS: [&str; 5] = ["default", "include", "path", "ref", "alias"];
const TRANSFORM_OPS: [&str; 5] = ["translate", "rotate", "scale", "matrix", "lookat"];

/// A parsed scene file: the root `<scene>` object and any warnings.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneTree {
    /// The root `<scene>` object (tag `"scene"`, empty plugin type).
    pub root: Arc<SceneObject>,
    /// Non-fatal problems found while parsing, in the order found.
    pub warnings: Vec<Diagnostic>,
}

/// One object of the scene (`<shape>`, `<bsdf>`, ... or the root `<scene>`).
///
/// An object referenced several times (through `<ref>`) is the same `Arc`
/// each time; use [`Arc::ptr_eq`] to recognise shared objects.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// The element name: `"scene"`, `"integrator"`, `"sensor"`, `"film"`,
    /// `"sampler"`, `"rfilter"`, `"shape"`, `"bsdf"`, `"emitter"`,
    /// `"texture"`, `"medium"`, `"phase"` or `"volume"`.
    pub tag: String,
    /// The `type` attribute (the plugin name); `""` for `<scene>`.
    pub plugin_type: String,
    /// The `id` attribute, if any.
    pub id: Option<String>,
    /// The `name` attribute: the slot this object fills in its parent (e.g.
    /// `reflectance` for `<texture name="reflectance" type="bitmap">`).
    pub name: Option<String>,
    /// Where the object's element is.
    pub location: Location,
    /// The object's properties, in document order.
    pub properties: Vec<Property>,
    /// Nested objects, inline or through `<ref>`, in document order.
    pub children: Vec<Child>,
    /// Absolute directories to resolve this object's relative file names
    /// against, in order (see the module documentation).
    pub search_paths: Arc<Vec<PathBuf>>,
}

/// A nested object of a [`SceneObject`].
#[derive(Debug, Clone, PartialEq)]
pub struct Child {
    /// The slot name: the `name` attribute of the nested element or `<ref>`.
    pub name: Option<String>,
    /// The nested (or referenced) object.
    pub object: Arc<SceneObject>,
    /// Where the nested element or the `<ref>` is.
    pub location: Location,
}

/// A named value of a [`SceneObject`] (`<float name="fov" value="45"/>`).
#[derive(Debug, Clone, PartialEq)]
pub struct Property {
    /// The `name` attribute.
    pub name: String,
    /// The parsed value.
    pub value: Value,
    /// Where the property's element is.
    pub location: Location,
}

/// The value of a [`Property`].
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `<integer>`.
    Integer(i64),
    /// `<float>`.
    Float(f64),
    /// `<boolean>`.
    Boolean(bool),
    /// `<string>`.
    String(String),
    /// `<rgb>`, or a uniform `<spectrum>` (all three components equal).
    Rgb([f64; 3]),
    /// `<point>`.
    Point([f64; 3]),
    /// `<vector>`.
    Vector([f64; 3]),
    /// `<transform>`: the composed matrix (column vectors, `p' = M * p`).
    Transform(DMat4),
}

impl Value {
    /// The XML tag name of the value's kind (`"integer"`, `"float"`,
    /// `"boolean"`, `"string"`, `"rgb"`, `"point"`, `"vector"`,
    /// `"transform"`), for error messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Integer(_) => "integer",
            Value::Float(_) => "float",
            Value::Boolean(_) => "boolean",
            Value::String(_) => "string",
            Value::Rgb(_) => "rgb",
            Value::Point(_) => "point",
            Value::Vector(_) => "vector",
            Value::Transform(_) => "transform",
        }
    }
}

impl SceneObject {
    /// Finds a file named by this object: an absolute `filename` is returned
    /// as is if it exists; a relative one is joined to each of the
    /// [`search_paths`](Self::search_paths) in turn and the first that exists
    /// is returned. `None` when nothing exists.
    pub fn resolve_file(&self, filename: &str) -> Option<PathBuf> {
        resolve_in(filename, &self.search_paths, |p| p.exists())
    }

    /// The property called `name`, if any.
    pub fn property(&self, name: &str) -> Option<&Property> {
        self.properties.iter().find(|p| p.name == name)
    }

    /// The child in the slot called `name`, if any.
    pub fn child(&self, name: &str) -> Option<&Child> {
        self.children.iter().find(|c| c.name.as_deref() == Some(name))
    }
}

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

// ---------------------------------------------------------------------------
// Parsing
// ---------------------------------------------------------------------------

/// A `$variable`.
struct Param {
    name: String,
    value: String,
    from_override: bool,
    used: bool,
}

/// An object as parsed, before references are resolved.
struct RawObject {
    tag: String,
    plugin_type: String,
    id: Option<String>,
    name: Option<String>,
    location: Location,
    properties: Vec<Property>,
    children: Vec<RawChild>,
    /// The declaring file's directory, then the including files' ones.
    dirs: Arc<Vec<PathBuf>>,
}

enum Target {
    Inline(usize),
    Ref(String),
}

struct RawChild {
    name: Option<String>,
    target: Target,
    location: Location,
}

struct IdEntry {
    object: usize,
    location: Location,
}

/// A file being parsed.
struct Frame {
    canonical: PathBuf,
    display: PathBuf,
    /// This file's directory, then the including files' ones.
    dirs: Arc<Vec<PathBuf>>,
}

/// Per-file information for locations and version upgrades.
struct Source {
    path: PathBuf,
    line_starts: Vec<usize>,
    /// The file's version is below 2.0.0.
    upgrade: bool,
}

impl Source {
    fn new(path: &Path, text: &str) -> Self {
        let line_starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        Source { path: path.to_path_buf(), line_starts, upgrade: false }
    }

    fn loc(&self, node: Node<'_, '_>) -> Location {
        let text = node.document().input_text();
        let pos = node.range().start;
        let line = self.line_starts.partition_point(|&s| s <= pos);
        let start = self.line_starts.get(line.wrapping_sub(1)).copied().unwrap_or(0);
        let column = text.get(start..pos).map_or(0, |s| s.chars().count()) + 1;
        Location {
            file: self.path.clone(),
            line: u32::try_from(line).unwrap_or(u32::MAX),
            column: u32::try_from(column).unwrap_or(u32::MAX),
        }
    }

    /// An error about `node`: `<tag name="..">: msg`.
    fn err(&self, node: Node<'_, '_>, msg: impl Display) -> Diagnostic {
        Diagnostic::at(self.loc(node), format!("{}: {}", describe(node), msg))
    }

    /// The element's tag, with the pre-2.0 `lookAt` spelling upgraded.
    fn tag(&self, node: Node<'_, '_>) -> String {
        let tag = node.tag_name().name();
        if self.upgrade && tag == "lookAt" {
            "lookat".to_string()
        } else {
            tag.to_string()
        }
    }
}

/// The attributes of one element after `$variable` substitution.
struct Attrs(Vec<(String, String)>);

impl Attrs {
    fn get(&self, key: &str) -> Option<&str> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    fn has(&self, key: &str) -> bool {
        self.get(key).is_some()
    }
}

/// What an object (or the scene) collects while its children are parsed.
struct Container {
    at_scene_root: bool,
    properties: Vec<Property>,
    children: Vec<RawChild>,
    names: HashMap<String, Location>,
}

impl Container {
    fn new(at_scene_root: bool) -> Self {
        Container { at_scene_root, properties: Vec::new(), children: Vec::new(), names: HashMap::new() }
    }

    fn claim_name(&mut self, src: &Source, node: Node<'_, '_>, name: &str) -> Result<Location> {
        let loc = src.loc(node);
        if let Some(previous) = self.names.get(name) {
            return Err(src.err(node, format!("property '{name}' was specified multiple times (first at {previous})")));
        }
        self.names.insert(name.to_string(), loc.clone());
        Ok(loc)
    }

    fn add_property(&mut self, src: &Source, node: Node<'_, '_>, name: String, value: Value) -> Result<()> {
        let location = self.claim_name(src, node, &name)?;
        self.properties.push(Property { name, value, location });
        Ok(())
    }

    fn add_child(&mut self, src: &Source, node: Node<'_, '_>, name: Option<String>, target: Target) -> Result<()> {
        let location = match &name {
            Some(n) => self.claim_name(src, node, n)?,
            None => src.loc(node),
        };
        self.children.push(RawChild { name, target, location });
        Ok(())
    }
}

struct Parser {
    objects: Vec<Option<RawObject>>,
    ids: HashMap<String, IdEntry>,
    params: Vec<Param>,
    path_dirs: Vec<PathBuf>,
    frames: Vec<Frame>,
    warnings: Vec<Diagnostic>,
    total_bytes: u64,
}

impl Parser {
    fn new(overrides: &[(String, String)]) -> Result<Self> {
        let mut params: Vec<Param> = Vec::new();
        for (name, value) in overrides {
            if name.is_empty() {
                return Err(Diagnostic::new(format!(
                    "override with an empty variable name (value '{}')",
                    shorten(value)
                )));
            }
            match params.iter_mut().find(|p| &p.name == name) {
                Some(p) => p.value = value.clone(),
                None => {
                    params.push(Param { name: name.clone(), value: value.clone(), from_override: true, used: false })
                }
            }
        }
        Ok(Parser {
            objects: Vec::new(),
            ids: HashMap::new(),
            params,
            path_dirs: Vec::new(),
            frames: Vec::new(),
            warnings: Vec::new(),
            total_bytes: 0,
        })
    }

    fn run(mut self, text: &str, path: &Path, canonical: PathBuf) -> Result<SceneTree> {
        self.add_bytes(text.len()).map_err(|msg| Diagnostic::at(Location::file(path), msg))?;
        let doc = parse_document(text, path)?;
        let root = doc.root_element();
        self.push_frame(canonical, path);
        let mut src = Source::new(path, text);
        if root.tag_name().name() != "scene" {
            return Err(src.err(root, "the root element must be <scene version=\"...\">"));
        }
        let attrs = self.attrs(&src, root)?;
        let version = require(&src, root, &attrs, "version")?;
        src.upgrade = self.check_version(&src, root, version)?;
        check_allowed(&src, root, &attrs, &["version", "id"])?;
        let index = self.reserve();
        let id = self.id_attr(&src, root, &attrs)?;
        if let Some(id) = &id {
            self.register_id(&src, root, id, index)?;
        }
        let mut container = Container::new(true);
        self.parse_children(&src, root, &mut container, 1)?;
        let dirs = self.current_dirs();
        self.finish_object(
            index,
            RawObject {
                tag: "scene".to_string(),
                plugin_type: String::new(),
                id,
                name: None,
                location: src.loc(root),
                properties: container.properties,
                children: container.children,
                dirs,
            },
        );
        self.frames.pop();

        for p in &self.params {
            if p.from_override && !p.used {
                self.warnings.push(Diagnostic::new(format!(
                    "override '{}' is never used: no attribute of the scene refers to ${}",
                    p.name, p.name
                )));
            }
        }

        let mut builder = Builder {
            objects: self.objects,
            ids: self.ids,
            path_dirs: self.path_dirs,
            memo: Vec::new(),
            search_paths: HashMap::new(),
        };
        builder.memo.resize_with(builder.objects.len(), || None);
        let (root, _) = builder.build(index, 0)?;
        Ok(SceneTree { root, warnings: self.warnings })
    }

    fn add_bytes(&mut self, len: usize) -> std::result::Result<(), String> {
        self.total_bytes = self.total_bytes.saturating_add(len as u64);
        if self.total_bytes > MAX_TOTAL_BYTES {
            return Err(format!(
                "the scene's XML files (counting repeated includes) exceed {} MiB in total",
                MAX_TOTAL_BYTES / (1024 * 1024)
            ));
        }
        Ok(())
    }

    fn push_frame(&mut self, canonical: PathBuf, display: &Path) {
        let mut dirs = vec![parent_dir(display)];
        if let Some(outer) = self.frames.last() {
            for d in outer.dirs.iter() {
                if !dirs.contains(d) {
                    dirs.push(d.clone());
                }
            }
        }
        self.frames.push(Frame { canonical, display: display.to_path_buf(), dirs: Arc::new(dirs) });
    }

    fn current_dirs(&self) -> Arc<Vec<PathBuf>> {
        self.frames.last().map(|f| f.dirs.clone()).unwrap_or_default()
    }

    /// Where `<include>` and `<path>` look right now.
    fn lookup_dirs(&self) -> Vec<PathBuf> {
        search_order(&self.current_dirs(), &self.path_dirs)
    }

    fn reserve(&mut self) -> usize {
        self.objects.push(None);
        self.objects.len() - 1
    }

    fn finish_object(&mut self, index: usize, object: RawObject) {
        if let Some(slot) = self.objects.get_mut(index) {
            *slot = Some(object);
        }
    }

    fn register_id(&mut self, src: &Source, node: Node<'_, '_>, id: &str, object: usize) -> Result<()> {
        if let Some(previous) = self.ids.get(id) {
            return Err(src.err(node, format!("duplicate id '{id}' (first declared at {})", previous.location)));
        }
        self.ids.insert(id.to_string(), IdEntry { object, location: src.loc(node) });
        Ok(())
    }

    /// Parses a version attribute; returns whether the file needs the
    /// pre-2.0 upgrade.
    fn check_version(&mut self, src: &Source, node: Node<'_, '_>, version: &str) -> Result<bool> {
        let parts: Vec<&str> = version.split(['.', ' ']).filter(|s| !s.is_empty()).collect();
        let numbers: Option<Vec<u32>> = parts.iter().map(|p| p.parse::<u32>().ok()).collect();
        let major = match numbers.as_deref() {
            Some([major, _, _]) => *major,
            _ => {
                return Err(src.err(
                    node,
                    format!(
                        "could not parse version number '{}' (expected three numbers, like \"3.0.0\")",
                        shorten(version)
                    ),
                ))
            }
        };
        if major < 2 {
            self.warnings.push(Diagnostic::at(
                src.loc(node),
                format!(
                    "scene version {version} predates Mitsuba 2: parameter names are camelCase \
                     there; converting them to snake_case (e.g. 'toWorld' -> 'to_world')"
                ),
            ));
            return Ok(true);
        }
        Ok(false)
    }

    /// The element's attributes, with `$variables` substituted.
    fn attrs(&mut self, src: &Source, node: Node<'_, '_>) -> Result<Attrs> {
        let mut list = Vec::new();
        for a in node.attributes() {
            let value = self.substitute(src, node, a.name(), a.value())?;
            list.push((a.name().to_string(), value));
        }
        Ok(Attrs(list))
    }

    fn substitute(&mut self, src: &Source, node: Node<'_, '_>, attr: &str, raw: &str) -> Result<String> {
        if !raw.contains('$') {
            return Ok(raw.to_string());
        }
        let mut out = String::new();
        let mut rest = raw;
        while let Some(pos) = rest.find('$') {
            out.push_str(&rest[..pos]);
            let after = &rest[pos + 1..];
            let best = self
                .params
                .iter()
                .enumerate()
                .filter(|(_, p)| after.starts_with(p.name.as_str()))
                .max_by_key(|(_, p)| p.name.len())
                .map(|(i, _)| i);
            let Some(param) = best.and_then(|i| self.params.get_mut(i)) else {
                let ident: String = after.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                let msg = if ident.is_empty() {
                    format!("stray '$' in attribute '{attr}' ('{}'): '$' starts a variable reference", shorten(raw))
                } else {
                    format!(
                        "undefined variable '${ident}' in attribute '{attr}' (declare it with \
                         <default name=\"{ident}\" value=\"...\"/> before its first use, or \
                         pass an override)"
                    )
                };
                return Err(src.err(node, msg));
            };
            param.used = true;
            out.push_str(&param.value);
            rest = &after[param.name.len()..];
            if out.len() > MAX_ATTRIBUTE_BYTES {
                return Err(src.err(
                    node,
                    format!(
                        "attribute '{attr}' is longer than {MAX_ATTRIBUTE_BYTES} bytes after \
                         variable substitution"
                    ),
                ));
            }
        }
        out.push_str(rest);
        Ok(out)
    }

    /// The `id` attribute, checked (and renamed for pre-2.0 files).
    fn id_attr(&mut self, src: &Source, node: Node<'_, '_>, attrs: &Attrs) -> Result<Option<String>> {
        let Some(id) = attrs.get("id") else {
            return Ok(None);
        };
        if id.is_empty() {
            return Err(src.err(node, "attribute 'id' must not be empty"));
        }
        if id.starts_with('_') {
            if src.upgrade {
                let new_id = format!("ID{id}__UPGR");
                self.warnings.push(Diagnostic::at(
                    src.loc(node),
                    format!("changing identifier '{id}' to '{new_id}' (leading underscores are reserved)"),
                ));
                return Ok(Some(new_id));
            }
            return Err(
                src.err(node, format!("invalid id '{id}': leading underscores are reserved for internal identifiers"))
            );
        }
        Ok(Some(id.to_string()))
    }

    fn parse_children(
        &mut self,
        src: &Source,
        node: Node<'_, '_>,
        container: &mut Container,
        depth: usize,
    ) -> Result<()> {
        for child in node.children() {
            match child.node_type() {
                NodeType::Element => self.parse_element(src, child, container, depth)?,
                NodeType::Text => check_blank_text(src, child)?,
                _ => {}
            }
        }
        Ok(())
    }

    fn parse_element(
        &mut self,
        src: &Source,
        node: Node<'_, '_>,
        container: &mut Container,
        depth: usize,
    ) -> Result<()> {
        if depth > MAX_NESTING_DEPTH {
            return Err(src.err(
                node,
                format!("elements are nested too deeply (limit {MAX_NESTING_DEPTH}, counting <include>s)"),
            ));
        }
        let tag = src.tag(node);
        let attrs = self.attrs(src, node)?;
        let tag = tag.as_str();
        if OBJECT_TAGS.contains(&tag) {
            let (index, name) = self.parse_object(src, node, tag, &attrs, depth)?;
            return container.add_child(src, node, name, Target::Inline(index));
        }
        if PROPERTY_TAGS.contains(&tag) {
            let (name, value) = self.parse_property(src, node, tag, &attrs)?;
            return container.add_property(src, node, name, value);
        }
        match tag {
            "ref" => {
                check_allowed(src, node, &attrs, &["id", "name"])?;
                check_leaf(src, node)?;
                let Some(id) = self.id_attr(src, node, &attrs)? else {
                    return Err(src.err(node, "missing required attribute 'id'"));
                };
                let name = slot_name(src, node, &attrs)?;
                container.add_child(src, node, name, Target::Ref(id))
            }
            "alias" => {
                check_allowed(src, node, &attrs, &["id", "as"])?;
                check_leaf(src, node)?;
                require(src, node, &attrs, "id")?;
                let as_id = require(src, node, &attrs, "as")?.to_string();
                let id = self.id_attr(src, node, &attrs)?.unwrap_or_default();
                let Some(object) = self.ids.get(&id).map(|e| e.object) else {
                    return Err(src.err(
                        node,
                        format!("unknown id '{id}' (an <alias> must refer to an object declared before it)"),
                    ));
                };
                if as_id.is_empty() {
                    return Err(src.err(node, "attribute 'as' must not be empty"));
                }
                self.register_id(src, node, &as_id, object)
            }
            "default" => {
                check_allowed(src, node, &attrs, &["name", "value"])?;
                check_leaf(src, node)?;
                let name = require(src, node, &attrs, "name")?;
                let value = require(src, node, &attrs, "value")?;
                if name.is_empty() {
                    return Err(src.err(node, "attribute 'name' must not be empty"));
                }
                if name.contains(',') {
                    return Err(src.err(node, format!("invalid character ',' in variable name '{name}'")));
                }
                if !self.params.iter().any(|p| p.name == name) {
                    self.params.push(Param {
                        name: name.to_string(),
                        value: value.to_string(),
                        from_override: false,
                        used: true,
                    });
                }
                Ok(())
            }
            "path" => {
                check_allowed(src, node, &attrs, &["value"])?;
                check_leaf(src, node)?;
                let value = require(src, node, &attrs, "value")?;
                if !container.at_scene_root {
                    return Err(src.err(node, "<path> can only occur directly inside the root <scene>"));
                }
                let dirs = self.lookup_dirs();
                let Some(found) = resolve_in(value, &dirs, |p| p.is_dir()) else {
                    return Err(src.err(
                        node,
                        format!("directory '{}' not found (searched: {})", shorten(value), list_dirs(&dirs)),
                    ));
                };
                self.path_dirs.push(absolute(&found));
                Ok(())
            }
            "include" => self.parse_include(src, node, &attrs, container, depth),
            "scene" => Err(src.err(node, "<scene> can only be the root element of a file")),
            t if TRANSFORM_OPS.contains(&t) => Err(src.err(node, format!("<{t}> can only occur inside a <transform>"))),
            t => Err(src.err(
                node,
                format!(
                    "unknown tag <{t}>; known tags are: {}, {}, {}",
                    OBJECT_TAGS.join(", "),
                    PROPERTY_TAGS.join(", "),
                    OTHER_TAGS.join(", ")
                ),
            )),
        }
    }

    fn parse_object(
        &mut self,
        src: &Source,
        node: Node<'_, '_>,
        tag: &str,
        attrs: &Attrs,
        depth: usize,
    ) -> Result<(usize, Option<String>)> {
        let at_file_root = node.parent().is_some_and(|p| p.is_root());
        let allowed: &[&str] = if at_file_root { &["type", "id", "name", "version"] } else { &["type", "id", "name"] };
        check_allowed(src, node, attrs, allowed)?;
        let plugin_type = require(src, node, attrs, "type")?.to_string();
        if plugin_type.is_empty() {
            return Err(src.err(node, "attribute 'type' must not be empty"));
        }
        let name = slot_name(src, node, attrs)?;
        let id = self.id_attr(src, node, attrs)?;
        let index = self.reserve();
        if let Some(id) = &id {
            self.register_id(src, node, id, index)?;
        }
        let mut container = Container::new(false);
        self.parse_children(src, node, &mut container, depth + 1)?;
        let dirs = self.current_dirs();
        self.finish_object(
            index,
            RawObject {
                tag: tag.to_string(),
                plugin_type,
                id,
                name: name.clone(),
                location: src.loc(node),
                properties: container.properties,
                children: container.children,
                dirs,
            },
        );
        Ok((index, name))
    }

    fn parse_property(
        &mut self,
        src: &Source,
        node: Node<'_, '_>,
        tag: &str,
        attrs: &Attrs,
    ) -> Result<(String, Value)> {
        if tag == "spectrum" && attrs.has("type") {
            return Err(src.err(
                node,
                "spectrum plugins (<spectrum type=\"...\">) are not supported; use <rgb> or a \
                 uniform <spectrum name=\"...\" value=\"0.5\"/>",
            ));
        }
        let allowed: &[&str] = match tag {
            "transform" => &["name"],
            "spectrum" => &["name", "value", "filename"],
            "point" | "vector" => &["name", "value", "x", "y", "z"],
            _ => &["name", "value"],
        };
        check_allowed(src, node, attrs, allowed)?;
        let Some(name) = slot_name(src, node, attrs)? else {
            return Err(src.err(node, "missing required attribute 'name'"));
        };
        if tag == "transform" {
            let matrix = self.parse_transform(src, node)?;
            return Ok((name, Value::Transform(matrix)));
        }
        check_leaf(src, node)?;
        let value = match tag {
            "integer" => {
                let v = require(src, node, attrs, "value")?;
                match v.trim().parse::<i64>() {
                    Ok(i) => Value::Integer(i),
                    Err(_) => {
                        return Err(
                            src.err(node, format!("expected an integer for attribute 'value', got '{}'", shorten(v)))
                        )
                    }
                }
            }
            "float" => Value::Float(number(src, node, "value", require(src, node, attrs, "value")?)?),
            "boolean" => {
                let v = require(src, node, attrs, "value")?;
                match v.trim().to_ascii_lowercase().as_str() {
                    "true" => Value::Boolean(true),
                    "false" => Value::Boolean(false),
                    _ => {
                        return Err(src.err(
                            node,
                            format!("expected 'true' or 'false' for attribute 'value', got '{}'", shorten(v)),
                        ))
                    }
                }
            }
            "string" => Value::String(require(src, node, attrs, "value")?.to_string()),
            "rgb" => {
                let v = require(src, node, attrs, "value")?;
                let n = numbers(src, node, "value", v)?;
                match n.as_slice() {
                    [g] => Value::Rgb([*g; 3]),
                    [r, g, b] => Value::Rgb([*r, *g, *b]),
                    _ => {
                        return Err(src.err(
                            node,
                            format!(
                                "expected 1 or 3 numbers for attribute 'value', got {} ('{}')",
                                n.len(),
                                shorten(v)
                            ),
                        ))
                    }
                }
            }
            "spectrum" => parse_spectrum(src, node, attrs)?,
            "point" | "vector" => {
                let Some(v) = xyz(src, node, attrs, "value", 0.0)? else {
                    return Err(src.err(node, "expected a 'value' attribute or 'x'/'y'/'z' attributes"));
                };
                if tag == "point" {
                    Value::Point(v.to_array())
                } else {
                    Value::Vector(v.to_array())
                }
            }
            _ => return Err(src.err(node, format!("unknown property tag <{tag}>"))),
        };
        Ok((name, value))
    }

    fn parse_transform(&mut self, src: &Source, node: Node<'_, '_>) -> Result<DMat4> {
        let mut matrix = DMat4::IDENTITY;
        for op in node.children() {
            match op.node_type() {
                NodeType::Element => {}
                NodeType::Text => {
                    check_blank_text(src, op)?;
                    continue;
                }
                _ => continue,
            }
            let tag = src.tag(op);
            if !TRANSFORM_OPS.contains(&tag.as_str()) {
                return Err(src.err(
                    op,
                    format!("<{tag}> cannot occur inside a <transform>; expected one of: {}", TRANSFORM_OPS.join(", ")),
                ));
            }
            let attrs = self.attrs(src, op)?;
            check_leaf(src, op)?;
            let m = transform_op(src, op, &tag, &attrs)?;
            matrix = m * matrix;
        }
        if !matrix.is_finite() {
            return Err(src.err(node, "the resulting matrix is not finite"));
        }
        Ok(matrix)
    }

    fn parse_include(
        &mut self,
        src: &Source,
        node: Node<'_, '_>,
        attrs: &Attrs,
        container: &mut Container,
        depth: usize,
    ) -> Result<()> {
        check_allowed(src, node, attrs, &["filename"])?;
        check_leaf(src, node)?;
        let filename = require(src, node, attrs, "filename")?;
        if self.frames.len() > MAX_INCLUDE_DEPTH {
            return Err(src.err(node, format!("includes are nested too deeply (limit {MAX_INCLUDE_DEPTH})")));
        }
        let dirs = self.lookup_dirs();
        let Some(resolved) = resolve_in(filename, &dirs, |p| p.is_file()) else {
            return Err(src.err(
                node,
                format!("included file '{}' not found (searched: {})", shorten(filename), list_dirs(&dirs)),
            ));
        };
        let resolved = absolute(&resolved);
        let canonical = fs::canonicalize(&resolved).unwrap_or_else(|_| resolved.clone());
        if let Some(first) = self.frames.iter().position(|f| f.canonical == canonical) {
            let chain: Vec<String> = self.frames[first..]
                .iter()
                .map(|f| f.display.display().to_string())
                .chain(std::iter::once(resolved.display().to_string()))
                .collect();
            return Err(src.err(node, format!("recursive include: {}", chain.join(" -> "))));
        }
        let text = read_text_file(&resolved)
            .map_err(|msg| src.err(node, format!("cannot read included file '{}': {msg}", resolved.display())))?;
        self.add_bytes(text.len()).map_err(|msg| src.err(node, msg))?;
        let include_loc = src.loc(node);
        self.push_frame(canonical, &resolved);
        let result = self.parse_included(&text, &resolved, container, depth);
        self.frames.pop();
        result.map_err(|mut e| {
            if e.location.as_ref().is_some_and(|l| l.file != include_loc.file) {
                e.message.push_str(&format!(" (included from {include_loc})"));
            }
            e
        })
    }

    fn parse_included(&mut self, text: &str, path: &Path, container: &mut Container, depth: usize) -> Result<()> {
        let doc = parse_document(text, path)?;
        let root = doc.root_element();
        let mut src = Source::new(path, text);
        if let Some(raw) = root.attribute("version") {
            let version = self.substitute(&src, root, "version", raw)?;
            src.upgrade = self.check_version(&src, root, &version)?;
        }
        let tag = src.tag(root);
        if tag == "scene" {
            let attrs = self.attrs(&src, root)?;
            check_allowed(&src, root, &attrs, &["version"])?;
            self.parse_children(&src, root, container, depth + 1)
        } else if OBJECT_TAGS.contains(&tag.as_str()) {
            self.parse_element(&src, root, container, depth + 1)
        } else {
            Err(src.err(root, "the root element of an included file must be <scene> or an object"))
        }
    }
}

// ---------------------------------------------------------------------------
// Resolving references
// ---------------------------------------------------------------------------

/// A shared list of directories.
type Dirs = Arc<Vec<PathBuf>>;

struct Builder {
    objects: Vec<Option<RawObject>>,
    ids: HashMap<String, IdEntry>,
    path_dirs: Vec<PathBuf>,
    /// Finished objects and their height (longest chain of objects below).
    memo: Vec<Option<(Arc<SceneObject>, usize)>>,
    /// Search paths per file-directory chain, keyed by the chain's address
    /// (the chain is kept alive in the value so the address stays unique).
    search_paths: HashMap<usize, (Dirs, Dirs)>,
}

impl Builder {
    fn build(&mut self, index: usize, depth: usize) -> Result<(Arc<SceneObject>, usize)> {
        if let Some(Some(done)) = self.memo.get(index) {
            return Ok(done.clone());
        }
        let Some(raw) = self.objects.get_mut(index).and_then(Option::take) else {
            return Err(Diagnostic::new("internal error: object graph is inconsistent"));
        };
        let too_deep = || {
            Diagnostic::at(
                raw.location.clone(),
                format!("objects are nested too deeply (limit {MAX_OBJECT_DEPTH} levels, counting <ref>s)"),
            )
        };
        if depth > MAX_OBJECT_DEPTH {
            return Err(too_deep());
        }
        let mut height = 0;
        let mut children = Vec::with_capacity(raw.children.len());
        for child in raw.children.iter() {
            let target = match &child.target {
                Target::Inline(i) => *i,
                Target::Ref(id) => match self.ids.get(id) {
                    Some(entry) => entry.object,
                    None => {
                        return Err(Diagnostic::at(
                            child.location.clone(),
                            format!("<ref id=\"{id}\">: unknown id '{id}'"),
                        ))
                    }
                },
            };
            let finished = matches!(self.memo.get(target), Some(Some(_)));
            let pending = matches!(self.objects.get(target), Some(Some(_)));
            if !finished && !pending {
                let id = match &child.target {
                    Target::Ref(id) => id.as_str(),
                    Target::Inline(_) => "",
                };
                return Err(Diagnostic::at(
                    child.location.clone(),
                    format!(
                        "<ref id=\"{id}\">: reference cycle: the object with id '{id}' contains \
                         this reference"
                    ),
                ));
            }
            let (object, h) = self.build(target, depth + 1)?;
            height = height.max(h + 1);
            children.push(Child { name: child.name.clone(), object, location: child.location.clone() });
        }
        if height > MAX_OBJECT_DEPTH {
            return Err(too_deep());
        }
        let search_paths = self.search_paths_for(&raw.dirs);
        let object = Arc::new(SceneObject {
            tag: raw.tag,
            plugin_type: raw.plugin_type,
            id: raw.id,
            name: raw.name,
            location: raw.location,
            properties: raw.properties,
            children,
            search_paths,
        });
        if let Some(slot) = self.memo.get_mut(index) {
            *slot = Some((object.clone(), height));
        }
        Ok((object, height))
    }

    fn search_paths_for(&mut self, dirs: &Arc<Vec<PathBuf>>) -> Arc<Vec<PathBuf>> {
        let key = Arc::as_ptr(dirs) as usize;
        if let Some((_, paths)) = self.search_paths.get(&key) {
            return paths.clone();
        }
        let paths = Arc::new(search_order(dirs, &self.path_dirs));
        self.search_paths.insert(key, (dirs.clone(), paths.clone()));
        paths
    }
}

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// `[own dir, <path> dirs latest first, enclosing files' dirs]`, deduplicated.
fn search_order(dirs: &[PathBuf], path_dirs: &[PathBuf]) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    let candidates = dirs.iter().take(1).chain(path_dirs.iter().rev()).chain(dirs.iter().skip(1));
    for d in candidates {
        if !out.contains(d) {
            out.push(d.clone());
        }
    }
    out
}

fn resolve_in(name: &str, dirs: &[PathBuf], ok: impl Fn(&Path) -> bool) -> Option<PathBuf> {
    if name.is_empty() {
        return None;
    }
    let path = Path::new(name);
    if path.is_absolute() {
        return ok(path).then(|| path.to_path_buf());
    }
    dirs.iter().map(|d| d.join(path)).find(|p| ok(p))
}

fn list_dirs(dirs: &[PathBuf]) -> String {
    if dirs.is_empty() {
        return "no directories".to_string();
    }
    dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
}

fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// The absolute directory containing `file`.
fn parent_dir(file: &Path) -> PathBuf {
    let abs = absolute(file);
    match abs.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => absolute(Path::new(".")),
    }
}

fn read_text_file(path: &Path) -> std::result::Result<String, String> {
    let meta = fs::metadata(path).map_err(|e| e.to_string())?;
    if meta.is_dir() {
        return Err("it is a directory".to_string());
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!(
            "the file is too large ({} bytes; the limit is {} MiB)",
            meta.len(),
            MAX_FILE_BYTES / (1024 * 1024)
        ));
    }
    let bytes = fs::read(path).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(format!("the file is too large (the limit is {} MiB)", MAX_FILE_BYTES / (1024 * 1024)));
    }
    let mut text = String::from_utf8(bytes)
        .map_err(|e| format!("the file is not valid UTF-8 (at byte {})", e.utf8_error().valid_up_to()))?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

fn parse_document<'i>(text: &'i str, path: &Path) -> Result<Document<'i>> {
    let options = ParsingOptions { allow_dtd: true, ..ParsingOptions::default() };
    Document::parse_with_options(text, options).map_err(|e| {
        let pos = e.pos();
        let full = e.to_string();
        let suffix = format!(" at {pos}");
        let msg = full.strip_suffix(&suffix).unwrap_or(&full);
        Diagnostic::at(
            Location { file: path.to_path_buf(), line: pos.row, column: pos.col },
            format!("XML syntax error: {msg}"),
        )
    })
}

/// `<tag name=".." type=".." id="..">`, for messages.
fn describe(node: Node<'_, '_>) -> String {
    let mut s = format!("<{}", node.tag_name().name());
    let mut keys = vec!["name", "type", "id", "filename"];
    if node.tag_name().name() == "path" {
        keys.push("value");
    }
    for key in keys {
        if let Some(v) = node.attribute(key) {
            s.push_str(&format!(" {key}=\"{}\"", shorten(v)));
        }
    }
    s.push('>');
    s
}

/// At most 60 characters of `s`, for messages.
fn shorten(s: &str) -> String {
    const MAX: usize = 60;
    if s.chars().count() <= MAX {
        s.to_string()
    } else {
        let mut out: String = s.chars().take(MAX).collect();
        out.push_str("...");
        out
    }
}

fn check_allowed(src: &Source, node: Node<'_, '_>, attrs: &Attrs, allowed: &[&str]) -> Result<()> {
    for (key, _) in &attrs.0 {
        if !allowed.contains(&key.as_str()) {
            return Err(src.err(node, format!("unexpected attribute '{key}' (allowed: {})", allowed.join(", "))));
        }
    }
    Ok(())
}

fn require<'a>(src: &Source, node: Node<'_, '_>, attrs: &'a Attrs, key: &str) -> Result<&'a str> {
    attrs.get(key).ok_or_else(|| src.err(node, format!("missing required attribute '{key}'")))
}

/// The `name` attribute of a property, object or reference, checked (and
/// converted to snake_case for pre-2.0 files).
fn slot_name(src: &Source, node: Node<'_, '_>, attrs: &Attrs) -> Result<Option<String>> {
    let Some(name) = attrs.get("name") else {
        return Ok(None);
    };
    let name = if src.upgrade { camel_to_snake(name) } else { name.to_string() };
    if name.is_empty() {
        return Err(src.err(node, "attribute 'name' must not be empty"));
    }
    if name.starts_with('_') {
        return Err(
            src.err(node, format!("invalid name '{name}': leading underscores are reserved for internal identifiers"))
        );
    }
    Ok(Some(name))
}

/// Mitsuba's pre-2.0 name upgrade (`toWorld` -> `to_world`, `intIOR` ->
/// `int_ior`), reproduced step by step.
fn camel_to_snake(name: &str) -> String {
    let mut c: Vec<char> = name.chars().collect();
    let mut i = 0;
    while i + 1 < c.len() {
        if c[i].is_ascii_lowercase() && c[i + 1].is_ascii_uppercase() {
            c.insert(i + 1, '_');
            i += 2;
            while i < c.len() && c[i].is_ascii_uppercase() {
                c[i] = c[i].to_ascii_lowercase();
                i += 1;
            }
        }
        i += 1;
    }
    c.into_iter().collect()
}

fn check_blank_text(src: &Source, node: Node<'_, '_>) -> Result<()> {
    let text = node.text().unwrap_or("");
    if text.trim().is_empty() {
        return Ok(());
    }
    let parent = node.parent().map(describe).unwrap_or_else(|| "the document".to_string());
    Err(Diagnostic::at(src.loc(node), format!("unexpected text '{}' inside {parent}", shorten(text.trim()))))
}

/// Checks that a non-object element has no element or text children.
fn check_leaf(src: &Source, node: Node<'_, '_>) -> Result<()> {
    for child in node.children() {
        match child.node_type() {
            NodeType::Element => {
                return Err(src
                    .err(child, format!("cannot occur inside {} (only objects have nested elements)", describe(node))))
            }
            NodeType::Text => check_blank_text(src, child)?,
            _ => {}
        }
    }
    Ok(())
}

/// Parses a number the way Mitsuba's `stof` does (decimal, exponent,
/// `inf`; surrounding whitespace allowed; trailing garbage rejected). NaN is
/// rejected.
fn parse_f64(s: &str) -> Option<f64> {
    let v: f64 = s.trim().parse().ok()?;
    (!v.is_nan()).then_some(v)
}

fn number(src: &Source, node: Node<'_, '_>, attr: &str, s: &str) -> Result<f64> {
    parse_f64(s).ok_or_else(|| {
        src.err(node, format!("expected a floating point number for attribute '{attr}', got '{}'", shorten(s)))
    })
}

/// Numbers separated by commas and/or whitespace.
fn numbers(src: &Source, node: Node<'_, '_>, attr: &str, s: &str) -> Result<Vec<f64>> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| number(src, node, attr, t))
        .collect()
}

fn exactly3(src: &Source, node: Node<'_, '_>, attrs: &Attrs, attr: &str) -> Result<Option<DVec3>> {
    let Some(s) = attrs.get(attr) else {
        return Ok(None);
    };
    match numbers(src, node, attr, s)?.as_slice() {
        [x, y, z] => Ok(Some(DVec3::new(*x, *y, *z))),
        n => {
            Err(src.err(node, format!("expected 3 numbers for attribute '{attr}', got {} ('{}')", n.len(), shorten(s))))
        }
    }
}

/// A 3-vector from `value_key="x, y, z"` (or one number for all three) or
/// from `x`/`y`/`z` attributes (missing or empty ones are `default`).
/// `None` when none of these attributes is present.
fn xyz(src: &Source, node: Node<'_, '_>, attrs: &Attrs, value_key: &str, default: f64) -> Result<Option<DVec3>> {
    let has_xyz = ["x", "y", "z"].iter().any(|k| attrs.has(k));
    if let Some(s) = attrs.get(value_key) {
        if has_xyz {
            return Err(src.err(node, format!("cannot mix attribute '{value_key}' with 'x'/'y'/'z'")));
        }
        return match numbers(src, node, value_key, s)?.as_slice() {
            [v] => Ok(Some(DVec3::splat(*v))),
            [x, y, z] => Ok(Some(DVec3::new(*x, *y, *z))),
            n => Err(src.err(
                node,
                format!("expected 1 or 3 numbers for attribute '{value_key}', got {} ('{}')", n.len(), shorten(s)),
            )),
        };
    }
    if !has_xyz {
        return Ok(None);
    }
    let mut v = [default; 3];
    for (slot, key) in v.iter_mut().zip(["x", "y", "z"]) {
        if let Some(s) = attrs.get(key) {
            if !s.trim().is_empty() {
                *slot = number(src, node, key, s)?;
            }
        }
    }
    Ok(Some(DVec3::from_array(v)))
}

fn parse_spectrum(src: &Source, node: Node<'_, '_>, attrs: &Attrs) -> Result<Value> {
    match (attrs.get("value"), attrs.get("filename")) {
        (Some(_), Some(_)) | (None, None) => {
            Err(src.err(node, "expected exactly one of the attributes 'value' and 'filename'"))
        }
        (None, Some(_)) => Err(src.err(node, "only uniform spectra are supported (spectrum files are not)")),
        (Some(v), None) => {
            if v.contains(':') {
                return Err(src.err(
                    node,
                    format!("only uniform spectra are supported, got wavelength:value pairs '{}'", shorten(v)),
                ));
            }
            match numbers(src, node, "value", v)?.as_slice() {
                [g] => Ok(Value::Rgb([*g; 3])),
                n => Err(src.err(
                    node,
                    format!("expected a single number (a uniform spectrum) for attribute 'value', got {}", n.len()),
                )),
            }
        }
    }
}

fn transform_op(src: &Source, node: Node<'_, '_>, tag: &str, attrs: &Attrs) -> Result<DMat4> {
    let missing = || src.err(node, "expected a 'value' attribute or 'x'/'y'/'z' attributes");
    match tag {
        "translate" => {
            check_allowed(src, node, attrs, &["value", "x", "y", "z"])?;
            let v = xyz(src, node, attrs, "value", 0.0)?.ok_or_else(missing)?;
            Ok(DMat4::from_translation(v))
        }
        "scale" => {
            check_allowed(src, node, attrs, &["value", "x", "y", "z"])?;
            let v = xyz(src, node, attrs, "value", 1.0)?.ok_or_else(missing)?;
            Ok(DMat4::from_scale(v))
        }
        "rotate" => {
            check_allowed(src, node, attrs, &["angle", "axis", "value", "x", "y", "z"])?;
            let angle = number(src, node, "angle", require(src, node, attrs, "angle")?)?;
            let key = if attrs.has("axis") {
                if attrs.has("value") {
                    return Err(src.err(node, "cannot mix attributes 'axis' and 'value'"));
                }
                "axis"
            } else {
                "value"
            };
            let axis = xyz(src, node, attrs, key, 0.0)?.unwrap_or(DVec3::ZERO);
            if axis.length_squared() == 0.0 {
                return Err(src.err(node, "rotation axis is zero"));
            }
            Ok(rotation(axis, angle))
        }
        "matrix" => {
            check_allowed(src, node, attrs, &["value"])?;
            let s = require(src, node, attrs, "value")?;
            let n = numbers(src, node, "value", s)?;
            if let Ok(rows) = <[f64; 16]>::try_from(n.as_slice()) {
                Ok(DMat4::from_cols_array(&rows).transpose())
            } else if let Ok(rows) = <[f64; 9]>::try_from(n.as_slice()) {
                Ok(DMat4::from_mat3(DMat3::from_cols_array(&rows).transpose()))
            } else {
                Err(src
                    .err(node, format!("expected 16 (4x4) or 9 (3x3) numbers for attribute 'value', got {}", n.len())))
            }
        }
        "lookat" => {
            check_allowed(src, node, attrs, &["origin", "target", "up"])?;
            require(src, node, attrs, "origin")?;
            require(src, node, attrs, "target")?;
            let origin = exactly3(src, node, attrs, "origin")?.unwrap_or_default();
            let target = exactly3(src, node, attrs, "target")?.unwrap_or_default();
            let up = exactly3(src, node, attrs, "up")?;
            look_at(origin, target, up).map_err(|why| src.err(node, format!("degenerate lookat: {why}")))
        }
        _ => Err(src.err(node, format!("unknown transform operation <{tag}>"))),
    }
}

/// Mitsuba's `Transform::rotate`: rotation by `angle_deg` degrees about
/// `axis` (normalised here; must be nonzero), right-handed.
fn rotation(axis: DVec3, angle_deg: f64) -> DMat4 {
    let a = axis / axis.length();
    let (s, c) = angle_deg.to_radians().sin_cos();
    let omc = 1.0 - c;
    // Rows of the 3x3 rotation.
    let r0 = DVec3::new(a.x * a.x + (1.0 - a.x * a.x) * c, a.x * a.y * omc - a.z * s, a.x * a.z * omc + a.y * s);
    let r1 = DVec3::new(a.x * a.y * omc + a.z * s, a.y * a.y + (1.0 - a.y * a.y) * c, a.y * a.z * omc - a.x * s);
    let r2 = DVec3::new(a.x * a.z * omc - a.y * s, a.y * a.z * omc + a.x * s, a.z * a.z + (1.0 - a.z * a.z) * c);
    DMat4::from_mat3(DMat3::from_cols(r0, r1, r2).transpose())
}

/// Mitsuba's `Transform::look_at`: columns `(left, up', dir, origin)`. When
/// `up` is missing or zero it is chosen with Mitsuba's `coordinate_system`.
fn look_at(origin: DVec3, target: DVec3, up: Option<DVec3>) -> std::result::Result<DMat4, &'static str> {
    let d = target - origin;
    let len = d.length();
    if !(len > 0.0 && len.is_finite()) {
        return Err("origin and target coincide");
    }
    let dir = d / len;
    let up = match up {
        Some(u) if u.length_squared() > 0.0 => u,
        _ => coordinate_system(dir).0,
    };
    let left = up.cross(dir);
    let left_len = left.length();
    if left_len.is_nan() || left_len <= 1e-9 * up.length() {
        return Err("'up' is parallel to the viewing direction");
    }
    let left = left / left_len;
    let new_up = dir.cross(left);
    Ok(DMat4::from_cols(
        left.extend(0.0),
        new_up.extend(0.0),
        dir.extend(0.0),
        DVec4::new(origin.x, origin.y, origin.z, 1.0),
    ))
}

/// Mitsuba's `coordinate_system` (Duff et al. 2017): two unit vectors that
/// complete the unit vector `n` to an orthonormal basis.
fn coordinate_system(n: DVec3) -> (DVec3, DVec3) {
    let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    // mulsign(x, n.z) = x * sign; mulsign_neg(x, n.z) = -x * sign.
    (DVec3::new(n.x * n.x * a * sign + 1.0, b * sign, -n.x * sign), DVec3::new(b, n.y * n.y * a + sign, -n.y))
}

impl Display for Value {
    /// The value as it would appear in a `value` attribute.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Integer(i) => write!(f, "{i}"),
            Value::Float(x) => write!(f, "{x}"),
            Value::Boolean(b) => write!(f, "{b}"),
            Value::String(s) => f.write_str(s),
            Value::Rgb([r, g, b]) | Value::Point([r, g, b]) | Value::Vector([r, g, b]) => {
                write!(f, "{r}, {g}, {b}")
            }
            Value::Transform(m) => {
                let rows = m.transpose().to_cols_array();
                let parts: Vec<String> = rows.iter().map(|x| x.to_string()).collect();
                f.write_str(&parts.join(" "))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    const MEM: &str = "mem/test.xml";

    fn parse(text: &str) -> Result<SceneTree> {
        parse_str(text, Path::new(MEM), &[])
    }

    fn parse_with(text: &str, overrides: &[(&str, &str)]) -> Result<SceneTree> {
        let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        parse_str(text, Path::new(MEM), &o)
    }

    fn scene(body: &str) -> String {
        format!("<scene version=\"3.0.0\">\n{body}\n</scene>\n")
    }

    fn ok(text: &str) -> SceneTree {
        match parse(text) {
            Ok(t) => t,
            Err(e) => panic!("unexpected error: {e}"),
        }
    }

    fn fails(text: &str) -> Diagnostic {
        match parse(text) {
            Ok(_) => panic!("expected an error for:\n{text}"),
            Err(e) => e,
        }
    }

    /// Asserts the error's line (1-based) and that its message contains all
    /// of `needles`.
    fn assert_err(e: &Diagnostic, line: u32, needles: &[&str]) {
        let loc = e.location.as_ref().expect("error has a location");
        assert_eq!(loc.line, line, "wrong line in: {e}");
        for n in needles {
            assert!(e.message.contains(n), "'{n}' not in: {e}");
        }
    }

    fn prop<'a>(o: &'a SceneObject, name: &str) -> &'a Value {
        &o.property(name).expect("property exists").value
    }

    fn transform_of(text_ops: &str) -> Result<DMat4> {
        let t = parse(&scene(&format!(
            "<shape type=\"sphere\"><transform name=\"to_world\">{text_ops}</transform></shape>"
        )))?;
        match prop(&t.root.children[0].object, "to_world") {
            Value::Transform(m) => Ok(*m),
            v => panic!("not a transform: {v:?}"),
        }
    }

    fn mat(text_ops: &str) -> DMat4 {
        match transform_of(text_ops) {
            Ok(m) => m,
            Err(e) => panic!("unexpected error: {e}"),
        }
    }

    fn assert_mat_rows(m: DMat4, rows: [[f64; 4]; 4]) {
        let expected = DMat4::from_cols_array_2d(&rows).transpose();
        assert!(m.abs_diff_eq(expected, 1e-12), "got {m:?}\nexpected {expected:?}");
    }

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    /// A fresh directory under the system temp dir, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(tag: &str) -> Self {
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            let n = COUNTER.fetch_add(1, Ordering::SeqCst);
            let dir = std::env::temp_dir().join(format!("penumbra-xml-test-{}-{tag}-{n}", std::process::id()));
            let _ = fs::remove_dir_all(&dir);
            fs::create_dir_all(&dir).expect("create temp dir");
            TempDir(dir)
        }

        fn write(&self, rel: &str, text: &str) -> PathBuf {
            let p = self.0.join(rel);
            if let Some(parent) = p.parent() {
                fs::create_dir_all(parent).expect("create dir");
            }
            fs::write(&p, text).expect("write file");
            p
        }

        fn mkdir(&self, rel: &str) -> PathBuf {
            let p = self.0.join(rel);
            fs::create_dir_all(&p).expect("create dir");
            p
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    // ----------------------------------------------------------------- basics

    #[test]
    fn parses_objects_properties_and_locations() {
        let text = r#"<?xml version="1.0" encoding="utf-8"?>
<scene version="3.0.0">
    <!-- a comment -->
    <integrator type="path">
        <integer name="max_depth" value="8"/>
    </integrator>
    <sensor type="perspective" id="cam">
        <float name="fov" value="45"/>
        <film type="hdrfilm">
            <integer name="width" value="640"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>
    <shape type="obj">
        <boolean name="face_normals" value="TRUE"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.1, 0.2 0.3"/>
        </bsdf>
        <texture name="bump" type="bitmap"/>
    </shape>
</scene>
"#;
        let t = ok(text);
        assert!(t.warnings.is_empty(), "{:?}", t.warnings);
        let root = &t.root;
        assert_eq!(root.tag, "scene");
        assert_eq!(root.plugin_type, "");
        assert_eq!(root.location.line, 2);
        assert_eq!(root.location.file, PathBuf::from(MEM));
        assert_eq!(root.children.len(), 3);

        let integrator = &root.children[0].object;
        assert_eq!(integrator.tag, "integrator");
        assert_eq!(integrator.plugin_type, "path");
        assert_eq!(prop(integrator, "max_depth"), &Value::Integer(8));
        assert_eq!(integrator.location.line, 4);
        assert_eq!(integrator.location.column, 5);
        assert_eq!(integrator.properties[0].location.line, 5);
        assert_eq!(integrator.properties[0].location.column, 9);

        let sensor = &root.children[1].object;
        assert_eq!(sensor.id.as_deref(), Some("cam"));
        assert_eq!(prop(sensor, "fov"), &Value::Float(45.0));
        let film = &sensor.children[0].object;
        assert_eq!(film.tag, "film");
        assert_eq!(prop(film, "width"), &Value::Integer(640));
        assert_eq!(prop(film, "pixel_format"), &Value::String("rgb".into()));

        let shape = &root.children[2].object;
        assert_eq!(prop(shape, "face_normals"), &Value::Boolean(true));
        let bsdf = &shape.children[0];
        assert_eq!(bsdf.name, None);
        assert_eq!(bsdf.location.line, 16);
        assert_eq!(prop(&bsdf.object, "reflectance"), &Value::Rgb([0.1, 0.2, 0.3]));
        let bump = shape.child("bump").expect("named child");
        assert_eq!(bump.object.name.as_deref(), Some("bump"));
        assert_eq!(bump.object.plugin_type, "bitmap");
        assert_eq!(bump.location.line, 19);
    }

    #[test]
    fn property_order_is_document_order() {
        let t = ok(&scene(
            r#"<shape type="s"><float name="b" value="1"/><float name="a" value="2"/><integer name="c" value="3"/></shape>"#,
        ));
        let names: Vec<&str> = t.root.children[0].object.properties.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["b", "a", "c"]);
    }

    #[test]
    fn value_kinds_and_type_names() {
        let t = ok(&scene(
            r#"<shape type="s">
<float name="f1" value="1e-3"/>
<float name="f2" value=" 7 "/>
<float name="f3" value="-inf"/>
<float name="f4" value="+.5"/>
<integer name="i" value="-42"/>
<boolean name="b" value="False"/>
<string name="s" value="a b, c"/>
<rgb name="c1" value="0.5"/>
<rgb name="c3" value="1,2,3"/>
<spectrum name="sp" value="0.25"/>
<point name="p1" x="1" z="3"/>
<point name="p2" value="4, 5, 6"/>
<vector name="v1" y="2"/>
<vector name="v2" value="7"/>
</shape>"#,
        ));
        let s = &t.root.children[0].object;
        assert_eq!(prop(s, "f1"), &Value::Float(1e-3));
        assert_eq!(prop(s, "f2"), &Value::Float(7.0));
        assert_eq!(prop(s, "f3"), &Value::Float(f64::NEG_INFINITY));
        assert_eq!(prop(s, "f4"), &Value::Float(0.5));
        assert_eq!(prop(s, "i"), &Value::Integer(-42));
        assert_eq!(prop(s, "b"), &Value::Boolean(false));
        assert_eq!(prop(s, "s"), &Value::String("a b, c".into()));
        assert_eq!(prop(s, "c1"), &Value::Rgb([0.5; 3]));
        assert_eq!(prop(s, "c3"), &Value::Rgb([1.0, 2.0, 3.0]));
        assert_eq!(prop(s, "sp"), &Value::Rgb([0.25; 3]));
        assert_eq!(prop(s, "p1"), &Value::Point([1.0, 0.0, 3.0]));
        assert_eq!(prop(s, "p2"), &Value::Point([4.0, 5.0, 6.0]));
        assert_eq!(prop(s, "v1"), &Value::Vector([0.0, 2.0, 0.0]));
        assert_eq!(prop(s, "v2"), &Value::Vector([7.0; 3]));

        let names: Vec<&str> = s.properties.iter().map(|p| p.value.type_name()).collect();
        assert_eq!(
            names,
            [
                "float", "float", "float", "float", "integer", "boolean", "string", "rgb", "rgb", "rgb", "point",
                "point", "vector", "vector"
            ]
        );
        assert_eq!(Value::Transform(DMat4::IDENTITY).type_name(), "transform");
    }

    #[test]
    fn version_is_required_and_checked() {
        let e = fails("<scene>\n</scene>");
        assert_err(&e, 1, &["missing required attribute 'version'"]);
        let e = fails("<scene version=\"3.0\">\n</scene>");
        assert_err(&e, 1, &["could not parse version number '3.0'"]);
        let e = fails("\n<shape type=\"sphere\" version=\"3.0.0\"/>");
        assert_err(&e, 2, &["root element must be <scene"]);
    }

    #[test]
    fn old_versions_warn_and_upgrade_names() {
        let t = ok(r#"<scene version="0.5.0">
<shape type="sphere" id="_ball">
<transform name="toWorld"><lookAt origin="0,0,1" target="0,0,0" up="0,1,0"/></transform>
<float name="intIOR" value="1.5"/>
</shape>
<default name="camelName" value="1"/>
</scene>"#);
        assert!(t.warnings[0].message.contains("camelCase"), "{:?}", t.warnings);
        assert_eq!(t.warnings[0].location.as_ref().map(|l| l.line), Some(1));
        let s = &t.root.children[0].object;
        assert_eq!(s.id.as_deref(), Some("ID_ball__UPGR"));
        assert!(s.property("to_world").is_some());
        assert!(s.property("int_ior").is_some());
        assert_eq!(camel_to_snake("specularReflectance"), "specular_reflectance");
        assert_eq!(camel_to_snake("maxDepth"), "max_depth");
    }

    // -------------------------------------------------------------- variables

    #[test]
    fn defaults_and_overrides() {
        let text = scene(
            r#"<default name="spp" value="16"/>
<default name="spp2" value="99"/>
<default name="res" value="$spp0"/>
<sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
<film type="hdrfilm"><integer name="a" value="$spp2"/><integer name="b" value="$res"/>
<string name="c" value="x$spp-$spp2$spp"/><string name="d" value="$free"/></film>"#,
        );
        let t = match parse_with(&text, &[("free", "yes")]) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        assert!(t.warnings.is_empty(), "{:?}", t.warnings);
        let sampler = &t.root.children[0].object;
        assert_eq!(prop(sampler, "sample_count"), &Value::Integer(16));
        let film = &t.root.children[1].object;
        assert_eq!(prop(film, "a"), &Value::Integer(99));
        assert_eq!(prop(film, "b"), &Value::Integer(160));
        assert_eq!(prop(film, "c"), &Value::String("x16-9916".into()));
        assert_eq!(prop(film, "d"), &Value::String("yes".into()));

        // An override wins over the <default>.
        let t = match parse_with(&text, &[("spp", "64"), ("free", "no")]) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(prop(&t.root.children[0].object, "sample_count"), &Value::Integer(64));
        assert_eq!(prop(&t.root.children[1].object, "c"), &Value::String("x64-9964".into()));
    }

    #[test]
    fn substitution_applies_to_every_attribute() {
        let text = scene(
            r#"<default name="kind" value="sphere"/>
<default name="ang" value="90"/>
<shape type="$kind" id="s_$kind"><transform name="to_world"><rotate z="1" angle="$ang"/></transform></shape>
<shape type="x"><ref id="s_sphere" name="$kind"/></shape>"#,
        );
        let t = ok(&text);
        let s = &t.root.children[0].object;
        assert_eq!(s.plugin_type, "sphere");
        assert_eq!(s.id.as_deref(), Some("s_sphere"));
        let Value::Transform(m) = prop(s, "to_world") else { panic!("no transform") };
        assert!(close(m.transform_point3(DVec3::X), DVec3::Y));
        assert_eq!(t.root.children[1].object.children[0].name.as_deref(), Some("sphere"));
    }

    #[test]
    fn unused_override_warns() {
        let t = match parse_with(&scene(""), &[("nope", "1")]) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(t.warnings.len(), 1);
        assert!(t.warnings[0].message.contains("'nope' is never used"));
    }

    #[test]
    fn error_undefined_variable() {
        let e = fails(&scene(
            r#"<default name="sppx" value="1"/>
<sampler type="independent">
    <integer name="sample_count" value="$spp"/>
</sampler>"#,
        ));
        assert_err(&e, 4, &["undefined variable '$spp'", "'value'"]);
        assert!(e.to_string().starts_with("mem/test.xml:4:5: "), "{e}");
    }

    #[test]
    fn error_default_after_use() {
        let e = fails(&scene(
            r#"<integer name="x" value="$n"/>
<default name="n" value="1"/>"#,
        ));
        assert_err(&e, 2, &["undefined variable '$n'"]);
    }

    #[test]
    fn error_stray_dollar() {
        let e = fails(&scene(r#"<string name="x" value="5$"/>"#));
        assert_err(&e, 2, &["stray '$'"]);
    }

    // ----------------------------------------------------------- refs and ids

    #[test]
    fn refs_share_objects_and_allow_forward_references() {
        let t = ok(&scene(
            r#"<bsdf type="diffuse" id="white"/>
<shape type="a"><ref id="white"/></shape>
<shape type="b">
  <ref name="interior" id="glass"/>
</shape>
<shape type="c"><bsdf type="dielectric" id="glass"/></shape>
<alias id="white" as="blanc"/>
<shape type="d"><ref id="blanc"/></shape>"#,
        ));
        let c = &t.root.children;
        assert_eq!(c.len(), 5);
        let white = &c[0].object;
        assert!(Arc::ptr_eq(white, &c[1].object.children[0].object));
        assert!(Arc::ptr_eq(white, &c[4].object.children[0].object));
        let r = &c[2].object.children[0];
        assert_eq!(r.name.as_deref(), Some("interior"));
        assert_eq!(r.location.line, 5);
        assert_eq!(r.object.plugin_type, "dielectric");
        assert!(Arc::ptr_eq(&r.object, &c[3].object.children[0].object));
    }

    #[test]
    fn error_unknown_ref() {
        let e = fails(&scene(
            r#"<shape type="a">

  <ref id="nothing"/>
</shape>"#,
        ));
        assert_err(&e, 4, &["unknown id 'nothing'"]);
    }

    #[test]
    fn error_duplicate_id() {
        let e = fails(&scene(
            r#"<bsdf type="diffuse" id="m"/>
<shape type="a">
  <bsdf type="conductor" id="m"/>
</shape>"#,
        ));
        assert_err(&e, 4, &["duplicate id 'm'", "mem/test.xml:2:1"]);
    }

    #[test]
    fn error_reference_cycle() {
        let e = fails(&scene(
            r#"<bsdf type="blend" id="a">
  <bsdf type="twosided" id="b"><ref id="a"/></bsdf>
</bsdf>"#,
        ));
        assert_err(&e, 3, &["reference cycle"]);
    }

    #[test]
    fn error_alias_unknown() {
        let e = fails(&scene("\n<alias id=\"x\" as=\"y\"/>"));
        assert_err(&e, 3, &["unknown id 'x'"]);
    }

    // ------------------------------------------------------------- transforms

    #[test]
    fn transform_composition_scale_rotate_translate() {
        let m = mat(r#"<scale value="2"/><rotate z="1" angle="90"/><translate x="1" y="2" z="3"/>"#);
        // T * R * S, hand computed.
        assert_mat_rows(m, [[0.0, -2.0, 0.0, 1.0], [2.0, 0.0, 0.0, 2.0], [0.0, 0.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0]]);
        // (1,0,0) -> scale (2,0,0) -> rotate (0,2,0) -> translate (1,4,3).
        assert!(close(m.transform_point3(DVec3::X), DVec3::new(1.0, 4.0, 3.0)));
        // The other order: translate first, then rotate, then scale.
        let m = mat(r#"<translate value="1 2 3"/><rotate axis="0 0 1" angle="90"/><scale x="2" y="3"/>"#);
        // (1,0,0) -> (2,2,3) -> (-2,2,3) -> (-4,6,3)
        assert!(close(m.transform_point3(DVec3::X), DVec3::new(-4.0, 6.0, 3.0)));
    }

    #[test]
    fn transform_ops() {
        assert_mat_rows(
            mat(r#"<translate y="5"/>"#),
            [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 5.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        );
        assert_mat_rows(
            mat(r#"<scale z="4"/>"#),
            [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 4.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        );
        assert_mat_rows(
            mat(r#"<scale value="1, 2, 3"/>"#),
            [[1.0, 0.0, 0.0, 0.0], [0.0, 2.0, 0.0, 0.0], [0.0, 0.0, 3.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        );
        // Rotation about +y by 90 degrees takes +x to -z (right-handed).
        let m = mat(r#"<rotate y="1" angle="90"/>"#);
        assert!(close(m.transform_point3(DVec3::X), DVec3::new(0.0, 0.0, -1.0)));
        // The axis is normalised; value= works like x/y/z.
        let m = mat(r#"<rotate value="0, 0, 5" angle="180"/>"#);
        assert!(close(m.transform_point3(DVec3::X), DVec3::new(-1.0, 0.0, 0.0)));
        // 120 degrees about (1,1,1) permutes the axes: x -> y.
        let m = mat(r#"<rotate x="1" y="1" z="1" angle="120"/>"#);
        assert!(close(m.transform_point3(DVec3::X), DVec3::Y));

        assert_mat_rows(
            mat(r#"<matrix value="1 0 0 5  0 1 0 6  0 0 1 7  0 0 0 1"/>"#),
            [[1.0, 0.0, 0.0, 5.0], [0.0, 1.0, 0.0, 6.0], [0.0, 0.0, 1.0, 7.0], [0.0, 0.0, 0.0, 1.0]],
        );
        assert_mat_rows(
            mat(r#"<matrix value="0,-1,0, 1,0,0, 0,0,1"/>"#),
            [[0.0, -1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
        );
    }

    #[test]
    fn lookat_matches_mitsuba() {
        let m = mat(r#"<lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/>"#);
        // Columns (left, up, dir, origin).
        assert_mat_rows(m, [[-1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 5.0], [0.0, 0.0, 0.0, 1.0]]);
        // Without up: Mitsuba's coordinate_system picks up = (1, 0, 0) here.
        let m = mat(r#"<lookat origin="1 2 3" target="1 2 4"/>"#);
        assert_mat_rows(m, [[0.0, 1.0, 0.0, 1.0], [-1.0, 0.0, 0.0, 2.0], [0.0, 0.0, 1.0, 3.0], [0.0, 0.0, 0.0, 1.0]]);
        // A lookat after a scale is applied on the left.
        let m = mat(r#"<scale value="2"/><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/>"#);
        assert!(close(m.transform_point3(DVec3::Z), DVec3::new(0.0, 0.0, 3.0)));
    }

    #[test]
    fn error_zero_rotation_axis() {
        let e = transform_of("\n<rotate x=\"0\" y=\"0\" z=\"0\" angle=\"30\"/>").expect_err("zero axis");
        assert_err(&e, 3, &["<rotate>", "rotation axis is zero"]);
        let e = transform_of(r#"<rotate angle="30"/>"#).expect_err("no axis");
        assert_err(&e, 2, &["rotation axis is zero"]);
    }

    #[test]
    fn error_degenerate_lookat() {
        let e = transform_of("\n\n<lookat origin=\"1,1,1\" target=\"1,1,1\"/>").expect_err("coincide");
        assert_err(&e, 4, &["degenerate lookat", "coincide"]);
        let e = transform_of(r#"<lookat origin="0,0,0" target="0,5,0" up="0,1,0"/>"#).expect_err("parallel");
        assert_err(&e, 2, &["degenerate lookat", "parallel"]);
    }

    #[test]
    fn error_bad_transform_ops() {
        let e = transform_of(r#"<matrix value="1 2 3"/>"#).expect_err("count");
        assert_err(&e, 2, &["<matrix>", "16 (4x4) or 9 (3x3)", "got 3"]);
        let e = transform_of(r#"<translate x="1" y="q"/>"#).expect_err("number");
        assert_err(&e, 2, &["<translate>", "attribute 'y'", "got 'q'"]);
        let e = transform_of(r#"<translate value="1 2"/>"#).expect_err("count");
        assert_err(&e, 2, &["expected 1 or 3 numbers", "got 2"]);
        let e = transform_of(r#"<translate value="1" x="2"/>"#).expect_err("mix");
        assert_err(&e, 2, &["cannot mix"]);
        let e = transform_of(r#"<lookat origin="0 0" target="0 0 1"/>"#).expect_err("count");
        assert_err(&e, 2, &["expected 3 numbers for attribute 'origin'"]);
        let e = transform_of("\n<shear value=\"1\"/>").expect_err("unknown op");
        assert_err(&e, 3, &["<shear> cannot occur inside a <transform>", "translate, rotate"]);
        let e = transform_of(r#"<rotate z="1"/>"#).expect_err("angle");
        assert_err(&e, 2, &["missing required attribute 'angle'"]);
        let e = fails(&scene("<shape type=\"s\">\n<translate x=\"1\"/></shape>"));
        assert_err(&e, 3, &["can only occur inside a <transform>"]);
        let e = fails(&scene("<shape type=\"s\">\n<transform><scale value=\"2\"/></transform></shape>"));
        assert_err(&e, 3, &["missing required attribute 'name'"]);
    }

    // ------------------------------------------------------- malformed values

    #[test]
    fn error_bad_float() {
        let e = fails(&scene("<sensor type=\"perspective\">\n  <float name=\"fov\" value=\"abc\"/>\n</sensor>"));
        assert_err(
            &e,
            3,
            &["<float name=\"fov\">", "expected a floating point number for attribute 'value', got 'abc'"],
        );
        assert_eq!(e.location.as_ref().map(|l| l.column), Some(3));
        let e = fails(&scene("<float name=\"x\" value=\"1.5f\"/>"));
        assert_err(&e, 2, &["got '1.5f'"]);
        let e = fails(&scene("<float name=\"x\" value=\"nan\"/>"));
        assert_err(&e, 2, &["got 'nan'"]);
    }

    #[test]
    fn error_bad_integer() {
        let e = fails(&scene("\n<integer name=\"max_depth\" value=\"3.5\"/>"));
        assert_err(&e, 3, &["<integer name=\"max_depth\">", "expected an integer", "'3.5'"]);
    }

    #[test]
    fn error_bad_boolean() {
        let e = fails(&scene("<boolean name=\"b\" value=\"yes\"/>"));
        assert_err(&e, 2, &["expected 'true' or 'false'", "'yes'"]);
    }

    #[test]
    fn error_bad_rgb_count() {
        let e = fails(&scene("<bsdf type=\"diffuse\">\n<rgb name=\"reflectance\" value=\"0.1, 0.2\"/>\n</bsdf>"));
        assert_err(&e, 3, &["<rgb name=\"reflectance\">", "expected 1 or 3 numbers", "got 2"]);
        let e = fails(&scene("<rgb name=\"c\" value=\"0.1 x 0.3\"/>"));
        assert_err(&e, 2, &["got 'x'"]);
    }

    #[test]
    fn error_non_uniform_spectrum() {
        let e = fails(&scene("<spectrum name=\"eta\" value=\"400:1.5, 700:1.4\"/>"));
        assert_err(&e, 2, &["only uniform spectra are supported"]);
        let e = fails(&scene("<spectrum name=\"eta\" filename=\"x.spd\"/>"));
        assert_err(&e, 2, &["only uniform spectra are supported"]);
        let e = fails(&scene("<spectrum name=\"r\" type=\"blackbody\"/>"));
        assert_err(&e, 2, &["spectrum plugins"]);
    }

    #[test]
    fn error_duplicate_property() {
        let e = fails(&scene(
            "<bsdf type=\"diffuse\">\n<float name=\"alpha\" value=\"1\"/>\n<float name=\"alpha\" value=\"2\"/>\n</bsdf>",
        ));
        assert_err(&e, 4, &["property 'alpha' was specified multiple times", "mem/test.xml:3:1"]);
        // Named children share the namespace with properties.
        let e = fails(&scene(
            "<bsdf type=\"diffuse\">\n<rgb name=\"reflectance\" value=\"1\"/>\n<texture name=\"reflectance\" type=\"bitmap\"/>\n</bsdf>",
        ));
        assert_err(&e, 4, &["property 'reflectance' was specified multiple times"]);
    }

    #[test]
    fn error_point_mixing_and_missing() {
        let e = fails(&scene("<point name=\"p\" value=\"1 2 3\" x=\"1\"/>"));
        assert_err(&e, 2, &["cannot mix"]);
        let e = fails(&scene("<vector name=\"v\"/>"));
        assert_err(&e, 2, &["expected a 'value' attribute or 'x'/'y'/'z'"]);
    }

    // --------------------------------------------------------- malformed XML

    #[test]
    fn error_xml_syntax() {
        let e = fails("<scene version=\"3.0.0\">\n  <shape type=\"sphere\">\n</scene>\n");
        assert_err(&e, 3, &["XML syntax error"]);
        assert!(!e.message.contains(" at 3:"), "{e}");
        let e = fails("<scene version=\"3.0.0\">\n<float name=\"a\" value=\"1\" value=\"2\"/>\n</scene>");
        assert_err(&e, 2, &["XML syntax error"]);
    }

    #[test]
    fn error_unknown_tag() {
        let e = fails(&scene("<shape type=\"s\">\n  <colour name=\"x\" value=\"1\"/>\n</shape>"));
        assert_err(&e, 3, &["unknown tag <colour>", "integrator", "spectrum", "alias"]);
        let e = fails(&scene("<scene version=\"3.0.0\"/>"));
        assert_err(&e, 2, &["root element"]);
    }

    #[test]
    fn error_missing_type() {
        let e = fails(&scene("\n<shape id=\"x\">\n</shape>"));
        assert_err(&e, 3, &["<shape id=\"x\">", "missing required attribute 'type'"]);
    }

    #[test]
    fn error_missing_name_or_value() {
        let e = fails(&scene("<float value=\"1\"/>"));
        assert_err(&e, 2, &["missing required attribute 'name'"]);
        let e = fails(&scene("<string name=\"s\"/>"));
        assert_err(&e, 2, &["missing required attribute 'value'"]);
        let e = fails(&scene("<default name=\"s\"/>"));
        assert_err(&e, 2, &["missing required attribute 'value'"]);
    }

    #[test]
    fn error_unexpected_attribute_text_and_children() {
        let e = fails(&scene("<float name=\"x\" value=\"1\" units=\"cm\"/>"));
        assert_err(&e, 2, &["unexpected attribute 'units'"]);
        let e = fails(&scene("<shape type=\"s\">\n  hello\n</shape>"));
        assert_err(&e, 2, &["unexpected text 'hello'"]);
        let e = fails(&scene("<float name=\"x\" value=\"1\">\n<float name=\"y\" value=\"2\"/></float>"));
        assert_err(&e, 3, &["cannot occur inside <float name=\"x\">"]);
        let e = fails(&scene("<shape type=\"s\" name=\"_x\"/>"));
        assert_err(&e, 2, &["leading underscores"]);
    }

    // --------------------------------------------------------- files, includes

    #[test]
    fn parse_file_reads_and_reports_missing_files() {
        let dir = TempDir::new("file");
        let path = dir.write("scene.xml", &scene("<integrator type=\"path\"/>"));
        let t = match parse_file(&path, &[]) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(t.root.children[0].object.plugin_type, "path");
        assert_eq!(t.root.location.file, path);
        assert_eq!(*t.root.search_paths, vec![dir.0.clone()]);

        let missing = dir.0.join("nope.xml");
        let e = parse_file(&missing, &[]).expect_err("missing file");
        assert!(e.to_string().contains("nope.xml"), "{e}");
        assert!(e.message.contains("cannot read scene file"), "{e}");
        assert_eq!(e.location.as_ref().map(|l| l.line), Some(0));
    }

    #[test]
    fn include_splices_children_and_sets_search_paths() {
        let dir = TempDir::new("include");
        dir.write(
            "parts/inc.xml",
            r#"<scene version="3.0.0">
    <bsdf type="diffuse" id="shared"/>
    <shape type="obj" id="mesh"><string name="filename" value="mesh.obj"/></shape>
</scene>"#,
        );
        dir.write("parts/mesh.obj", "");
        dir.write("parts/single.xml", r#"<emitter type="constant" version="3.0.0"/>"#);
        let main = dir.write(
            "main.xml",
            &scene(
                r#"<integrator type="path"/>
<include filename="parts/inc.xml"/>
<include filename="parts/single.xml"/>
<shape type="sphere"><ref id="shared"/></shape>"#,
            ),
        );
        let t = match parse_file(&main, &[]) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        let tags: Vec<&str> = t.root.children.iter().map(|c| c.object.plugin_type.as_str()).collect();
        assert_eq!(tags, ["path", "diffuse", "obj", "constant", "sphere"]);
        let mesh = &t.root.children[2].object;
        assert_eq!(mesh.location.line, 3);
        assert_eq!(mesh.location.file, dir.0.join("parts/inc.xml"));
        assert_eq!(*mesh.search_paths, vec![dir.0.join("parts"), dir.0.clone()]);
        assert_eq!(mesh.resolve_file("mesh.obj"), Some(dir.0.join("parts/mesh.obj")));
        assert_eq!(mesh.resolve_file("none.obj"), None);
        assert!(Arc::ptr_eq(&t.root.children[1].object, &t.root.children[4].object.children[0].object));
    }

    #[test]
    fn include_errors_point_into_the_included_file() {
        let dir = TempDir::new("incerr");
        dir.write("bad.xml", "<scene version=\"3.0.0\">\n\n<float name=\"x\" value=\"y\"/>\n</scene>");
        let main = dir.write("main.xml", &scene("<include filename=\"bad.xml\"/>"));
        let e = parse_file(&main, &[]).expect_err("bad include");
        assert_err(&e, 3, &["got 'y'", "included from", "main.xml:2:1"]);
        assert_eq!(e.location.as_ref().map(|l| l.file.clone()), Some(dir.0.join("bad.xml")));
    }

    #[test]
    fn error_missing_include() {
        let e = fails(&scene("<shape type=\"s\"/>\n<include filename=\"missing.xml\"/>"));
        assert_err(&e, 3, &["<include filename=\"missing.xml\">", "not found"]);
    }

    #[test]
    fn error_recursive_include() {
        let dir = TempDir::new("recursive");
        dir.write("a.xml", &scene("<include filename=\"b.xml\"/>"));
        dir.write("b.xml", "<scene version=\"3.0.0\">\n\n<include filename=\"a.xml\"/>\n</scene>");
        let e = parse_file(&dir.0.join("a.xml"), &[]).expect_err("recursive");
        assert_err(&e, 3, &["recursive include", "a.xml -> ", "b.xml -> "]);
        assert_eq!(e.location.as_ref().map(|l| l.file.clone()), Some(dir.0.join("b.xml")));

        let selfish = dir.write("self.xml", &scene("<include filename=\"self.xml\"/>"));
        let e = parse_file(&selfish, &[]).expect_err("self include");
        assert_err(&e, 2, &["recursive include"]);
    }

    #[test]
    fn repeated_non_recursive_include_is_fine() {
        let dir = TempDir::new("repeat");
        dir.write("leaf.xml", &scene("<float name=\"x\" value=\"1\"/>"));
        let main = dir.write(
            "main.xml",
            &scene("<shape type=\"a\"><include filename=\"leaf.xml\"/></shape><shape type=\"b\"><include filename=\"leaf.xml\"/></shape>"),
        );
        let t = match parse_file(&main, &[]) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        for c in &t.root.children {
            assert_eq!(prop(&c.object, "x"), &Value::Float(1.0));
        }
    }

    #[test]
    fn path_elements_extend_search_paths() {
        let dir = TempDir::new("path");
        let textures = dir.mkdir("textures");
        let more = dir.mkdir("more");
        dir.write("textures/wood.png", "");
        dir.write("textures/inc.xml", &scene("<shape type=\"inc\"/>"));
        let main = dir.write(
            "main.xml",
            &scene(
                r#"<shape type="before"/>
<path value="textures"/>
<include filename="inc.xml"/>
<path value="more"/>
<shape type="after"/>"#,
            ),
        );
        let t = match parse_file(&main, &[]) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        };
        let c = &t.root.children;
        let expected = vec![dir.0.clone(), more.clone(), textures.clone()];
        assert_eq!(*c[0].object.search_paths, expected);
        assert_eq!(*c[2].object.search_paths, expected);
        assert_eq!(*t.root.search_paths, expected);
        assert_eq!(*c[1].object.search_paths, vec![textures.clone(), more.clone(), dir.0.clone()]);
        assert_eq!(c[0].object.resolve_file("wood.png"), Some(textures.join("wood.png")));
        let abs = textures.join("wood.png");
        let abs_str = abs.to_string_lossy().to_string();
        assert_eq!(c[0].object.resolve_file(&abs_str), Some(abs));
    }

    #[test]
    fn error_bad_path() {
        let e = fails(&scene("\n<path value=\"no/such/dir\"/>"));
        assert_err(&e, 3, &["directory 'no/such/dir' not found"]);
        let e = fails(&scene("<shape type=\"s\">\n<path value=\".\"/></shape>"));
        assert_err(&e, 3, &["only occur directly inside the root <scene>"]);
    }

    // ----------------------------------------------------------------- limits

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let depth = 100_000;
        let mut text = String::from("<scene version=\"3.0.0\">");
        for _ in 0..depth {
            text.push_str("<shape type=\"s\">");
        }
        for _ in 0..depth {
            text.push_str("</shape>");
        }
        text.push_str("</scene>");
        let e = fails(&text);
        assert!(e.message.contains("nested too deeply"), "{e}");
    }

    #[test]
    fn long_reference_chains_are_limited() {
        let mut body = String::from("<bsdf type=\"b\" id=\"b0\"/>\n");
        for i in 1..400 {
            body.push_str(&format!("<bsdf type=\"b\" id=\"b{i}\"><ref id=\"b{}\"/></bsdf>\n", i - 1));
        }
        let e = fails(&scene(&body));
        assert!(e.message.contains("nested too deeply"), "{e}");
        // A short chain is fine.
        let t = ok(&scene("<bsdf type=\"b\" id=\"b0\"/><bsdf type=\"b\" id=\"b1\"><ref id=\"b0\"/></bsdf>"));
        assert_eq!(t.root.children.len(), 2);
    }

    #[test]
    fn substitution_blowup_is_limited() {
        let big = "x".repeat(100_000);
        let text = scene(&format!(
            "<default name=\"a\" value=\"{big}\"/>\n<string name=\"s\" value=\"{}\"/>",
            "$a".repeat(20)
        ));
        let e = fails(&text);
        assert_err(&e, 3, &["longer than"]);
    }

    #[test]
    fn empty_override_name_is_rejected() {
        let e = parse_with(&scene(""), &[("", "1")]).expect_err("empty name");
        assert!(e.message.contains("empty variable name"), "{e}");
    }
}
