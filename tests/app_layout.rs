//! The desktop app's layout, legends, labels, zoom and help (issue 14, items 7–11), driven
//! headless with egui_kittest. Sizes are the window's minimum (1024 × 600) unless a test says
//! otherwise.
#![cfg(feature = "gui")]
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use std::path::Path;

use boresight::app::{
    AppCommand, BoresightApp, MIN_WINDOW_SIZE, Modal, Pending, Selection, TableTab, UiCommand,
};
use boresight::session::{Document, Edit};
use boresight::sim::example_project;
use common::TempDir;
use common::gui::harness_sized;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

fn small_example(recovery: &Path) -> Harness<'static, BoresightApp> {
    harness_sized(
        Document::new(example_project().unwrap(), None),
        recovery,
        MIN_WINDOW_SIZE,
    )
}

fn command(h: &mut Harness<'_, BoresightApp>, c: AppCommand) {
    let ctx = h.ctx.clone();
    h.state_mut().apply(&ctx, c);
    h.run();
}

fn window(size: [f32; 2]) -> egui::Rect {
    egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(size[0], size[1]))
}

/// Moves sensor `i`'s rough position by `dx` metres in x (an undoable edit, as a drag makes).
fn move_rough(h: &mut Harness<'_, BoresightApp>, i: usize, dx: f64, yaw_deg: f64) {
    let mut s = h.state().document().project().sensors[i].clone();
    s.rough_pose.position_m.x += dx;
    s.rough_pose.yaw_rad += yaw_deg.to_radians();
    command(
        h,
        AppCommand::Edit {
            edit: Edit::SetSensor {
                index: i,
                sensor: Box::new(s),
            },
            label: "move".into(),
            merge: None,
        },
    );
}

// ---- item 7: iterations and the cost plot ------------------------------------------------

/// After a rough-pose edit that makes the solve take a second pass (points behind the rough
/// pose rejoin), the solver panel's count and the cost plot say the same thing: the total, and
/// the final pass the plot shows.
#[test]
fn iterations_agree_with_the_cost_plot_after_an_edit() {
    let dir = TempDir::new("layout-iterations");
    let mut h = harness_sized(
        Document::new(example_project().unwrap(), None),
        &dir.path("recovery"),
        [1366.0, 768.0],
    );
    // Turn S1 until some points fall behind its rough pose but the solve still converges.
    let mut found = None;
    for yaw_deg in [
        20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, -20.0, -30.0, -40.0, -50.0, -60.0,
    ] {
        move_rough(&mut h, 0, 0.0, yaw_deg);
        h.state_mut().document_mut().finish();
        h.run();
        let r = h.state().document().report(0).unwrap().clone();
        if r.iterations != r.cost_history.len() - 1 {
            found = Some(r);
            break;
        }
        command(&mut h, AppCommand::Undo);
        h.state_mut().document_mut().finish();
        h.run();
    }
    let r = found.expect("an edit that makes the solve take two passes");
    let plotted = h.state().plots().residuals.cost_log10.len() - 1;
    assert_eq!(
        plotted,
        r.cost_history.len() - 1,
        "the plot shows the final pass"
    );
    assert!(plotted < r.iterations);
    // The panel says both numbers, the plot's header says which steps it shows.
    h.get_by_label(&format!("{} ({plotted} in the final pass)", r.iterations));
    h.get_by_label(&format!("final pass: {plotted} of {} steps", r.iterations));
}

// ---- item 8: legends ---------------------------------------------------------------------

