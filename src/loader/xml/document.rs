//! One XML document: its text parsed by roxmltree, locations of its nodes,
//! the attributes of its elements and their checks, and how messages name
//! elements.

use roxmltree::{Document, Node, NodeType, ParsingOptions};
use std::fmt::Display;
use std::path::{Path, PathBuf};

use crate::diagnostic::{Diagnostic, Location, Result};

/// Per-file information for locations and version upgrades.
pub(super) struct FileContext {
    path: PathBuf,
    line_starts: Vec<usize>,
    /// The file's version is below 2.0.0.
    pub(super) upgrade: bool,
}

impl FileContext {
    /// The context of the file `path` whose text is `text` (not yet upgraded).
    pub(super) fn new(path: &Path, text: &str) -> Self {
        let line_starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1)).collect();
        FileContext { path: path.to_path_buf(), line_starts, upgrade: false }
    }

    /// Where `node` starts: line and column (in characters), both 1-based.
    pub(super) fn loc(&self, node: Node<'_, '_>) -> Location {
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
    pub(super) fn err(&self, node: Node<'_, '_>, msg: impl Display) -> Diagnostic {
        Diagnostic::at(self.loc(node), format!("{}: {}", describe(node), msg))
    }

    /// The element's tag, with the pre-2.0 `lookAt` spelling upgraded.
    pub(super) fn tag(&self, node: Node<'_, '_>) -> String {
        let tag = node.tag_name().name();
        if self.upgrade && tag == "lookAt" {
            "lookat".to_string()
        } else {
            tag.to_string()
        }
    }
}

/// The attributes of one element after `$variable` substitution.
pub(super) struct Attrs(pub(super) Vec<(String, String)>);

impl Attrs {
    /// The value of attribute `key`.
    pub(super) fn get(&self, key: &str) -> Option<&str> {
        self.0.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    /// Whether attribute `key` is present.
    pub(super) fn has(&self, key: &str) -> bool {
        self.get(key).is_some()
    }
}

/// The roxmltree document of `text` (DTDs allowed); a syntax error names
/// `path`, line and column.
pub(super) fn parse_document<'i>(text: &'i str, path: &Path) -> Result<Document<'i>> {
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
pub(super) fn describe(node: Node<'_, '_>) -> String {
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
pub(super) fn shorten(s: &str) -> String {
    const MAX: usize = 60;
    if s.chars().count() <= MAX {
        s.to_string()
    } else {
        let mut out: String = s.chars().take(MAX).collect();
        out.push_str("...");
        out
    }
}

/// An error for the first attribute not in `allowed`.
pub(super) fn check_allowed(file: &FileContext, node: Node<'_, '_>, attrs: &Attrs, allowed: &[&str]) -> Result<()> {
    for (key, _) in &attrs.0 {
        if !allowed.contains(&key.as_str()) {
            return Err(file.err(node, format!("unexpected attribute '{key}' (allowed: {})", allowed.join(", "))));
        }
    }
    Ok(())
}

/// The attribute `key`, which must be present.
pub(super) fn require<'a>(file: &FileContext, node: Node<'_, '_>, attrs: &'a Attrs, key: &str) -> Result<&'a str> {
    attrs.get(key).ok_or_else(|| file.err(node, format!("missing required attribute '{key}'")))
}

/// The `name` attribute of a property, object or reference, checked (and
/// converted to snake_case for pre-2.0 files).
pub(super) fn slot_name(file: &FileContext, node: Node<'_, '_>, attrs: &Attrs) -> Result<Option<String>> {
    let Some(name) = attrs.get("name") else {
        return Ok(None);
    };
    let name = if file.upgrade { camel_to_snake(name) } else { name.to_string() };
    if name.is_empty() {
        return Err(file.err(node, "attribute 'name' must not be empty"));
    }
    if name.starts_with('_') {
        return Err(
            file.err(node, format!("invalid name '{name}': leading underscores are reserved for internal identifiers"))
        );
    }
    Ok(Some(name))
}

/// Mitsuba's pre-2.0 name upgrade (`toWorld` -> `to_world`, `intIOR` ->
/// `int_ior`), reproduced step by step.
pub(super) fn camel_to_snake(name: &str) -> String {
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

/// Checks that a non-object element has no element children. Text between
/// elements is ignored anywhere, as Mitsuba's parser skips every node that is
/// not an element (`parse_xml_node`, silently).
pub(super) fn check_leaf(file: &FileContext, node: Node<'_, '_>) -> Result<()> {
    match node.children().find(|child| child.node_type() == NodeType::Element) {
        Some(child) => {
            Err(file.err(child, format!("cannot occur inside {} (only objects have nested elements)", describe(node))))
        }
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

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

    #[test]
    fn text_between_elements_is_ignored_as_in_mitsuba() {
        let t = ok("<scene version=\"3.0.0\">\u{200b} stray words
<shape type=\"sphere\">hello<float name=\"radius\" value=\"2\">inside a leaf</float>
<transform name=\"to_world\">text<translate x=\"1\">op text</translate>more</transform>
</shape>trailing</scene>");
        assert!(t.warnings.is_empty(), "{:?}", t.warnings);
        let s = &t.root.children[0].object;
        assert!(s.property("radius").is_some() && s.property("to_world").is_some());
    }

    #[test]
    fn error_xml_syntax() {
        let e = fails_at("<scene version=\"3.0.0\">\n  <shape type=\"sphere\">\n</scene>\n", 3, &["XML syntax error"]);
        assert!(!e.message.contains(" at 3:"), "{e}");
        fails_at(
            "<scene version=\"3.0.0\">\n<float name=\"a\" value=\"1\" value=\"2\"/>\n</scene>",
            2,
            &["XML syntax error"],
        );
    }

    #[test]
    fn error_unexpected_attribute_text_and_children() {
        scene_fails_at("<float name=\"x\" value=\"1\" units=\"cm\"/>", 2, &["unexpected attribute 'units'"]);
        scene_fails_at(
            "<float name=\"x\" value=\"1\">\n<float name=\"y\" value=\"2\"/></float>",
            3,
            &["cannot occur inside <float name=\"x\">"],
        );
        scene_fails_at("<shape type=\"s\" name=\"_x\"/>", 2, &["leading underscores"]);
    }
}
