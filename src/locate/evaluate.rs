//! Accuracy evaluation (thesis ch. 4.2.3, Table 4.4): locate the tag at points whose true
//! position is known, with the poses of each calibration method, and report the XY and 3D
//! error percentiles.
//!
//! The points are the project's `test` points; without any, each calibration point in turn is
//! left out (leave-one-out): every method calibrates without it, then the point is located with
//! those poses, so no point ever influences the poses that locate it. A fix that fails counts
//! as an error larger than any other (CONVENTIONS, as in the thesis) and is reported in
//! `failed`. A sensor is used only where its pose is trustworthy (status `ok`); the rough poses
//! as entered ("manual") are always used. Every pose set is located on the same epochs (formed
//! from all sensors' samples), so one that loses sensors loses fixes, counted as failures.

use nalgebra::Vector3;

use crate::geometry::Pose;
use crate::model::{Project, Role};
use crate::sim::percentile;
use crate::solve::{Method, SiteData, Status, solve_sensor};

use super::{Epoch, FixOptions, LocatorSensor, Term, form_epochs, locate};

/// One set of sensor poses to evaluate (per project sensor; `None` = not usable).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSet {
    /// `flexible`, `single-point`, `multi-point-median`, `manual` or a file stem.
    pub name: String,
    /// Per sensor, in project order.
    pub poses: Vec<Option<Pose>>,
}

/// One evaluated fix.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalFix {
    /// Pose set name.
    pub method: String,
    /// Point id.
    pub point: String,
    /// Epoch time, if the samples have times.
    pub time_s: Option<f64>,
    /// The surveyed position.
    pub truth: Vector3<f64>,
    /// The fix, or `None` if it failed.
    pub estimate: Option<Vector3<f64>>,
    /// Sensors the fix used.
    pub sensors_used: Vec<String>,
}

impl EvalFix {
    /// Horizontal error (m); infinite for a failed fix.
    pub fn error_xy_m(&self) -> f64 {
        self.estimate.map_or(f64::INFINITY, |e| {
            (e.x - self.truth.x).hypot(e.y - self.truth.y)
        })
    }

    /// 3D error (m); infinite for a failed fix.
    pub fn error_xyz_m(&self) -> f64 {
        self.estimate
            .map_or(f64::INFINITY, |e| (e - self.truth).norm())
    }
}

/// Percentiles of one pose set.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodAccuracy {
    /// Pose set name.
    pub name: String,
    /// Fixes attempted.
    pub fixes: usize,
    /// Fixes that failed.
    pub failed: usize,
    /// XY error at 50, 90, 95 % (m; infinite when failures reach that share).
    pub xy_m: [f64; 3],
    /// 3D error at 50, 90, 95 % (m).
    pub xyz_m: [f64; 3],
}

/// Which points were located.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Holdout {
    /// The project's test points.
    TestPoints,
    /// Each calibration point, left out of the calibration that locates it.
    LeaveOneOut,
}

/// The evaluation of every pose set on the same points.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Which points.
    pub holdout: Holdout,
    /// Every fix of every pose set.
    pub fixes: Vec<EvalFix>,
    /// Per pose set, in evaluation order.
    pub methods: Vec<MethodAccuracy>,
    /// Every other pose set against the rough poses (see [`super::Verdict`]), except those in
    /// `not_held_out`.
    pub versus_manual: Vec<super::Comparison>,
    /// Pose sets the located points were not held out from (saved pose files in
    /// leave-one-out: they were calibrated with every point), so never compared or
    /// recommended.
    pub not_held_out: Vec<String>,
}

/// Evaluation options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalOptions {
    /// The fix options (e.g. a known tag height).
    pub fix: FixOptions,
    /// Samples of different sensors within this many seconds form one epoch.
    pub epoch_tolerance_s: f64,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            fix: FixOptions::default(),
            epoch_tolerance_s: 0.25,
        }
    }
}

