//! The recovery files: unsaved work written every few seconds, offered on the next start.
//!
//! Every running instance of the app has files of its own in the recovery directory,
//! `recovery-<id>.ron` (the project, in the project-file format) and `recovery-<id>.txt` (the
//! path of the file it belongs to; empty for a project never saved), and holds an exclusive
//! lock on `recovery-<id>.lock` for as long as it runs. So two windows never overwrite or
//! delete each other's work, and at start an instance offers only the work of instances that
//! are no longer running (their lock is free: they crashed or were killed), newest first. A
//! save, a clean exit or "discard" deletes an instance's own files; restoring adopts the
//! other's work (written as this instance's, then the old files deleted). Files written by
//! older versions (`recovery.ron` / `recovery.txt`) are offered the same way. Every write is
//! atomic.
//!
//! The directory: `$BORESIGHT_RECOVERY_DIR` if set, else the platform's state directory for
//! the app (`directories`: `$XDG_STATE_HOME/boresight` or `~/.local/state/boresight` on Linux,
//! the local application-data folder on Windows and macOS).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::SystemTime;

use crate::io::{IoError, commit_all, load_project, stage, stage_with, write_project};
use crate::model::Project;

/// This instance's recovery files in a directory.
#[derive(Debug, Clone)]
pub struct Recovery {
    dir: PathBuf,
    id: String,
    /// The lock that tells other instances this one is running (released when the last clone
    /// is dropped, or by the OS when the process dies).
    _lock: Option<Arc<File>>,
}

impl PartialEq for Recovery {
    fn eq(&self, other: &Self) -> bool {
        self.dir == other.dir && self.id == other.id
    }
}

/// What another instance's recovery files hold.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovered {
    /// The unsaved project.
    pub project: Project,
    /// The file it was opened from, if any.
    pub path: Option<PathBuf>,
    /// When it was written.
    pub written: Option<SystemTime>,
    /// The files it came from (deleted once adopted or discarded).
    files: Vec<PathBuf>,
}

/// Recovery files that could not be read, and why.
#[derive(Debug)]
pub struct Unreadable {
    /// Why.
    pub error: IoError,
    files: Vec<PathBuf>,
}

impl std::fmt::Display for Unreadable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

impl Recovered {
    /// The files the work was read from.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }
}

/// An instance's files: (project, path, lock) by id; `""` is the file name of older versions.
fn names(dir: &Path, id: &str) -> (PathBuf, PathBuf, PathBuf) {
    if id.is_empty() {
        (
            dir.join("recovery.ron"),
            dir.join("recovery.txt"),
            dir.join("recovery.lock"),
        )
    } else {
        (
            dir.join(format!("recovery-{id}.ron")),
            dir.join(format!("recovery-{id}.txt")),
            dir.join(format!("recovery-{id}.lock")),
        )
    }
}

/// True if the instance `id` still runs (its lock is held).
fn running(dir: &Path, id: &str) -> bool {
    let (_, _, lock) = names(dir, id);
    match File::options().read(true).write(true).open(&lock) {
        Ok(f) => f.try_lock().is_err(),
        Err(_) => false,
    }
}

impl Recovery {
    /// This instance's recovery files in `dir` (created if needed; without a lock if the
    /// directory cannot be created, in which case writes will say why).
    pub fn in_dir(dir: impl Into<PathBuf>) -> Self {
        let dir = dir.into();
        let nanos = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let id = format!("{}-{nanos}", std::process::id());
        let lock = std::fs::create_dir_all(&dir).ok().and_then(|()| {
            let path = names(&dir, &id).2;
            let f = File::options()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .ok()?;
            match f.try_lock() {
                Ok(()) => Some(Arc::new(f)),
                Err(_) => {
                    // No locking here (some network file systems): no recovery files either.
                    let _ = std::fs::remove_file(&path);
                    None
                }
            }
        });
        Self {
            dir,
            id,
            _lock: lock,
        }
    }

    /// `$BORESIGHT_RECOVERY_DIR`, else the platform's state directory for Boresight; `None`
    /// if there is none (no home directory).
    pub fn default_location() -> Option<Self> {
        if let Some(dir) = std::env::var_os("BORESIGHT_RECOVERY_DIR").filter(|v| !v.is_empty()) {
            return Some(Self::in_dir(PathBuf::from(dir)));
        }
        let dirs = directories::ProjectDirs::from("", "", "boresight")?;
        let dir = dirs
            .state_dir()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| dirs.data_local_dir().to_path_buf());
        Some(Self::in_dir(dir))
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// This instance's project file.
    pub fn project_file(&self) -> PathBuf {
        names(&self.dir, &self.id).0
    }

    /// Writes `project` (belonging to `path`) as this instance's recovery state: both files or
    /// neither.
    pub fn write(&self, project: &Project, path: Option<&Path>) -> Result<(), IoError> {
        crate::io::note_file_access("write", &self.dir);
        if self._lock.is_none() {
            // Without the lock another instance would take these files for a crashed one's
            // and could delete them: better no recovery file than one that is not safe.
            return Err(IoError::io(
                &self.dir,
                std::io::Error::other("the recovery directory cannot be locked"),
            ));
        }
        let (ron, txt, _) = names(&self.dir, &self.id);
        let path_text = path.map(|p| p.display().to_string()).unwrap_or_default();
        // The project streams into its temporary file (a large site is never held as text).
        commit_all(vec![
            stage(&txt, path_text.as_bytes())?,
            stage_with(&ron, |w: &mut dyn std::io::Write| write_project(w, project))?,
        ])
    }

