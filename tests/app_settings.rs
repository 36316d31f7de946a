//! What the app remembers (issue 13, "small things users expect"): recent files (File > Open
//! recent, the import window's Recent) and its settings, kept in eframe's storage between
//! sessions; and the shortcut texts per platform (⌘ on macOS).
//!
//! The storage here is an in-memory [`eframe::Storage`], so nothing is read from or written to
//! the user's settings; files are temporary, and no native dialog is ever opened.
#![cfg(feature = "gui")]
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::collections::HashMap;
use std::path::PathBuf;

use boresight::app::{
    AppCommand, AppSettings, ImportKind, Modal, Pending, SensorSort, SiteProjection, TableTab,
    UiCommand,
};
use boresight::sim::example_project;
use common::TempDir;
use common::gui::{click, command, files, harness};
use egui::os::OperatingSystem;
use egui_kittest::kittest::{NodeT, Queryable};

/// eframe's storage, in memory.
#[derive(Default)]
struct MemoryStorage(HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }

    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_owned(), value);
    }

    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }

    fn flush(&mut self) {}
}

fn recent(h: &egui_kittest::Harness<'_, boresight::app::BoresightApp>) -> Vec<PathBuf> {
    h.state().recent_files().paths().to_vec()
}

/// Opening and saving put the file first in File > Open recent (a failed open does not);
/// clicking one there opens it, asking about unsaved changes first as File > Open does.
#[test]
fn opened_and_saved_projects_are_recent_and_open_from_the_menu() {
    let dir = TempDir::new("settings-recent");
    let mut h = harness(example_project().unwrap(), &dir.path("recovery"));
    assert!(recent(&h).is_empty());
    let a = dir.path("site-a.ron");
    command(&mut h, AppCommand::SaveAs(a.clone()));
    assert_eq!(recent(&h), std::slice::from_ref(&a));
    // Another project, saved under another name: it comes first.
    command(&mut h, AppCommand::New);
    assert!(h.state().document().project().sensors.is_empty());
    let b = dir.path("site-b.ron");
    command(&mut h, AppCommand::SaveAs(b.clone()));
    assert_eq!(recent(&h), [b.clone(), a.clone()]);
    // A file that does not open is not added.
    let bad = dir.file("bad.ron", "(format_version: 1, sensors: [nope])");
    command(&mut h, AppCommand::Open(bad));
    assert!(matches!(h.state().modal(), Some(Modal::Message { .. })));
    click(&mut h, "OK");
    assert_eq!(recent(&h), [b.clone(), a.clone()]);
    // Unsaved changes, then File > Open recent > site-a.ron: asked first.
    command(&mut h, AppCommand::AddSensor);
    assert!(h.state().document().is_dirty());
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Open recent").click();
    h.run();
    h.get_by_label("Clear recent");
    h.get_by_label("site-b.ron");
    h.get_by_label("site-a.ron").click();
    h.run();
    assert_eq!(
        h.state().modal(),
        Some(&Modal::Unsaved(Pending::Open(a.clone())))
    );
    click(&mut h, "Discard changes");
    files(&mut h);
    assert_eq!(h.state().document().path(), Some(a.as_path()));
    assert_eq!(
        h.state().document().project().sensors.len(),
        4,
        "the example"
    );
    assert_eq!(recent(&h), [a.clone(), b.clone()]);
    // File > Open recent > Clear recent.
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Open recent").click();
    h.run();
    h.get_by_label("Clear recent").click();
    h.run();
    assert!(recent(&h).is_empty());
}

/// A recent file that is gone is shown greyed (found on the file worker at start).
#[test]
fn a_recent_file_that_is_gone_is_greyed() {
    let dir = TempDir::new("settings-gone");
    let kept = dir.file("kept.ron", "");
    let gone = dir.path("gone.ron");
    let mut storage = MemoryStorage::default();
    AppSettings {
        recent_projects: vec![gone.clone(), kept.clone()],
        ..AppSettings::default()
    }
    .store(&mut storage);
    let mut h = harness(example_project().unwrap(), &dir.path("recovery"));
    h.state_mut().restore_settings(Some(&storage));
    files(&mut h);
    assert!(h.state().recent_files().is_missing(&gone));
    assert!(!h.state().recent_files().is_missing(&kept));
    h.get_by_label("File").click();
    h.run();
    h.get_by_label("Open recent").click();
    h.run();
    assert!(h.get_by_label("gone.ron").accesskit_node().is_disabled());
    assert!(!h.get_by_label("kept.ron").accesskit_node().is_disabled());
}

/// An imported data file is offered again by the import window's Recent button.
#[test]
fn imported_data_files_are_recent_in_the_import_window() {
    let dir = TempDir::new("settings-data");
    let points = dir.file("points.csv", "point,x,y,z,role\nQ1,5.0,2.5,0.91,test\n");
    let mut h = harness(example_project().unwrap(), &dir.path("recovery"));
    command(
        &mut h,
        AppCommand::PreviewImport {
            kind: ImportKind::Points,
            path: points.clone(),
        },
    );
    // Only a preview: nothing imported, nothing recent.
    assert!(h.state().recent_data_files().paths().is_empty());
    click(&mut h, "Import");
    files(&mut h);
    assert_eq!(
        h.state().recent_data_files().paths(),
        std::slice::from_ref(&points)
    );
    assert!(recent(&h).is_empty(), "a data file is not a project");
    command(&mut h, AppCommand::ImportDialog(ImportKind::Points));
    h.get_by_label("Recent").click();
    h.run();
    h.get_by_label("points.csv").click();
    h.run();
    files(&mut h);
    let dialog = h.state().import_dialog().unwrap();
    assert_eq!(dialog.path_text, points.display().to_string());
    assert!(dialog.preview.is_some(), "chosen, it is read");
}

