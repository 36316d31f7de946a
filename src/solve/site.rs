//! A whole project: aggregate every (sensor, point) pair once, then solve each sensor.
//!
//! Aggregation is the expensive part (it touches every raw sample), so [`SiteData`] keeps its
//! result per sensor; re-solving one sensor after its rough pose or fixed set changed costs one
//! [`solve_sensor`] call, and editing one sensor's samples needs only
//! [`SiteData::aggregate_sensor`] for that sensor.
//!
//! Raw samples go through the sensor's correction map ([`crate::correction`]) before they are
//! aggregated, when it names one and the project's `apply_corrections` is on: everything built
//! on [`SiteData`] sees corrected angles, and [`SensorData::correction`] says which map was
//! applied and how many samples lay outside its mesh.

use std::collections::HashMap;

use crate::aggregate::PairAggregate;
use crate::correction::Corrections;
use crate::model::{Project, Role, SampleSeries, Sensor, SolvedPose};

use super::{
    Method, Observation, PointResidual, RejectReason, RejectedPoint, SolveReport, SolverSettings,
    solve_multi_point_median, solve_single_point,
};

/// One sensor's aggregated measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorData {
    /// Sensor id.
    pub sensor: String,
    /// Calibration points with a usable measurement, in project order.
    pub observations: Vec<Observation>,
    /// Test points with a usable measurement (used only to evaluate accuracy).
    pub test_observations: Vec<Observation>,
    /// Calibration points that had samples but no usable measurement.
    pub rejected: Vec<RejectedPoint>,
    /// Points that are not surveyed, with a usable measurement: `point_in_world` is only their
    /// start value, so the pose solvers never see them; the site adjustment
    /// ([`crate::adjust`]) estimates them with the sensors.
    pub unsurveyed_observations: Vec<Observation>,
    /// The angle correction applied to the raw samples before aggregation.
    pub correction: CorrectionUse,
}

/// Which correction a sensor's samples went through, and how many fell outside its map.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum CorrectionUse {
    /// Raw angles (no map, or corrections switched off).
    #[default]
    None,
    /// Corrected with a mesh map.
    Mesh {
        /// The map's name.
        map: String,
        /// Samples corrected.
        samples: usize,
        /// Of those, samples outside the mesh (correction held at its edge).
        extrapolated: usize,
        /// `(point, samples outside the mesh)` for points with any.
        extrapolated_points: Vec<(String, usize)>,
    },
    /// The sensor's map could not be built: its samples are used raw, and reports say so.
    Failed {
        /// The map's name.
        map: String,
        /// Why it could not be built.
        message: String,
    },
}

impl SensorData {
    /// The test points' residuals at `pose` (`used` = false): how well a pose calibrated
    /// without them predicts what the sensor measured there. Points behind the sensor at that
    /// pose have no image-plane position and are left out.
    pub fn held_out_residuals(&self, pose: &crate::geometry::Pose) -> Vec<PointResidual> {
        self.test_observations
            .iter()
            .filter_map(|o| {
                let predicted_image = crate::geometry::ImagePoint::from_point_in_sensor(
                    &pose.point_in_sensor(&o.point_in_world),
                )
                .ok()?;
                Some(PointResidual {
                    point: o.point.clone(),
                    used: false,
                    measured: o.measured,
                    measured_image: o.measured_image,
                    predicted_image,
                })
            })
            .collect()
    }
}

/// Every sensor's aggregated measurements, in project sensor order.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteData {
    /// Per sensor, same order as `Project::sensors`.
    pub sensors: Vec<SensorData>,
}

fn series_by_sensor(project: &Project) -> HashMap<&str, Vec<&SampleSeries>> {
    let mut map: HashMap<&str, Vec<&SampleSeries>> = HashMap::new();
    for s in &project.samples {
        map.entry(s.sensor.as_str()).or_default().push(s);
    }
    map
}

/// Point ids → their index in `project.points` (built once per aggregation).
fn point_indices(project: &Project) -> HashMap<&str, usize> {
    project
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| (p.id.as_str(), i))
        .collect()
}

