//! The output plan of a command: every file it will write and every file it
//! reads, checked before any work starts (loading, BVH, render, solve), so
//! that a mistyped path fails in milliseconds, not after hours, and no
//! output ever replaces an input.
//!
//! [`OutputPlan::check`] refuses, naming the flag and the file:
//! - two outputs that are the same file (`--convergence X -o X`);
//! - an output that is an input (the scene, its includes, meshes and
//!   textures, the reference, a part to merge, an image to compare), unless
//!   declared as that input's own continuation ([`OutputPlan::replaceable_input`]:
//!   the `--resume` state by the new state, a merged `--part` by the part
//!   holding it): "same" is the same canonical path (symlinks resolved) or
//!   the same device and inode (hard links);
//! - an output whose name does not end as what is written there (an EXR
//!   named `.xml`, a PNG named `.exr`; see [`FileKind`]);
//! - an output that exists and is a directory or no regular file (a fifo,
//!   `/dev/null`: a rename would replace the device node);
//! - an output whose directory does not exist, is no directory, or does not
//!   take a new file: tried by creating (and removing at once) a file there,
//!   so read-only mounts and permissions count as the write would see them.
//!
//! Then it removes the temporary files that killed runs left beside the
//! outputs ([`crate::io::atomic::remove_stale_partial_files`]) and returns a
//! note for each.

use std::path::{Path, PathBuf};

use crate::diagnostic::{Diagnostic, Result};
use crate::io::atomic::{directory_of, remove_stale_partial_files};

/// What is written to an output, and so how its name must end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// A linear OpenEXR image (`.exr`).
    Exr,
    /// A PNG image (`.png`).
    Png,
    /// An 8-bit image, PNG or JPEG by its name (`.png`, `.jpg`, `.jpeg`).
    Ldr,
    /// A CSV table (`.csv`).
    Csv,
    /// A PLY mesh (`.ply`).
    Ply,
    /// A JSON document (`.json`).
    Json,
    /// A render state (`.state`).
    State,
    /// An animated GIF (`.gif`).
    Gif,
}

impl FileKind {
    /// The accepted extensions (lowercase; a name's is compared lowercased).
    pub fn extensions(self) -> &'static [&'static str] {
        match self {
            FileKind::Exr => &["exr"],
            FileKind::Png => &["png"],
            FileKind::Ldr => &["png", "jpg", "jpeg"],
            FileKind::Csv => &["csv"],
            FileKind::Ply => &["ply"],
            FileKind::Json => &["json"],
            FileKind::State => &["state"],
            FileKind::Gif => &["gif"],
        }
    }

    /// What is written, for messages.
    fn describe(self) -> &'static str {
        match self {
            FileKind::Exr => "an OpenEXR image",
            FileKind::Png => "a PNG image",
            FileKind::Ldr => "an 8-bit image",
            FileKind::Csv => "a CSV table",
            FileKind::Ply => "a PLY mesh",
            FileKind::Json => "a JSON summary",
            FileKind::State => "a render state",
            FileKind::Gif => "an animated GIF",
        }
    }

    /// Whether `path`'s extension is one of [`Self::extensions`].
    pub fn matches(self, path: &Path) -> bool {
        let extension = path.extension().map(|e| e.to_string_lossy().to_lowercase()).unwrap_or_default();
        self.extensions().contains(&extension.as_str())
    }
}

/// A file the command will write.
#[derive(Clone, Debug)]
struct PlannedOutput {
    path: PathBuf,
    /// The flag that names it (or the file it is derived from): `-o`,
    /// `--convergence`.
    flag: String,
    kind: FileKind,
    /// What it is when derived from the flag's file ("the preview").
    role: Option<String>,
}

impl PlannedOutput {
    /// "PATH" or "PATH (the preview of -o)".
    fn name(&self) -> String {
        match &self.role {
            Some(role) => format!("{} ({role} of {})", self.path.display(), self.flag),
            None => format!("{} ({})", self.path.display(), self.flag),
        }
    }
}

/// A file the command reads.
#[derive(Clone, Debug)]
struct PlannedInput {
    path: PathBuf,
    /// What it is, for messages: "a file the scene reads", "the reference".
    what: String,
    /// An output that may replace it (its own continuation).
    replaced_by: Option<PathBuf>,
}

/// Every file a command writes and reads; see the module documentation.
#[derive(Clone, Debug, Default)]
pub struct OutputPlan {
    outputs: Vec<PlannedOutput>,
    /// Future outputs of which only the directory is known to be right
    /// (their names are decided later), with their flags.
    directories: Vec<(PathBuf, String)>,
    inputs: Vec<PlannedInput>,
}

