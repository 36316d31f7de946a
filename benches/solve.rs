//! `cargo bench`: the speed targets of the core.
#![allow(clippy::unwrap_used)] // a benchmark that cannot set up should stop loudly
//!
//! * `one_sensor/flexible_15_points` — one sensor, 15 aggregated points, from a rough pose, full
//!   report (target ≤ 7.5 µs). `one_sensor/baseline_thesis_literal` is the thesis's algorithm
//!   written plainly — the 30 × 6 Jacobian formed, nalgebra's SVD pseudo-inverse, Euler angles
//!   added — measured in the same run as the yardstick for the ratio.
//! * `site/aggregate_and_solve_200x30x100` — 200 sensors × 30 points × 100 raw samples, from
//!   scratch (target < 200 ms), next to `site/baseline_read_every_sample` (summing every raw
//!   sample once, the floor for any aggregation); `site/resolve_one_sensor` — re-solving one
//!   sensor whose rough pose was edited, aggregates cached (target < 1 ms).
//! * `initialise/15_points` — the automatic initial pose (no rough pose) of the
//!   `one_sensor` data: RANSAC over P3P triples, scoring over all 15 points, refinement of the
//!   distinct candidates; compare with `one_sensor/flexible_15_points`, which it precedes.
//!   `initialise/12_points_every_triple` — the first 12 of those points, all 220 triples.

use std::hint::black_box;

use boresight::geometry::{Aoa, Pose};
use boresight::model::{FixedParams, RoughKnown, Sensor};
use boresight::sim::{Rng, large_site, thesis_scenario};
use boresight::solve::init::{BearingPair, InitSettings, initialise};
use boresight::solve::{
    Observation, SiteCalibration, SiteData, SolverSettings, solve_flexible, solve_flexible_auto,
    solve_sensor,
};
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, DVector};

fn thesis_observations(rng: &mut Rng) -> (Pose, Pose, Vec<Observation>) {
    let s = thesis_scenario(15);
    let obs = s
        .points
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let t = Aoa::from_point_in_sensor(&s.true_pose.point_in_sensor(q)).unwrap();
            let a = Aoa::new(
                t.azimuth_rad + 0.001 * rng.normal(),
                t.elevation_rad + 0.001 * rng.normal(),
            );
            let mut o = Observation::new(format!("P{i:02}"), *q, a).unwrap();
            o.std_error_rad = [0.001; 2];
            o
        })
        .collect();
    let rough = Pose::from_deg([0.3, -0.2, 2.0], 35.0, -30.0, 5.0);
    (s.true_pose, rough, obs)
}

/// The thesis's algorithm, literally: J formed in full, SVD pseudo-inverse, Euler increments.
fn thesis_literal(rough: &Pose, obs: &[Observation]) -> Pose {
    let mut a = rough.to_array();
    for _ in 0..50 {
        let pose = Pose::from_array(a);
        let r = pose.world_from_sensor_rotation();
        let e = pose.body_rates_from_angle_rates();
        let mut j = DMatrix::<f64>::zeros(2 * obs.len(), 6);
        let mut res = DVector::<f64>::zeros(2 * obs.len());
        for (i, o) in obs.iter().enumerate() {
            let t = boresight::solve::point_terms(
                &r,
                &pose.position_m,
                Some(&e),
                &o.point_in_world,
                &o.measured_image,
            )
            .unwrap();
            for row in 0..2 {
                res[2 * i + row] = t.residual[row];
                for c in 0..6 {
                    j[(2 * i + row, c)] = t.jacobian[row][c];
                }
            }
        }
        let svd = j.svd(true, true);
        let step = svd.solve(&res, 1e-12).unwrap();
        for c in 0..6 {
            a[c] -= step[c];
        }
        if step.norm() < 1e-9 {
            break;
        }
    }
    Pose::from_array(a)
}

fn one_sensor(c: &mut Criterion) {
    let mut rng = Rng::new(1);
    let (truth, rough, obs) = thesis_observations(&mut rng);
    let settings = SolverSettings::default();
    let check = solve_flexible(&rough, FixedParams::NONE, &obs, &settings);
    assert!((check.pose.position_m - truth.position_m).norm() < 0.05);
    assert!((thesis_literal(&rough, &obs).position_m - check.pose.position_m).norm() < 0.05);
    let mut g = c.benchmark_group("one_sensor");
    g.bench_function("flexible_15_points", |b| {
        b.iter(|| {
            solve_flexible(
                black_box(&rough),
                FixedParams::NONE,
                black_box(&obs),
                &settings,
            )
        })
    });
    g.bench_function("baseline_thesis_literal", |b| {
        b.iter(|| thesis_literal(black_box(&rough), black_box(&obs)))
    });
    // What `calibrate` runs: the same solve, plus the check of whether to initialise
    // automatically (nothing more runs for a rough pose that works).
    let sensor = Sensor::new("S", rough);
    assert!(
        solve_flexible_auto(&sensor, &obs, &settings)
            .initialisation
            .is_none()
    );
    g.bench_function("flexible_15_points_with_auto_check", |b| {
        b.iter(|| solve_flexible_auto(black_box(&sensor), black_box(&obs), &settings))
    });
    // No rough pose at all: initialisation, then the refinement of each candidate.
    let mut unknown = Sensor::new("S", Pose::from_array([0.0; 6]));
    unknown.rough_known = RoughKnown::NONE;
    let auto = solve_flexible_auto(&unknown, &obs, &settings);
    assert!((auto.pose.position_m - check.pose.position_m).norm() < 1e-3);
    g.bench_function("flexible_15_points_no_rough_pose", |b| {
        b.iter(|| solve_flexible_auto(black_box(&unknown), black_box(&obs), &settings))
    });
    g.finish();
}

