//! Atomic writes: a file on disk is always either its old or its new contents, never half of
//! either, and a set of files written together is either the old set or the new one.
//!
//! One file: the contents go to a temporary file in the target's directory (created by
//! `tempfile` with an unpredictable name and `O_EXCL`, so nothing placed there beforehand — a
//! symbolic link, say — is followed), take the permissions of the file they replace, are
//! flushed to disk (a large file is synced as it is written, [`super::writeback`]), and the
//! temporary is renamed over the target (atomic on POSIX and NTFS); then the directory is
//! flushed so the rename itself survives a power cut.
//!
//! Several files ([`commit_all`]): each is staged as above; before the first rename every
//! existing target is kept under a temporary name (a hard link, else a copy), so that when a
//! later rename fails the ones already made are undone by renaming the kept versions back.
//! Only a crash in the middle of the renames (not an error) can leave a mixed set.

use std::io::Write;
use std::path::{Path, PathBuf};

use tempfile::{NamedTempFile, TempPath};

use super::IoError;

/// Writes `contents` to `path` atomically (see the module docs): a crash or a full disk never
/// leaves a half-written file and the previous version survives any failure.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), IoError> {
    stage(path, contents)?.commit()
}

/// A file written under a temporary name but not yet renamed over its target. Dropping it
/// without committing removes the temporary, so several outputs can be staged and committed
/// only once every one of them was written.
#[derive(Debug)]
pub struct Staged {
    file: NamedTempFile,
    target: PathBuf,
}

fn dir_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn temp_prefix(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    format!(".{name}.")
}

/// Writes `contents` next to `path` under a temporary name (the first half of
/// [`write_atomic`]).
pub fn stage(path: &Path, contents: &[u8]) -> Result<Staged, IoError> {
    stage_with(path, |w| w.write_all(contents))
}

/// [`stage`] with the contents streamed by `write` (through a buffer), for outputs too large
/// to hold in memory.
pub fn stage_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<Staged, IoError> {
    super::note_file_access("write", path);
    let dir = dir_of(path);
    let result = (|| {
        let prefix = temp_prefix(path);
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".tmp");
        // A new file gets the usual permissions (0666 less the umask), not a temporary's 0600.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let file = builder.tempfile_in(&dir)?;
        {
            let writer = super::writeback::Writeback::new(file.as_file());
            let mut buffered = std::io::BufWriter::with_capacity(1 << 20, writer);
            write(&mut buffered)?;
            buffered.flush()?;
        }
        // Keep the permissions of the file being replaced (a new file gets the default).
        if let Ok(meta) = std::fs::metadata(path) {
            file.as_file().set_permissions(meta.permissions())?;
        }
        file.as_file().sync_all()?;
        Ok::<_, std::io::Error>(file)
    })();
    let file = result.map_err(|e| IoError::io(path, e))?;
    Ok(Staged {
        file,
        target: path.to_path_buf(),
    })
}

impl Staged {
    /// Renames the temporary over the target.
    pub fn commit(self) -> Result<(), IoError> {
        commit_all(vec![self])
    }

    /// The file this will replace.
    pub fn target(&self) -> &Path {
        &self.target
    }
}

/// The previous version of a target, kept until every rename of a set is done.
struct Kept {
    target: PathBuf,
    /// `None`: the target did not exist (undoing means removing the new file).
    old: Option<TempPath>,
}

fn keep(target: &Path) -> std::io::Result<Kept> {
    if std::fs::symlink_metadata(target).is_err() {
        return Ok(Kept {
            target: target.to_path_buf(),
            old: None,
        });
    }
    let dir = dir_of(target);
    let prefix = temp_prefix(target);
    // A hard link keeps the old contents under another name without copying them, and leaves
    // the target in place; where links are not supported, a copy does the same.
    let old = tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(".old")
        .make_in(&dir, |p| std::fs::hard_link(target, p))
        .or_else(|_| {
            tempfile::Builder::new()
                .prefix(&prefix)
                .suffix(".old")
                .make_in(&dir, |p| std::fs::copy(target, p).map(|_| ()))
        })?;
    Ok(Kept {
        target: target.to_path_buf(),
        old: Some(old.into_temp_path()),
    })
}

