//! The one table of menu commands and their keyboard shortcuts (as rerun's `UICommand`).
//!
//! Every entry is a [`UiCommand`]: a label, a one-line description, its shortcuts (the first is
//! the one shown) and the [`AppCommand`] it stands for. The File and Edit menus take their
//! labels and shortcut texts from here, [`crate::app::BoresightApp::logic_pass`] consumes the
//! key presses from here ([`bindings`]), and Help > Keyboard shortcuts lists this table, so
//! the three can never disagree.
//!
//! Shortcuts use [`Modifiers::COMMAND`]: Ctrl on Linux and Windows, Cmd on macOS; the texts
//! say so ([`shortcut_text`]): "Ctrl+S" on Linux and Windows, "⌘S" on macOS (the symbols macOS
//! menus use; "Cmd+S" if the font lacks them, as egui decides: [`symbols_shown`]).

use egui::os::OperatingSystem;
use egui::{Key, KeyboardShortcut, ModifierNames, Modifiers};

use super::{AppCommand, CaptureCommand};

/// A command of the menus, with its label and shortcuts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum UiCommand {
    /// Start an empty project.
    New,
    /// Open a project file.
    Open,
    /// Open the embedded example.
    OpenExample,
    /// Save to the project's file.
    Save,
    /// Save to another file.
    SaveAs,
    /// Close the window.
    Quit,
    /// Undo the last edit.
    Undo,
    /// Redo the last undone edit.
    Redo,
    /// Re-solve every sensor.
    ResolveAll,
    /// Initialise the selected sensor's pose automatically (it becomes the rough pose).
    InitialiseSelected,
    /// Initialise every sensor's pose automatically.
    InitialiseAll,
    /// Show the live capture window.
    LiveCapture,
    /// Record at the selected point, or stop recording.
    RecordToggle,
    /// Stop, and record at the next point.
    RecordNext,
}

const CMD: Modifiers = Modifiers::COMMAND;
const CMD_SHIFT: Modifiers = Modifiers {
    alt: false,
    ctrl: false,
    shift: true,
    mac_cmd: false,
    command: true,
};

impl UiCommand {
    /// Every command, in menu order.
    pub const ALL: [UiCommand; 14] = [
        UiCommand::New,
        UiCommand::Open,
        UiCommand::OpenExample,
        UiCommand::Save,
        UiCommand::SaveAs,
        UiCommand::Quit,
        UiCommand::Undo,
        UiCommand::Redo,
        UiCommand::ResolveAll,
        UiCommand::InitialiseSelected,
        UiCommand::InitialiseAll,
        UiCommand::LiveCapture,
        UiCommand::RecordToggle,
        UiCommand::RecordNext,
    ];

