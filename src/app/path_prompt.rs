//! The in-app file chooser: a path field that always works, and the system's file dialog
//! (rfd) as a "Browse…" button where a desktop portal can show one.
//!
//! On Linux rfd's dialogs go through the XDG desktop portal (D-Bus); without a running portal
//! (desktops without GNOME/KDE, remote sessions, Xvfb) the dialog never appears and rfd just
//! returns "nothing chosen". So the app never depends on it: every Open, Save as, Export and
//! Compare asks for its path in this prompt, with the current directory and a sensible file
//! name filled in. The native dialog runs on its own thread (it blocks until closed), its
//! answer fills the field; when it answers "nothing" at once, the prompt says the dialog could
//! not open instead of pretending the user cancelled.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, channel};

use super::ExportFormat;
use super::Pending;

/// What the path is for.
#[derive(Debug, Clone, PartialEq)]
pub enum PathPurpose {
    /// Open a project file (the unsaved-changes question was already asked).
    OpenProject,
    /// Save the project; then carry on with `then` (the unsaved-changes question's Save).
    SaveProject {
        /// What to do once saved.
        then: Option<Pending>,
    },
    /// Export the sensor configuration.
    Export(ExportFormat),
    /// A solved-pose CSV to compare in the Accuracy tab.
    ComparePoses,
}

impl PathPurpose {
    /// The window title.
    pub fn title(&self) -> &'static str {
        match self {
            Self::OpenProject => "Open project",
            Self::SaveProject { .. } => "Save project as",
            Self::Export(ExportFormat::Csv) => "Export sensor configuration (CSV)",
            Self::Export(ExportFormat::Json) => "Export sensor configuration (JSON)",
            Self::Export(ExportFormat::Silabs) => "Export Silicon Labs positioning config",
            Self::Export(ExportFormat::Report) => "Export report",
            Self::ComparePoses => "Compare a pose file",
        }
    }

    /// The confirm button.
    pub fn action(&self) -> &'static str {
        match self {
            Self::OpenProject => "Open",
            Self::SaveProject { .. } => "Save",
            Self::Export(_) => "Export",
            Self::ComparePoses => "Compare",
        }
    }

    /// True when the path names a file to write.
    pub fn writes(&self) -> bool {
        matches!(self, Self::SaveProject { .. } | Self::Export(_))
    }

    fn extension(&self) -> &'static str {
        match self {
            Self::OpenProject | Self::SaveProject { .. } => "ron",
            Self::Export(f) => f.extension(),
            Self::ComparePoses => "csv",
        }
    }
}

/// The prompt's state.
#[derive(Debug)]
pub struct PathPrompt {
    /// What the path is for.
    pub purpose: PathPurpose,
    /// The path as typed.
    pub text: String,
    /// The last problem (shown in red).
    pub error: Option<String>,
    /// The file exists: the next confirm replaces it.
    pub replace: bool,
    /// The job it started is running (the buttons wait).
    pub busy: bool,
    /// That job, once it is on the file worker (its progress shows here; Cancel stops it).
    pub(crate) job: Option<u64>,
    native: Option<(Receiver<Option<PathBuf>>, std::time::Instant)>,
}

/// A file name from the project name: letters, digits, `.`, `_` and `-` are kept, every other
/// run of characters becomes one dash.
pub fn file_stem(project_name: &str) -> String {
    let mut stem = String::new();
    for c in project_name.trim().chars() {
        if c.is_alphanumeric() || matches!(c, '.' | '_' | '-') {
            stem.push(c);
        } else if !stem.ends_with('-') {
            stem.push('-');
        }
    }
    let stem = stem.trim_matches('-');
    if stem.is_empty() {
        "untitled".into()
    } else {
        stem.into()
    }
}

/// True when a system file dialog can be shown: on Linux and the BSDs only with a D-Bus
/// session (the desktop portal's transport); elsewhere the platform always has one.
pub fn native_dialog_possible() -> bool {
    if cfg!(any(target_os = "windows", target_os = "macos")) {
        return true;
    }
    std::env::var_os("DBUS_SESSION_BUS_ADDRESS").is_some_and(|v| !v.is_empty())
}