    /// Ids (`""` for an older version's files) of the recovery files of instances that no
    /// longer run, newest first.
    fn orphans(&self) -> Vec<(String, SystemTime)> {
        let Ok(entries) = std::fs::read_dir(&self.dir) else {
            return Vec::new();
        };
        let mut found: Vec<(String, SystemTime)> = entries
            .filter_map(Result::ok)
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                let id = if name == "recovery.ron" {
                    String::new()
                } else {
                    name.strip_prefix("recovery-")?
                        .strip_suffix(".ron")?
                        .to_owned()
                };
                if id == self.id || id.starts_with("unreadable") || running(&self.dir, &id) {
                    return None;
                }
                let written = e.metadata().and_then(|m| m.modified()).ok()?;
                Some((id, written))
            })
            .collect();
        found.sort_by_key(|f| std::cmp::Reverse(f.1));
        found
    }

    /// The newest work left by an instance that no longer runs, if any (`Err` if it is
    /// unreadable: give it to [`Recovery::set_aside`]).
    pub fn read(&self) -> Option<Result<Recovered, Unreadable>> {
        crate::io::note_file_access("read", &self.dir);
        let (id, written) = self.orphans().into_iter().next()?;
        let (ron, txt, lock) = names(&self.dir, &id);
        let path = std::fs::read_to_string(&txt)
            .ok()
            .map(|s| s.trim().to_owned())
            .filter(|s| !s.is_empty())
            .map(PathBuf::from);
        let files = vec![ron.clone(), txt, lock];
        Some(
            load_project(&ron)
                .map(|project| Recovered {
                    project,
                    path,
                    written: Some(written),
                    files: files.clone(),
                })
                .map_err(|error| Unreadable { error, files }),
        )
    }

    /// Moves the unreadable recovery file that [`Recovery::read`] returned aside
    /// (`recovery-unreadable-<unix time ns>.ron`), so it is neither lost nor offered again;
    /// returns where it went.
    pub fn set_aside(&self, unreadable: &Unreadable) -> Result<PathBuf, String> {
        let nanos = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let to = self.dir.join(format!("recovery-unreadable-{nanos}.ron"));
        crate::io::note_file_access("rename", &to);
        let [ron, others @ ..] = unreadable.files.as_slice() else {
            return Err("There is no recovery file to set aside".into());
        };
        std::fs::rename(ron, &to)
            .map(|()| {
                for f in others {
                    let _ = std::fs::remove_file(f);
                }
                to
            })
            .map_err(|e| {
                format!(
                    "It could not be moved aside ({e}); it is still at {}",
                    ron.display()
                )
            })
    }

    /// Deletes the files of recovered work ([`Recovered::files`], after it was adopted or
    /// discarded).
    pub fn forget(&self, files: &[PathBuf]) {
        for f in files {
            crate::io::note_file_access("delete", f);
            // Missing files are fine: there is nothing to forget then.
            let _ = std::fs::remove_file(f);
        }
    }

    /// Deletes this instance's recovery state (after a save, a clean exit or "discard").
    pub fn clear(&self) {
        let (ron, txt, _) = names(&self.dir, &self.id);
        crate::io::note_file_access("delete", &ron);
        let _ = std::fs::remove_file(ron);
        let _ = std::fs::remove_file(txt);
    }
}

impl Drop for Recovery {
    fn drop(&mut self) {
        // The last clone of a cleanly ending instance removes its lock file when it holds no
        // recovery state; a crash leaves it (free) for the next start to find.
        if let Some(lock) = &self._lock
            && Arc::strong_count(lock) == 1
        {
            let (ron, _, lock_file) = names(&self.dir, &self.id);
            if !ron.exists() {
                let _ = std::fs::remove_file(lock_file);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("boresight-recovery-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn project(name: &str) -> Project {
        Project {
            name: name.into(),
            ..Project::default()
        }
    }

    /// Two running instances keep their own files: neither is offered the other's work, and
    /// clearing one leaves the other's.
    #[test]
    fn running_instances_never_touch_each_others_work() {
        let d = dir("two");
        let a = Recovery::in_dir(&d);
        let b = Recovery::in_dir(&d);
        a.write(&project("a"), None).unwrap();
        b.write(&project("b"), Some(Path::new("/x/b.ron"))).unwrap();
        assert!(a.read().is_none(), "b still runs");
        assert!(b.read().is_none(), "a still runs");
        a.clear();
        assert!(b.project_file().exists());
        // b "crashes": its lock goes with it, and the next instance is offered its work.
        drop(b);
        let c = Recovery::in_dir(&d);
        let found = c.read().unwrap().unwrap();
        assert_eq!(found.project.name, "b");
        assert_eq!(found.path.as_deref(), Some(Path::new("/x/b.ron")));
        c.forget(found.files());
        assert!(c.read().is_none());
        let _ = std::fs::remove_dir_all(&d);
    }

    /// The single recovery file of older versions is offered too.
    #[test]
    fn an_older_versions_file_is_offered() {
        let d = dir("legacy");
        std::fs::create_dir_all(&d).unwrap();
        crate::io::save_project(&d.join("recovery.ron"), &project("old")).unwrap();
        let r = Recovery::in_dir(&d);
        assert_eq!(r.read().unwrap().unwrap().project.name, "old");
        let _ = std::fs::remove_dir_all(&d);
    }
}
