//! Files and directories: reading scene files, `<include>`, `<path>`, and the
//! search paths objects resolve their file names against.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use roxmltree::Node;

use crate::diagnostic::Result;
use crate::properties::tree::resolve_in;

use super::document::{check_allowed, check_leaf, require, shorten, Attrs, FileContext};
use super::parser::{ObjectContents, Parser};
use super::{MAX_FILE_BYTES, MAX_INCLUDE_DEPTH, MAX_TOTAL_BYTES};

/// A file being parsed: the main file or an included one.
pub(super) struct IncludeFrame {
    canonical: PathBuf,
    display: PathBuf,
    /// This file's directory, then the including files' ones.
    dirs: Arc<Vec<PathBuf>>,
}

impl Parser {
    /// Counts `len` more bytes of XML against [`MAX_TOTAL_BYTES`].
    pub(super) fn add_bytes(&mut self, len: usize) -> std::result::Result<(), String> {
        self.total_bytes = self.total_bytes.saturating_add(len as u64);
        if self.total_bytes > MAX_TOTAL_BYTES {
            return Err(format!(
                "the scene's XML files (counting repeated includes) exceed {} MiB in total",
                MAX_TOTAL_BYTES / (1024 * 1024)
            ));
        }
        Ok(())
    }

    /// Enters the file `display` (canonically `canonical`).
    pub(super) fn push_include_frame(&mut self, canonical: PathBuf, display: &Path) {
        let mut dirs = vec![parent_dir(display)];
        if let Some(outer) = self.frames.last() {
            for d in outer.dirs.iter() {
                if !dirs.contains(d) {
                    dirs.push(d.clone());
                }
            }
        }
        self.frames.push(IncludeFrame { canonical, display: display.to_path_buf(), dirs: Arc::new(dirs) });
    }

    /// The current file's directory, then the including files' ones.
    pub(super) fn current_dirs(&self) -> Arc<Vec<PathBuf>> {
        self.frames.last().map(|f| f.dirs.clone()).unwrap_or_default()
    }

    /// Where `<include>` and `<path>` look right now.
    pub(super) fn lookup_dirs(&self) -> Vec<PathBuf> {
        search_order(&self.current_dirs(), &self.path_dirs)
    }

    /// `<path value=".."/>`: adds a directory to the search paths.
    pub(super) fn parse_path(
        &mut self,
        file: &FileContext,
        node: Node<'_, '_>,
        attrs: &Attrs,
        contents: &ObjectContents,
    ) -> Result<()> {
        check_allowed(file, node, attrs, &["value"])?;
        check_leaf(file, node)?;
        let value = require(file, node, attrs, "value")?;
        if !contents.at_scene_root {
            return Err(file.err(node, "<path> can only occur directly inside the root <scene>"));
        }
        let dirs = self.lookup_dirs();
        let Some(found) = resolve_in(value, &dirs, |p| p.is_dir()) else {
            return Err(
                file.err(node, format!("directory '{}' not found (searched: {})", shorten(value), list_dirs(&dirs)))
            );
        };
        self.path_dirs.push(absolute(&found));
        Ok(())
    }

    /// `<include filename=".."/>`: splices the file's children into `contents`.
    pub(super) fn parse_include(
        &mut self,
        file: &FileContext,
        node: Node<'_, '_>,
        attrs: &Attrs,
        contents: &mut ObjectContents,
    ) -> Result<()> {
        check_allowed(file, node, attrs, &["filename"])?;
        check_leaf(file, node)?;
        let filename = require(file, node, attrs, "filename")?;
        if self.frames.len() > MAX_INCLUDE_DEPTH {
            return Err(file.err(node, format!("includes are nested too deeply (limit {MAX_INCLUDE_DEPTH})")));
        }
        let dirs = self.lookup_dirs();
        let Some(resolved) = resolve_in(filename, &dirs, |p| p.exists()) else {
            return Err(file.err(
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
            return Err(file.err(node, format!("recursive include: {}", chain.join(" -> "))));
        }
        let text = read_text_file(&resolved)
            .map_err(|msg| file.err(node, format!("cannot read included file '{}': {msg}", resolved.display())))?;
        self.add_bytes(text.len()).map_err(|msg| file.err(node, msg))?;
        let include_loc = file.loc(node);
        self.push_include_frame(canonical, &resolved);
        contents.depth += 1;
        let result = self.parse_included(&text, &resolved, contents);
        contents.depth -= 1;
        self.frames.pop();
        result.map_err(|mut e| {
            if e.location.as_ref().is_some_and(|l| l.file != include_loc.file) {
                e.message.push_str(&format!(" (included from {include_loc})"));
            }
            e
        })
    }
}

/// `[own dir, <path> dirs latest first, enclosing files' dirs]`, deduplicated.
pub(super) fn search_order(dirs: &[PathBuf], path_dirs: &[PathBuf]) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    let candidates = dirs.iter().take(1).chain(path_dirs.iter().rev()).chain(dirs.iter().skip(1));
    for d in candidates {
        if !out.contains(d) {
            out.push(d.clone());
        }
    }
    out
}

/// `dirs` for messages.
pub(super) fn list_dirs(dirs: &[PathBuf]) -> String {
    if dirs.is_empty() {
        return "no directories".to_string();
    }
    dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
}

/// `path` made absolute (not canonicalised).
pub(super) fn absolute(path: &Path) -> PathBuf {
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

/// The text of a scene file: at most [`MAX_FILE_BYTES`], UTF-8, without a
/// byte-order mark. The error is a message without location.
pub(super) fn read_text_file(path: &Path) -> std::result::Result<String, String> {
    let bytes = crate::io::limits::read_input(path, Some(MAX_FILE_BYTES))?;
    let mut text = String::from_utf8(bytes)
        .map_err(|e| format!("the file is not valid UTF-8 (at byte {})", e.utf8_error().valid_up_to()))?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;

    #[test]
    fn parse_file_reads_and_reports_missing_files() {
        let dir = TempDir::new("file");
        let path = dir.write("scene.xml", &scene("<integrator type=\"path\"/>"));
        let t = file_ok(&path);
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
        let main = dir.write_scene(
            "main.xml",
            r#"<integrator type="path"/>
<include filename="parts/inc.xml"/>
<include filename="parts/single.xml"/>
<shape type="sphere"><ref id="shared"/></shape>"#,
        );
        let t = file_ok(&main);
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
        scene_fails_at(
            "<shape type=\"s\"/>\n<include filename=\"missing.xml\"/>",
            3,
            &["<include filename=\"missing.xml\">", "not found"],
        );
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
        let include = "<include filename=\"leaf.xml\"/>";
        let main = dir.write_scene(
            "main.xml",
            &format!("<shape type=\"a\">{include}</shape><shape type=\"b\">{include}</shape>"),
        );
        let t = file_ok(&main);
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
        let main = dir.write_scene(
            "main.xml",
            r#"<shape type="before"/>
<path value="textures"/>
<include filename="inc.xml"/>
<path value="more"/>
<shape type="after"/>"#,
        );
        let t = file_ok(&main);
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
        scene_fails_at("\n<path value=\"no/such/dir\"/>", 3, &["directory 'no/such/dir' not found"]);
        scene_fails_at(
            "<shape type=\"s\">\n<path value=\".\"/></shape>",
            3,
            &["only occur directly inside the root <scene>"],
        );
    }
}