    /// The menu label.
    pub fn label(self) -> &'static str {
        match self {
            UiCommand::New => "New",
            UiCommand::Open => "Open…",
            UiCommand::OpenExample => "Open example",
            UiCommand::Save => "Save",
            UiCommand::SaveAs => "Save as…",
            UiCommand::Quit => "Quit",
            UiCommand::Undo => "Undo",
            UiCommand::Redo => "Redo",
            UiCommand::ResolveAll => "Re-solve all",
            UiCommand::InitialiseSelected => "Initialise selected sensor automatically",
            UiCommand::InitialiseAll => "Initialise all automatically",
            UiCommand::LiveCapture => "Live capture…",
            UiCommand::RecordToggle => "Record at point / Stop",
            UiCommand::RecordNext => "Record at next point",
        }
    }

    /// What it does, in one line (the shortcuts window).
    pub fn description(self) -> &'static str {
        match self {
            UiCommand::New => "Start an empty project (asks first about unsaved changes)",
            UiCommand::Open => "Open a project file (.ron)",
            UiCommand::OpenExample => "Open the embedded example site",
            UiCommand::Save => "Save the project to its file (or ask for one)",
            UiCommand::SaveAs => "Save the project to another file",
            UiCommand::Quit => "Close Boresight (asks first about unsaved changes)",
            UiCommand::Undo => "Undo the last edit",
            UiCommand::Redo => "Redo the last undone edit",
            UiCommand::ResolveAll => "Solve every sensor again from its rough pose",
            UiCommand::InitialiseSelected => {
                "Find the selected sensor's pose from its measurements alone and make it the rough pose"
            }
            UiCommand::InitialiseAll => {
                "Find every sensor's pose from its measurements alone and make it the rough pose"
            }
            UiCommand::LiveCapture => {
                "Connect to Silicon Labs locators (MQTT) or a u-blox anchor (serial) and record at points"
            }
            UiCommand::RecordToggle => {
                "Record the tag's samples at the selected point, or stop the recording"
            }
            UiCommand::RecordNext => "Stop, and record at the next point of the Points table",
        }
    }

    /// Its shortcuts; the first is the one the menus show.
    pub fn shortcuts(self) -> &'static [KeyboardShortcut] {
        const NEW: [KeyboardShortcut; 1] = [KeyboardShortcut::new(CMD, Key::N)];
        const OPEN: [KeyboardShortcut; 1] = [KeyboardShortcut::new(CMD, Key::O)];
        const SAVE: [KeyboardShortcut; 1] = [KeyboardShortcut::new(CMD, Key::S)];
        const SAVE_AS: [KeyboardShortcut; 1] = [KeyboardShortcut::new(CMD_SHIFT, Key::S)];
        const QUIT: [KeyboardShortcut; 1] = [KeyboardShortcut::new(CMD, Key::Q)];
        const RECORD: [KeyboardShortcut; 1] = [KeyboardShortcut::new(CMD, Key::R)];
        const NEXT: [KeyboardShortcut; 1] = [KeyboardShortcut::new(CMD_SHIFT, Key::R)];
        const UNDO: [KeyboardShortcut; 1] = [KeyboardShortcut::new(CMD, Key::Z)];
        const REDO: [KeyboardShortcut; 2] = [
            KeyboardShortcut::new(CMD_SHIFT, Key::Z),
            KeyboardShortcut::new(CMD, Key::Y),
        ];
        match self {
            UiCommand::New => &NEW,
            UiCommand::Open => &OPEN,
            UiCommand::Save => &SAVE,
            UiCommand::SaveAs => &SAVE_AS,
            UiCommand::Quit => &QUIT,
            UiCommand::Undo => &UNDO,
            UiCommand::Redo => &REDO,
            UiCommand::RecordToggle => &RECORD,
            UiCommand::RecordNext => &NEXT,
            UiCommand::LiveCapture
            | UiCommand::OpenExample
            | UiCommand::ResolveAll
            | UiCommand::InitialiseSelected
            | UiCommand::InitialiseAll => &[],
        }
    }

    /// The command the app carries out.
    pub fn app_command(self) -> AppCommand {
        match self {
            UiCommand::New => AppCommand::New,
            UiCommand::Open => AppCommand::OpenDialog,
            UiCommand::OpenExample => AppCommand::OpenExample,
            UiCommand::Save => AppCommand::Save,
            UiCommand::SaveAs => AppCommand::SaveAsDialog,
            UiCommand::Quit => AppCommand::Quit,
            UiCommand::Undo => AppCommand::Undo,
            UiCommand::Redo => AppCommand::Redo,
            UiCommand::ResolveAll => AppCommand::ResolveAll,
            UiCommand::InitialiseSelected => AppCommand::InitialiseSelected,
            UiCommand::InitialiseAll => AppCommand::InitialiseAll,
            UiCommand::LiveCapture => AppCommand::Capture(CaptureCommand::ShowWindow(true)),
            UiCommand::RecordToggle => AppCommand::Capture(CaptureCommand::Toggle),
            UiCommand::RecordNext => AppCommand::Capture(CaptureCommand::RecordNext),
        }
    }

    /// The shown shortcut as text for `os` ("Ctrl+S"; on macOS "⌘S", or "Cmd+S" without
    /// `symbols`), if it has one.
    pub fn shortcut_text(self, os: OperatingSystem, symbols: bool) -> Option<String> {
        self.shortcuts()
            .first()
            .map(|s| shortcut_text(s, os, symbols))
    }

    /// All its shortcuts as text for `os`, joined by " or ".
    pub fn all_shortcuts_text(self, os: OperatingSystem, symbols: bool) -> String {
        self.shortcuts()
            .iter()
            .map(|s| shortcut_text(s, os, symbols))
            .collect::<Vec<_>>()
            .join(" or ")
    }

    /// [`UiCommand::shortcut_text`] for the platform `ctx` runs on and its fonts.
    pub fn shortcut_label(self, ctx: &egui::Context) -> Option<String> {
        self.shortcut_text(ctx.os(), symbols_shown(ctx))
    }

    /// [`UiCommand::all_shortcuts_text`] for the platform `ctx` runs on and its fonts.
    pub fn all_shortcuts_label(self, ctx: &egui::Context) -> String {
        self.all_shortcuts_text(ctx.os(), symbols_shown(ctx))
    }
}