fn sync_dir(dir: &Path) {
    // Flushes the directory entry of a rename (POSIX); not possible, or needed, elsewhere.
    #[cfg(unix)]
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// Renames every staged file over its target, in order; if one fails, the targets already
/// replaced get their previous contents back (or are removed if they did not exist), so the
/// files on disk are the old set, and the error is returned.
pub fn commit_all(staged: Vec<Staged>) -> Result<(), IoError> {
    let mut kept = Vec::with_capacity(staged.len());
    for s in &staged {
        kept.push(keep(&s.target).map_err(|e| IoError::io(&s.target, e))?);
    }
    let mut done: Vec<&Kept> = Vec::new();
    for (s, k) in staged.into_iter().zip(&kept) {
        let target = s.target.clone();
        if let Err(e) = s.file.persist(&target) {
            // Undo, newest first. (The failed temporary is removed when `e` is dropped.)
            let mut not_undone = Vec::new();
            for d in done.iter().rev() {
                let undone = match &d.old {
                    Some(old) => std::fs::rename(old, &d.target),
                    None => std::fs::remove_file(&d.target),
                };
                if undone.is_err() {
                    not_undone.push(d.target.display().to_string());
                }
            }
            if !not_undone.is_empty() {
                // Keep every previous version on disk (they are not deleted) and say so.
                for k in kept {
                    if let Some(old) = k.old {
                        let _ = old.keep();
                    }
                }
                return Err(IoError::io(
                    &target,
                    std::io::Error::other(format!(
                        "{}; and {} could not be put back (their previous versions are kept \
                         beside them as .<name>.*.old)",
                        e.error,
                        not_undone.join(", ")
                    )),
                ));
            }
            return Err(IoError::io(&target, e.error));
        }
        done.push(k);
    }
    let mut dirs: Vec<PathBuf> = kept.iter().map(|k| dir_of(&k.target)).collect();
    dirs.sort();
    dirs.dedup();
    for d in &dirs {
        sync_dir(d);
    }
    // Dropping `kept` deletes the previous versions.
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("boresight-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> usize {
        std::fs::read_dir(dir)
            .unwrap()
            .filter_map(Result::ok)
            .count()
    }

    #[test]
    fn replaces_and_leaves_no_temporary() {
        let dir = temp_dir("replace");
        let path = dir.join("a.txt");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        assert_eq!(entries(&dir), 1);
        // A directory that does not exist fails cleanly.
        assert!(write_atomic(&dir.join("missing/b.txt"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// When the second of two renames fails, the first file has its old contents back and a
    /// file that did not exist before is gone again: the old set, no temporaries.
    #[test]
    fn a_failed_set_leaves_the_old_set() {
        let dir = temp_dir("set");
        let a = dir.join("a.csv");
        let fresh = dir.join("fresh.csv");
        std::fs::write(&a, "old a").unwrap();
        // The last file's folder disappears after it was staged: its rename fails after the
        // first two renames were made.
        let sub = dir.join("sub");
        std::fs::create_dir_all(&sub).unwrap();
        let set = vec![
            stage(&a, b"new a").unwrap(),
            stage(&fresh, b"new fresh").unwrap(),
            stage(&sub.join("c.csv"), b"new c").unwrap(),
        ];
        std::fs::remove_dir_all(&sub).unwrap();
        assert!(commit_all(set).is_err());
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert!(
            !fresh.exists(),
            "a file that was not there before is gone again"
        );
        assert_eq!(
            entries(&dir),
            1,
            "a.csv only: no temporaries, no kept versions"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A link planted where a predictable temporary name would be is never written through.
    #[cfg(unix)]
    #[test]
    fn a_planted_link_is_not_followed() {
        let dir = temp_dir("link");
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "keep me").unwrap();
        let target = dir.join("out.csv");
        for name in [
            format!(".out.csv.tmp-{}", std::process::id()),
            ".out.csv.tmp".to_owned(),
        ] {
            std::os::unix::fs::symlink(&victim, dir.join(name)).unwrap();
        }
        write_atomic(&target, b"data").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "data");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A new file gets the usual permissions (not a temporary's 0600).
    #[cfg(unix)]
    #[test]
    fn a_new_file_is_readable_by_others_as_usual() {
        use std::os::unix::fs::PermissionsExt;
        let dir = temp_dir("newperm");
        let path = dir.join("new.ron");
        write_atomic(&path, b"x").unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_ne!(mode & 0o044, 0, "mode {mode:o}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A replaced file keeps its permissions.
    #[cfg(unix)]
    #[test]
    fn permissions_are_kept() {
        use std::os::unix::fs::PermissionsExt;
        let dir = temp_dir("perm");
        let path = dir.join("private.ron");
        std::fs::write(&path, "old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_atomic(&path, b"new").unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
