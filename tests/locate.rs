//! The positioning engine: tag fixes from the AOA of calibrated sensors (CONVENTIONS angles:
//! azimuth positive to the sensor's left, elevation positive up; radians).
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use boresight::geometry::{Aoa, Fov, Pose};
use boresight::locate::{
    FixOptions, FixTermination, LocatorSensor, SensorRejection, Term, locate, triangulate,
};
use boresight::sim::{Rng, example_true_poses};
use nalgebra::{Matrix3, Vector3};

fn sensors(sigma_rad: f64) -> Vec<LocatorSensor> {
    example_true_poses()
        .into_iter()
        .map(|(id, pose)| LocatorSensor {
            id,
            pose,
            sigma_rad,
            fov: Fov::default(),
        })
        .collect()
}

fn observe(
    sensors: &[LocatorSensor],
    tag: &Vector3<f64>,
    rng: Option<(&mut Rng, f64)>,
) -> Vec<Term> {
    let mut rng = rng;
    sensors
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let a = Aoa::from_point_in_sensor(&s.pose.point_in_sensor(tag)).ok()?;
            let (da, de) = match rng.as_mut() {
                Some((r, sigma)) => (*sigma * r.normal(), *sigma * r.normal()),
                None => (0.0, 0.0),
            };
            Some(Term::Aoa {
                sensor: i,
                measured: Aoa::new(a.azimuth_rad + da, a.elevation_rad + de),
            })
        })
        .collect()
}

#[test]
fn noise_free_angles_give_the_tag_exactly() {
    let s = sensors(0.01);
    for tag in [
        Vector3::new(3.0, 2.0, 0.91),
        Vector3::new(7.5, 3.9, 1.4),
        Vector3::new(5.2, 0.8, 0.2),
    ] {
        let terms = observe(&s, &tag, None);
        assert_eq!(terms.len(), 4);
        let x0 = triangulate(&s, &terms, None).unwrap();
        assert!((x0 - tag).norm() < 1e-9, "triangulation {x0:?}");
        let fix = locate(&s, &terms, &FixOptions::default());
        assert_eq!(fix.termination, FixTermination::Converged);
        assert!((fix.position_m.unwrap() - tag).norm() < 1e-9);
        assert_eq!(fix.used.len(), 4);
        assert!(fix.dop.unwrap() > 0.0);
    }
}

/// The reported covariance is the spread of the fixes (seeded Monte Carlo, within 20 %).
#[test]
fn the_covariance_matches_the_monte_carlo_spread() {
    let sigma = 0.01;
    let s = sensors(sigma);
    let tag = Vector3::new(4.0, 2.5, 0.91);
    let predicted = locate(&s, &observe(&s, &tag, None), &FixOptions::default())
        .covariance_m2
        .unwrap();
    let mut rng = Rng::new(44);
    let n = 4000;
    let mut errors = Vec::with_capacity(n);
    for _ in 0..n {
        let terms = observe(&s, &tag, Some((&mut rng, sigma)));
        let fix = locate(&s, &terms, &FixOptions::default());
        errors.push(fix.position_m.unwrap() - tag);
    }
    let mean: Vector3<f64> = errors.iter().sum::<Vector3<f64>>() / n as f64;
    let mut cov = Matrix3::zeros();
    for e in &errors {
        cov += (e - mean) * (e - mean).transpose();
    }
    cov /= (n - 1) as f64;
    for k in 0..3 {
        let ratio = cov[(k, k)] / predicted[(k, k)];
        assert!(
            (0.8..1.2).contains(&ratio),
            "axis {k}: MC {} vs predicted {}",
            cov[(k, k)],
            predicted[(k, k)]
        );
    }
    assert!(
        mean.norm() < 3.0 * predicted.trace().sqrt() / (n as f64).sqrt() + 1e-3,
        "bias {mean:?}"
    );
}

#[test]
fn a_known_height_solves_x_and_y_even_from_one_sensor() {
    let s = sensors(0.01);
    let tag = Vector3::new(6.0, 2.0, 0.91);
    let options = FixOptions {
        known_z_m: Some(0.91),
        ..FixOptions::default()
    };
    let terms = observe(&s, &tag, None);
    let fix = locate(&s, &terms[..1], &options);
    assert_eq!(fix.termination, FixTermination::Converged);
    let x = fix.position_m.unwrap();
    assert!((x - tag).norm() < 1e-9, "{x:?}");
    let c = fix.covariance_m2.unwrap();
    assert_eq!(c[(2, 2)], 0.0);
    assert!(c[(0, 0)] > 0.0 && c[(1, 1)] > 0.0);
    // In 3D, one sensor is not enough.
    let fix3 = locate(&s, &terms[..1], &FixOptions::default());
    assert_eq!(
        fix3.termination,
        FixTermination::TooFewSensors { have: 1, needed: 2 }
    );
    assert!(fix3.position_m.is_none());
}

#[test]
fn one_sensor_far_off_is_rejected_as_an_outlier() {
    let s = sensors(0.01);
    let tag = Vector3::new(5.0, 2.0, 0.91);
    let mut terms = observe(&s, &tag, None);
    let Term::Aoa { measured, .. } = &mut terms[2];
    measured.azimuth_rad += 8f64.to_radians(); // multipath
    let fix = locate(&s, &terms, &FixOptions::default());
    assert!((fix.position_m.unwrap() - tag).norm() < 1e-6);
    assert_eq!(fix.used.len(), 3);
    assert!(matches!(
        fix.rejected.as_slice(),
        [r] if r.sensor == 2 && matches!(r.reason, SensorRejection::Outlier { sigmas } if sigmas > 5.0)
    ));
}

#[test]
fn bad_measurements_are_reported_not_used() {
    let s = sensors(0.01);
    let tag = Vector3::new(5.0, 2.0, 0.91);
    let mut terms = observe(&s, &tag, None);
    terms[0] = Term::Aoa {
        sensor: 0,
        measured: Aoa::new(f64::NAN, 0.0),
    };
    terms[1] = Term::Aoa {
        sensor: 1,
        measured: Aoa::from_deg(80.0, 0.0),
    }; // beyond ±65°
    let fix = locate(&s, &terms, &FixOptions::default());
    assert!((fix.position_m.unwrap() - tag).norm() < 1e-6);
    assert_eq!(fix.used, vec![2, 3]);
    let reasons: Vec<_> = fix.rejected.iter().map(|r| r.reason).collect();
    assert_eq!(
        reasons,
        vec![SensorRejection::NonFinite, SensorRejection::OutsideFov]
    );
}

#[test]
fn parallel_rays_are_degenerate() {
    // Two sensors side by side looking the same way at a point "at infinity".
    let s = vec![
        LocatorSensor {
            id: "A".into(),
            pose: Pose::from_deg([0.0, 0.0, 1.0], 0.0, 0.0, 0.0),
            sigma_rad: 0.01,
            fov: Fov::default(),
        },
        LocatorSensor {
            id: "B".into(),
            pose: Pose::from_deg([0.0, 1.0, 1.0], 0.0, 0.0, 0.0),
            sigma_rad: 0.01,
            fov: Fov::default(),
        },
    ];
    let terms = vec![
        Term::Aoa {
            sensor: 0,
            measured: Aoa::new(0.0, 0.0),
        },
        Term::Aoa {
            sensor: 1,
            measured: Aoa::new(0.0, 0.0),
        },
    ];
    let fix = locate(&s, &terms, &FixOptions::default());
    assert_eq!(fix.termination, FixTermination::Degenerate);
    assert!(fix.position_m.is_none());
}