fn initialise_bench(c: &mut Criterion) {
    let mut rng = Rng::new(1);
    let (truth, _, obs) = thesis_observations(&mut rng);
    let pairs = BearingPair::from_observations(&obs);
    let settings = InitSettings::default();
    let check = initialise(&pairs, None, &settings).unwrap();
    assert!((check.best.pose.position_m - truth.position_m).norm() < 0.05);
    assert_eq!(check.best.inlier_count(), 15);
    let mut g = c.benchmark_group("initialise");
    g.bench_function("15_points", |b| {
        b.iter(|| initialise(black_box(&pairs), None, &settings))
    });
    // The first 12 of them: every one of the 220 triples is solved and scored.
    assert!(
        initialise(&pairs[..12], None, &settings)
            .unwrap()
            .exhaustive
    );
    g.bench_function("12_points_every_triple", |b| {
        b.iter(|| initialise(black_box(&pairs[..12]), None, &settings))
    });
    g.finish();
}

fn site(c: &mut Criterion) {
    let project = large_site(200, 30, 100, 2);
    let data = SiteData::aggregate(&project);
    let cal = SiteCalibration::from_data(&project, &data);
    assert!(cal.all_ok());
    let mut g = c.benchmark_group("site");
    g.sample_size(20);
    // Yardstick: touching every raw sample once (a sum), the floor for any aggregation.
    g.bench_function("baseline_read_every_sample", |b| {
        b.iter(|| {
            black_box(&project)
                .samples
                .iter()
                .map(|s| s.azimuth_rad().iter().chain(s.elevation_rad()).sum::<f64>())
                .sum::<f64>()
        })
    });
    g.bench_function("aggregate_and_solve_200x30x100", |b| {
        b.iter(|| SiteCalibration::run(black_box(&project)))
    });
    // The same site with every sensor corrected by one 25 × 19-node mesh map (issue 11): the
    // cost of correcting 600 000 raw samples before aggregation.
    let mut corrected = project.clone();
    let distortion = boresight::correction::Distortion::Radial { k1: 0.05, k2: 0.0 };
    let mut nodes = Vec::new();
    for i in -12..=12 {
        for j in -9..=9 {
            let t = boresight::geometry::Aoa::from_deg(5.0 * i as f64, 5.0 * j as f64);
            let m = distortion.distort(t);
            nodes.push(boresight::model::MeshNode {
                measured_rad: [m.azimuth_rad, m.elevation_rad],
                true_rad: [t.azimuth_rad, t.elevation_rad],
                samples: 1,
                spread_rad: [0.0; 2],
            });
        }
    }
    corrected
        .correction_maps
        .push(boresight::model::CorrectionMap {
            name: "antenna".into(),
            nodes,
            source: None,
        });
    for s in &mut corrected.sensors {
        s.correction = Some("antenna".into());
    }
    g.bench_function("aggregate_and_solve_200x30x100_mesh_corrected", |b| {
        b.iter(|| SiteCalibration::run(black_box(&corrected)))
    });
    // The in-situ correction (k1 per sensor, with its leave-one-point-out verdict) after the
    // solve of the same site.
    let mut in_situ = project.clone();
    in_situ.settings.in_situ = boresight::model::InSitu::PerSensor;
    g.bench_function("in_situ_per_sensor_200x30x100", |b| {
        b.iter(|| {
            let mut cal = SiteCalibration::from_data(&in_situ, &data);
            boresight::solve::in_situ::calibrate_in_situ(black_box(&in_situ), &data, &mut cal, 1)
        })
    });
    let mut edited = project.sensors[17].clone();
    edited.rough_pose.yaw_rad += 0.05;
    g.bench_function("resolve_one_sensor", |b| {
        b.iter(|| solve_sensor(black_box(&edited), &data.sensors[17], &project.settings))
    });
    g.finish();
}

