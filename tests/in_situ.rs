//! The in-situ correction (issue 11 part 2): a radial correction fitted from the calibration
//! points jointly with the poses, on seeded distorted sites with a known truth.
#![allow(clippy::unwrap_used)] // test helpers fail loudly

use boresight::correction::{Distortion, RadialCorrection};
use boresight::geometry::PoseParam;
use boresight::geometry::{Pose, log_so3};
use boresight::model::{FixedParams, InSitu};
use boresight::sim::{DistortedSite, distorted_site};
use boresight::solve::in_situ::{
    InSituGroup, InSituReport, JointMember, calibrate_in_situ, joint_jacobian,
    joint_residuals_after_step,
};
use boresight::solve::{SiteCalibration, SiteData, Status};
use nalgebra::DVector;

fn orientation_error_deg(a: &Pose, b: &Pose) -> f64 {
    let r = a.world_from_sensor_rotation().transpose() * b.world_from_sensor_rotation();
    log_so3(&r).norm().to_degrees()
}

struct Run {
    groups: Vec<InSituGroup>,
    uncorrected: Vec<Pose>,
    corrected: Vec<Pose>,
    truth: Vec<Pose>,
}

fn run(config: &DistortedSite, share: InSitu, terms: usize) -> Run {
    let (mut project, truth) = distorted_site(config);
    project.settings.in_situ = share;
    let data = SiteData::aggregate(&project);
    let mut cal = SiteCalibration::from_data(&project, &data);
    for c in &cal.sensors {
        assert_eq!(c.report.status(), Status::Ok, "{:?}", c.report.termination);
    }
    let uncorrected = cal.sensors.iter().map(|c| c.report.pose).collect();
    let groups = calibrate_in_situ(&project, &data, &mut cal, terms);
    let corrected = cal.sensors.iter().map(|c| c.report.pose).collect();
    Run {
        groups,
        uncorrected,
        corrected,
        truth,
    }
}

/// The k₁ that best inverts the distortion at the scenario's points: the in-situ fit on the
/// same site without noise. A one-term correction is not the exact inverse of a one-term
/// distortion (`p_t = p_m (1 − d r² + 3 d² r⁴ − …)`), so this, not `−d`, is the truth of the
/// model.
fn k1_without_noise(config: &DistortedSite, share: InSitu) -> f64 {
    let exact = DistortedSite {
        noise_rad: 0.0,
        samples: 1,
        ..config.clone()
    };
    report(&run(&exact, share, 1).groups[0]).parameters[0]
}

fn report(g: &InSituGroup) -> &InSituReport {
    g.outcome.as_ref().unwrap()
}

#[test]
fn joint_jacobian_matches_finite_differences() {
    let config = DistortedSite {
        sensors: 3,
        distortion: Distortion::Radial { k1: 0.05, k2: 0.0 },
        ..Default::default()
    };
    let (project, truth) = distorted_site(&config);
    let data = SiteData::aggregate(&project);
    // Three parametrisations: all free (incremental rotations), positions fixed, roll fixed
    // (Euler steps).
    let fixed = [
        FixedParams::NONE,
        FixedParams::POSITION,
        FixedParams::NONE.with(PoseParam::Roll),
    ];
    let members: Vec<JointMember> = truth
        .iter()
        .zip(&data.sensors)
        .zip(fixed)
        .map(|((pose, d), fixed)| {
            let mut a = pose.to_array();
            a[0] += 0.05;
            a[3] += 0.02;
            a[4] -= 0.03;
            JointMember {
                sensor: d.sensor.clone(),
                pose: Pose::from_array(a),
                fixed,
                observations: d.observations.clone(),
            }
        })
        .collect();
    let k = RadialCorrection {
        k: [-0.04, 0.01],
        terms: 2,
    };
    let (_, j) = joint_jacobian(&members, &k).unwrap();
    assert_eq!(j.ncols(), 6 + 3 + 5 + 2);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for col in 0..j.ncols() {
        let mut step = DVector::zeros(j.ncols());
        step[col] = h;
        let plus = joint_residuals_after_step(&members, &k, &step).unwrap();
        step[col] = -h;
        let minus = joint_residuals_after_step(&members, &k, &step).unwrap();
        for row in 0..j.nrows() {
            let fd = (plus[row] - minus[row]) / (2.0 * h);
            let an = j[(row, col)];
            let err = (fd - an).abs() / (1.0 + an.abs());
            worst = worst.max(err);
            assert!(err < 1e-6, "row {row} col {col}: fd {fd} analytic {an}");
        }
    }
    assert!(worst < 1e-6);
}

