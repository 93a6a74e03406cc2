//! Where the commands write, and how: only where asked, atomically, never through a symlink.
//!
//! Every file is written to a temporary file created exclusively beside it (a random name,
//! `O_EXCL`: `tempfile`) and renamed over it, so a reader never sees half a file and a planted
//! link is never followed. A target that exists and is not a regular file (a symlink, a device,
//! a FIFO, a folder) is an error, not replaced. An output folder is held by a lock for the
//! command's lifetime, so two processes never write one folder.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

/// Fails unless `path` is absent or a regular file.
pub(crate) fn check_target(path: &Path) -> anyhow::Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_file() => Ok(()),
        Ok(m) => bail!(
            "{}: expected a regular file to replace (or nothing), found {}; not replaced",
            path.display(),
            digitus::input::kind_of(&m)
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e).with_context(|| format!("{}: cannot look at it", path.display())),
    }
}

/// The folder `path` is written into, created if needed.
fn folder_of(path: &Path) -> anyhow::Result<&Path> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}

/// Writes `contents` to `path` atomically: an exclusive temporary file beside it, then a rename.
pub(crate) fn write_atomic(path: &Path, contents: &[u8]) -> anyhow::Result<()> {
    check_target(path)?;
    let mut tmp = temporary_beside(path, ".tmp")?;
    // Through the file itself: tempfile's own writer adds the temporary path to its errors.
    let file = tmp.as_file_mut();
    let written = file.write_all(contents).and_then(|()| file.flush());
    // On failure the temporary file is removed when `tmp` drops.
    written.with_context(|| format!("writing {}", path.display()))?;
    tmp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// An exclusive temporary file in `path`'s folder, named after it (`.NAME.XXXXXX.SUFFIX`).
pub(crate) fn temporary_beside(
    path: &Path,
    suffix: &str,
) -> anyhow::Result<tempfile::NamedTempFile> {
    let dir = folder_of(path)?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(suffix)
        .tempfile_in(dir)
        .with_context(|| format!("creating a temporary file in {}", dir.display()))
}

/// The default output folder of a scenario named `name`: `out/NAME`, the name reduced to
/// letters, digits, `-`, `_` and `.` (anything else becomes `_`), so that no name leads out
/// of `out/`.
pub(crate) fn default_out(name: &str) -> PathBuf {
    let mut safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .take(100)
        .collect();
    if safe.chars().all(|c| c == '.') {
        safe = format!("scenario{}", safe.len());
    }
    PathBuf::from("out").join(safe)
}

/// A lock on an output folder, held until dropped.
pub(crate) struct FolderLock {
    _file: File,
}

/// Creates `dir` if needed and takes its lock (`DIR/.digitus.lock`), or fails at once naming
/// the folder if another process holds it.
pub(crate) fn lock_folder(dir: &Path) -> anyhow::Result<FolderLock> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let path = dir.join(".digitus.lock");
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .custom_flags(libc::O_NOFOLLOW)
        .open(&path)
        .with_context(|| format!("{}: cannot open the folder's lock", path.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(FolderLock { _file: file }),
        Err(std::fs::TryLockError::WouldBlock) => bail!(
            "{}: another digitus process is writing this folder (it holds {}); wait for it or choose another --out",
            dir.display(),
            path.display()
        ),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("{}: cannot lock", path.display()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_folders_stay_inside_out() {
        for name in [
            "../../x",
            "/etc/passwd",
            "..",
            ".",
            "a/b",
            "paper",
            "ok.name-1",
        ] {
            let p = default_out(name);
            let parts: Vec<_> = p.components().collect();
            assert_eq!(parts.len(), 2, "{name} → {}", p.display());
            assert_eq!(parts[0].as_os_str(), "out");
            let last = parts[1].as_os_str().to_str().unwrap();
            assert!(
                last != ".." && last != "." && !last.contains('/'),
                "{name} → {last}"
            );
        }
        assert_eq!(default_out("paper"), PathBuf::from("out/paper"));
    }

    #[test]
    fn symlinks_and_special_files_are_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::write(&victim, b"keep").unwrap();
        let link = dir.path().join("report.json");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        let e = write_atomic(&link, b"new").unwrap_err().to_string();
        assert!(
            e.contains("symbolic link") && e.contains("report.json"),
            "{e}"
        );
        assert_eq!(std::fs::read(&victim).unwrap(), b"keep");
        let e = write_atomic(Path::new("/dev/null"), b"x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("character device"), "{e}");
        let file = dir.path().join("plain.json");
        write_atomic(&file, b"one").unwrap();
        write_atomic(&file, b"two").unwrap();
        assert_eq!(std::fs::read(&file).unwrap(), b"two");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 3, "no temporary file left: {left:?}");
    }

    #[test]
    fn a_second_lock_on_a_folder_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let first = lock_folder(dir.path()).unwrap();
        let e = lock_folder(dir.path()).err().unwrap().to_string();
        assert!(e.contains("another digitus process"), "{e}");
        drop(first);
        lock_folder(dir.path()).unwrap();
    }
}
