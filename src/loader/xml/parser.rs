//! The parser proper: walks the document, element by element, collecting
//! objects and properties, and hands the result to the reference resolver.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3};
use roxmltree::{Node, NodeType};

use crate::diagnostic::{Diagnostic, Location, Result};

use super::document::{check_allowed, check_leaf, parse_document, require, shorten, slot_name, Attrs, FileContext};
use super::includes::IncludeFrame;
use super::references::{IdEntry, RawChild, RawObject, ReferenceResolver, Target};
use super::transform::{parse_transform, TRANSFORM_OPS};
use super::values::{parse_spectrum, parse_value};
use super::variables::Variables;
use super::{Property, SceneTree, Value, MAX_NESTING_DEPTH};

/// The elements that declare objects.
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

/// What an object (or the scene) collects while its children are parsed.
pub(super) struct ObjectContents {
    pub(super) at_scene_root: bool,
    /// The nesting depth of the elements collected (the root `<scene>`'s
    /// children are at 1; an `<include>` counts as a level).
    pub(super) depth: usize,
    properties: Vec<Property>,
    children: Vec<RawChild>,
    /// Property and child slot names, with where each was first given.
    names: HashMap<String, Location>,
}

impl ObjectContents {
    /// An empty contents whose elements are at nesting `depth`.
    pub(super) fn new(at_scene_root: bool, depth: usize) -> Self {
        ObjectContents { at_scene_root, depth, properties: Vec::new(), children: Vec::new(), names: HashMap::new() }
    }

    /// Records `name` as taken in this object; a second use is an error.
    fn claim_name(&mut self, file: &FileContext, node: Node<'_, '_>, name: &str) -> Result<Location> {
        let loc = file.loc(node);
        self.claim_name_at(file, node, name, loc.clone())?;
        Ok(loc)
    }

    /// Adds a property, its name unique in the object.
    fn add_property(&mut self, file: &FileContext, node: Node<'_, '_>, name: String, value: Value) -> Result<()> {
        let location = self.claim_name(file, node, &name)?;
        self.properties.push(Property { name, value, location });
        Ok(())
    }

    /// Adds a child, its slot name (if any) unique in the object.
    pub(super) fn add_child(
        &mut self,
        file: &FileContext,
        node: Node<'_, '_>,
        name: Option<String>,
        target: Target,
    ) -> Result<()> {
        let location = match &name {
            Some(n) => self.claim_name(file, node, n)?,
            None => file.loc(node),
        };
        self.children.push(RawChild { name, target, location });
        Ok(())
    }

    /// Mitsuba's `upgrade_from_v1` (parser.cpp) after the camelCase names
    /// (done by [`slot_name`]), for an object of a file older than 2.0:
    /// `diffuse_reflectance` becomes `reflectance` on a `diffuse`, and
    /// `uoffset`, `voffset`, `uscale`, `vscale` (defaults 0, 0, 1, 1) become
    /// `to_uv = scale(uscale, vscale, 1) · translate(uoffset, voffset, 0)`.
    fn upgrade_from_v1(&mut self, file: &FileContext, node: Node<'_, '_>, plugin_type: &str) -> Result<()> {
        if plugin_type == "diffuse" {
            if let Some(location) = self.names.remove("diffuse_reflectance") {
                self.rename(file, node, "diffuse_reflectance", "reflectance", location)?;
            }
        }
        let mut offset = DVec3::ZERO;
        let mut scale = DVec3::ONE;
        let mut first: Option<Location> = None;
        for (name, target) in
            [("uoffset", &mut offset.x), ("voffset", &mut offset.y), ("uscale", &mut scale.x), ("vscale", &mut scale.y)]
        {
            let Some(i) = self.properties.iter().position(|p| p.name == name) else { continue };
            let property = self.properties.remove(i);
            self.names.remove(name);
            *target = match property.value {
                Value::Float(v) => v,
                Value::Integer(v) => v as f64,
                other => {
                    return Err(Diagnostic::at(
                        property.location,
                        format!("'{name}' must be a <float>, got <{}>", other.type_name()),
                    ))
                }
            };
            first = first.or(Some(property.location));
        }
        if let Some(location) = first {
            let to_uv = DMat4::from_scale(scale) * DMat4::from_translation(offset);
            self.claim_name_at(file, node, "to_uv", location.clone())?;
            self.properties.push(Property { name: "to_uv".to_string(), value: Value::Transform(to_uv), location });
        }
        Ok(())
    }