/// The thesis-like site (one corner sensor, 15 points, positions fixed) with a radial
/// distortion of k = 0.06: the in-situ fit recovers k₁ ≈ −0.06, the orientation error drops
/// to near what the same data without distortion give, held-out points are predicted better
/// and the correction is used.
#[test]
fn radial_distortion_is_recovered_with_positions_fixed() {
    let d1 = 0.06;
    for seed in [1, 2, 3] {
        let base = DistortedSite {
            fixed: FixedParams::POSITION,
            seed,
            ..Default::default()
        };
        let distorted = DistortedSite {
            distortion: Distortion::Radial { k1: d1, k2: 0.0 },
            ..base.clone()
        };
        let r = run(&distorted, InSitu::PerSensor, 1);
        let clean = run(&base, InSitu::Off, 1);
        let g = report(&r.groups[0]);
        let (k1, s1) = (g.parameters[0], g.sigma[0]);
        let k1_true = k1_without_noise(&distorted, InSitu::PerSensor);
        let e_raw = orientation_error_deg(&r.uncorrected[0], &r.truth[0]);
        let e_cor = orientation_error_deg(&r.corrected[0], &r.truth[0]);
        let e_clean = orientation_error_deg(&clean.uncorrected[0], &clean.truth[0]);
        eprintln!(
            "seed {seed}: k1 {k1:.4} ± {s1:.4} (noise-free {k1_true:.4}), condition {:.2}, LOO {:?} vs {:?}, orientation error {e_raw:.3}° → {e_cor:.3}° (clean {e_clean:.3}°), {}",
            g.condition,
            g.loo_with_deg(),
            g.loo_without_deg(),
            g.reason
        );
        assert!(
            (k1 - k1_true).abs() < 3.0 * s1,
            "seed {seed}: k1 {k1} ± {s1} vs {k1_true}"
        );
        // The model's bias from −d is the missing 3 d² r⁴ (r² ≲ 0.8 here).
        assert!(
            (k1_true + d1).abs() < 0.3 * d1 && k1_true < 0.0,
            "{k1_true}"
        );
        assert!(s1 < 0.1 * d1, "σ(k1) {s1}");
        assert!(g.determined && g.condition < 10.0);
        assert!(g.used, "{}", g.reason);
        assert!(g.loo_with_deg().unwrap() < 0.5 * g.loo_without_deg().unwrap());
        assert!(e_cor < 0.5 * e_raw, "{e_raw} → {e_cor}");
        assert!(e_cor < 2.0 * e_clean + 0.05, "{e_cor} vs clean {e_clean}");
        assert_eq!(r.corrected[0].position_m, r.truth[0].position_m);
    }
}

/// Without distortion the correction does not predict held-out points better and is not used;
/// whatever it does, a used correction never predicts held-out points worse.
#[test]
fn without_distortion_the_correction_is_not_used() {
    let mut used = 0;
    for seed in 1..=8 {
        let config = DistortedSite {
            fixed: FixedParams::POSITION,
            seed,
            ..Default::default()
        };
        let r = run(&config, InSitu::PerSensor, 1);
        let g = report(&r.groups[0]);
        eprintln!(
            "seed {seed}: {} condition {:.2}, LOO {:?} vs {:?}: {}",
            g.parameters_text(),
            g.condition,
            g.loo_with_deg(),
            g.loo_without_deg(),
            g.reason
        );
        let (w, wo) = (g.loo_with_deg().unwrap(), g.loo_without_deg().unwrap());
        if g.used {
            used += 1;
            assert!(w < wo);
        } else {
            assert_eq!(r.corrected[0], r.uncorrected[0], "not used: the pose stays");
        }
        // k₁ is compatible with zero.
        assert!(g.parameters[0].abs() < 3.0 * g.sigma[0], "seed {seed}");
    }
    assert_eq!(used, 0, "the correction was used without distortion");
}

/// Positions free and only four points: 6 + 1 parameters from 8 residuals, and no point can be
/// left out — not determined, or not used.
#[test]
fn positions_free_with_few_points_is_not_used() {
    for seed in [1, 2] {
        let config = DistortedSite {
            points: 4,
            seed,
            distortion: Distortion::Radial { k1: 0.06, k2: 0.0 },
            ..Default::default()
        };
        let r = run(&config, InSitu::PerSensor, 1);
        match &r.groups[0].outcome {
            Ok(g) => {
                eprintln!(
                    "seed {seed}: {} condition {:.1}, determined {}, {}",
                    g.parameters_text(),
                    g.condition,
                    g.determined,
                    g.reason
                );
                assert!(!g.used && (!g.determined || g.loo_predictions == 0));
                assert_eq!(r.corrected[0], r.uncorrected[0]);
            }
            Err(e) => eprintln!("seed {seed}: {e}"),
        }
    }
}