/// `locate/*`: tag fixes (issue 4). One epoch from 4 sensors (the example's true poses) and from
/// 50 sensors on a 10 m circle, next to the linear triangulation alone (the start of every fix);
/// the percentile update of 10 000 fixes (what the Accuracy view redoes per change), and the
/// verdict (cluster bootstrap) of two sets of 10 000 fixes.
fn locate_bench(c: &mut Criterion) {
    use boresight::geometry::Fov;
    use boresight::locate::{
        EvalFix, FixOptions, FixTermination, Granularity, LocatorSensor, Term, compare_with_manual,
        locate, summarize, triangulate,
    };
    use nalgebra::Vector3;
    let mut rng = Rng::new(7);
    let tag = Vector3::new(4.0, 2.5, 0.91);
    let four: Vec<LocatorSensor> = boresight::sim::example_true_poses()
        .into_iter()
        .map(|(id, pose)| LocatorSensor {
            id,
            pose,
            sigma_rad: 0.01,
            fov: Fov::default(),
        })
        .collect();
    let fifty: Vec<LocatorSensor> = (0..50)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 50.0;
            let at = [tag.x + 10.0 * a.cos(), tag.y + 10.0 * a.sin(), 3.0];
            let yaw = (a + std::f64::consts::PI).to_degrees();
            let pitch = -(3.0f64 - tag.z).atan2(10.0).to_degrees();
            LocatorSensor {
                id: format!("A{k}"),
                pose: Pose::from_deg(at, yaw, pitch, 0.0),
                sigma_rad: 0.01,
                fov: Fov::default(),
            }
        })
        .collect();
    let mut observe = |sensors: &[LocatorSensor]| -> Vec<Term> {
        sensors
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let a = Aoa::from_point_in_sensor(&s.pose.point_in_sensor(&tag)).unwrap();
                Term::Aoa {
                    sensor: i,
                    measured: Aoa::new(
                        a.azimuth_rad + 0.01 * rng.normal(),
                        a.elevation_rad + 0.01 * rng.normal(),
                    ),
                }
            })
            .collect()
    };
    let (t4, t50) = (observe(&four), observe(&fifty));
    let options = FixOptions::default();
    assert!((locate(&four, &t4, &options).position_m.unwrap() - tag).norm() < 0.3);
    assert!((locate(&fifty, &t50, &options).position_m.unwrap() - tag).norm() < 0.3);
    let fixes: Vec<EvalFix> = (0..10_000)
        .map(|k| EvalFix {
            method: "flexible".into(),
            point: "P".into(),
            time_s: None,
            truth: tag,
            estimate: (k % 100 != 0).then(|| {
                tag + Vector3::new(
                    0.05 * rng.normal(),
                    0.05 * rng.normal(),
                    0.05 * rng.normal(),
                )
            }),
            sensors_used: Vec::new(),
            termination: if k % 100 != 0 {
                FixTermination::Converged
            } else {
                FixTermination::NoDescent
            },
            granularity: Granularity::Sample,
            terms: boresight::locate::Terms::Aoa,
        })
        .collect();
    // Two pose sets' 10 000 fixes each at 50 places, for the verdict's bootstrap.
    let at_places = |method: &str, scale: f64, rng: &mut Rng| -> Vec<EvalFix> {
        (0..10_000)
            .map(|k| {
                let truth = tag + Vector3::new((k % 50) as f64 * 0.2, 0.0, 0.0);
                EvalFix {
                    method: method.into(),
                    point: format!("P{}", k % 50),
                    time_s: None,
                    truth,
                    estimate: Some(truth + Vector3::new(scale * rng.normal(), 0.0, 0.0)),
                    sensors_used: Vec::new(),
                    termination: FixTermination::Converged,
                    granularity: Granularity::Sample,
                    terms: boresight::locate::Terms::Aoa,
                }
            })
            .collect()
    };
    let mut two_sets = at_places("flexible", 0.05, &mut rng);
    two_sets.extend(at_places("manual", 0.5, &mut rng));
    let methods = vec![
        summarize("flexible", &two_sets[..10_000]),
        summarize("manual", &two_sets[10_000..]),
    ];
    let mut g = c.benchmark_group("locate");
    g.bench_function("baseline_triangulate_4_sensors", |b| {
        b.iter(|| triangulate(black_box(&four), black_box(&t4), None))
    });
    g.bench_function("fix_4_sensors", |b| {
        b.iter(|| locate(black_box(&four), black_box(&t4), &options))
    });
    g.bench_function("fix_50_sensors", |b| {
        b.iter(|| locate(black_box(&fifty), black_box(&t50), &options))
    });
    g.bench_function("percentiles_10000_fixes", |b| {
        b.iter(|| summarize("flexible", black_box(&fixes)))
    });
    g.bench_function("verdict_2x10000_fixes_50_places", |b| {
        b.iter(|| compare_with_manual(black_box(&methods), black_box(&two_sets)))
    });
    g.finish();
}

criterion_group!(benches, one_sensor, initialise_bench, site, locate_bench);
criterion_main!(benches);