/// Opens the system's "pick a file" dialog on a thread of its own (it blocks until closed);
/// its answer arrives on the receiver, `None` when nothing was chosen or no dialog could open.
pub fn pick_file_in_thread(
    title: String,
    filter: (&'static str, &'static [&'static str]),
) -> std::io::Result<Receiver<Option<PathBuf>>> {
    let (tx, rx) = channel();
    std::thread::Builder::new()
        .name("boresight-file-dialog".into())
        .spawn(move || {
            let chosen = rfd::FileDialog::new()
                .set_title(title)
                .add_filter(filter.0, filter.1)
                .pick_file();
            let _ = tx.send(chosen);
        })?;
    Ok(rx)
}

impl PathPrompt {
    /// A prompt for `purpose`, filled with `dir` and, when it writes, `<stem>.<ext>`.
    pub fn new(purpose: PathPurpose, dir: &Path, current: Option<&Path>, stem: &str) -> Self {
        let text = match (&purpose, current) {
            (PathPurpose::SaveProject { .. }, Some(p)) => p.display().to_string(),
            (PathPurpose::Export(ExportFormat::Silabs), _) => dir
                .join(format!("{stem}-positioning_config.json"))
                .display()
                .to_string(),
            (PathPurpose::Export(ExportFormat::Report), _) => dir
                .join(format!("{stem}-report.html"))
                .display()
                .to_string(),
            (PathPurpose::Export(f), _) => dir
                .join(format!("{stem}-sensors.{}", f.extension()))
                .display()
                .to_string(),
            (p, _) if p.writes() => dir
                .join(format!("{stem}.{}", p.extension()))
                .display()
                .to_string(),
            _ => format!("{}{}", dir.display(), std::path::MAIN_SEPARATOR),
        };
        Self {
            purpose,
            text,
            error: None,
            replace: false,
            busy: false,
            job: None,
            native: None,
        }
    }

    /// The path typed, if any (`~/` expands to the home directory).
    pub fn path(&self) -> Result<PathBuf, String> {
        let t = self.text.trim();
        if t.is_empty() {
            return Err("Type the path of a file".into());
        }
        if t.ends_with('/') || t.ends_with(std::path::MAIN_SEPARATOR) {
            return Err(format!("{t} is a folder: add a file name"));
        }
        let path = match t.strip_prefix("~/") {
            Some(rest) => match std::env::var_os("HOME") {
                Some(home) => PathBuf::from(home).join(rest),
                None => PathBuf::from(t),
            },
            None => PathBuf::from(t),
        };
        Ok(path)
    }

    /// Opens the system's file dialog on a thread of its own.
    pub fn browse(&mut self) {
        let (tx, rx) = channel();
        let purpose = self.purpose.clone();
        let start = self.path().ok();
        let spawned = std::thread::Builder::new()
            .name("boresight-file-dialog".into())
            .spawn(move || {
                let ext = purpose.extension();
                let mut dialog = rfd::FileDialog::new()
                    .set_title(purpose.title())
                    .add_filter(ext, &[ext]);
                if let Some(p) = &start {
                    if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                        dialog = dialog.set_directory(dir);
                    }
                    if purpose.writes()
                        && let Some(name) = p.file_name()
                    {
                        dialog = dialog.set_file_name(name.to_string_lossy());
                    }
                }
                let chosen = if purpose.writes() {
                    dialog.save_file()
                } else {
                    dialog.pick_file()
                };
                let _ = tx.send(chosen);
            });
        match spawned {
            Ok(_) => {
                self.native = Some((rx, std::time::Instant::now()));
                self.error = None;
            }
            Err(e) => self.error = Some(format!("The system file dialog could not start: {e}")),
        }
    }

    /// True while the system dialog is open.
    pub fn browsing(&self) -> bool {
        self.native.is_some()
    }

    /// Picks up the system dialog's answer: `Some(path)` when a file was chosen.
    pub fn poll_browse(&mut self) -> Option<PathBuf> {
        let (rx, started) = self.native.as_ref()?;
        let answer = rx.try_recv().ok()?;
        let quick = started.elapsed() < std::time::Duration::from_millis(1500);
        self.native = None;
        match answer {
            Some(p) => {
                self.text = p.display().to_string();
                self.error = None;
                // The system dialog asked about replacing an existing file itself.
                self.replace = self.purpose.writes();
                Some(p)
            }
            None if quick => {
                self.error = Some(
                    "The system file dialog could not open (no desktop portal is running): \
                     type the path above."
                        .into(),
                );
                None
            }
            None => {
                self.error = Some("No file was chosen.".into());
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_name_a_file_in_the_directory() {
        let dir = Path::new("/data/site");
        let save = PathPrompt::new(PathPurpose::SaveProject { then: None }, dir, None, "Hall 3");
        assert_eq!(save.text, "/data/site/Hall 3.ron");
        let export = PathPrompt::new(PathPurpose::Export(ExportFormat::Csv), dir, None, "hall");
        assert_eq!(export.text, "/data/site/hall-sensors.csv");
        let report = PathPrompt::new(PathPurpose::Export(ExportFormat::Report), dir, None, "hall");
        assert_eq!(report.text, "/data/site/hall-report.html");
        let open = PathPrompt::new(PathPurpose::OpenProject, dir, None, "hall");
        assert_eq!(open.text, "/data/site/");
        assert!(open.path().is_err(), "a folder is not a file");
        let again = PathPrompt::new(
            PathPurpose::SaveProject { then: None },
            dir,
            Some(Path::new("/x/y.ron")),
            "hall",
        );
        assert_eq!(again.text, "/x/y.ron");
    }

    /// No desktop portal: rfd answers "nothing" at once. The prompt says the dialog could not
    /// open (the path field still works); a "nothing" after a while is the user's cancel.
    #[test]
    fn a_dialog_that_cannot_open_says_so_and_the_typed_path_still_works() {
        let dir = Path::new("/data/site");
        let mut p = PathPrompt::new(PathPurpose::OpenProject, dir, None, "hall");
        let (tx, rx) = channel();
        p.native = Some((rx, std::time::Instant::now()));
        assert!(p.browsing());
        assert_eq!(p.poll_browse(), None, "no answer yet");
        tx.send(None).unwrap();
        assert_eq!(p.poll_browse(), None);
        assert!(!p.browsing());
        let said = p.error.clone().unwrap_or_default();
        assert!(said.contains("could not open"), "{said}");
        assert!(said.contains("type the path"), "{said}");
        p.text = "/data/site/hall.ron".into();
        assert_eq!(p.path(), Ok(PathBuf::from("/data/site/hall.ron")));

        let (tx, rx) = channel();
        let earlier = std::time::Instant::now()
            .checked_sub(std::time::Duration::from_secs(5))
            .unwrap();
        p.native = Some((rx, earlier));
        tx.send(None).unwrap();
        assert_eq!(p.poll_browse(), None);
        assert_eq!(p.error.as_deref(), Some("No file was chosen."));

        let (tx, rx) = channel();
        p.native = Some((rx, std::time::Instant::now()));
        tx.send(Some(PathBuf::from("/x/chosen.ron"))).unwrap();
        assert_eq!(p.poll_browse(), Some(PathBuf::from("/x/chosen.ron")));
        assert_eq!(p.text, "/x/chosen.ron");
        assert_eq!(p.error, None);
    }

    #[test]
    fn stems_have_no_spaces_or_slashes() {
        assert_eq!(file_stem("Hall 3/north"), "Hall-3-north");
        assert_eq!(
            file_stem("Thesis external experiment (simulated)"),
            "Thesis-external-experiment-simulated"
        );
        assert_eq!(file_stem("  "), "untitled");
    }
}