/// Where a path leads: its canonical path (of its directory, with its name,
/// when it does not exist yet) and, for an existing file, its device and
/// inode.
#[derive(Clone, Debug, PartialEq)]
struct Identity {
    canonical: Option<PathBuf>,
    inode: Option<(u64, u64)>,
}

impl Identity {
    fn of(path: &Path) -> Self {
        let canonical = std::fs::canonicalize(path).ok().or_else(|| {
            let name = path.file_name()?;
            Some(std::fs::canonicalize(directory_of(path)).ok()?.join(name))
        });
        Identity { canonical, inode: inode(path) }
    }

    fn same(&self, other: &Identity) -> bool {
        let paths = self.canonical.is_some() && self.canonical == other.canonical;
        paths || (self.inode.is_some() && self.inode == other.inode)
    }
}

#[cfg(unix)]
fn inode(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn inode(_: &Path) -> Option<(u64, u64)> {
    None
}

/// Checks that `dir` exists, is a directory and takes a new file; else
/// says why.
fn check_directory(dir: &Path) -> std::result::Result<(), String> {
    match std::fs::metadata(dir) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(format!("the directory {} does not exist", dir.display()))
        }
        Err(e) => return Err(format!("the directory {} cannot be read: {e}", dir.display())),
        Ok(m) if !m.is_dir() => return Err(format!("{} is not a directory", dir.display())),
        Ok(_) => {}
    }
    match tempfile::Builder::new().prefix(".penumbra-probe-").tempfile_in(dir) {
        Ok(probe) => probe.close().map_err(|e| format!("the directory {}: {e}", dir.display())),
        Err(e) => Err(format!("cannot create a file in the directory {}: {}", dir.display(), io_reason(&e))),
    }
}

/// An I/O error's reason without tempfile's "at path …" decoration.
fn io_reason(error: &std::io::Error) -> String {
    let text = error.to_string();
    match text.split_once(" at path ") {
        Some((reason, _)) => reason.to_string(),
        None => text,
    }
}

impl OutputPlan {
    /// An empty plan.
    pub fn new() -> Self {
        Self::default()
    }

    /// An output named by `flag` (`-o`, `--convergence`) holding `kind`.
    pub fn output(&mut self, path: impl Into<PathBuf>, flag: &str, kind: FileKind) -> &mut Self {
        self.outputs.push(PlannedOutput { path: path.into(), flag: flag.to_string(), kind, role: None });
        self
    }

    /// [`Self::output`] if `path` is given.
    pub fn output_opt(&mut self, path: Option<&PathBuf>, flag: &str, kind: FileKind) -> &mut Self {
        if let Some(path) = path {
            self.output(path.clone(), flag, kind);
        }
        self
    }

    /// The inputs of a rendered scene: its file, the files it reads
    /// (`files`: includes, meshes, textures) and `--reference`.
    pub fn scene_inputs(&mut self, scene_file: &Path, files: &[PathBuf], reference: Option<&PathBuf>) -> &mut Self {
        self.input(scene_file, "a file the scene reads").inputs(files, "a file the scene reads");
        self.inputs(reference.map(std::slice::from_ref).unwrap_or_default(), "the reference (--reference)")
    }

    /// An output derived from the file of `flag` (`role`: "the preview").
    pub fn derived_output(&mut self, path: impl Into<PathBuf>, flag: &str, kind: FileKind, role: &str) -> &mut Self {
        let role = Some(role.to_string());
        self.outputs.push(PlannedOutput { path: path.into(), flag: flag.to_string(), kind, role });
        self
    }

    /// Outputs in the directory of `path` whose names are decided later:
    /// only the directory is checked.
    pub fn directory_of_output(&mut self, path: impl Into<PathBuf>, flag: &str) -> &mut Self {
        self.directories.push((path.into(), flag.to_string()));
        self
    }

    /// An input; `what` names it in messages ("the reference").
    pub fn input(&mut self, path: impl Into<PathBuf>, what: &str) -> &mut Self {
        self.inputs.push(PlannedInput { path: path.into(), what: what.to_string(), replaced_by: None });
        self
    }

    /// Inputs of one kind.
    pub fn inputs(&mut self, paths: &[PathBuf], what: &str) -> &mut Self {
        for path in paths {
            self.input(path.clone(), what);
        }
        self
    }