/// The legends sit outside the plots: no legend entry overlaps the plot area, so none covers
/// a sensor or point; rough and solved poses have entries of their own.
#[test]
fn legends_do_not_cover_data() {
    let dir = TempDir::new("layout-legends");
    let mut h = small_example(&dir.path("recovery"));
    for elevation in [false, true] {
        h.state_mut().set_site_elevation(elevation);
        h.run();
        let frame = h.state().site_view_frame().unwrap();
        for name in ["rough pose", "solved pose", "calibration points"] {
            let entry = h.get_by_label(name).rect();
            assert!(
                !entry.intersects(frame),
                "legend entry {name} {entry:?} overlaps the site plot {frame:?}"
            );
        }
        let ids: Vec<String> = h
            .state()
            .document()
            .project()
            .sensors
            .iter()
            .map(|s| s.id.clone())
            .collect();
        let rough = h.get_by_label("rough pose").rect();
        for id in ids {
            let at = h.state().site_view_position_of_sensor(&id).unwrap();
            assert!(frame.contains(at), "{id} is drawn inside the plot");
            assert!(!rough.contains(at));
        }
    }
    let frame = h.state().image_plane_frame().unwrap();
    for name in ["measured", "predicted (solved)", "predicted (rough)"] {
        let entry = h.get_by_label(name).rect();
        assert!(
            !entry.intersects(frame),
            "legend entry {name} overlaps the image plane"
        );
    }
    // The legends can be hidden (the image plane's "key" is the one right of the site view).
    let site_right = h.state().site_view_frame().unwrap().right();
    h.get_all_by_label("key")
        .find(|n| n.rect().left() > site_right)
        .unwrap()
        .click();
    h.run();
    assert!(h.query_by_label("predicted (rough)").is_none());
    assert!(h.query_by_label("rough pose").is_some());
    h.get_all_by_label("key")
        .find(|n| n.rect().left() < site_right)
        .unwrap()
        .click();
    h.run();
    assert!(h.query_by_label("rough pose").is_none());
}

// ---- item 9: the layout at 1024 × 600 ----------------------------------------------------

/// At the window's minimum size every header, the status bar and the plots are inside the
/// window and inside their own area; the plots keep a usable size.
#[test]
fn the_layout_fits_1024_by_600() {
    assert_eq!(MIN_WINDOW_SIZE, [1024.0, 600.0]);
    let dir = TempDir::new("layout-small");
    let h = small_example(&dir.path("recovery"));
    let win = window(MIN_WINDOW_SIZE);
    let solver_left = h.get_by_label("Solver").rect().left();
    for header in [
        "Image plane of S1",
        "Residual per point (°)",
        "CDF of |residual| (°)",
        "Cost per step (log10)",
        "Fit",
    ] {
        let r = h.get_by_label(header).rect();
        assert!(win.contains_rect(r), "{header} {r:?} is cut off");
        assert!(
            r.right() <= solver_left,
            "{header} runs under the solver panel"
        );
    }
    let status = h.get_by_label_contains("4 sensors: 4 ok").rect();
    assert!(win.contains_rect(status), "status bar {status:?} cut off");
    let message = h.get_by_label_contains("embedded example project").rect();
    assert!(
        win.contains_rect(message),
        "status message {message:?} cut off"
    );
    for (name, frame) in [
        ("site", h.state().site_view_frame().unwrap()),
        ("image plane", h.state().image_plane_frame().unwrap()),
    ] {
        assert!(
            win.contains_rect(frame),
            "{name} plot {frame:?} outside the window"
        );
        assert!(frame.height() >= 100.0, "{name} plot only {frame:?}");
        assert!(frame.right() <= solver_left);
    }
    // The cost plot's header and the tables are not on top of each other.
    let cost = h.get_by_label("Cost per step (log10)").rect();
    let tabs = h.get_by_label("Sensors").rect();
    assert!(
        cost.bottom() + 60.0 < tabs.top(),
        "cost plot squeezed: header {cost:?}, tables from {tabs:?}"
    );
}

/// The solver panel can be made wider and narrower by dragging its edge, within limits.
#[test]
fn the_solver_panel_is_resizable() {
    let dir = TempDir::new("layout-resize");
    let mut h = small_example(&dir.path("recovery"));
    let left = |h: &Harness<'_, BoresightApp>| h.get_by_label("Solver").rect().left();
    let before = left(&h);
    // The panel's edge is its inner margin left of the heading.
    let edge = egui::pos2(before - 8.0, 200.0);
    let drag_to = |h: &mut Harness<'_, BoresightApp>, from: egui::Pos2, dx: f32| {
        h.hover_at(from);
        h.step();
        h.drag_at(from);
        h.step();
        for k in 1..=5 {
            h.hover_at(from + egui::vec2(dx * k as f32 / 5.0, 0.0));
            h.step();
        }
        h.drop_at(from + egui::vec2(dx, 0.0));
        h.run();
    };
    drag_to(&mut h, edge, -120.0);
    let wider = left(&h);
    assert!(
        wider < before - 100.0,
        "dragging the edge left widens the panel: {before} → {wider}"
    );
    drag_to(&mut h, egui::pos2(wider - 8.0, 200.0), 400.0);
    let narrow = left(&h);
    let width = MIN_WINDOW_SIZE[0] - narrow;
    assert!(
        (200.0..300.0).contains(&width),
        "the panel narrows down to its minimum, not to nothing: {width}"
    );
}

