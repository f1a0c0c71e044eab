//! The scene tree the parser produces: objects, their properties and
//! children, and property values.

use std::fmt::{self, Display};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DMat4;

use crate::diagnostic::{Diagnostic, Location};
use crate::spectrum::SampledSpectrum;

/// A parsed scene file: the root `<scene>` object and any warnings.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneTree {
    /// The root `<scene>` object (tag `"scene"`, empty plugin type).
    pub root: Arc<SceneObject>,
    /// Non-fatal problems found while parsing, in the order found.
    pub warnings: Vec<Diagnostic>,
    /// Every `<default name=.. value=..>` element, in document order: the
    /// name, the value as written (before any override) and where it is.
    pub defaults: Vec<DeclaredDefault>,
}

/// A `<default>` element of a scene (see [`SceneTree::defaults`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DeclaredDefault {
    /// The variable's name.
    pub name: String,
    /// The value the file gives it.
    pub value: String,
    /// Where the element is.
    pub location: Location,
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
    /// `<rgb>`.
    Rgb([f64; 3]),
    /// A uniform `<spectrum value="0.5"/>`.
    UniformSpectrum(f64),
    /// `<spectrum value="λ:v, …"/>` or `<spectrum filename="….spd"/>`,
    /// converted to RGB by the plugin that reads it, for its role
    /// ([`crate::spectrum::SpectrumRole`]).
    Spectrum(SampledSpectrum),
    /// `<point>`.
    Point([f64; 3]),
    /// `<vector>`.
    Vector([f64; 3]),
    /// `<transform>`: the composed matrix (column vectors, `p' = M * p`).
    Transform(DMat4),
}

impl Value {
    /// The XML tag name of the value's kind (`"integer"`, `"float"`,
    /// `"boolean"`, `"string"`, `"rgb"`, `"spectrum"`, `"point"`,
    /// `"vector"`, `"transform"`), for error messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Integer(_) => "integer",
            Value::Float(_) => "float",
            Value::Boolean(_) => "boolean",
            Value::String(_) => "string",
            Value::Rgb(_) => "rgb",
            Value::UniformSpectrum(_) | Value::Spectrum(_) => "spectrum",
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
            Value::UniformSpectrum(v) => write!(f, "{v}"),
            Value::Spectrum(s) => {
                let pairs: Vec<String> =
                    s.wavelengths().iter().zip(s.values()).map(|(w, v)| format!("{w}:{v}")).collect();
                f.write_str(&pairs.join(", "))
            }
            Value::Transform(m) => {
                let rows = m.transpose().to_cols_array();
                let parts: Vec<String> = rows.iter().map(|x| x.to_string()).collect();
                f.write_str(&parts.join(" "))
            }
        }
    }
}

/// `name` itself if absolute, else the first `dir/name` among `dirs`, that
/// passes `ok` (exists, is a file, is a directory).
pub fn resolve_in(name: &str, dirs: &[PathBuf], ok: impl Fn(&Path) -> bool) -> Option<PathBuf> {
    if name.is_empty() {
        return None;
    }
    let path = Path::new(name);
    if path.is_absolute() {
        return ok(path).then(|| path.to_path_buf());
    }
    dirs.iter().map(|d| d.join(path)).find(|p| ok(p))
}