/// Each sensor's angle noise: the median sample spread of its aggregated pairs (0.01 rad if
/// it has none).
fn sensor_sigmas(data: &SiteData) -> Vec<f64> {
    data.sensors
        .iter()
        .map(|d| {
            let mut spreads: Vec<f64> = d
                .observations
                .iter()
                .chain(&d.test_observations)
                .filter_map(|o| o.aggregate.as_ref())
                .map(|a| 0.5 * (a.spread_rad[0] + a.spread_rad[1]))
                .filter(|s| s.is_finite() && *s > 0.0)
                .collect();
            if spreads.is_empty() {
                0.01
            } else {
                percentile(&mut spreads, 0.5)
            }
        })
        .collect()
}

/// The calibrated pose sets (flexible, single point, multi-point median) with `holdout` left
/// out of every sensor's calibration, then the rough poses ("manual").
pub fn pose_sets(project: &Project, data: &SiteData, holdout: Option<&str>) -> Vec<PoseSet> {
    let mut sets = Vec::new();
    for method in [
        Method::Flexible,
        Method::SinglePoint,
        Method::MultiPointMedian,
    ] {
        let mut settings = project.settings;
        settings.method = method;
        let poses = project
            .sensors
            .iter()
            .zip(&data.sensors)
            .map(|(sensor, d)| {
                // Copied only to leave a point out.
                let d = match holdout {
                    Some(q) => {
                        let mut without = d.clone();
                        without.observations.retain(|o| &*o.point != q);
                        std::borrow::Cow::Owned(without)
                    }
                    None => std::borrow::Cow::Borrowed(d),
                };
                let r = solve_sensor(sensor, &d, &settings);
                (r.status() == Status::Ok).then_some(r.pose)
            })
            .collect();
        sets.push(PoseSet {
            name: method.name().into(),
            poses,
        });
    }
    sets.push(PoseSet {
        name: "manual".into(),
        poses: project.sensors.iter().map(|s| Some(s.rough_pose)).collect(),
    });
    sets
}

/// The epochs of point `point_index`, from every sensor's samples whatever a pose set can use:
/// every pose set is judged on the same epochs, and one it cannot locate (its usable sensors
/// did not see the tag then) is a failed fix, not a fix that never happened.
pub fn point_epochs(project: &Project, point_index: usize, options: &EvalOptions) -> Vec<Epoch> {
    let point = &project.points[point_index];
    let series: Vec<_> = project
        .samples
        .iter()
        .filter(|s| s.point == point.id && project.sensor_index(&s.sensor).is_some())
        .collect();
    let min_bearings = if options.fix.known_z_m.is_some() {
        1
    } else {
        2
    };
    form_epochs(&point.id, &series, options.epoch_tolerance_s, min_bearings)
}

/// Locates `epochs` (of point `point_index`, see [`point_epochs`]) with `set`.
pub fn locate_epochs(
    project: &Project,
    set: &PoseSet,
    sigmas: &[f64],
    point_index: usize,
    epochs: &[Epoch],
    options: &EvalOptions,
) -> Vec<EvalFix> {
    let point = &project.points[point_index];
    let locators: Vec<LocatorSensor> = project
        .sensors
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            set.poses
                .get(i)
                .copied()
                .flatten()
                .map(|pose| LocatorSensor {
                    id: s.id.clone(),
                    pose,
                    sigma_rad: sigmas.get(i).copied().unwrap_or(0.01),
                    fov: s.fov,
                })
        })
        .collect();
    epochs
        .iter()
        .map(|epoch| {
            let terms: Vec<Term> = epoch
                .bearings
                .iter()
                .filter_map(|(id, aoa)| {
                    locators
                        .iter()
                        .position(|l| &l.id == id)
                        .map(|k| Term::Aoa {
                            sensor: k,
                            measured: *aoa,
                        })
                })
                .collect();
            let fix = locate(&locators, &terms, &options.fix);
            EvalFix {
                method: set.name.clone(),
                point: point.id.clone(),
                time_s: epoch.time_s,
                truth: point.point_in_world,
                estimate: fix.position_m,
                sensors_used: fix.used.iter().map(|&k| locators[k].id.clone()).collect(),
            }
        })
        .collect()
}

