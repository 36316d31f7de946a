//! A list of recently used files (File > Open recent, the import window's Recent): the most
//! recent first, each once, at most [`RecentFiles::MAX`].
//!
//! Paths are kept absolute (made so against the current directory, which touches no file),
//! so a list stored by one session means the same files in the next one started elsewhere.
//! Whether each file still exists is not asked here (the UI thread never touches files): the
//! app checks on its file worker and marks the missing ones ([`RecentFiles::set_missing`]).

use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// Recently used files, most recent first.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecentFiles {
    files: Vec<PathBuf>,
    missing: HashSet<PathBuf>,
}

impl RecentFiles {
    /// How many files the list keeps.
    pub const MAX: usize = 10;

    /// The list of `paths` (most recent first), duplicates and empty paths dropped, cut to
    /// [`RecentFiles::MAX`].
    pub fn from_paths(paths: impl IntoIterator<Item = PathBuf>) -> Self {
        let mut files: Vec<PathBuf> = Vec::new();
        for p in paths {
            if p.as_os_str().is_empty() {
                continue;
            }
            let p = absolute(&p);
            if !files.contains(&p) {
                files.push(p);
            }
            if files.len() == Self::MAX {
                break;
            }
        }
        Self {
            files,
            missing: HashSet::new(),
        }
    }

    /// Puts `path` first (moving it if it is there already); it exists (it was just opened or
    /// saved).
    pub fn add(&mut self, path: &Path) {
        let path = absolute(path);
        self.files.retain(|p| p != &path);
        self.missing.remove(&path);
        self.files.insert(0, path);
        self.files.truncate(Self::MAX);
    }

    /// Empties the list.
    pub fn clear(&mut self) {
        self.files.clear();
        self.missing.clear();
    }

    /// The files, most recent first.
    pub fn paths(&self) -> &[PathBuf] {
        &self.files
    }

    /// True when the last check found that `path` no longer exists.
    pub fn is_missing(&self, path: &Path) -> bool {
        self.missing.contains(path)
    }

    /// Marks these files as no longer there (the file worker's check).
    pub fn set_missing(&mut self, missing: impl IntoIterator<Item = PathBuf>) {
        self.missing = missing
            .into_iter()
            .filter(|p| self.files.contains(p))
            .collect();
    }

    /// Each file with its menu label: the file name, and its folder's name after it when
    /// another file of the list has the same name ("site.ron (hall-3)").
    pub fn labelled(&self) -> Vec<(&Path, String)> {
        let name = |p: &Path| {
            p.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|| p.display().to_string())
        };
        self.files
            .iter()
            .map(|p| {
                let n = name(p);
                let shared = self.files.iter().filter(|q| name(q) == n).count() > 1;
                let folder = p
                    .parent()
                    .and_then(Path::file_name)
                    .map(|f| f.to_string_lossy().into_owned());
                match folder {
                    Some(f) if shared => (p.as_path(), format!("{n} ({f})")),
                    _ => (p.as_path(), n),
                }
            })
            .collect()
    }
}

/// `path` made absolute against the current directory (no file is touched); as given when
/// that fails.
fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn most_recent_first_once_and_at_most_ten() {
        let mut r = RecentFiles::default();
        for k in 0..12 {
            r.add(Path::new(&format!("/sites/s{k}.ron")));
        }
        assert_eq!(r.paths().len(), RecentFiles::MAX);
        assert_eq!(r.paths()[0], Path::new("/sites/s11.ron"));
        assert_eq!(r.paths()[9], Path::new("/sites/s2.ron"));
        r.add(Path::new("/sites/s5.ron"));
        assert_eq!(r.paths()[0], Path::new("/sites/s5.ron"));
        assert_eq!(r.paths().len(), RecentFiles::MAX);
        assert_eq!(
            r.paths()
                .iter()
                .filter(|p| p.as_path() == Path::new("/sites/s5.ron"))
                .count(),
            1
        );
    }

    #[test]
    fn relative_paths_become_absolute_and_duplicates_go() {
        let r = RecentFiles::from_paths([
            PathBuf::from("a.ron"),
            PathBuf::new(),
            PathBuf::from("/x/a.ron"),
            PathBuf::from("a.ron"),
        ]);
        assert_eq!(r.paths().len(), 2);
        assert!(r.paths()[0].is_absolute());
        assert!(r.paths()[0].ends_with("a.ron"));
    }

    #[test]
    fn same_names_are_told_apart_by_folder() {
        let r = RecentFiles::from_paths([
            PathBuf::from("/hall-3/site.ron"),
            PathBuf::from("/hall-4/site.ron"),
            PathBuf::from("/lab/lab.ron"),
        ]);
        let labels: Vec<String> = r.labelled().into_iter().map(|(_, l)| l).collect();
        assert_eq!(
            labels,
            ["site.ron (hall-3)", "site.ron (hall-4)", "lab.ron"]
        );
    }

    #[test]
    fn missing_marks_only_listed_files_and_adding_clears_it() {
        let mut r = RecentFiles::from_paths([PathBuf::from("/a.ron"), PathBuf::from("/b.ron")]);
        r.set_missing([PathBuf::from("/b.ron"), PathBuf::from("/c.ron")]);
        assert!(r.is_missing(Path::new("/b.ron")));
        assert!(!r.is_missing(Path::new("/a.ron")));
        assert!(!r.is_missing(Path::new("/c.ron")));
        r.add(Path::new("/b.ron"));
        assert!(!r.is_missing(Path::new("/b.ron")));
        r.clear();
        assert!(r.paths().is_empty());
    }
}