/// A shortcut as text: "Ctrl+Shift+Z" on Linux and Windows; on macOS "⇧⌘Z" with `symbols`,
/// else "Shift+Cmd+Z".
pub fn shortcut_text(shortcut: &KeyboardShortcut, os: OperatingSystem, symbols: bool) -> String {
    let mac = os == OperatingSystem::Mac;
    let names = if mac && symbols {
        &ModifierNames::SYMBOLS
    } else {
        &ModifierNames::NAMES
    };
    shortcut.format(names, mac)
}

/// True when `ctx` shows modifier symbols (⌘ ⇧ ⌥ ⌃): on macOS with a font that has them
/// (egui's own rule for [`egui::Context::format_shortcut`]).
pub fn symbols_shown(ctx: &egui::Context) -> bool {
    ctx.os() == OperatingSystem::Mac
        && ctx.format_modifiers(Modifiers::COMMAND) == ModifierNames::SYMBOLS.mac_cmd
}

/// Every (shortcut, command) pair, the ones with more modifiers first: egui matches Ctrl+Z
/// also when Shift is held, so Ctrl+Shift+Z must be tried before it.
pub fn bindings() -> Vec<(KeyboardShortcut, UiCommand)> {
    let mut out: Vec<(KeyboardShortcut, UiCommand)> = UiCommand::ALL
        .iter()
        .flat_map(|c| c.shortcuts().iter().map(move |s| (*s, *c)))
        .collect();
    let weight = |m: &Modifiers| usize::from(m.shift) + usize::from(m.alt);
    out.sort_by_key(|(s, _)| std::cmp::Reverse(weight(&s.modifiers)));
    out
}

/// The commands whose shortcut was pressed this frame (each press consumed, so no widget sees
/// it too).
pub fn pressed(ctx: &egui::Context) -> Vec<AppCommand> {
    let mut out = Vec::new();
    for (shortcut, command) in bindings() {
        if ctx.input_mut(|i| i.consume_shortcut(&shortcut)) {
            out.push(command.app_command());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ctrl_on_linux_and_windows_command_symbol_on_mac() {
        let text = |c: UiCommand, os, symbols| c.shortcut_text(os, symbols);
        for symbols in [true, false] {
            assert_eq!(
                text(UiCommand::Save, OperatingSystem::Nix, symbols).as_deref(),
                Some("Ctrl+S")
            );
            assert_eq!(
                text(UiCommand::Save, OperatingSystem::Windows, symbols).as_deref(),
                Some("Ctrl+S")
            );
        }
        assert_eq!(
            text(UiCommand::Save, OperatingSystem::Mac, true).as_deref(),
            Some("⌘S")
        );
        assert_eq!(
            text(UiCommand::Redo, OperatingSystem::Mac, true).as_deref(),
            Some("⇧⌘Z")
        );
        // A font without the symbols: words.
        assert_eq!(
            text(UiCommand::Save, OperatingSystem::Mac, false).as_deref(),
            Some("Cmd+S")
        );
        assert_eq!(
            text(UiCommand::Redo, OperatingSystem::Mac, false).as_deref(),
            Some("Shift+Cmd+Z")
        );
        assert_eq!(
            UiCommand::Redo.all_shortcuts_text(OperatingSystem::Nix, true),
            "Ctrl+Shift+Z or Ctrl+Y"
        );
        assert_eq!(
            UiCommand::Redo.all_shortcuts_text(OperatingSystem::Mac, true),
            "⇧⌘Z or ⌘Y"
        );
        assert_eq!(
            text(UiCommand::OpenExample, OperatingSystem::Nix, true),
            None
        );
    }

    #[test]
    fn no_shortcut_is_bound_twice_and_shift_goes_first() {
        let b = bindings();
        for (k, (s, _)) in b.iter().enumerate() {
            assert!(b[k + 1..].iter().all(|(t, _)| t != s), "{s:?} bound twice");
        }
        let first_plain_z = b
            .iter()
            .position(|(s, _)| s.logical_key == Key::Z && !s.modifiers.shift);
        let shift_z = b
            .iter()
            .position(|(s, _)| s.logical_key == Key::Z && s.modifiers.shift);
        assert!(shift_z < first_plain_z);
    }
}