/// One sensor's observations, in project point order. Only the sensor's own series are
/// visited, so a whole site costs O(samples), not O(sensors × points).
fn sensor_data(
    project: &Project,
    point_index: &HashMap<&str, usize>,
    corrections: &CorrectionsOrError,
    sensor_index: usize,
    series: &[&SampleSeries],
) -> SensorData {
    let sensor = &project.sensors[sensor_index];
    // Series in point order; several series of one pair are pooled.
    let mut indexed: Vec<(usize, &SampleSeries)> = series
        .iter()
        .filter_map(|s| point_index.get(s.point.as_str()).map(|&i| (i, *s)))
        .collect();
    indexed.sort_by_key(|(i, _)| *i);
    let mut by_point: Vec<(usize, Vec<&SampleSeries>)> = Vec::new();
    for (index, s) in indexed {
        match by_point.last_mut() {
            Some((last, list)) if *last == index => list.push(s),
            _ => by_point.push((index, vec![s])),
        }
    }
    let mut data = SensorData {
        sensor: sensor.id.clone(),
        observations: Vec::new(),
        test_observations: Vec::new(),
        rejected: Vec::new(),
        unsurveyed_observations: Vec::new(),
        correction: CorrectionUse::None,
    };
    let map = match corrections {
        Ok(c) => c.map(sensor_index).cloned(),
        Err(bad) => {
            if sensor.correction.as_deref() == Some(bad.map.as_str())
                && project.settings.apply_corrections
            {
                data.correction = CorrectionUse::Failed {
                    map: bad.map.clone(),
                    message: bad.error.to_string(),
                };
            }
            None
        }
    };
    let (mut corrected_total, mut extrapolated_total, mut extrapolated_points) =
        (0usize, 0usize, Vec::new());
    for (index, list) in &by_point {
        let point = &project.points[*index];
        let aggregate = if let Some(map) = &map {
            // Correct the raw samples (all series of the pair, pooled), then aggregate.
            let mut az = Vec::new();
            let mut el = Vec::new();
            let mut outside = 0usize;
            for s in list {
                for (&a, &e) in s.azimuth_rad().iter().zip(s.elevation_rad()) {
                    let c = map.correct(a, e);
                    az.push(c.azimuth_rad);
                    el.push(c.elevation_rad);
                    outside += usize::from(c.extrapolated);
                }
            }
            corrected_total += az.len();
            extrapolated_total += outside;
            if outside > 0 {
                extrapolated_points.push((point.id.as_str().to_owned(), outside));
            }
            crate::aggregate::aggregate_pair(&az, &el, &sensor.fov, &project.settings.aggregation)
        } else if list.len() == 1 {
            crate::aggregate::aggregate_pair(
                list[0].azimuth_rad(),
                list[0].elevation_rad(),
                &sensor.fov,
                &project.settings.aggregation,
            )
        } else {
            let az: Vec<f64> = list
                .iter()
                .flat_map(|s| s.azimuth_rad().iter().copied())
                .collect();
            let el: Vec<f64> = list
                .iter()
                .flat_map(|s| s.elevation_rad().iter().copied())
                .collect();
            crate::aggregate::aggregate_pair(&az, &el, &sensor.fov, &project.settings.aggregation)
        };
        let observation = aggregate
            .map_err(|none| {
                if none.samples_total > 0 && none.dropped_outside_fov == none.samples_total {
                    RejectReason::OutsideFov
                } else {
                    RejectReason::NoUsableSamples
                }
            })
            .and_then(|a: PairAggregate| {
                Observation::from_aggregate(point.id.clone(), point.point_in_world, a)
                    .map_err(|_| RejectReason::OutsideFov)
            });
        match (observation, point.role) {
            (Ok(o), _) if !point.surveyed => data.unsurveyed_observations.push(o),
            (Err(_), _) if !point.surveyed => {}
            (Ok(o), Role::Calibration) => data.observations.push(o),
            (Ok(o), Role::Test) => data.test_observations.push(o),
            (Err(reason), Role::Calibration) => data.rejected.push(RejectedPoint {
                point: point.id.as_str().into(),
                reason,
            }),
            (Err(_), Role::Test) => {}
        }
    }
    if let Some(map) = &map {
        data.correction = CorrectionUse::Mesh {
            map: map.name.clone(),
            samples: corrected_total,
            extrapolated: extrapolated_total,
            extrapolated_points,
        };
    }
    data
}

type CorrectionsOrError = Result<Corrections, crate::correction::BadMap>;

impl SiteData {
    /// Aggregates every pair of the project with its settings.
    pub fn aggregate(project: &Project) -> Self {
        let map = series_by_sensor(project);
        let point_index = point_indices(project);
        let corrections = Corrections::for_project(project);
        let sensors = project
            .sensors
            .iter()
            .enumerate()
            .map(|(i, s)| {
                sensor_data(
                    project,
                    &point_index,
                    &corrections,
                    i,
                    map.get(s.id.as_str()).map(Vec::as_slice).unwrap_or(&[]),
                )
            })
            .collect();
        Self { sensors }
    }

