//! The editing model behind the app (UI-free): edits, undo/redo, unsaved state, live solve.
//! Poses follow CONVENTIONS.md (yaw about +z, radians inside).
#![allow(clippy::unwrap_used)] // test helpers fail loudly

mod common;

use boresight::model::Project;
use boresight::session::{Document, Edit, MergeKey};
use boresight::sim::example_project;
use boresight::solve::{SiteCalibration, Status};

fn example() -> Document {
    Document::new(example_project().unwrap(), None)
}

fn yaw_edit(doc: &Document, sensor: usize, yaw_rad: f64) -> Edit {
    let mut s = doc.project().sensors[sensor].clone();
    s.rough_pose.yaw_rad = yaw_rad;
    Edit::SetSensor {
        index: sensor,
        sensor: Box::new(s),
    }
}

#[test]
fn the_example_opens_solved_and_clean() {
    let doc = example();
    assert!(!doc.is_dirty());
    assert!(doc.live().is_current());
    for i in 0..doc.project().sensors.len() {
        assert_eq!(doc.report(i).unwrap().status(), Status::Ok, "sensor {i}");
        assert!(doc.project().sensors[i].solved.is_some());
    }
}

#[test]
fn live_reports_equal_a_fresh_batch_solve_after_edits() {
    let mut doc = example();
    let yaw = doc.project().sensors[2].rough_pose.yaw_rad + 0.15;
    doc.apply(yaw_edit(&doc, 2, yaw), "yaw", None).unwrap();
    let mut p = doc.project().points[4].clone();
    p.point_in_world.y += 0.3;
    doc.apply(Edit::SetPoint { index: 4, point: p }, "move point", None)
        .unwrap();
    doc.apply(Edit::RemovePoint { index: 0 }, "delete point", None)
        .unwrap();
    let batch = SiteCalibration::run(doc.project());
    for (i, cal) in batch.sensors.iter().enumerate() {
        let live = doc.report(i).unwrap();
        assert_eq!(live.pose, cal.report.pose, "sensor {i}");
        assert_eq!(live.residuals, cal.report.residuals, "sensor {i}");
    }
}

#[test]
fn a_drag_is_one_undo_step_and_undo_restores_the_saved_state() {
    let mut doc = example();
    let before: Project = doc.project().clone();
    let key = MergeKey("S1 yaw".into());
    let yaw0 = doc.project().sensors[0].rough_pose.yaw_rad;
    for k in 1..=10 {
        let e = yaw_edit(&doc, 0, yaw0 + 0.01 * f64::from(k));
        doc.apply(e, "edit S1 yaw", Some(key.clone())).unwrap();
    }
    doc.end_gesture();
    assert!(doc.is_dirty());
    let rms_dragged = doc.report(0).unwrap().rms_rad();
    // A new gesture on the same field is a new step.
    let e = yaw_edit(&doc, 0, yaw0 + 0.5);
    doc.apply(e, "edit S1 yaw", Some(key)).unwrap();
    assert_eq!(doc.undo().unwrap().as_deref(), Some("edit S1 yaw"));
    assert!((doc.project().sensors[0].rough_pose.yaw_rad - (yaw0 + 0.1)).abs() < 1e-12);
    assert_eq!(doc.report(0).unwrap().rms_rad(), rms_dragged);
    doc.undo().unwrap().unwrap();
    assert_eq!(
        doc.project().sensors[0].rough_pose,
        before.sensors[0].rough_pose
    );
    assert!(!doc.is_dirty(), "back at the opened state");
    assert!(doc.undo().unwrap().is_none());
    doc.redo().unwrap().unwrap();
    assert!(doc.is_dirty());
    assert!((doc.project().sensors[0].rough_pose.yaw_rad - (yaw0 + 0.1)).abs() < 1e-12);
}

#[test]
fn delete_and_undo_restore_sensor_samples_exactly() {
    let mut doc = example();
    let before = doc.project().clone();
    doc.apply(Edit::RemoveSensor { index: 1 }, "delete S2", None)
        .unwrap();
    assert_eq!(doc.project().sensors.len(), 3);
    assert!(
        doc.project()
            .samples
            .iter()
            .all(|s| s.sensor != before.sensors[1].id)
    );
    doc.undo().unwrap().unwrap();
    let mut restored = doc.project().clone();
    // `solved` is recomputed; compare inputs.
    for (a, b) in restored.sensors.iter_mut().zip(&before.sensors) {
        a.solved.clone_from(&b.solved);
    }
    assert_eq!(restored, before);
    assert_eq!(doc.report(1).unwrap().status(), Status::Ok);
}

