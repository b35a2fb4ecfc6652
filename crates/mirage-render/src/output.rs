//! Files written atomically: the contents go to a temp file beside the target, which is
//! renamed into place only once it is complete, so a failed or interrupted run never leaves
//! a half-written output. Every writer of the renderer and the CLI goes through here.

use std::path::Path;

/// Writes `path` by `write`, which fills the temp file whose path it is given (named
/// `.mirage-*` with the target's extension, in the target's folder).
pub fn atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), String> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let suffix = path
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let tmp = tempfile::Builder::new()
        .prefix(".mirage-")
        .suffix(&suffix)
        .tempfile_in(dir)
        .map_err(|e| {
            format!(
                "{}: cannot create a file in {}: {e}",
                path.display(),
                dir.display()
            )
        })?;
    write(tmp.path())?;
    tmp.persist(path)
        .map(|_| ())
        .map_err(|e| format!("{}: {}", path.display(), e.error))
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    atomically(path, |tmp| {
        std::fs::write(tmp, bytes).map_err(|e| format!("{}: {e}", path.display()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_write_leaves_neither_the_target_nor_a_temp_file() {
        let dir = tempfile::tempdir().expect("a temp dir");
        let target = dir.path().join("out.json");
        let e = atomically(&target, |_| Err("encoder failed".into())).unwrap_err();
        assert_eq!(e, "encoder failed");
        assert_eq!(std::fs::read_dir(dir.path()).expect("readable").count(), 0);
        write_atomic(&target, b"{}").expect("writes");
        assert_eq!(std::fs::read(&target).expect("written"), b"{}");
        assert_eq!(std::fs::read_dir(dir.path()).expect("readable").count(), 1);
    }
}
