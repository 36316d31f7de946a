//! The recovery file: unsaved work written every few seconds, offered on the next start.
//!
//! `recovery.ron` is the project (same format as a saved project) and `recovery.txt` the path
//! of the file it belongs to (empty for a project never saved). Both are written atomically;
//! a clean exit, a save or "discard" deletes them.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use crate::io::{IoError, load_project, project_to_string, write_atomic};
use crate::model::Project;

/// Where the recovery files live.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    dir: PathBuf,
}

/// What a recovery file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovered {
    /// The unsaved project.
    pub project: Project,
    /// The file it was opened from, if any.
    pub path: Option<PathBuf>,
    /// When it was written.
    pub written: Option<SystemTime>,
}

impl Recovery {
    /// Recovery files in `dir`.
    pub fn in_dir(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// `$BORESIGHT_RECOVERY_DIR`, else `$XDG_STATE_HOME/boresight`, else
    /// `~/.local/state/boresight`; `None` if none of them can be found.
    pub fn default_location() -> Option<Self> {
        let var = |name: &str| {
            std::env::var_os(name)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        var("BORESIGHT_RECOVERY_DIR")
            .or_else(|| var("XDG_STATE_HOME").map(|p| p.join("boresight")))
            .or_else(|| var("HOME").map(|p| p.join(".local/state/boresight")))
            .map(Self::in_dir)
    }

    /// The project file.
    pub fn project_file(&self) -> PathBuf {
        self.dir.join("recovery.ron")
    }

    fn path_file(&self) -> PathBuf {
        self.dir.join("recovery.txt")
    }

    /// Writes `project` (belonging to `path`) as the recovery state.
    pub fn write(&self, project: &Project, path: Option<&Path>) -> Result<(), IoError> {
        crate::io::note_file_access("write", &self.dir);
        std::fs::create_dir_all(&self.dir).map_err(|e| IoError::io(&self.dir, e))?;
        let text = project_to_string(project)?;
        let path_text = path.map(|p| p.display().to_string()).unwrap_or_default();
        write_atomic(&self.path_file(), path_text.as_bytes())?;
        write_atomic(&self.project_file(), text.as_bytes())
    }

    /// The recovery state, if a previous run left one (`Err` if it is unreadable).
    pub fn read(&self) -> Option<Result<Recovered, IoError>> {
        let file = self.project_file();
        crate::io::note_file_access("read", &file);
        if !file.exists() {
            return None;
        }
        let written = std::fs::metadata(&file).and_then(|m| m.modified()).ok();
        let path = std::fs::read_to_string(self.path_file())
            .ok()
            .map(|s| s.trim().to_owned())
            .filter(|s| !s.is_empty())
            .map(PathBuf::from);
        Some(load_project(&file).map(|project| Recovered {
            project,
            path,
            written,
        }))
    }

    /// Moves an unreadable recovery file aside (`recovery-unreadable-<unix time>.ron`), so it is
    /// neither lost nor offered again; returns where it went.
    pub fn set_aside(&self) -> Result<PathBuf, String> {
        let secs = SystemTime::now()
            .duration_since(SystemTime::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        let to = self.dir.join(format!("recovery-unreadable-{secs}.ron"));
        crate::io::note_file_access("rename", &to);
        std::fs::rename(self.project_file(), &to)
            .map(|()| to)
            .map_err(|e| {
                format!(
                    "It could not be moved aside ({e}); it is still at {}",
                    self.project_file().display()
                )
            })
    }

    /// Deletes the recovery state (after a save, a clean exit or "discard").
    pub fn clear(&self) {
        crate::io::note_file_access("delete", &self.project_file());
        // Missing files are fine: there is nothing to recover then.
        let _ = std::fs::remove_file(self.project_file());
        let _ = std::fs::remove_file(self.path_file());
    }
}