#[test]
fn edits_that_change_nothing_leave_no_undo_step() {
    let mut doc = example();
    let same = doc.project().sensors[0].clone();
    doc.apply(
        Edit::SetSensor {
            index: 0,
            sensor: Box::new(same),
        },
        "nothing",
        None,
    )
    .unwrap();
    doc.apply(Edit::Batch(Vec::new()), "nothing", None).unwrap();
    assert!(!doc.is_dirty());
    assert!(doc.undo_label().is_none());
}

#[test]
fn refused_edits_are_errors_and_leave_no_undo_step() {
    let mut doc = example();
    let mut dup = doc.project().sensors[1].clone();
    dup.id = doc.project().sensors[0].id.clone();
    let err = doc
        .apply(
            Edit::SetSensor {
                index: 1,
                sensor: Box::new(dup),
            },
            "rename",
            None,
        )
        .unwrap_err();
    assert!(err.to_string().contains("already used"), "{err}");
    assert!(!doc.is_dirty());
    assert!(doc.undo_label().is_none());
}

#[test]
fn background_aggregation_gives_the_same_reports_and_drops_stale_results() {
    let mut sync = example();
    let mut settings = sync.project().settings;
    settings.aggregation.aggregator = boresight::aggregate::Aggregator::Median;
    sync.apply(Edit::SetSettings(settings), "median", None)
        .unwrap();
    assert!(sync.live().is_current());

    let mut bg = example();
    bg.live_mut().background_samples = 0; // every aggregation goes to the worker
    bg.apply(Edit::SetSettings(settings), "median", None)
        .unwrap();
    // While the worker runs, an edit that needs this sensor re-aggregated overtakes it.
    let mut s = bg.project().sensors[3].clone();
    s.fov.azimuth_rad = 60f64.to_radians();
    bg.apply(
        Edit::SetSensor {
            index: 3,
            sensor: Box::new(s.clone()),
        },
        "fov",
        None,
    )
    .unwrap();
    sync.apply(
        Edit::SetSensor {
            index: 3,
            sensor: Box::new(s),
        },
        "fov",
        None,
    )
    .unwrap();
    bg.finish();
    assert!(bg.live().is_current());
    for i in 0..4 {
        assert_eq!(
            bg.report(i).unwrap().pose,
            sync.report(i).unwrap().pose,
            "sensor {i}"
        );
        assert_eq!(bg.live().data(i), sync.live().data(i), "sensor {i}");
    }
}

#[test]
fn saving_is_atomic_and_clears_the_unsaved_marker() {
    let dir = common::TempDir::new("session-save");
    let mut doc = example();
    let yaw = doc.project().sensors[0].rough_pose.yaw_rad + 0.1;
    doc.apply(yaw_edit(&doc, 0, yaw), "yaw", None).unwrap();
    let path = dir.path("site.ron");
    doc.save_to(&path).unwrap();
    assert!(!doc.is_dirty());
    let loaded = boresight::io::load_project(&path).unwrap();
    assert!((loaded.sensors[0].rough_pose.yaw_rad - yaw).abs() < 1e-9);
    // A save into a missing directory fails and changes nothing.
    doc.apply(yaw_edit(&doc, 0, yaw + 0.1), "yaw", None)
        .unwrap();
    let bad = dir.path("missing/site.ron");
    assert!(doc.save_to(&bad).is_err());
    assert!(doc.is_dirty());
    assert_eq!(doc.path(), Some(path.as_path()));
}

/// A point moved while the worker aggregates: the accepted result uses the new position.
#[test]
fn a_point_moved_during_background_aggregation_is_not_lost() {
    let mut bg = example();
    bg.live_mut().background_samples = 0;
    let mut settings = bg.project().settings;
    settings.aggregation.aggregator = boresight::aggregate::Aggregator::Median;
    bg.apply(Edit::SetSettings(settings), "median", None)
        .unwrap();
    let mut p = bg.project().points[3].clone();
    p.point_in_world.y += 0.5;
    bg.apply(
        Edit::SetPoint {
            index: 3,
            point: p.clone(),
        },
        "move",
        None,
    )
    .unwrap();
    bg.finish();
    let batch = SiteCalibration::run(bg.project());
    for i in 0..4 {
        let data = bg.live().data(i).unwrap();
        if let Some(o) = data
            .observations
            .iter()
            .find(|o| &*o.point == p.id.as_str())
        {
            assert_eq!(o.point_in_world, p.point_in_world, "sensor {i}");
        }
        assert_eq!(
            bg.report(i).unwrap().pose,
            batch.sensors[i].report.pose,
            "sensor {i}"
        );
    }
}

