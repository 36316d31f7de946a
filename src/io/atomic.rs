use std::io::Write;
use std::path::{Path, PathBuf};

use super::IoError;

/// Writes `contents` to `path` atomically: a temporary file in the same directory is written,
/// flushed to disk and renamed over `path`, so a crash or a full disk never leaves a half-written
/// file and the previous version survives any failure.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), IoError> {
    stage(path, contents)?.commit()
}

/// A file written under a temporary name but not yet renamed over its target. Dropping it
/// without [`Staged::commit`] removes the temporary, so several outputs can be staged and
/// committed only once every one of them was written.
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

/// Writes `contents` next to `path` under a temporary name (the first half of
/// [`write_atomic`]).
pub fn stage(path: &Path, contents: &[u8]) -> Result<Staged, IoError> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let staged = Staged {
        tmp,
        target: path.to_path_buf(),
        committed: false,
    };
    super::note_file_access("write", path);
    let result = (|| {
        let mut file = std::fs::File::create(&staged.tmp)?;
        file.write_all(contents)?;
        file.sync_all()
    })();
    result.map_err(|e| IoError::io(path, e))?;
    Ok(staged)
}

impl Staged {
    /// Renames the temporary over the target.
    pub fn commit(mut self) -> Result<(), IoError> {
        std::fs::rename(&self.tmp, &self.target).map_err(|e| IoError::io(&self.target, e))?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("boresight-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.txt");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(Result::ok)
            .collect();
        assert_eq!(leftovers.len(), 1);
        // A directory that does not exist fails cleanly.
        assert!(write_atomic(&dir.join("missing/b.txt"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
