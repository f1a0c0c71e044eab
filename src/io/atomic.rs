//! Writing a file so that a file with the final name is always complete:
//! the data goes to a temporary file in the same directory (the `tempfile`
//! crate), which is flushed, synced to disk and then renamed over the final
//! name (atomic on POSIX file systems). On every error path the temporary
//! file is removed (tempfile's `TempPath` deletes it when dropped), and an
//! existing file with the final name is left untouched.
//!
//! Every writer of the library goes through [`write_atomically`]: film EXR
//! and PNG images, render states, parts, the radiosity PLY export.
//!
//! The temporary file of `DIR/NAME` is `DIR/.NAME.partial-PID-RANDOM` (PID
//! the writing process). Besides the error paths (the file is removed when
//! its `TempPath` drops, also when a panic unwinds), a process that leaves
//! at once (the second Ctrl-C, `std::process::exit`) first calls
//! [`remove_partial_files`], which removes the temporaries in flight; and
//! the temporaries of a process that was killed (SIGKILL, power loss) are
//! found by [`stale_partial_files`] (their PID no longer runs) and removed
//! by the next run writing the same file ([`remove_stale_partial_files`],
//! called by [`crate::io::output_plan::OutputPlan::check`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::diagnostic::{Diagnostic, Result};

/// Writes `path` atomically: `write` fills a buffered temporary file in
/// `path`'s directory, which then replaces `path`.
///
/// The temporary file is created like `File::create` would create `path`
/// (mode 0666 minus the umask on Unix, not tempfile's default 0600), so the
/// result has the permissions a direct write would give it.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let dir = directory_of(path);
    let prefix = partial_prefix(path);
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix("");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let (file, temporary) = builder.tempfile_in(dir)?.into_parts();
    let _in_flight = InFlight::register(temporary.to_path_buf());
    let mut writer = BufWriter::new(file);
    write(&mut writer)?;
    writer.flush()?;
    let file = writer.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    drop(file);
    temporary.persist(path).map_err(|e| e.error)
}

/// The directory `path` is in (`.` for a bare file name).
pub fn directory_of(path: &Path) -> &Path {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    }
}

/// The longest part of a file name kept in the names of its temporaries
/// (so that they stay within the 255 bytes of a name).
const NAME_IN_PARTIAL: usize = 160;

/// `.NAME.partial-` of the temporaries of `path` (NAME shortened to
/// [`NAME_IN_PARTIAL`] bytes).
fn partial_stem(path: &Path) -> String {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let mut end = name.len().min(NAME_IN_PARTIAL);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    format!(".{}.partial-", &name[..end])
}

/// `.NAME.partial-PID-` of this process's temporaries of `path`.
fn partial_prefix(path: &Path) -> String {
    format!("{}{}-", partial_stem(path), std::process::id())
}

/// The temporaries being written now, for [`remove_partial_files`].
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// A temporary in [`IN_FLIGHT`] while it lives.
struct InFlight(PathBuf);

impl InFlight {
    fn register(path: PathBuf) -> Self {
        if let Ok(mut list) = IN_FLIGHT.lock() {
            list.push(path.clone());
        }
        InFlight(path)
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        if let Ok(mut list) = IN_FLIGHT.lock() {
            list.retain(|p| *p != self.0);
        }
    }
}

/// Removes the temporary files being written now: for a process about to
/// leave without unwinding (`std::process::exit` on a second Ctrl-C), whose
/// writers would otherwise leave them behind. A writer whose temporary is
/// removed fails; the caller is leaving anyway.
pub fn remove_partial_files() {
    remove_partial_files_where(|_| true);
}