// ---- item 10: labels on a big site, one table height ------------------------------------

fn overlapping(labels: &[(String, egui::Rect)]) -> Option<(String, String)> {
    for (k, (a, ra)) in labels.iter().enumerate() {
        for (b, rb) in &labels[k + 1..] {
            if ra.intersects(*rb) {
                return Some((a.clone(), b.clone()));
            }
        }
    }
    None
}

/// On the 200-sensor site the site view draws no label over another; zooming in shows more
/// labels; the selected sensor is always labelled.
#[test]
fn site_labels_do_not_overlap_on_a_big_site() {
    let dir = TempDir::new("layout-labels");
    let mut h = harness_sized(
        Document::new(boresight::sim::large_site(200, 30, 100, 2), None),
        &dir.path("recovery"),
        [1366.0, 768.0],
    );
    h.state_mut().document_mut().finish();
    h.run();
    let n = 200 + h.state().document().project().points.len();
    let labels = h.state().site_view_labels().to_vec();
    assert!(!labels.is_empty());
    assert!(
        labels.len() < n,
        "not every label fits: {} of {n}",
        labels.len()
    );
    assert_eq!(overlapping(&labels), None);
    let selected = match h.state().selection() {
        Selection::Sensor(id) => id.clone(),
        other => panic!("a sensor is selected at start, not {other:?}"),
    };
    assert!(labels.iter().any(|(id, _)| *id == selected));
    // Zoom in (Ctrl + scroll, as a user does) over the middle of the plot.
    let frame = h.state().site_view_frame().unwrap();
    for _ in 0..4 {
        h.hover_at(frame.center());
        h.event(egui::Event::Zoom(1.8));
        h.run();
    }
    let zoomed = h.state().site_view_labels().to_vec();
    assert_eq!(overlapping(&zoomed), None);
    let shown: std::collections::HashSet<&str> = labels.iter().map(|(id, _)| id.as_str()).collect();
    assert!(
        zoomed.iter().any(|(id, _)| !shown.contains(id.as_str())),
        "zooming in shows labels hidden before"
    );
}

/// The bottom panel keeps its height whichever tab it shows.
#[test]
fn the_tables_panel_keeps_one_height_across_tabs() {
    let dir = TempDir::new("layout-tabs");
    for doc in [
        Document::new(example_project().unwrap(), None),
        Document::new(boresight::sim::large_site(40, 30, 20, 2), None),
    ] {
        let mut h = harness_sized(doc, &dir.path("recovery"), MIN_WINDOW_SIZE);
        h.state_mut().document_mut().finish();
        h.run();
        let mut tops = Vec::new();
        for tab in [
            TableTab::Sensors,
            TableTab::Points,
            TableTab::Accuracy,
            TableTab::Sensors,
        ] {
            h.state_mut().set_table_tab(tab);
            h.run();
            h.state_mut().wait_for_accuracy();
            h.run();
            // The panel's height: from its tab row to the status bar under it (the status bar
            // itself may wrap to another line when its text grows; the panel then moves up
            // whole, it does not change size).
            let status_top = h.get_by_label_contains(" ok, ").rect().top();
            tops.push(status_top - h.get_by_label("Points").rect().top());
        }
        assert!(
            tops.iter().all(|t| (t - tops[0]).abs() < 0.5),
            "the tables panel changed height between tabs: {tops:?}"
        );
    }
}

// ---- item 11: help, shortcuts, tooltips, zoom kept ---------------------------------------

/// The File menu shows the shortcut of each item from the command table.
#[test]
fn the_file_menu_shows_the_table_shortcuts() {
    let dir = TempDir::new("layout-menu");
    let mut h = small_example(&dir.path("recovery"));
    h.get_by_label("File").click();
    h.run();
    for c in [
        UiCommand::New,
        UiCommand::Open,
        UiCommand::Save,
        UiCommand::SaveAs,
        UiCommand::Quit,
    ] {
        let key = c.shortcut_label(&h.ctx).unwrap();
        // The menu item reads "label shortcut", both from the table.
        h.get_by_label(&format!("{} {key}", c.label()));
    }
}