    /// Aggregates the sensors at `indices` (in that order), reading the samples once.
    pub fn aggregate_sensors(project: &Project, indices: &[usize]) -> Vec<SensorData> {
        let map = series_by_sensor(project);
        let point_index = point_indices(project);
        let corrections = Corrections::for_project(project);
        indices
            .iter()
            .filter_map(|&i| project.sensors.get(i).map(|s| (i, s)))
            .map(|(i, s)| {
                sensor_data(
                    project,
                    &point_index,
                    &corrections,
                    i,
                    map.get(s.id.as_str()).map(Vec::as_slice).unwrap_or(&[]),
                )
            })
            .collect()
    }

    /// Aggregates one sensor's pairs (after its samples or field of view changed).
    pub fn aggregate_sensor(project: &Project, sensor_index: usize) -> Option<SensorData> {
        let sensor = project.sensors.get(sensor_index)?;
        let series: Vec<&SampleSeries> = project
            .samples
            .iter()
            .filter(|s| s.sensor == sensor.id)
            .collect();
        Some(sensor_data(
            project,
            &point_indices(project),
            &Corrections::for_project(project),
            sensor_index,
            &series,
        ))
    }
}

/// Solves one sensor with the method of `settings`, from its rough pose; the flexible
/// calibration initialises automatically where the rough pose is missing or fails
/// ([`super::solve_flexible_auto`]). The baselines need a start too: without a complete
/// rough pose they start from the automatic initialisation's pose.
pub fn solve_sensor(sensor: &Sensor, data: &SensorData, settings: &SolverSettings) -> SolveReport {
    let mut report = match settings.method {
        Method::Flexible => super::solve_flexible_auto(sensor, &data.observations, settings),
        Method::SinglePoint | Method::MultiPointMedian => {
            let baseline = match settings.method {
                Method::SinglePoint => solve_single_point,
                _ => solve_multi_point_median,
            };
            if sensor.rough_known.is_complete() {
                baseline(
                    &sensor.rough_pose,
                    sensor.fixed,
                    &data.observations,
                    settings,
                )
            } else {
                let automatic = super::solve_flexible_auto(sensor, &data.observations, settings);
                if automatic.status() == super::Status::Ok {
                    let mut r =
                        baseline(&automatic.pose, sensor.fixed, &data.observations, settings);
                    r.initialisation = automatic.initialisation;
                    r
                } else {
                    automatic
                }
            }
        }
    };
    report.rejected_points.extend(data.rejected.iter().cloned());
    report
}

/// [`solve_sensor`] from the automatic initialisation whatever the rough pose (the app's
/// "Initialise automatically"; flexible calibration).
pub fn solve_sensor_automatic_data(
    sensor: &Sensor,
    data: &SensorData,
    settings: &SolverSettings,
) -> SolveReport {
    let mut report = super::solve_sensor_automatic(sensor, &data.observations, settings);
    report.rejected_points.extend(data.rejected.iter().cloned());
    report
}

/// One sensor's result.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorCalibration {
    /// Sensor id.
    pub sensor: String,
    /// The full report.
    pub report: SolveReport,
}

/// The result for a whole project.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteCalibration {
    /// Per sensor, in project order.
    pub sensors: Vec<SensorCalibration>,
}

impl SiteCalibration {
    /// Aggregates and solves every sensor of the project.
    pub fn run(project: &Project) -> Self {
        Self::from_data(project, &SiteData::aggregate(project))
    }

    /// Solves every sensor from already aggregated data.
    pub fn from_data(project: &Project, data: &SiteData) -> Self {
        let sensors = project
            .sensors
            .iter()
            .zip(&data.sensors)
            .map(|(sensor, d)| SensorCalibration {
                sensor: sensor.id.clone(),
                report: solve_sensor(sensor, d, &project.settings),
            })
            .collect();
        Self { sensors }
    }

    /// True if every sensor's status is `ok`.
    pub fn all_ok(&self) -> bool {
        self.sensors
            .iter()
            .all(|s| s.report.status() == super::Status::Ok)
    }

    /// Stores each sensor's solution in the project.
    pub fn store_in(&self, project: &mut Project) {
        for (sensor, cal) in project.sensors.iter_mut().zip(&self.sensors) {
            let r = &cal.report;
            sensor.solved = Some(SolvedPose {
                pose: r.pose,
                status: r.status(),
                method: r.method,
                sigma: r.sigma(),
                rms_rad: r.rms_rad(),
                iterations: r.iterations,
                cable_offset_m: None,
                sigma_cable_offset_m: None,
            });
        }
    }
}
