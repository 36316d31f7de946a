//! Everything a view can ask for. Views push commands; [`super::BoresightApp::apply`] carries
//! them out in one place, after the frame's drawing.

use std::path::PathBuf;

use crate::session::{Edit, MergeKey};

use super::{CaptureCommand, ExportFormat, ImportKind, Selection};

/// A user action.
#[derive(Debug, Clone, PartialEq)]
pub enum AppCommand {
    /// Change the project (undoable). `merge` joins the edits of one drag into one step.
    Edit {
        /// The change.
        edit: Edit,
        /// What Undo will say ("edit S1 yaw").
        label: String,
        /// The gesture this edit belongs to.
        merge: Option<MergeKey>,
    },
    /// Undo the last edit.
    Undo,
    /// Redo the last undone edit.
    Redo,
    /// Select a sensor or point (or nothing).
    Select(Selection),
    /// Start an empty project (asks first if there are unsaved changes).
    New,
    /// Open the embedded example project (asks first if there are unsaved changes).
    OpenExample,
    /// Ask for a project file to open.
    OpenDialog,
    /// Empty the recent files list: the projects' (File > Open recent), or (`data`) the
    /// import window's.
    ClearRecent {
        /// The import window's list.
        data: bool,
    },
    /// Open a project file (asks first if there are unsaved changes).
    Open(PathBuf),
    /// Save to the project's file, or ask for one.
    Save,
    /// Ask for a file to save to.
    SaveAsDialog,
    /// Save to this file.
    SaveAs(PathBuf),
    /// Show the import window for this kind of CSV file.
    ImportDialog(ImportKind),
    /// Read a CSV file and show what importing it would do (nothing changes yet).
    PreviewImport {
        /// What the file holds.
        kind: ImportKind,
        /// The file.
        path: PathBuf,
    },
    /// Carry out the previewed import (one undoable step).
    ConfirmImport,
    /// Read the import window's file again (its options or path changed).
    RereadImport,
    /// Close the import window.
    CancelImport,
    /// The import window's Browse: the system file dialog (on a thread), for the CSV file or
    /// (`visits`) the visits file.
    ImportBrowse {
        /// For the visits file.
        visits: bool,
    },
    /// Ask for a file to export the sensor configuration to.
    ExportDialog(ExportFormat),
    /// Write the sensor configuration.
    Export {
        /// The file.
        path: PathBuf,
        /// CSV or JSON.
        format: ExportFormat,
    },
    /// Ask for a saved pose file (solved-pose CSV) to compare in the Accuracy tab.
    ComparePoseFileDialog,
    /// Compare the poses of this solved-pose CSV in the Accuracy tab.
    ComparePoseFile(PathBuf),
    /// Stop comparing the k-th pose file.
    RemovePoseFile(usize),
    /// Solve every sensor again from its rough pose.
    ResolveAll,
    /// Make the sensor's solved pose its rough pose.
    UseSolvedAsRough(usize),
    /// Put the sensor's rough pose back to what it was when the project was opened.
    ResetRough(usize),
    /// Make the sensor's rough pose the automatically initialised and refined pose (found
    /// from the measurements alone, whatever the rough pose); if the initialisation fails,
    /// nothing changes and the status bar says why.
    InitialiseAutomatically(usize),
    /// [`AppCommand::InitialiseAutomatically`] for the selected sensor (the menu's entry).
    InitialiseSelected,
    /// [`AppCommand::InitialiseAutomatically`] for every sensor, as one undo step (the
    /// sensors whose initialisation fails keep their rough pose, and are named).
    InitialiseAll,
    /// Add a sensor (at the site's centre, looking along +x).
    AddSensor,
    /// Copy a sensor (new id, samples not copied).
    DuplicateSensor(usize),
    /// Delete a sensor and its samples.
    DeleteSensor(usize),
    /// Add a point.
    AddPoint,
    /// Delete a point and its samples.
    DeletePoint(usize),
    /// Restore the project from the recovery file.
    RestoreRecovery,
    /// Delete the recovery file.
    DiscardRecovery,
    /// The unsaved-changes question: save, then go on.
    ConfirmSave,
    /// The unsaved-changes question: go on without saving.
    ConfirmDiscard,
    /// The unsaved-changes question: do nothing.
    ConfirmCancel,
    /// Close the window (asks first if there are unsaved changes).
    Quit,
    /// Close the message window.
    DismissMessage,
    /// The path prompt's confirm button: open, save, export or compare the typed path.
    PromptConfirm,
    /// The path prompt's "Browse…": the system file dialog, where one can open.
    PromptBrowse,
    /// The path prompt's Cancel: stop the save or export it started, or close it.
    PromptCancel,
    /// Stop a file job (open, save, import, export): what it read or wrote stays as it was.
    CancelFileJob(u64),
    /// Live capture: connect, record at a point, stop.
    Capture(CaptureCommand),
    /// Say something in the status bar (a refused entry, a hint).
    Notify(String),
}

impl AppCommand {
    /// True for commands that name a sensor or point by its index in the project as drawn.
    pub fn uses_indices(&self) -> bool {
        matches!(
            self,
            Self::Edit { .. }
                | Self::UseSolvedAsRough(_)
                | Self::ResetRough(_)
                | Self::InitialiseAutomatically(_)
                | Self::DuplicateSensor(_)
                | Self::DeleteSensor(_)
                | Self::DeletePoint(_)
        )
    }
}
