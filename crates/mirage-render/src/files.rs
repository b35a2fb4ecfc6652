//! Files, one definition each: atomic writes (the contents go to a temp file beside the
//! target, renamed into place only once complete, so a failed or interrupted run never
//! leaves a half-written output), the check that an output's folder takes a file before the
//! work, and the typed error of all file work.

use std::path::{Path, PathBuf};

/// What went wrong with a file. [`FileError::Read`] and [`FileError::Format`] are the user's
/// input; the others are the machine's.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FileError {
    /// An input file that cannot be read or decoded.
    #[error("{}: {message}", path.display())]
    Read { path: PathBuf, message: String },
    /// A file name whose extension names no format we write.
    #[error("{}: field `{field}`: unsupported image format; use .png or .exr", path.display())]
    Format { path: PathBuf, field: String },
    /// An output that cannot be written.
    #[error("{}: {message}", path.display())]
    Write { path: PathBuf, message: String },
    /// An output whose folder is missing or cannot take a new file: found before the work.
    #[error("{}: field `{field}`: {message}", path.display())]
    Unwritable {
        path: PathBuf,
        field: String,
        message: String,
    },
    /// Pixels that are not numbers, which no output may carry.
    #[error("{}: refusing to write an image with NaN values", path.display())]
    NotANumber { path: PathBuf },
}

impl FileError {
    pub fn read(path: &Path, e: impl ToString) -> FileError {
        FileError::Read {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }

    pub fn write(path: &Path, e: impl ToString) -> FileError {
        FileError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }

    /// Whether the error is in what the user gave (exit code 2) rather than in writing.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            FileError::Read { .. } | FileError::Format { .. } | FileError::Unwritable { .. }
        )
    }
}

/// The folder an output goes to (`.` for a bare file name).
fn folder(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Checks, before any work, that `path` (given as `field`) can be written: its folder exists
/// and takes a new file (one is made there and removed), so that a render or solve is not
/// thrown away at its end.
pub fn check_writable(path: &Path, field: &str) -> Result<(), FileError> {
    let dir = folder(path);
    let unwritable = |message: String| FileError::Unwritable {
        path: path.to_path_buf(),
        field: field.to_string(),
        message,
    };
    if !dir.is_dir() {
        return Err(unwritable(format!(
            "the folder {} does not exist; create it first",
            dir.display()
        )));
    }
    tempfile::Builder::new()
        .prefix(".mirage-check-")
        .tempfile_in(dir)
        .map(drop)
        .map_err(|e| unwritable(format!("no file can be made in {}: {e}", dir.display())))
}

/// Writes `path` by `write`, which fills the temp file whose path it is given (named
/// `.mirage-*` with the target's extension, in the target's folder).
pub fn atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), FileError>,
) -> Result<(), FileError> {
    let dir = folder(path);
    let suffix = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let mut builder = tempfile::Builder::new();
    builder.prefix(".mirage-").suffix(&suffix);
    // Created as any new file is (0666 less the umask), not tempfile's private 0600, so that
    // a compositor or farm user other than the one who rendered can read it.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let tmp = builder.tempfile_in(dir).map_err(|e| {
        FileError::write(
            path,
            format!("cannot create a file in {}: {e}", dir.display()),
        )
    })?;
    write(tmp.path())?;
    tmp.persist(path)
        .map(|_| ())
        .map_err(|e| FileError::write(path, e.error))
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    atomically(path, |tmp| {
        std::fs::write(tmp, bytes).map_err(|e| FileError::write(path, e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_neither_the_target_nor_a_temp_file() {
        let dir = tempfile::tempdir().expect("a temp dir");
        let target = dir.path().join("out.json");
        let e = atomically(&target, |_| {
            Err(FileError::write(&target, "encoder failed"))
        })
        .unwrap_err();
        assert_eq!(e, FileError::write(&target, "encoder failed"));
        assert!(!e.is_input());
        assert_eq!(std::fs::read_dir(dir.path()).expect("readable").count(), 0);
        write_atomic(&target, b"{}").expect("writes");
        assert_eq!(std::fs::read(&target).expect("written"), b"{}");
        assert_eq!(std::fs::read_dir(dir.path()).expect("readable").count(), 1);
    }
}