    /// Renames the property or child `from` (its name already released) to
    /// `to`, which must be free.
    fn rename(
        &mut self,
        file: &FileContext,
        node: Node<'_, '_>,
        from: &str,
        to: &str,
        location: Location,
    ) -> Result<()> {
        self.claim_name_at(file, node, to, location)?;
        for property in self.properties.iter_mut().filter(|p| p.name == from) {
            property.name = to.to_string();
        }
        for child in self.children.iter_mut().filter(|c| c.name.as_deref() == Some(from)) {
            child.name = Some(to.to_string());
        }
        Ok(())
    }

    /// Records `name`, given at `location` (by the element `node`), as taken
    /// in this object; a second use is an error.
    fn claim_name_at(&mut self, file: &FileContext, node: Node<'_, '_>, name: &str, location: Location) -> Result<()> {
        if let Some(previous) = self.names.get(name) {
            return Err(file.err(node, format!("property '{name}' was specified multiple times (first at {previous})")));
        }
        self.names.insert(name.to_string(), location);
        Ok(())
    }
}

/// The state of one parse: the objects so far (indexed; a slot is `None`
/// while its element is being parsed), ids, variables, `<path>` directories,
/// the stack of files being read, and warnings.
pub(super) struct Parser {
    pub(super) objects: Vec<Option<RawObject>>,
    pub(super) ids: HashMap<String, IdEntry>,
    pub(super) variables: Variables,
    pub(super) path_dirs: Vec<PathBuf>,
    pub(super) frames: Vec<IncludeFrame>,
    pub(super) warnings: Vec<Diagnostic>,
    pub(super) total_bytes: u64,
}

impl Parser {
    /// A parser with the `overrides` as variables.
    pub(super) fn new(overrides: &[(String, String)]) -> Result<Self> {
        Ok(Parser {
            objects: Vec::new(),
            ids: HashMap::new(),
            variables: Variables::new(overrides)?,
            path_dirs: Vec::new(),
            frames: Vec::new(),
            warnings: Vec::new(),
            total_bytes: 0,
        })
    }

    /// Parses the main file `path` (canonically `canonical`) whose text is
    /// `text`, and resolves references.
    pub(super) fn run(mut self, text: &str, path: &Path, canonical: PathBuf) -> Result<SceneTree> {
        self.add_bytes(text.len()).map_err(|msg| Diagnostic::at(Location::file(path), msg))?;
        let doc = parse_document(text, path)?;
        let root = doc.root_element();
        self.push_include_frame(canonical, path);
        let mut file = FileContext::new(path, text);
        if root.tag_name().name() != "scene" {
            return Err(file.err(root, "the root element must be <scene version=\"...\">"));
        }
        let attrs = self.variables.attrs(&file, root)?;
        let version = require(&file, root, &attrs, "version")?;
        file.upgrade = self.check_version(&file, root, version)?;
        check_allowed(&file, root, &attrs, &["version", "id"])?;
        let index = self.reserve();
        let id = self.id_attr(&file, root, &attrs)?;
        if let Some(id) = &id {
            self.register_id(&file, root, id, index)?;
        }
        let mut contents = ObjectContents::new(true, 1);
        self.parse_children(&file, root, &mut contents)?;
        let dirs = self.current_dirs();
        self.finish_object(
            index,
            RawObject {
                tag: "scene".to_string(),
                plugin_type: String::new(),
                id,
                name: None,
                location: file.loc(root),
                properties: contents.properties,
                children: contents.children,
                dirs,
            },
        );
        self.frames.pop();

        self.warnings.extend(self.variables.unused_override_warnings());

        let mut resolver = ReferenceResolver::new(self.objects, self.ids, self.path_dirs);
        let (root, _) = resolver.build(index, 0)?;
        Ok(SceneTree { root, warnings: self.warnings, defaults: std::mem::take(&mut self.variables.declared) })
    }

    /// A slot for an object whose element is being parsed.
    pub(super) fn reserve(&mut self) -> usize {
        self.objects.push(None);
        self.objects.len() - 1
    }