/// The app reacts to the shortcuts of the table: Ctrl+Q (only in the table) asks about the
/// unsaved edit before quitting, the Undo shortcut undoes.
#[test]
fn the_table_shortcuts_drive_the_app() {
    let dir = TempDir::new("layout-keys");
    let mut h = small_example(&dir.path("recovery"));
    move_rough(&mut h, 1, 0.5, 0.0);
    assert!(h.state().document().is_dirty());
    let undo = UiCommand::Undo.shortcuts()[0];
    h.key_press_modifiers(undo.modifiers, undo.logical_key);
    h.run();
    assert!(
        !h.state().document().is_dirty(),
        "undone by the table's shortcut"
    );
    move_rough(&mut h, 1, 0.5, 0.0);
    let quit = UiCommand::Quit.shortcuts()[0];
    h.key_press_modifiers(quit.modifiers, quit.logical_key);
    h.run();
    assert_eq!(h.state().modal(), Some(&Modal::Unsaved(Pending::Quit)));
}

/// Help > Keyboard shortcuts lists every shortcut of the table; Help > About names the version
/// and the thesis.
#[test]
fn help_windows_list_the_shortcuts_and_the_version() {
    let dir = TempDir::new("layout-help");
    let mut h = harness_sized(
        Document::new(example_project().unwrap(), None),
        &dir.path("recovery"),
        [1366.0, 768.0],
    );
    h.get_by_label("Help").click();
    h.run();
    h.get_by_label("Keyboard shortcuts").click();
    h.run();
    assert!(h.state().help_windows().shortcuts);
    for c in UiCommand::ALL {
        if !c.shortcuts().is_empty() {
            h.get_by_label(&c.all_shortcuts_label(&h.ctx));
            h.get_by_label(c.description());
        }
    }
    h.get_by_label("Help").click();
    h.run();
    h.get_by_label("About Boresight").click();
    h.run();
    h.get_by_label(&format!("Boresight {}", env!("CARGO_PKG_VERSION")));
    h.get_by_label_contains("University of Vaasa");
}

/// The fit numbers explain themselves on hover.
#[test]
fn fit_numbers_have_tooltips() {
    let dir = TempDir::new("layout-tips");
    let mut h = harness_sized(
        Document::new(example_project().unwrap(), None),
        &dir.path("recovery"),
        [1366.0, 768.0],
    );
    for (label, words) in [
        ("condition number", "singular value"),
        ("residual / sample noise", "measurement noise"),
        ("degrees of freedom", "free parameters"),
        ("RMS residual", "Root mean square"),
    ] {
        h.get_by_label(label).hover();
        // The tooltip comes after egui's delay (each step advances the clock by 1/60 s).
        for _ in 0..60 {
            h.step();
            if h.query_by_label_contains(words).is_some() {
                break;
            }
        }
        assert!(
            h.query_by_label_contains(words).is_some(),
            "hovering {label} explains it"
        );
    }
}

/// A rough-pose edit keeps the site view's zoom; Fit shows the whole site again.
#[test]
fn an_edit_keeps_the_site_zoom() {
    let dir = TempDir::new("layout-zoom");
    let mut h = small_example(&dir.path("recovery"));
    let before = h.state().site_view_bounds().unwrap();
    // Move S2 far outside the site: a re-fit would zoom out to include it.
    move_rough(&mut h, 1, 40.0, 0.0);
    h.state_mut().document_mut().finish();
    h.run();
    let after = h.state().site_view_bounds().unwrap();
    // The x range and the centre stay; y may only follow the plot's shape (equal axes: the
    // legend grows a row when the Accuracy tab's fixes arrive).
    assert_eq!(
        (before.0[0], before.1[0]),
        (after.0[0], after.1[0]),
        "the edit changed the zoom"
    );
    let centre_y = |b: ([f64; 2], [f64; 2])| (b.0[1] + b.1[1]) / 2.0;
    assert!((centre_y(before) - centre_y(after)).abs() < 1e-9);
    h.get_by_label("Fit").click();
    h.run();
    let fitted = h.state().site_view_bounds().unwrap();
    let x = h.state().document().project().sensors[1]
        .rough_pose
        .position_m
        .x;
    assert!(
        fitted.1[0] > x,
        "Fit shows the moved sensor: {fitted:?}, x = {x}"
    );
}
