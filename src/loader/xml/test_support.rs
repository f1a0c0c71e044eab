//! Helpers for the parser's unit tests.

use std::fs;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::diagnostic::{Diagnostic, Result};

pub(super) use super::*;
pub(super) use glam::{DMat4, DVec3};
pub(super) use std::path::PathBuf;
pub(super) use std::sync::Arc;

pub(super) const MEM: &str = "mem/test.xml";

pub(super) fn parse(text: &str) -> Result<SceneTree> {
    parse_str(text, Path::new(MEM), &[])
}

pub(super) fn parse_with(text: &str, overrides: &[(&str, &str)]) -> Result<SceneTree> {
    let o: Vec<(String, String)> = overrides.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
    parse_str(text, Path::new(MEM), &o)
}

pub(super) fn scene(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n{body}\n</scene>\n")
}

/// The tree, or a panic naming the error.
pub(super) fn expect_tree(result: Result<SceneTree>) -> SceneTree {
    match result {
        Ok(t) => t,
        Err(e) => panic!("unexpected error: {e}"),
    }
}

pub(super) fn ok(text: &str) -> SceneTree {
    expect_tree(parse(text))
}

pub(super) fn ok_with(text: &str, overrides: &[(&str, &str)]) -> SceneTree {
    expect_tree(parse_with(text, overrides))
}

pub(super) fn file_ok(path: &Path) -> SceneTree {
    expect_tree(parse_file(path, &[]))
}

pub(super) fn fails(text: &str) -> Diagnostic {
    match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e,
    }
}

/// Asserts the error's line (1-based) and that its message contains all
/// of `needles`.
pub(super) fn assert_err(e: &Diagnostic, line: u32, needles: &[&str]) {
    let loc = e.location.as_ref().expect("error has a location");
    assert_eq!(loc.line, line, "wrong line in: {e}");
    for n in needles {
        assert!(e.message.contains(n), "'{n}' not in: {e}");
    }
}

pub(super) fn prop<'a>(o: &'a SceneObject, name: &str) -> &'a Value {
    &o.property(name).expect("property exists").value
}

pub(super) fn transform_of(text_ops: &str) -> Result<DMat4> {
    let t =
        parse(&scene(&format!("<shape type=\"sphere\"><transform name=\"to_world\">{text_ops}</transform></shape>")))?;
    match prop(&t.root.children[0].object, "to_world") {
        Value::Transform(m) => Ok(*m),
        v => panic!("not a transform: {v:?}"),
    }
}

pub(super) fn mat(text_ops: &str) -> DMat4 {
    match transform_of(text_ops) {
        Ok(m) => m,
        Err(e) => panic!("unexpected error: {e}"),
    }
}

pub(super) fn assert_mat_rows(m: DMat4, rows: [[f64; 4]; 4]) {
    let expected = DMat4::from_cols_array_2d(&rows).transpose();
    assert!(m.abs_diff_eq(expected, 1e-12), "got {m:?}\nexpected {expected:?}");
}

pub(super) fn close(a: DVec3, b: DVec3) -> bool {
    (a - b).length() < 1e-12
}

/// A fresh directory under the system temp dir, removed on drop.
pub(super) struct TempDir(pub(super) PathBuf);

impl TempDir {
    pub(super) fn new(tag: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::SeqCst);
        let dir = std::env::temp_dir().join(format!("penumbra-xml-test-{}-{tag}-{n}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("create temp dir");
        TempDir(dir)
    }

    pub(super) fn write(&self, rel: &str, text: &str) -> PathBuf {
        let p = self.0.join(rel);
        if let Some(parent) = p.parent() {
            fs::create_dir_all(parent).expect("create dir");
        }
        fs::write(&p, text).expect("write file");
        p
    }

    /// Writes `scene(body)` to `rel`.
    pub(super) fn write_scene(&self, rel: &str, body: &str) -> PathBuf {
        self.write(rel, &scene(body))
    }

    pub(super) fn mkdir(&self, rel: &str) -> PathBuf {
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

/// Parses `text`, expecting an error at `line` (1-based) whose message
/// contains all of `needles`; returns the error.
pub(super) fn fails_at(text: &str, line: u32, needles: &[&str]) -> Diagnostic {
    let e = fails(text);
    assert_err(&e, line, needles);
    e
}

/// [`fails_at`] for `body` inside a `<scene version="3.0.0">` whose first
/// line is line 1 (so `body` starts on line 2).
pub(super) fn scene_fails_at(body: &str, line: u32, needles: &[&str]) -> Diagnostic {
    fails_at(&scene(body), line, needles)
}

/// [`fails_at`] for the transform operations `text_ops` (see [`transform_of`]).
pub(super) fn transform_fails_at(text_ops: &str, line: u32, needles: &[&str]) -> Diagnostic {
    let e = match transform_of(text_ops) {
        Ok(m) => panic!("expected an error for {text_ops}, got {m:?}"),
        Err(e) => e,
    };
    assert_err(&e, line, needles);
    e
}