    /// An input that the output `by` may replace, being its continuation
    /// (it is read whole before anything is written).
    pub fn replaceable_input(&mut self, path: impl Into<PathBuf>, what: &str, by: &Path) -> &mut Self {
        let replaced_by = Some(by.to_path_buf());
        self.inputs.push(PlannedInput { path: path.into(), what: what.to_string(), replaced_by });
        self
    }

    /// Adds every output and input of `other` (the plans of the frames of
    /// a sequence, checked as one before any of them is rendered).
    pub fn extend(&mut self, other: OutputPlan) -> &mut Self {
        self.outputs.extend(other.outputs);
        self.directories.extend(other.directories);
        self.inputs.extend(other.inputs);
        self
    }

    /// The outputs, in the order given.
    pub fn output_paths(&self) -> impl Iterator<Item = &Path> {
        self.outputs.iter().map(|o| o.path.as_path())
    }

    /// Checks the plan (see the module documentation); returns the notes
    /// about stale temporary files removed or found.
    pub fn check(&self) -> Result<Vec<String>> {
        let identities: Vec<Identity> = self.outputs.iter().map(|o| Identity::of(&o.path)).collect();
        for (i, a) in self.outputs.iter().enumerate() {
            if let Some(j) = (0..i).find(|&j| identities[j].same(&identities[i])) {
                let b = &self.outputs[j];
                return Err(Diagnostic::new(format!(
                    "{} and {} are the same file: each output needs its own name",
                    b.name(),
                    a.name()
                )));
            }
        }
        for input in &self.inputs {
            let identity = Identity::of(&input.path);
            for (output, id) in self.outputs.iter().zip(&identities) {
                let allowed = input.replaced_by.as_deref() == Some(output.path.as_path());
                if !allowed && id.same(&identity) {
                    let path = match &output.role {
                        Some(role) => format!("{} ({role} of {})", output.path.display(), output.flag),
                        None => output.path.display().to_string(),
                    };
                    return Err(Diagnostic::new(format!(
                        "{path}: refusing to write over {} (choose another output with {})",
                        input.what, output.flag
                    )));
                }
            }
        }
        for output in &self.outputs {
            if !output.kind.matches(&output.path) {
                let endings: Vec<String> = output.kind.extensions().iter().map(|e| format!(".{e}")).collect();
                return Err(Diagnostic::new(format!(
                    "{}: {} {} is written there, so its name must end in {}",
                    output.flag,
                    output.path.display(),
                    output.kind.describe(),
                    endings.join(", ")
                )));
            }
            if let Ok(m) = std::fs::metadata(&output.path) {
                if m.is_dir() {
                    return Err(Diagnostic::new(format!("{}: {} is a directory", output.flag, output.path.display())));
                }
                if !m.is_file() {
                    return Err(Diagnostic::new(format!(
                        "{}: {} exists and is not a regular file (a device, a fifo or a socket): refusing to replace it",
                        output.flag,
                        output.path.display()
                    )));
                }
            }
        }
        let mut checked: Vec<PathBuf> = Vec::new();
        let wanted =
            self.outputs.iter().map(|o| (&o.path, &o.flag)).chain(self.directories.iter().map(|(p, f)| (p, f)));
        for (path, flag) in wanted {
            let dir = directory_of(path).to_path_buf();
            if checked.contains(&dir) {
                continue;
            }
            check_directory(&dir).map_err(|reason| Diagnostic::new(format!("{flag} {}: {reason}", path.display())))?;
            checked.push(dir);
        }
        Ok(self.outputs.iter().flat_map(|o| remove_stale_partial_files(&o.path)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("penumbra-plan-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn error(plan: &OutputPlan) -> String {
        plan.check().err().map(|e| e.to_string()).unwrap_or_default()
    }

    #[test]
    fn a_plain_plan_passes_and_writes_nothing() {
        let dir = scratch("plain");
        std::fs::write(dir.join("scene.xml"), "<scene/>").unwrap();
        let mut plan = OutputPlan::new();
        plan.output(dir.join("out.exr"), "-o", FileKind::Exr)
            .derived_output(dir.join("out.png"), "-o", FileKind::Ldr, "the preview")
            .output(dir.join("c.csv"), "--convergence", FileKind::Csv)
            .input(dir.join("scene.xml"), "a file the scene reads");
        assert_eq!(plan.check().unwrap(), Vec::<String>::new());
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, ["scene.xml"], "the probe is removed");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn an_output_that_is_an_input_is_refused_also_through_links() {
        let dir = scratch("inputs");
        let scene = dir.join("scene.xml");
        std::fs::write(&scene, "<scene/>").unwrap();
        let check = |output: PathBuf| {
            let mut plan = OutputPlan::new();
            plan.output(output, "-o", FileKind::Exr).input(scene.clone(), "a file the scene reads");
            error(&plan)
        };
        let e = check(scene.clone());
        assert!(
            e.contains("scene.xml: refusing to write over a file the scene reads (choose another output with -o)"),
            "{e}"
        );
        // Through `..`, a symlink and a hard link.
        std::fs::create_dir(dir.join("sub")).unwrap();
        assert!(check(dir.join("sub/../scene.xml")).contains("refusing"));
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&scene, dir.join("link.exr")).unwrap();
            assert!(check(dir.join("link.exr")).contains("refusing to write over"));
            std::fs::hard_link(&scene, dir.join("hard.exr")).unwrap();
            assert!(check(dir.join("hard.exr")).contains("refusing to write over"));
        }
        assert_eq!(std::fs::read_to_string(&scene).unwrap(), "<scene/>");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn two_outputs_that_are_one_file_are_refused() {
        let dir = scratch("twice");
        let mut plan = OutputPlan::new();
        plan.output(dir.join("x.csv"), "-o", FileKind::Exr).output(dir.join("./x.csv"), "--convergence", FileKind::Csv);
        let e = error(&plan);
        assert!(e.contains("(-o) and") && e.contains("(--convergence) are the same file"), "{e}");
    }

    #[test]
    fn a_replaceable_input_may_be_replaced_by_its_continuation_only() {
        let dir = scratch("replace");
        let state = dir.join("out.exr.state");
        std::fs::write(&state, "state").unwrap();
        let mut plan = OutputPlan::new();
        plan.output(dir.join("out.exr"), "-o", FileKind::Exr)
            .derived_output(state.clone(), "-o", FileKind::State, "the render state")
            .replaceable_input(state.clone(), "the state to resume (--resume)", &state);
        plan.check().unwrap();
        let mut plan = OutputPlan::new();
        plan.output(state.clone(), "-o", FileKind::State).input(state.clone(), "the state to resume (--resume)");
        assert!(error(&plan).contains("refusing to write over the state to resume"));
    }

    #[test]
    fn names_must_end_as_what_is_written() {
        let dir = scratch("names");
        for (name, kind, ok) in [
            ("a.exr", FileKind::Exr, true),
            ("a.EXR", FileKind::Exr, true),
            ("a.xml", FileKind::Exr, false),
            ("a", FileKind::Exr, false),
            ("a.exr", FileKind::Png, false),
            ("a.JPEG", FileKind::Ldr, true),
            ("a.csv", FileKind::Csv, true),
            ("a.ply", FileKind::Csv, false),
        ] {
            let mut plan = OutputPlan::new();
            plan.output(dir.join(name), "--flag", kind);
            let e = error(&plan);
            assert_eq!(e.is_empty(), ok, "{name}: {e}");
            if !ok {
                assert!(e.contains("--flag") && e.contains("so its name must end in ."), "{e}");
            }
        }
    }

    #[test]
    fn missing_or_unusable_directories_are_refused() {
        let dir = scratch("dirs");
        std::fs::write(dir.join("file"), "x").unwrap();
        std::fs::create_dir(dir.join("sub.exr")).unwrap();
        let check = |path: PathBuf| {
            let mut plan = OutputPlan::new();
            plan.output(path, "-o", FileKind::Exr);
            error(&plan)
        };
        let e = check(dir.join("missing/dir/o.exr"));
        assert!(e.starts_with("-o ") && e.contains("missing/dir does not exist"), "{e}");
        assert!(check(dir.join("file/o.exr")).contains("is not a directory"));
        assert!(check(dir.join("sub.exr")).contains("is a directory"));
        // A directory only, for outputs named later.
        let mut plan = OutputPlan::new();
        plan.directory_of_output(dir.join("missing/views.exr"), "--render");
        assert!(error(&plan).contains("--render"));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_never_an_output() {
        let mut plan = OutputPlan::new();
        plan.output("/dev/null", "--summary", FileKind::Json);
        // (The name check comes first: /dev/null has no extension.)
        assert!(error(&plan).contains("so its name must end in .json"));
        let dir = scratch("fifo");
        let fifo = dir.join("f.json");
        if std::process::Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()) {
            let mut plan = OutputPlan::new();
            plan.output(fifo.clone(), "--summary", FileKind::Json);
            assert!(error(&plan).contains("is not a regular file"), "{}", error(&plan));
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