/// A superseded aggregation stops: cancelled right after it started on the 200-sensor site, its
/// worker aggregates only the chunk it was on, not the whole site (jobs do not pile up under
/// fast edits).
#[test]
fn a_superseded_aggregation_stops_early() {
    let mut doc = Document::new(boresight::sim::large_site(200, 30, 100, 2), None);
    doc.finish();
    let mut settings = doc.project().settings;
    settings.aggregation.aggregator = boresight::aggregate::Aggregator::Median;
    doc.live_mut().background_samples = 0;
    doc.apply(Edit::SetSettings(settings), "median", None)
        .unwrap();
    let (_, total) = doc.live().progress().expect("the worker runs");
    assert_eq!(total, 200);
    let aggregated = doc.live_mut().supersede_and_join().unwrap();
    assert!(
        aggregated < total,
        "the cancelled worker aggregated {aggregated} of {total} sensors"
    );
}

/// Workers (saves, autosave, export, the accuracy evaluation) take the project as a shared
/// snapshot, not a copy: the snapshot is the document's own allocation until an edit, which
/// copies it once and leaves the snapshot as it was (copy on write).
#[test]
fn workers_share_the_project_and_edits_copy_on_write() {
    let mut doc = example();
    let a = doc.shared();
    let b = doc.shared();
    assert!(std::sync::Arc::ptr_eq(&a, &b), "no copy for a snapshot");
    let before = a.sensors[0].rough_pose;
    let mut s = doc.project().sensors[0].clone();
    s.rough_pose.yaw_rad += 0.1;
    doc.apply(
        Edit::SetSensor {
            index: 0,
            sensor: Box::new(s),
        },
        "yaw",
        None,
    )
    .unwrap();
    assert_eq!(a.sensors[0].rough_pose, before, "the snapshot is unchanged");
    assert_ne!(doc.project().sensors[0].rough_pose, before);
    assert!(!std::sync::Arc::ptr_eq(&a, &doc.shared()));
    // With no snapshot held, an edit does not copy.
    drop((a, b));
    let p0 = std::sync::Arc::as_ptr(&doc.shared());
    doc.undo().unwrap();
    assert_eq!(std::sync::Arc::as_ptr(&doc.shared()), p0);
}

#[test]
fn deleting_or_renaming_keeps_the_tdoa_series_consistent_and_undo_restores_them() {
    // A sensor deleted takes the TDOA series it is in (as sensor or reference) with it, a
    // point its series; renames carry over; undo puts every series back where it was.
    let (project, _) = boresight::sim::hall_site(&boresight::sim::HallConfig {
        walk_points: 4,
        ..Default::default()
    });
    let mut doc = Document::new(project, None);
    let before = doc.project().clone();
    doc.apply(Edit::RemoveSensor { index: 0 }, "delete S1", None)
        .unwrap();
    assert!(
        doc.project()
            .tdoa
            .iter()
            .all(|t| t.sensor != "S1" && t.reference != "S1")
    );
    doc.project().validate().unwrap();
    doc.undo().unwrap().unwrap();
    assert_eq!(doc.project().tdoa, before.tdoa);
    let mut s = doc.project().sensors[0].clone();
    s.id = "North".into();
    doc.apply(
        Edit::SetSensor {
            index: 0,
            sensor: Box::new(s),
        },
        "rename",
        None,
    )
    .unwrap();
    assert!(doc.project().tdoa.iter().any(|t| t.reference == "North"));
    doc.project().validate().unwrap();
    let w = doc.project().point_index("W01").unwrap();
    doc.apply(Edit::RemovePoint { index: w }, "delete W01", None)
        .unwrap();
    assert!(doc.project().tdoa.iter().all(|t| t.point != "W01"));
    doc.project().validate().unwrap();
    doc.undo().unwrap().unwrap();
    doc.undo().unwrap().unwrap();
    assert_eq!(doc.project().tdoa, before.tdoa);
}