/// The settings round-trip through eframe's storage; a corrupt stored value gives the
/// defaults, and no stored value leaves them.
#[test]
fn settings_round_trip_through_the_storage() {
    let dir = TempDir::new("settings-store");
    let site = dir.path("site.ron");
    let mut h = harness(example_project().unwrap(), &dir.path("recovery"));
    command(&mut h, AppCommand::SaveAs(site.clone()));
    let defaults = AppSettings::default();
    assert_eq!(h.state().settings().table_tab(), TableTab::Sensors);
    h.state_mut().set_table_tab(TableTab::Points);
    h.state_mut().set_site_elevation(true);
    h.run();
    // The image plane's ×10 and its test points, as the user clicks them.
    click(&mut h, "10");
    h.get_by_role_and_label(egui::accesskit::Role::CheckBox, "test points")
        .click();
    h.run();
    let mut storage = MemoryStorage::default();
    eframe::App::save(h.state_mut(), &mut storage);
    let stored = h.state().settings();
    assert_eq!(stored.residual_scale, 10.0);
    assert!(!stored.show_test_points);
    assert_eq!(stored.recent_projects, std::slice::from_ref(&site));
    assert!(storage.0.contains_key(AppSettings::KEY));

    // The next session.
    let mut h2 = harness(example_project().unwrap(), &dir.path("recovery"));
    assert_eq!(h2.state().settings(), defaults);
    h2.state_mut().restore_settings(Some(&storage));
    files(&mut h2);
    let restored = h2.state().settings();
    assert_eq!(restored, stored);
    assert_eq!(restored.table_tab(), TableTab::Points);
    assert_eq!(restored.projection(), SiteProjection::Elevation);
    assert_eq!(restored.sort(), SensorSort::Project);
    assert_eq!(
        h2.state().recent_files().paths(),
        std::slice::from_ref(&site)
    );
    // Drawn as restored: the Points tab's table shows.
    h2.run();
    h2.get_by_label("Add point");

    // Corrupt, and of the wrong shape: the defaults, no panic.
    for bad in ["{{{ not ron", "(tab: 3, residual_scale: \"big\")", ""] {
        let mut corrupt = MemoryStorage::default();
        corrupt.0.insert(AppSettings::KEY.into(), bad.into());
        let mut h3 = harness(example_project().unwrap(), &dir.path("recovery"));
        h3.state_mut().restore_settings(Some(&corrupt));
        files(&mut h3);
        assert_eq!(h3.state().settings(), defaults, "{bad:?}");
    }
    // Nothing stored (first start): the defaults.
    let mut h4 = harness(example_project().unwrap(), &dir.path("recovery"));
    h4.state_mut().restore_settings(None);
    files(&mut h4);
    assert_eq!(h4.state().settings(), defaults);
}

/// The File menu shows the shortcuts as the platform writes them: "Ctrl+S" on Linux; on macOS
/// "⌘S" once the fonts have the symbols (macOS's system fonts do, reached through eframe's
/// system-font fallback), "Cmd+S" with fonts that lack them (egui's own, which the tests use).
#[test]
fn shortcuts_read_ctrl_on_linux_and_command_symbol_on_mac() {
    let dir = TempDir::new("settings-mac");
    let mut h = harness(example_project().unwrap(), &dir.path("recovery"));
    let menu_shows = |h: &mut egui_kittest::Harness<'_, boresight::app::BoresightApp>,
                      save: &str,
                      save_as: &str| {
        h.get_by_label("File").click();
        h.run();
        h.get_by_label(&format!("Save {save}"));
        h.get_by_label(&format!("Save as… {save_as}"));
        h.key_press(egui::Key::Escape);
        h.run();
    };
    h.ctx.set_os(OperatingSystem::Nix);
    h.run();
    menu_shows(&mut h, "Ctrl+S", "Ctrl+Shift+S");
    h.ctx.set_os(OperatingSystem::Mac);
    h.run();
    // egui's fonts have no ⌘ ⇧ ⌥ ⌃: words, as egui's own format_shortcut gives then.
    assert!(!boresight::app::shortcuts::symbols_shown(&h.ctx));
    menu_shows(&mut h, "Cmd+S", "Shift+Cmd+S");
    // A font with the symbols (DejaVu Sans, where installed, standing in for macOS's).
    let dejavu = std::path::Path::new("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf");
    let Ok(bytes) = std::fs::read(dejavu) else {
        eprintln!(
            "{} not installed: the symbol texts are checked by the unit test only",
            dejavu.display()
        );
        return;
    };
    h.ctx.add_font(egui::epaint::text::FontInsert::new(
        "symbols",
        egui::FontData::from_owned(bytes),
        vec![egui::epaint::text::InsertFontFamily {
            family: egui::FontFamily::Proportional,
            priority: egui::epaint::text::FontPriority::Lowest,
        }],
    ));
    h.run();
    assert!(boresight::app::shortcuts::symbols_shown(&h.ctx));
    menu_shows(&mut h, "⌘S", "⇧⌘S");
    assert_eq!(UiCommand::Redo.all_shortcuts_label(&h.ctx), "⇧⌘Z or ⌘Y");
}
