//! Writing a file so that a file with the final name is always complete:
//! the data goes to a temporary file in the same directory (the `tempfile`
//! crate), which is flushed, synced to disk and then renamed over the final
//! name (atomic on POSIX file systems). On every error path the temporary
//! file is removed (tempfile's `TempPath` deletes it when dropped), and an
//! existing file with the final name is left untouched.
//!
//! Every writer of the library goes through [`write_atomically`]: film EXR
//! and PNG images, render states, parts, the radiosity PLY export.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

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
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    let mut builder = tempfile::Builder::new();
    builder.prefix(".penumbra-").suffix(".partial");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let (file, temporary) = builder.tempfile_in(dir)?.into_parts();
    let mut writer = BufWriter::new(file);
    write(&mut writer)?;
    writer.flush()?;
    let file = writer.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    drop(file);
    temporary.persist(path).map_err(|e| e.error)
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
}