/// Four sensors of one antenna model: one shared k₁ from all their points is better determined
/// than each sensor's own.
#[test]
fn a_model_shared_by_an_antenna_has_a_smaller_sigma() {
    let config = DistortedSite {
        sensors: 4,
        fixed: FixedParams::POSITION,
        distortion: Distortion::Radial { k1: 0.06, k2: 0.0 },
        seed: 5,
        ..Default::default()
    };
    let per_sensor = run(&config, InSitu::PerSensor, 1);
    let shared = run(&config, InSitu::PerAntenna, 1);
    assert_eq!(per_sensor.groups.len(), 4);
    assert_eq!(shared.groups.len(), 1);
    let s = report(&shared.groups[0]);
    assert_eq!(s.sensors.len(), 4);
    eprintln!(
        "shared: {} condition {:.2} LOO {:?} vs {:?}",
        s.parameters_text(),
        s.condition,
        s.loo_with_deg(),
        s.loo_without_deg()
    );
    for g in &per_sensor.groups {
        let g = report(g);
        eprintln!("{:?}: {}", g.sensors, g.parameters_text());
        assert!(s.sigma[0] < 0.75 * g.sigma[0]);
    }
    let k1_true = k1_without_noise(&config, InSitu::PerAntenna);
    assert!(
        s.used && (s.parameters[0] - k1_true).abs() < 3.0 * s.sigma[0],
        "{} vs {k1_true}",
        s.parameters_text()
    );
    for (c, t) in shared.corrected.iter().zip(&shared.truth) {
        assert!(orientation_error_deg(c, t) < 0.3);
    }
}

fn boresight(args: &[&str]) -> (i32, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_boresight"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
    )
}

/// The command line: a simulated distorted scenario, calibrated with `--correction in-situ`,
/// reports the correction per sensor in the JSON (and `"kind": "none"` without it); `simulate
/// mesh` writes one row per node and sample.
#[test]
fn command_line_reports_the_correction() {
    // Removed when the test ends, passed or not.
    let temp = tempfile::Builder::new()
        .prefix("boresight-in-situ-cli-")
        .tempdir()
        .unwrap();
    let dir = temp.path().to_path_buf();
    let d = dir.to_str().unwrap();
    let (code, _) = boresight(&[
        "simulate",
        "scenario",
        "--distortion",
        "radial:0.06",
        "--fix",
        "x y z",
        "--csv-dir",
        d,
    ]);
    assert_eq!(code, 0);
    let files = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let (points, sensors, aoa) = (files("points.csv"), files("sensors.csv"), files("aoa.csv"));
    let base = [
        "calibrate",
        "--points",
        &points,
        "--sensors",
        &sensors,
        "--aoa",
        &aoa,
        "--fix",
        "x y z",
        "--json",
    ];
    let (code, text) = boresight(&[&base[..], &["--correction", "in-situ"]].concat());
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let c = &v["sensors"][0]["correction"];
    assert_eq!(c["kind"], "in_situ");
    assert_eq!(c["used"], true, "{c}");
    assert!(c["k1"].as_f64().unwrap() < -0.03 && c["sigma_k1"].as_f64().unwrap() > 0.0);
    assert!(c["loo_with_deg"].as_f64().unwrap() < c["loo_without_deg"].as_f64().unwrap());
    assert!(c["condition"].as_f64().unwrap() >= 1.0 && c["reason"].is_string());
    let (code, text) = boresight(&base);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["sensors"][0]["correction"]["kind"], "none");
    let (code, mesh) = boresight(&["simulate", "mesh", "--nodes", "4,3", "--samples", "2"]);
    assert_eq!(code, 0);
    let lines: Vec<&str> = mesh.lines().collect();
    assert_eq!(lines[0], "azimuth_true,elevation_true,azimuth,elevation");
    assert_eq!(lines.len(), 1 + 4 * 3 * 2);
    assert!(lines[1].starts_with("-42.500000,-22.500000,"));
    let (code, _) = boresight(&["simulate", "mesh", "--distortion", "lens:1"]);
    assert_eq!(code, 2);
}