/// The percentiles of one pose set's fixes.
pub fn summarize(name: &str, fixes: &[EvalFix]) -> MethodAccuracy {
    let mut xy: Vec<f64> = fixes.iter().map(EvalFix::error_xy_m).collect();
    let mut xyz: Vec<f64> = fixes.iter().map(EvalFix::error_xyz_m).collect();
    let q = |v: &mut Vec<f64>| {
        if v.is_empty() {
            [f64::NAN; 3]
        } else {
            [percentile(v, 0.5), percentile(v, 0.9), percentile(v, 0.95)]
        }
    };
    MethodAccuracy {
        name: name.to_owned(),
        fixes: fixes.len(),
        failed: fixes.iter().filter(|f| f.estimate.is_none()).count(),
        xy_m: q(&mut xy),
        xyz_m: q(&mut xyz),
    }
}

/// Evaluates every method (and `extra` pose sets) on the same points: the test points, or
/// leave-one-out over the calibration points when there are none.
pub fn evaluate(
    project: &Project,
    data: &SiteData,
    extra: &[PoseSet],
    options: &EvalOptions,
) -> Evaluation {
    let sigmas = sensor_sigmas(data);
    let has_samples = |id: &str| {
        project
            .samples
            .iter()
            .any(|s| s.point == id && !s.is_empty())
    };
    let tests: Vec<usize> = (0..project.points.len())
        .filter(|&i| project.points[i].role == Role::Test && has_samples(&project.points[i].id))
        .collect();
    let mut fixes = Vec::new();
    let mut names: Vec<String> = Vec::new();
    let holdout = if tests.is_empty() {
        Holdout::LeaveOneOut
    } else {
        Holdout::TestPoints
    };
    match holdout {
        Holdout::TestPoints => {
            let mut sets = pose_sets(project, data, None);
            sets.extend(extra.iter().cloned());
            let epochs: Vec<Vec<Epoch>> = tests
                .iter()
                .map(|&i| point_epochs(project, i, options))
                .collect();
            for set in &sets {
                names.push(set.name.clone());
                for (&i, epochs) in tests.iter().zip(&epochs) {
                    fixes.extend(locate_epochs(project, set, &sigmas, i, epochs, options));
                }
            }
        }
        Holdout::LeaveOneOut => {
            let calibration: Vec<usize> = (0..project.points.len())
                .filter(|&i| {
                    project.points[i].role == Role::Calibration
                        && has_samples(&project.points[i].id)
                })
                .collect();
            for &i in &calibration {
                let mut sets = pose_sets(project, data, Some(&project.points[i].id));
                // Saved pose sets were made with every point: they are evaluated as they are.
                sets.extend(extra.iter().cloned());
                let epochs = point_epochs(project, i, options);
                for set in &sets {
                    if !names.contains(&set.name) {
                        names.push(set.name.clone());
                    }
                    fixes.extend(locate_epochs(project, set, &sigmas, i, &epochs, options));
                }
            }
        }
    }
    let methods: Vec<MethodAccuracy> = names
        .iter()
        .map(|n| {
            let own: Vec<EvalFix> = fixes.iter().filter(|f| &f.method == n).cloned().collect();
            summarize(n, &own)
        })
        .collect();
    let not_held_out: Vec<String> = match holdout {
        Holdout::TestPoints => Vec::new(),
        Holdout::LeaveOneOut => extra.iter().map(|p| p.name.clone()).collect(),
    };
    let compared: Vec<MethodAccuracy> = methods
        .iter()
        .filter(|m| !not_held_out.contains(&m.name))
        .cloned()
        .collect();
    let versus_manual = super::verdict::compare_with_manual(&compared, &fixes);
    Evaluation {
        holdout,
        fixes,
        methods,
        versus_manual,
        not_held_out,
    }
}
