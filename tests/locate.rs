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
    let Term::Aoa { measured, .. } = &mut terms[2] else {
        unreachable!("observe makes angle terms")
    };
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

/// Time differences of arrival (range differences, CONVENTIONS: metres) against sensor 0,
/// with each sensor's cable offset `cable_m[i]` in the measurement, and noise `sigma_m`.
fn tdoa_terms(
    sensors: &[LocatorSensor],
    tag: &Vector3<f64>,
    cable_m: &[f64],
    sigma_m: f64,
    rng: Option<&mut Rng>,
) -> Vec<Term> {
    let range = |i: usize| (tag - sensors[i].pose.position_m).norm() + cable_m[i];
    let mut rng = rng;
    (1..sensors.len())
        .map(|i| {
            let noise = rng.as_mut().map_or(0.0, |r| sigma_m * r.normal());
            Term::Tdoa {
                sensor: i,
                reference: 0,
                measured_m: range(i) - range(0) + noise,
                offset_m: cable_m[i] - cable_m[0],
                sigma_m,
            }
        })
        .collect()
}

/// TDOA terms join the same fit: exact without noise, with or without angles (from the
/// sensors' centroid when no angles start it), and the cable offsets are taken into account.
#[test]
fn time_differences_join_the_fit_with_their_cable_offsets() {
    let s = sensors(0.01);
    let tag = Vector3::new(4.0, 2.5, 0.91);
    let cable_m = [0.0, 3.2, -1.5, 0.7];
    let tdoa = tdoa_terms(&s, &tag, &cable_m, 0.05, None);
    // Angles of two sensors plus three time differences.
    let mut terms = observe(&s, &tag, None)[..2].to_vec();
    terms.extend(tdoa.iter().copied());
    let fix = locate(&s, &terms, &FixOptions::default());
    assert_eq!(fix.termination, FixTermination::Converged);
    assert!((fix.position_m.unwrap() - tag).norm() < 1e-7);
    assert_eq!(fix.tdoa_residuals_m.len(), 3);
    // Time differences alone, at a known height: three equations for x and y.
    let options = FixOptions {
        known_z_m: Some(0.91),
        ..FixOptions::default()
    };
    let fix = locate(&s, &tdoa, &options);
    assert!(
        (fix.position_m.unwrap() - tag).norm() < 1e-6,
        "{:?}",
        fix.position_m
    );
    assert!(fix.dop.is_none(), "no angles: no angle DOP");
    // Ignoring the cable offsets moves the fix by metres.
    let ignored: Vec<Term> = tdoa
        .iter()
        .map(|t| match *t {
            Term::Tdoa {
                sensor,
                reference,
                measured_m,
                sigma_m,
                ..
            } => Term::Tdoa {
                sensor,
                reference,
                measured_m,
                offset_m: 0.0,
                sigma_m,
            },
            other => other,
        })
        .collect();
    let wrong = locate(&s, &ignored, &options);
    assert!(wrong.position_m.is_none_or(|x| (x - tag).norm() > 0.5));
    // Too few equations: two time differences cannot give x, y, z.
    let fix = locate(&s, &tdoa[..2], &FixOptions::default());
    assert!(matches!(
        fix.termination,
        FixTermination::TooFewSensors { .. }
    ));
}

/// Angles and time differences together: the covariance still matches the Monte Carlo spread,
/// and the time differences make the fix tighter than the angles alone.
#[test]
fn time_differences_tighten_the_fix_as_their_covariance_says() {
    let (sigma_rad, sigma_m) = (0.02, 0.05);
    let s = sensors(sigma_rad);
    let tag = Vector3::new(4.0, 2.5, 0.91);
    let cable_m = [0.0, 3.2, -1.5, 0.7];
    let exact = |rng: Option<&mut Rng>| {
        let mut terms = observe(&s, &tag, None);
        terms.extend(tdoa_terms(&s, &tag, &cable_m, sigma_m, rng));
        terms
    };
    let options = FixOptions::default();
    let predicted = locate(&s, &exact(None), &options).covariance_m2.unwrap();
    let angles_only = locate(&s, &observe(&s, &tag, None), &options)
        .covariance_m2
        .unwrap();
    assert!(predicted.trace() < 0.8 * angles_only.trace());
    let mut rng = Rng::new(9);
    let n = 3000;
    let mut cov = Matrix3::zeros();
    for _ in 0..n {
        let mut terms = observe(&s, &tag, Some((&mut rng, sigma_rad)));
        terms.truncate(4);
        terms.extend(tdoa_terms(&s, &tag, &cable_m, sigma_m, Some(&mut rng)));
        let e = locate(&s, &terms, &options).position_m.unwrap() - tag;
        cov += e * e.transpose();
    }
    cov /= n as f64;
    for k in 0..3 {
        let ratio = cov[(k, k)] / predicted[(k, k)];
        assert!((0.8..1.2).contains(&ratio), "axis {k}: ratio {ratio}");
    }
}