    /// Fills the slot `index`.
    pub(super) fn finish_object(&mut self, index: usize, object: RawObject) {
        if let Some(slot) = self.objects.get_mut(index) {
            *slot = Some(object);
        }
    }

    /// Parses a version attribute; returns whether the file needs the
    /// pre-2.0 upgrade.
    pub(super) fn check_version(&mut self, file: &FileContext, node: Node<'_, '_>, version: &str) -> Result<bool> {
        let parts: Vec<&str> = version.split(['.', ' ']).filter(|s| !s.is_empty()).collect();
        let numbers: Option<Vec<u32>> = parts.iter().map(|p| p.parse::<u32>().ok()).collect();
        let major = match numbers.as_deref() {
            Some([major, _, _]) => *major,
            _ => {
                return Err(file.err(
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
                file.loc(node),
                format!(
                    "scene version {version} predates Mitsuba 2: parameter names are camelCase \
                     there; converting them to snake_case (e.g. 'toWorld' -> 'to_world')"
                ),
            ));
            return Ok(true);
        }
        Ok(false)
    }

    /// The element children of `node`; text between them is ignored, as in
    /// Mitsuba (its parser skips non-element nodes silently).
    fn parse_children(&mut self, file: &FileContext, node: Node<'_, '_>, contents: &mut ObjectContents) -> Result<()> {
        for child in node.children().filter(|child| child.node_type() == NodeType::Element) {
            self.parse_element(file, child, contents)?;
        }
        Ok(())
    }

    /// One element inside an object, the scene or a file's root.
    fn parse_element(&mut self, file: &FileContext, node: Node<'_, '_>, contents: &mut ObjectContents) -> Result<()> {
        if contents.depth > MAX_NESTING_DEPTH {
            return Err(file.err(
                node,
                format!("elements are nested too deeply (limit {MAX_NESTING_DEPTH}, counting <include>s)"),
            ));
        }
        let tag = file.tag(node);
        let attrs = self.variables.attrs(file, node)?;
        let tag = tag.as_str();
        if OBJECT_TAGS.contains(&tag) {
            let (index, name) = self.parse_object(file, node, tag, &attrs, contents.depth)?;
            return contents.add_child(file, node, name, Target::Inline(index));
        }
        if tag == "spectrum" && attrs.has("type") {
            // A spectrum plugin is an object, as in Mitsuba (a texture).
            self.check_spectrum_plugin(file, node, &attrs)?;
            let (index, name) = self.parse_object(file, node, tag, &attrs, contents.depth)?;
            return contents.add_child(file, node, name, Target::Inline(index));
        }
        if PROPERTY_TAGS.contains(&tag) {
            let (name, value) = self.parse_property(file, node, tag, &attrs)?;
            return contents.add_property(file, node, name, value);
        }
        match tag {
            "ref" => {
                let id = self.parse_ref(file, node, &attrs)?;
                let name = slot_name(file, node, &attrs)?;
                contents.add_child(file, node, name, Target::Ref(id))
            }
            "alias" => self.parse_alias(file, node, &attrs),
            "default" => self.variables.parse_default(file, node, &attrs),
            "path" => self.parse_path(file, node, &attrs, contents),
            "include" => self.parse_include(file, node, &attrs, contents),
            "scene" => Err(file.err(node, "<scene> can only be the root element of a file")),
            t if TRANSFORM_OPS.contains(&t) => {
                Err(file.err(node, format!("<{t}> can only occur inside a <transform>")))
            }
            t => Err(file.err(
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

    /// An object element; returns its index and slot name.
    fn parse_object(
        &mut self,
        file: &FileContext,
        node: Node<'_, '_>,
        tag: &str,
        attrs: &Attrs,
        depth: usize,
    ) -> Result<(usize, Option<String>)> {
        let at_file_root = node.parent().is_some_and(|p| p.is_root());
        let allowed: &[&str] = if at_file_root { &["type", "id", "name", "version"] } else { &["type", "id", "name"] };
        check_allowed(file, node, attrs, allowed)?;
        let plugin_type = require(file, node, attrs, "type")?.to_string();
        if plugin_type.is_empty() {
            return Err(file.err(node, "attribute 'type' must not be empty"));
        }
        let name = slot_name(file, node, attrs)?;
        let id = self.id_attr(file, node, attrs)?;
        let index = self.reserve();
        if let Some(id) = &id {
            self.register_id(file, node, id, index)?;
        }
        let mut contents = ObjectContents::new(false, depth + 1);
        self.parse_children(file, node, &mut contents)?;
        if file.upgrade {
            contents.upgrade_from_v1(file, node, &plugin_type)?;
        }
        let dirs = self.current_dirs();
        self.finish_object(
            index,
            RawObject {
                tag: tag.to_string(),
                plugin_type,
                id,
                name: name.clone(),
                location: file.loc(node),
                properties: contents.properties,
                children: contents.children,
                dirs,
            },
        );
        Ok((index, name))
    }

    /// The included file's root `<scene>` (its children) or single object.
    pub(super) fn parse_included(&mut self, text: &str, path: &Path, contents: &mut ObjectContents) -> Result<()> {
        let doc = parse_document(text, path)?;
        let root = doc.root_element();
        let mut file = FileContext::new(path, text);
        if let Some(raw) = root.attribute("version") {
            let version = self.variables.substitute(&file, root, "version", raw)?;
            file.upgrade = self.check_version(&file, root, &version)?;
        }
        let tag = file.tag(root);
        if tag == "scene" {
            let attrs = self.variables.attrs(&file, root)?;
            check_allowed(&file, root, &attrs, &["version"])?;
            self.parse_children(&file, root, contents)
        } else if OBJECT_TAGS.contains(&tag.as_str()) {
            self.parse_element(&file, root, contents)
        } else {
            Err(file.err(root, "the root element of an included file must be <scene> or an object"))
        }
    }

    /// A property element; returns its name and value.
    fn parse_property(
        &mut self,
        file: &FileContext,
        node: Node<'_, '_>,
        tag: &str,
        attrs: &Attrs,
    ) -> Result<(String, Value)> {
        let allowed: &[&str] = match tag {
            "transform" => &["name"],
            "spectrum" => &["name", "value", "filename"],
            "point" | "vector" => &["name", "value", "x", "y", "z"],
            _ => &["name", "value"],
        };
        check_allowed(file, node, attrs, allowed)?;
        let Some(name) = slot_name(file, node, attrs)? else {
            return Err(file.err(node, "missing required attribute 'name'"));
        };
        if tag == "transform" {
            let matrix = parse_transform(&mut self.variables, file, node)?;
            return Ok((name, Value::Transform(matrix)));
        }
        check_leaf(file, node)?;
        if tag == "spectrum" {
            return Ok((name, parse_spectrum(file, node, attrs, &self.lookup_dirs())?));
        }
        Ok((name, parse_value(file, node, tag, attrs)?))
    }

    /// `<spectrum type="...">`: only Mitsuba's `blackbody` and `d65` plugins
    /// are supported (the other spectrum plugins are what `value` and
    /// `filename` already give, or spectral-only).
    fn check_spectrum_plugin(&self, file: &FileContext, node: Node<'_, '_>, attrs: &Attrs) -> Result<()> {
        match attrs.get("type") {
            Some("blackbody" | "d65") => Ok(()),
            other => Err(file.err(
                node,
                format!(
                    "unsupported spectrum plugin '{}'; supported: blackbody, d65 (and the properties \
                     <spectrum name=\"...\" value=\"...\"/> or filename=\"...\")",
                    shorten(other.unwrap_or(""))
                ),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;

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
    fn version_is_required_and_checked() {
        let cases = [
            ("<scene>\n</scene>", 1, "missing required attribute 'version'"),
            ("<scene version=\"3.0\">\n</scene>", 1, "could not parse version number '3.0'"),
            ("\n<shape type=\"sphere\" version=\"3.0.0\"/>", 2, "root element must be <scene"),
        ];
        for (text, line, message) in cases {
            fails_at(text, line, &[message]);
        }
    }

    /// A pre-2.0 scene with `body` inside its only object.
    fn old_object(body: &str) -> crate::diagnostic::Result<SceneTree> {
        parse(&format!("<scene version=\"0.6.0\">\n{body}\n</scene>"))
    }

    #[test]
    fn pre_2_diffuse_reflectance_becomes_reflectance() {
        let t = old_object(r#"<bsdf type="diffuse"><rgb name="diffuseReflectance" value="0.5"/></bsdf>"#).unwrap();
        assert_eq!(prop(&t.root.children[0].object, "reflectance"), &Value::Rgb([0.5; 3]));
        let t =
            old_object(r#"<bsdf type="diffuse"><texture name="diffuse_reflectance" type="bitmap"/></bsdf>"#).unwrap();
        assert!(t.root.children[0].object.child("reflectance").is_some());
        // Only on a diffuse, and only before 2.0.
        let t = old_object(r#"<bsdf type="plastic"><rgb name="diffuseReflectance" value="0.5"/></bsdf>"#).unwrap();
        assert!(t.root.children[0].object.property("diffuse_reflectance").is_some());
        let t = ok(
            r#"<scene version="2.0.0"><bsdf type="diffuse"><rgb name="diffuse_reflectance" value="0.5"/></bsdf></scene>"#,
        );
        assert!(t.root.children[0].object.property("diffuse_reflectance").is_some());
        let both = r#"<bsdf type="diffuse"><rgb name="reflectance" value="1"/><rgb name="diffuseReflectance" value="1"/></bsdf>"#;
        assert!(old_object(both).unwrap_err().message.contains("'reflectance' was specified multiple times"));
    }

    #[test]
    fn pre_2_uv_offsets_and_scales_become_to_uv() {
        let t = old_object(
            r#"<texture type="bitmap"><float name="uoffset" value="0.25"/><float name="uscale" value="2"/><integer name="vscale" value="4"/></texture>"#,
        )
        .unwrap();
        let texture = &t.root.children[0].object;
        let Some(Value::Transform(m)) = texture.property("to_uv").map(|p| &p.value) else { panic!("no to_uv") };
        // scale · translate: u' = 2 (u + 0.25), v' = 4 v.
        let p = m.transform_point3(DVec3::new(1.0, 1.0, 0.0));
        assert_eq!((p.x, p.y, p.z), (2.5, 4.0, 0.0));
        assert!(texture.property("uoffset").is_none() && texture.property("uscale").is_none());
        let t =
            ok(r#"<scene version="3.0.0"><texture type="bitmap"><float name="uscale" value="2"/></texture></scene>"#);
        assert!(t.root.children[0].object.property("uscale").is_some());
        let bad = old_object(r#"<texture type="bitmap"><string name="voffset" value="a"/></texture>"#).unwrap_err();
        assert!(bad.message.contains("'voffset' must be a <float>, got <string>"), "{bad}");
    }

    #[test]
    fn error_unknown_tag() {
        scene_fails_at(
            "<shape type=\"s\">\n  <colour name=\"x\" value=\"1\"/>\n</shape>",
            3,
            &["unknown tag <colour>", "integrator", "spectrum", "alias"],
        );
        scene_fails_at("<scene version=\"3.0.0\"/>", 2, &["root element"]);
    }

    #[test]
    fn error_missing_type() {
        scene_fails_at("\n<shape id=\"x\">\n</shape>", 3, &["<shape id=\"x\">", "missing required attribute 'type'"]);
    }

    #[test]
    fn error_missing_name_or_value() {
        for (body, attribute) in [
            ("<float value=\"1\"/>", "'name'"),
            ("<string name=\"s\"/>", "'value'"),
            ("<default name=\"s\"/>", "'value'"),
        ] {
            scene_fails_at(body, 2, &["missing required attribute", attribute]);
        }
    }

    #[test]
    fn error_duplicate_property() {
        let alpha_twice = r#"<bsdf type="diffuse">
<float name="alpha" value="1"/>
<float name="alpha" value="2"/>
</bsdf>"#;
        scene_fails_at(alpha_twice, 4, &["property 'alpha' was specified multiple times", "mem/test.xml:3:1"]);
        // Named children share the namespace with properties.
        let slot_twice = r#"<bsdf type="diffuse">
<rgb name="reflectance" value="1"/>
<texture name="reflectance" type="bitmap"/>
</bsdf>"#;
        scene_fails_at(slot_twice, 4, &["property 'reflectance' was specified multiple times"]);
    }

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
}
