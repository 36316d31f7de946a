//! Unusual but legal input: nothing panics, nothing turns into a silent NaN or a made-up
//! number, and the report says what happened.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use std::path::Path;

use boresight::geometry::{Aoa, GeometryError, Pose};
use boresight::io::{parse_csv, solved_csv, solved_json_value};
use boresight::model::{FixedParams, Project, SampleSeries, Sensor, SurveyPoint};
use boresight::solve::{
    Observation, RejectReason, SiteCalibration, SolverSettings, Status, solve_flexible,
};
use nalgebra::Vector3;

fn point(id: &str, x: f64, y: f64, z: f64) -> SurveyPoint {
    SurveyPoint {
        id: id.into(),
        point_in_world: Vector3::new(x, y, z),
        surveyed: true,
        sigma_m: None,
        role: Default::default(),
    }
}

/// A pair with no samples is `no_usable_samples`; one whose samples are all outside the field
/// of view is `outside_fov`; the sensor with too few points left says so.
#[test]
fn empty_and_out_of_view_pairs_are_rejected_by_name() {
    let mut project = Project {
        name: "t".into(),
        ..Project::default()
    };
    project.sensors.push(Sensor::new(
        "S1",
        Pose::from_deg([0.0, 0.0, 2.0], 0.0, 0.0, 0.0),
    ));
    project.points = vec![
        point("A", 3.0, 0.0, 1.0),
        point("B", 3.0, 1.0, 1.0),
        point("C", 3.0, -1.0, 1.0),
    ];
    project.samples.push(SampleSeries::new("S1", "A"));
    let mut b = SampleSeries::new("S1", "B");
    b.push(80f64.to_radians(), 0.0, None); // beyond ±65°
    project.samples.push(b);
    let mut c = SampleSeries::new("S1", "C");
    c.push(-0.3, -0.3, None);
    project.samples.push(c);
    project.validate().unwrap();
    let cal = SiteCalibration::run(&project);
    let r = &cal.sensors[0].report;
    assert_eq!(r.status(), Status::TooFewPoints);
    let reasons: Vec<(&str, &RejectReason)> = r
        .rejected_points
        .iter()
        .map(|p| (&*p.point, &p.reason))
        .collect();
    assert!(
        reasons.contains(&("A", &RejectReason::NoUsableSamples)),
        "{reasons:?}"
    );
    assert!(
        reasons.contains(&("B", &RejectReason::OutsideFov)),
        "{reasons:?}"
    );
}

/// Three exact points and six free parameters: no residual degrees of freedom and no sample
/// spread, so σ is unknown — NaN inside, `null` in JSON, empty in CSV — never zero.
#[test]
fn unknown_sigma_is_reported_as_unknown() {
    let truth = Pose::from_deg([0.0, 0.0, 2.0], 10.0, -15.0, 0.0);
    let pts = [
        Vector3::new(4.0, 1.0, 1.0),
        Vector3::new(5.0, -2.0, 0.5),
        Vector3::new(3.0, 0.5, 0.0),
    ];
    let obs: Vec<Observation> = pts
        .iter()
        .enumerate()
        .map(|(i, q)| {
            Observation::new(
                format!("P{i}"),
                *q,
                Aoa::from_point_in_sensor(&truth.point_in_sensor(q)).unwrap(),
            )
            .unwrap()
        })
        .collect();
    let r = solve_flexible(&truth, FixedParams::NONE, &obs, &SolverSettings::default());
    assert_eq!(r.dof, 0);
    assert!(r.sigma_residual.is_none() && r.sigma_prior.is_none());
    assert!(r.sigma().iter().all(|s| s.is_nan()), "{:?}", r.sigma());

    let mut project = Project {
        name: "t".into(),
        ..Project::default()
    };
    project.sensors.push(Sensor::new("S1", truth));
    let cal = SiteCalibration {
        sensors: vec![boresight::solve::SensorCalibration {
            sensor: "S1".into(),
            report: r,
        }],
    };
    let json = solved_json_value(&project, &cal, None);
    assert!(json["sensors"][0]["sigma"]["x"].is_null());
    assert!(json["sensors"][0]["pose"]["x"].is_f64());
    let csv = solved_csv(&project, &cal);
    assert!(csv.lines().nth(1).unwrap().ends_with(",,,,,,"), "{csv}");
}

#[test]
fn ninety_degrees_is_off_the_image_plane() {
    assert!(matches!(
        Aoa::from_deg(90.0, 0.0).to_image(),
        Err(GeometryError::AzimuthBeyondImagePlane { .. })
    ));
    assert!(Aoa::from_deg(0.0, 90.0).to_image().is_err());
    assert!(Aoa::from_deg(89.9, 89.9).to_image().is_ok());
}

#[test]
fn lone_carriage_returns_end_lines() {
    let t = parse_csv(
        Path::new("mac.csv"),
        "# old Mac export\rpoint,x\rP1,1\r\rP2,2\r",
    )
    .unwrap();
    assert_eq!(t.rows.len(), 2);
    assert_eq!(
        (t.rows[1].line, t.rows[1].fields[0].text.as_str()),
        (5, "P2")
    );
}

#[test]
fn overlapping_visits_are_warned_even_when_not_neighbours() {
    // Removed when the test ends, passed or not.
    let temp = tempfile::Builder::new()
        .prefix("boresight-visits-")
        .tempdir()
        .unwrap();
    let dir = temp.path().to_path_buf();
    let v = dir.join("visits.csv");
    std::fs::write(&v, "point,start,end\nA,0,100\nB,10,20\nC,30,40\n").unwrap();
    let points = vec![
        point("A", 1.0, 0.0, 0.0),
        point("B", 2.0, 0.0, 0.0),
        point("C", 3.0, 0.0, 0.0),
    ];
    let (_, warnings) = boresight::io::read_visits(&v, &points).unwrap();
    let text: Vec<String> = warnings.iter().map(ToString::to_string).collect();
    assert!(
        text.iter()
            .any(|w| w.contains("'B' overlaps the visit of 'A'")),
        "{text:?}"
    );
    assert!(
        text.iter()
            .any(|w| w.contains("'C' overlaps the visit of 'A'")),
        "{text:?}"
    );
}