/// [`remove_partial_files`] of the temporaries `which` selects.
fn remove_partial_files_where(which: impl Fn(&Path) -> bool) {
    // try_lock: never wait for a writer in a signal handler's thread.
    if let Ok(list) = IN_FLIGHT.try_lock() {
        for path in list.iter().filter(|p| which(p)) {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// A temporary file of another process found beside an output.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartialFile {
    /// The temporary file.
    pub path: PathBuf,
    /// The process that wrote it.
    pub pid: u32,
    /// That process still runs (its `/proc/PID` exists).
    pub running: bool,
}

/// The temporaries of `path` left by other processes (see the module
/// documentation): `.NAME.partial-PID-…` in its directory.
pub fn stale_partial_files(path: &Path) -> Vec<PartialFile> {
    let stem = partial_stem(path);
    let Ok(entries) = std::fs::read_dir(directory_of(path)) else { return Vec::new() };
    let mut found = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix(&stem) else { continue };
        let Some(pid) = rest.split_once('-').and_then(|(pid, _)| pid.parse::<u32>().ok()) else { continue };
        if pid == std::process::id() {
            continue;
        }
        let running = Path::new("/proc").join(pid.to_string()).exists();
        found.push(PartialFile { path: entry.path(), pid, running });
    }
    found.sort_by(|a, b| a.path.cmp(&b.path));
    found
}

/// Removes the temporaries of `path` whose process no longer runs and
/// returns a note for each temporary found (removed, or left to the
/// process still writing it).
pub fn remove_stale_partial_files(path: &Path) -> Vec<String> {
    let mut notes = Vec::new();
    // Without /proc, no process can be told to be gone: report only.
    let proc_known = Path::new("/proc/self").exists();
    for partial in stale_partial_files(path) {
        let file = partial.path.display();
        if partial.running || !proc_known {
            notes.push(format!(
                "{file}: a temporary file of {} written by process {}, which may still be running: left as it is",
                path.display(),
                partial.pid
            ));
            continue;
        }
        match std::fs::remove_file(&partial.path) {
            Ok(()) => notes.push(format!(
                "removed {file}, an incomplete temporary file of {} left by process {} (no longer running)",
                path.display(),
                partial.pid
            )),
            Err(e) => notes.push(format!("{file}: a stale temporary file that cannot be removed: {e}")),
        }
    }
    notes
}

/// [`write_atomically`] with its error as the library's message
/// `cannot write PATH: ERROR`.
pub(crate) fn write_file(path: &Path, write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>) -> Result<()> {
    write_atomically(path, write).map_err(|e| Diagnostic::new(format!("cannot write {}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch_dir(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("penumbra-atomic-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    }

    #[test]
    fn writes_and_replaces() {
        let dir = scratch_dir("replace");
        let path = dir.join("out.bin");
        write_atomically(&path, |w| w.write_all(b"first")).unwrap();
        write_atomically(&path, |w| w.write_all(b"second")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert_eq!(entries(&dir), ["out.bin"]);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&path).unwrap().permissions().mode();
            assert_ne!(mode & 0o044, 0, "readable by others as with File::create (mode {mode:o})");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = scratch_dir("fail");
        let path = dir.join("out.bin");
        write_atomically(&path, |w| w.write_all(b"complete")).unwrap();
        let err = write_atomically(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk on fire"))
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "disk on fire");
        assert_eq!(std::fs::read(&path).unwrap(), b"complete");
        assert_eq!(entries(&dir), ["out.bin"]);
        let err = write_file(&dir.join("missing/x.bin"), |w| w.write_all(b"x")).unwrap_err();
        assert!(err.message.starts_with("cannot write ") && err.message.contains("x.bin"), "{}", err.message);
        std::fs::remove_dir_all(&dir).ok();
    }

    /// The temporary is named after the output and the process, is in the
    /// in-flight list while it is written, and is removed by
    /// `remove_partial_files` (the writer then fails).
    #[test]
    fn temporaries_in_flight_are_named_and_removable() {
        let dir = scratch_dir("flight");
        let path = dir.join("out.bin");
        let err = write_atomically(&path, |w| {
            w.write_all(b"half")?;
            w.flush()?;
            let names = entries(&dir);
            let prefix = format!(".out.bin.partial-{}-", std::process::id());
            assert!(names.len() == 1 && names[0].starts_with(&prefix), "{names:?}");
            assert!(IN_FLIGHT.lock().unwrap().iter().any(|p| p.starts_with(&dir)));
            // (Only this test's: the other tests of the binary write too.)
            remove_partial_files_where(|p| p.starts_with(&dir));
            assert!(entries(&dir).is_empty());
            Ok(())
        })
        .unwrap_err();
        assert_eq!(err.kind(), std::io::ErrorKind::NotFound, "{err}");
        assert!(!IN_FLIGHT.lock().unwrap().iter().any(|p| p.starts_with(&dir)), "deregistered");
        assert!(entries(&dir).is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A temporary of a process that is gone is removed with a note; one of
    /// a running process (here: PID 1) is reported and left; other files
    /// are not touched.
    #[test]
    fn stale_temporaries_are_removed_and_live_ones_reported() {
        let dir = scratch_dir("stale");
        let path = dir.join("out.exr");
        // PIDs above the kernel's maximum (4194304) never run.
        let gone = dir.join(".out.exr.partial-4999999-abc123");
        let live = dir.join(".out.exr.partial-1-def456");
        let other = dir.join(".other.exr.partial-4999999-abc123");
        for f in [&gone, &live, &other] {
            std::fs::write(f, b"x").unwrap();
        }
        let found = stale_partial_files(&path);
        assert_eq!(found.len(), 2, "{found:?}");
        let notes = remove_stale_partial_files(&path);
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(notes.iter().any(|n| n.starts_with("removed ") && n.contains("process 4999999")), "{notes:?}");
        assert!(notes.iter().any(|n| n.contains("process 1, which may still be running")), "{notes:?}");
        assert!(!gone.exists() && live.exists() && other.exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
