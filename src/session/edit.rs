//! Edits of a project and their inverses.
//!
//! Every change a user makes is an [`Edit`]. [`Edit::apply`] checks it, changes the project and
//! returns the edit that undoes it, so undo/redo is a stack of inverse edits (no project
//! snapshots: a 200-sensor site with 600 000 samples is never copied for a drag).

use crate::model::{Project, SampleSeries, Sensor, SurveyPoint, TdoaSeries};
use crate::solve::SolverSettings;

/// One change to a project.
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    /// Replace the sensor at `index` (rough pose, label, fixed set, FOV, cable offset or id; a
    /// new id is carried over to the sensor's samples).
    SetSensor {
        /// Position in `Project::sensors`.
        index: usize,
        /// The new value.
        sensor: Box<Sensor>,
    },
    /// Insert a sensor (and, when undoing a delete, its samples).
    InsertSensor {
        /// Position in `Project::sensors`.
        index: usize,
        /// The sensor.
        sensor: Box<Sensor>,
        /// Sample series restored with it, with their positions in `Project::samples`.
        samples: Vec<(usize, SampleSeries)>,
        /// TDOA series restored with it (as sensor or reference), with their positions in
        /// `Project::tdoa`.
        tdoa: Vec<(usize, TdoaSeries)>,
    },
    /// Delete the sensor at `index` with its samples and the TDOA series it is in.
    RemoveSensor {
        /// Position in `Project::sensors`.
        index: usize,
    },
    /// Replace the point at `index` (a new id is carried over to its samples).
    SetPoint {
        /// Position in `Project::points`.
        index: usize,
        /// The new value.
        point: SurveyPoint,
    },
    /// Insert a point (and, when undoing a delete, its samples).
    InsertPoint {
        /// Position in `Project::points`.
        index: usize,
        /// The point.
        point: SurveyPoint,
        /// Sample series restored with it, with their positions in `Project::samples`.
        samples: Vec<(usize, SampleSeries)>,
        /// TDOA series restored with it, with their positions in `Project::tdoa`.
        tdoa: Vec<(usize, TdoaSeries)>,
    },
    /// Delete the point at `index` with its samples and TDOA series.
    RemovePoint {
        /// Position in `Project::points`.
        index: usize,
    },
    /// Replace the solver settings.
    SetSettings(SolverSettings),
    /// Rename the project.
    SetName(String),
    /// Replace the project's correction maps and which map each sensor uses (importing a mesh,
    /// assigning or removing a map). Every map must build; every name used must exist.
    SetCorrections {
        /// The maps.
        maps: Vec<crate::model::CorrectionMap>,
        /// Per sensor (project order): the map it uses.
        sensor_maps: Vec<Option<String>>,
    },
    /// Append recorded samples at one point (live capture): each series' samples go after
    /// those of the (sensor, point) series already in the project, or start one. A sample
    /// without a time drops the series' times (times are kept only when every sample has one).
    AppendSamples {
        /// The point every series is at (it must exist).
        point: String,
        /// The new samples, one series per sensor (every sensor in the project).
        series: Vec<SampleSeries>,
    },
    /// Make the samples at `point` exactly `series` again: a series at the point is replaced
    /// by the one of its sensor (in place) or removed when `series` has none for it. The
    /// inverse of [`Edit::AppendSamples`], also of several merged into one recording; the
    /// series share their stored columns with the project they came from, so it is cheap.
    RestoreSamples {
        /// The point.
        point: String,
        /// Every series the point is to have.
        series: Vec<SampleSeries>,
    },
    /// Replace the whole project (import, new).
    ReplaceProject(Box<Project>),
    /// Several edits undone as one, applied in order.
    Batch(Vec<Edit>),
}

/// An edit that was refused; the project is unchanged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    /// No sensor or point at that index.
    #[error("no {what} at index {index}")]
    NoSuchIndex {
        /// "sensor" or "point".
        what: &'static str,
        /// The index.
        index: usize,
    },
    /// Ids must be unique and non-empty.
    #[error("{what} id '{id}' is already used")]
    DuplicateId {
        /// "sensor" or "point".
        what: &'static str,
        /// The id.
        id: String,
    },
    /// Ids must be non-empty.
    #[error("'{id}' is not a valid {what} id: an id cannot be empty")]
    BadId {
        /// "sensor" or "point".
        what: &'static str,
        /// The id.
        id: String,
    },
    /// A value is NaN or infinite, or out of range.
    #[error("{0}")]
    BadValue(String),
}

/// What an applied edit touched, so the live solve recomputes only that.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// Only this sensor's pose inputs (rough pose, fixed set): re-solve it.
    SensorPose(usize),
    /// This sensor's measurements (FOV, id): re-aggregate and re-solve it.
    SensorData(usize),
    /// A sensor was inserted at this index.
    SensorInserted(usize),
    /// The sensor at this index was removed.
    SensorRemoved(usize),
    /// A point's position or sigma changed: update observations, re-solve who sees it.
    PointMoved(String),
    /// Points or samples changed in a way that needs these sensors re-aggregated (by id).
    SensorsOfPoint(Vec<String>),
    /// Method or iteration settings changed: re-solve all.
    SolveSettings,
    /// Everything (aggregation settings, a new project).
    All,
    /// Nothing the solver needs (name, label).
    Nothing,
}

/// Ids must be non-empty (the same rule as [`Project::validate`]; CSV output quotes the rest).
/// The series at `point`, in project order (sharing their stored columns).
fn series_at(project: &Project, point: &str) -> Vec<SampleSeries> {
    project
        .samples
        .iter()
        .filter(|s| s.point == point)
        .cloned()
        .collect()
}

/// [`Edit::AppendSamples`]: checks every series first, so a refused edit changes nothing.
fn append_samples(
    project: &mut Project,
    point: String,
    series: Vec<SampleSeries>,
) -> Result<(Edit, Vec<Change>), EditError> {
    if project.point_index(&point).is_none() {
        return Err(EditError::BadValue(format!(
            "no point '{point}' to record samples at"
        )));
    }
    let half_pi = std::f64::consts::FRAC_PI_2;
    for s in &series {
        if s.point != point {
            return Err(EditError::BadValue(format!(
                "samples of sensor '{}' are at point '{}', not '{point}'",
                s.sensor, s.point
            )));
        }
        if project.sensor_index(&s.sensor).is_none() {
            return Err(EditError::BadValue(format!(
                "unknown sensor '{}' (not in the project)",
                s.sensor
            )));
        }
        let bad = s
            .azimuth_rad()
            .iter()
            .any(|a| !a.is_finite() || a.abs() > std::f64::consts::PI)
            || s.elevation_rad()
                .iter()
                .any(|e| !e.is_finite() || e.abs() > half_pi)
            || s.time_s().iter().any(|t| !t.is_finite());
        if bad {
            return Err(EditError::BadValue(format!(
                "sensor '{}': a sample is not finite or out of range (azimuth within ±180°, elevation within ±90°)",
                s.sensor
            )));
        }
    }
    let before = series_at(project, &point);
    let mut affected = Vec::new();
    for new in series.into_iter().filter(|s| !s.is_empty()) {
        affected.push(new.sensor.clone());
        let existing = project
            .samples
            .iter_mut()
            .find(|s| s.point == point && s.sensor == new.sensor);
        match existing {
            Some(s) => s.append(new.columns()),
            None => project.samples.push(new),
        }
    }
    Ok(restore_samples_inverse(point, before, affected))
}

/// The inverse of an edit of the samples at `point` (which were `before`) and what it changed:
/// the series of the `affected` sensors there.
fn restore_samples_inverse(
    point: String,
    before: Vec<SampleSeries>,
    mut affected: Vec<String>,
) -> (Edit, Vec<Change>) {
    affected.sort();
    affected.dedup();
    (
        Edit::RestoreSamples {
            point,
            series: before,
        },
        vec![Change::SensorsOfPoint(affected)],
    )
}

fn valid_id(id: &str) -> bool {
    !id.trim().is_empty()
}

fn check_sensor(project: &Project, sensor: &Sensor, skip: Option<usize>) -> Result<(), EditError> {
    if !valid_id(&sensor.id) {
        return Err(EditError::BadId {
            what: "sensor",
            id: sensor.id.clone(),
        });
    }
    if project
        .sensors
        .iter()
        .enumerate()
        .any(|(i, s)| Some(i) != skip && s.id == sensor.id)
    {
        return Err(EditError::DuplicateId {
            what: "sensor",
            id: sensor.id.clone(),
        });
    }
    // The same checks as loading a project, so whatever an edit accepts can be saved.
    sensor
        .check()
        .map_err(|e| EditError::BadValue(e.to_string()))
}

fn check_point(
    project: &Project,
    point: &SurveyPoint,
    skip: Option<usize>,
) -> Result<(), EditError> {
    if !valid_id(&point.id) {
        return Err(EditError::BadId {
            what: "point",
            id: point.id.clone(),
        });
    }
    if project
        .points
        .iter()
        .enumerate()
        .any(|(i, p)| Some(i) != skip && p.id == point.id)
    {
        return Err(EditError::DuplicateId {
            what: "point",
            id: point.id.clone(),
        });
    }
    point
        .check()
        .map_err(|e| EditError::BadValue(e.to_string()))
}

/// Sensors (ids) with samples at `point`.
fn sensors_seeing(project: &Project, point: &str) -> Vec<String> {
    let mut ids: Vec<String> = Vec::new();
    for s in project.samples.iter().filter(|s| s.point == point) {
        if !ids.contains(&s.sensor) {
            ids.push(s.sensor.clone());
        }
    }
    ids
}

/// Removes and returns the series matching `pred` with their positions, keeping the order of
/// the rest.
fn take_samples(
    project: &mut Project,
    pred: impl Fn(&SampleSeries) -> bool,
) -> Vec<(usize, SampleSeries)> {
    let mut taken = Vec::new();
    let mut kept = Vec::with_capacity(project.samples.len());
    for (i, s) in std::mem::take(&mut project.samples).into_iter().enumerate() {
        if pred(&s) {
            taken.push((i, s));
        } else {
            kept.push(s);
        }
    }
    project.samples = kept;
    taken
}

/// Puts series back at their positions (ascending), the inverse of [`take_samples`].
/// Removes the TDOA series `pred` selects, returning them with their positions.
fn take_tdoa(
    project: &mut Project,
    pred: impl Fn(&TdoaSeries) -> bool,
) -> Vec<(usize, TdoaSeries)> {
    let mut taken = Vec::new();
    let mut kept = Vec::with_capacity(project.tdoa.len());
    for (i, s) in std::mem::take(&mut project.tdoa).into_iter().enumerate() {
        if pred(&s) {
            taken.push((i, s));
        } else {
            kept.push(s);
        }
    }
    project.tdoa = kept;
    taken
}

/// Puts back TDOA series taken by [`take_tdoa`], at their old positions.
fn restore_tdoa(project: &mut Project, tdoa: Vec<(usize, TdoaSeries)>) {
    for (i, s) in tdoa {
        let at = i.min(project.tdoa.len());
        project.tdoa.insert(at, s);
    }
}

fn restore_samples(project: &mut Project, samples: Vec<(usize, SampleSeries)>) {
    for (i, s) in samples {
        let at = i.min(project.samples.len());
        project.samples.insert(at, s);
    }
}

impl Edit {
    /// True if applying the edit would change nothing (it then needs no undo step).
    pub fn is_noop(&self, project: &Project) -> bool {
        match self {
            // `solved` is derived (and may hold NaN σ): compare what the user edits.
            Edit::SetSensor { index, sensor } => project.sensors.get(*index).is_some_and(|s| {
                s.id == sensor.id
                    && s.label == sensor.label
                    && s.rough_pose == sensor.rough_pose
                    && s.rough_known == sensor.rough_known
                    && s.fixed == sensor.fixed
                    && s.cable_offset_m == sensor.cable_offset_m
                    && s.fov == sensor.fov
                    && s.correction == sensor.correction
            }),
            Edit::SetPoint { index, point } => project.points.get(*index) == Some(point),
            Edit::SetSettings(settings) => &project.settings == settings,
            Edit::SetName(name) => &project.name == name,
            Edit::SetCorrections { maps, sensor_maps } => {
                &project.correction_maps == maps
                    && project.sensors.len() == sensor_maps.len()
                    && project
                        .sensors
                        .iter()
                        .zip(sensor_maps)
                        .all(|(s, m)| &s.correction == m)
            }
            Edit::Batch(edits) => edits.iter().all(|e| e.is_noop(project)),
            Edit::AppendSamples { series, .. } => series.iter().all(SampleSeries::is_empty),
            _ => false,
        }
    }

    /// The edit that gives a project `target`'s correction maps and sensor assignments (e.g.
    /// [`crate::io::MeshImport::applied_to`] of the open project: an imported mesh).
    pub fn corrections_of(target: &Project) -> Self {
        Edit::SetCorrections {
            maps: target.correction_maps.clone(),
            sensor_maps: target
                .sensors
                .iter()
                .map(|s| s.correction.clone())
                .collect(),
        }
    }

    /// Checks the edit against `project`, applies it and returns its inverse with what changed.
    /// A refused edit leaves the project exactly as it was.
    pub fn apply(self, project: &mut Project) -> Result<(Edit, Vec<Change>), EditError> {
        match self {
            Edit::SetSensor { index, sensor } => {
                let old = project.sensors.get(index).ok_or(EditError::NoSuchIndex {
                    what: "sensor",
                    index,
                })?;
                check_sensor(project, &sensor, Some(index))?;
                let renamed = old.id != sensor.id;
                if let Some(name) = &sensor.correction
                    && project.correction_map(name).is_none()
                {
                    return Err(EditError::BadValue(format!(
                        "sensor '{}': the project has no correction map '{name}'",
                        sensor.id
                    )));
                }
                let data_changed =
                    renamed || old.fov != sensor.fov || old.correction != sensor.correction;
                if renamed {
                    for s in project.samples.iter_mut().filter(|s| s.sensor == old.id) {
                        s.sensor = sensor.id.clone();
                    }
                    for t in &mut project.tdoa {
                        if t.sensor == old.id {
                            t.sensor = sensor.id.clone();
                        }
                        if t.reference == old.id {
                            t.reference = sensor.id.clone();
                        }
                    }
                }
                // A cable offset is a start value (or held value) of the site adjustment.
                let pose_changed = old.rough_pose != sensor.rough_pose
                    || old.rough_known != sensor.rough_known
                    || old.fixed != sensor.fixed
                    || old.cable_offset_m != sensor.cable_offset_m;
                let old = std::mem::replace(&mut project.sensors[index], *sensor);
                let change = if data_changed {
                    Change::SensorData(index)
                } else if pose_changed {
                    Change::SensorPose(index)
                } else {
                    Change::Nothing
                };
                Ok((
                    Edit::SetSensor {
                        index,
                        sensor: Box::new(old),
                    },
                    vec![change],
                ))
            }
            Edit::InsertSensor {
                index,
                sensor,
                samples,
                tdoa,
            } => {
                if index > project.sensors.len() {
                    return Err(EditError::NoSuchIndex {
                        what: "sensor",
                        index,
                    });
                }
                check_sensor(project, &sensor, None)?;
                if let Some((_, bad)) = samples
                    .iter()
                    .find(|(_, s)| s.sensor != sensor.id || project.point_index(&s.point).is_none())
                {
                    return Err(EditError::BadValue(format!(
                        "samples of sensor {} at point {} do not belong to the inserted sensor",
                        bad.sensor, bad.point
                    )));
                }
                project.sensors.insert(index, *sensor);
                restore_samples(project, samples);
                restore_tdoa(project, tdoa);
                Ok((
                    Edit::RemoveSensor { index },
                    vec![Change::SensorInserted(index)],
                ))
            }
            Edit::RemoveSensor { index } => {
                if index >= project.sensors.len() {
                    return Err(EditError::NoSuchIndex {
                        what: "sensor",
                        index,
                    });
                }
                let sensor = project.sensors.remove(index);
                let samples = take_samples(project, |s| s.sensor == sensor.id);
                let tdoa = take_tdoa(project, |t| {
                    t.sensor == sensor.id || t.reference == sensor.id
                });
                Ok((
                    Edit::InsertSensor {
                        index,
                        sensor: Box::new(sensor),
                        samples,
                        tdoa,
                    },
                    vec![Change::SensorRemoved(index)],
                ))
            }
            Edit::SetPoint { index, point } => {
                let old = project.points.get(index).ok_or(EditError::NoSuchIndex {
                    what: "point",
                    index,
                })?;
                check_point(project, &point, Some(index))?;
                let change = if old.id != point.id
                    || old.role != point.role
                    || old.surveyed != point.surveyed
                {
                    Change::SensorsOfPoint(sensors_seeing(project, &old.id))
                } else if old.point_in_world != point.point_in_world || old.sigma_m != point.sigma_m
                {
                    Change::PointMoved(point.id.clone())
                } else {
                    Change::Nothing
                };
                if old.id != point.id {
                    let old_id = old.id.clone();
                    for s in project.samples.iter_mut().filter(|s| s.point == old_id) {
                        s.point = point.id.clone();
                    }
                    for t in project.tdoa.iter_mut().filter(|t| t.point == old_id) {
                        t.point = point.id.clone();
                    }
                }
                let old = std::mem::replace(&mut project.points[index], point);
                Ok((Edit::SetPoint { index, point: old }, vec![change]))
            }
            Edit::InsertPoint {
                index,
                point,
                samples,
                tdoa,
            } => {
                if index > project.points.len() {
                    return Err(EditError::NoSuchIndex {
                        what: "point",
                        index,
                    });
                }
                check_point(project, &point, None)?;
                if let Some((_, bad)) = samples
                    .iter()
                    .find(|(_, s)| s.point != point.id || project.sensor_index(&s.sensor).is_none())
                {
                    return Err(EditError::BadValue(format!(
                        "samples of sensor {} at point {} do not belong to the inserted point",
                        bad.sensor, bad.point
                    )));
                }
                let id = point.id.clone();
                project.points.insert(index, point);
                restore_samples(project, samples);
                restore_tdoa(project, tdoa);
                let change = Change::SensorsOfPoint(sensors_seeing(project, &id));
                Ok((Edit::RemovePoint { index }, vec![change]))
            }
            Edit::RemovePoint { index } => {
                if index >= project.points.len() {
                    return Err(EditError::NoSuchIndex {
                        what: "point",
                        index,
                    });
                }
                let affected = sensors_seeing(project, &project.points[index].id);
                let point = project.points.remove(index);
                let samples = take_samples(project, |s| s.point == point.id);
                let tdoa = take_tdoa(project, |t| t.point == point.id);
                Ok((
                    Edit::InsertPoint {
                        index,
                        point,
                        samples,
                        tdoa,
                    },
                    vec![Change::SensorsOfPoint(affected)],
                ))
            }
            Edit::SetSettings(settings) => {
                settings.validate().map_err(EditError::BadValue)?;
                let old = std::mem::replace(&mut project.settings, settings);
                let change = if old.aggregation != settings.aggregation
                    || old.apply_corrections != settings.apply_corrections
                {
                    Change::All
                } else if old != settings {
                    Change::SolveSettings
                } else {
                    Change::Nothing
                };
                Ok((Edit::SetSettings(old), vec![change]))
            }
            Edit::SetName(name) => {
                let old = std::mem::replace(&mut project.name, name);
                Ok((Edit::SetName(old), vec![Change::Nothing]))
            }
            Edit::SetCorrections { maps, sensor_maps } => {
                if sensor_maps.len() != project.sensors.len() {
                    return Err(EditError::BadValue(format!(
                        "{} sensor map choices for {} sensors",
                        sensor_maps.len(),
                        project.sensors.len()
                    )));
                }
                for m in &maps {
                    crate::correction::MeshMap::build(m).map_err(|e| {
                        EditError::BadValue(format!("correction map '{}': {e}", m.name))
                    })?;
                }
                for (k, m) in maps.iter().enumerate() {
                    if maps[..k].iter().any(|o| o.name == m.name) {
                        return Err(EditError::BadValue(format!(
                            "correction map name '{}' is used twice",
                            m.name
                        )));
                    }
                }
                for (s, name) in project.sensors.iter().zip(&sensor_maps) {
                    if let Some(name) = name
                        && !maps.iter().any(|m| &m.name == name)
                    {
                        return Err(EditError::BadValue(format!(
                            "sensor '{}': no correction map '{name}'",
                            s.id
                        )));
                    }
                }
                let old_maps = std::mem::replace(&mut project.correction_maps, maps);
                let old_sensor_maps = project
                    .sensors
                    .iter_mut()
                    .zip(sensor_maps)
                    .map(|(s, m)| std::mem::replace(&mut s.correction, m))
                    .collect();
                Ok((
                    Edit::SetCorrections {
                        maps: old_maps,
                        sensor_maps: old_sensor_maps,
                    },
                    vec![Change::All],
                ))
            }
            Edit::AppendSamples { point, series } => append_samples(project, point, series),
            Edit::RestoreSamples { point, series } => {
                let before = series_at(project, &point);
                let mut affected: Vec<String> = before.iter().map(|s| s.sensor.clone()).collect();
                let mut wanted: std::collections::HashMap<String, SampleSeries> =
                    series.into_iter().map(|s| (s.sensor.clone(), s)).collect();
                let mut k = 0;
                while k < project.samples.len() {
                    if project.samples[k].point != point {
                        k += 1;
                        continue;
                    }
                    match wanted.remove(&project.samples[k].sensor) {
                        Some(s) => {
                            project.samples[k] = s;
                            k += 1;
                        }
                        None => {
                            project.samples.remove(k);
                        }
                    }
                }
                let mut rest: Vec<SampleSeries> = wanted.into_values().collect();
                rest.sort_by(|a, b| a.sensor.cmp(&b.sensor));
                affected.extend(rest.iter().map(|s| s.sensor.clone()));
                project.samples.extend(rest);
                Ok(restore_samples_inverse(point, before, affected))
            }
            Edit::ReplaceProject(new) => {
                new.validate()
                    .map_err(|e| EditError::BadValue(e.to_string()))?;
                let old = std::mem::replace(project, *new);
                Ok((Edit::ReplaceProject(Box::new(old)), vec![Change::All]))
            }
            Edit::Batch(edits) => {
                let mut inverses = Vec::with_capacity(edits.len());
                let mut changes = Vec::new();
                for edit in edits {
                    match edit.apply(project) {
                        Ok((inverse, c)) => {
                            inverses.push(inverse);
                            changes.extend(c);
                        }
                        Err(e) => {
                            // Roll back what was applied so the project is unchanged.
                            for inverse in inverses.into_iter().rev() {
                                let _ = inverse.apply(project);
                            }
                            return Err(e);
                        }
                    }
                }
                inverses.reverse();
                Ok((Edit::Batch(inverses), changes))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::example_project;

    #[test]
    fn marking_a_rough_pose_unknown_is_an_edit() {
        let project = example_project().unwrap();
        let mut sensor = project.sensors[0].clone();
        sensor.rough_known = crate::model::RoughKnown::NONE;
        let edit = Edit::SetSensor {
            index: 0,
            sensor: Box::new(sensor),
        };
        assert!(!edit.is_noop(&project));
    }

    #[test]
    fn every_edit_is_undone_by_its_inverse() {
        let original = example_project().unwrap();
        let mut sensor = original.sensors[1].clone();
        sensor.id = "S2-renamed".into();
        sensor.rough_pose.yaw_rad += 0.2;
        let mut point = original.points[3].clone();
        point.id = "P-new".into();
        point.point_in_world.x += 0.5;
        let edits = vec![
            Edit::SetSensor {
                index: 1,
                sensor: Box::new(sensor),
            },
            Edit::RemoveSensor { index: 0 },
            Edit::SetPoint { index: 3, point },
            Edit::RemovePoint { index: 5 },
            Edit::SetName("other".into()),
            Edit::Batch(vec![
                Edit::RemoveSensor { index: 2 },
                Edit::RemovePoint { index: 0 },
            ]),
        ];
        for edit in edits {
            let mut project = original.clone();
            let (inverse, _) = edit.clone().apply(&mut project).unwrap();
            assert_ne!(project, original, "{edit:?} changed nothing");
            project.validate().unwrap();
            inverse.apply(&mut project).unwrap();
            assert_eq!(project, original, "{edit:?}");
        }
    }

    #[test]
    fn refused_edits_change_nothing() {
        let original = example_project().unwrap();
        let mut dup = original.sensors[1].clone();
        dup.id = original.sensors[0].id.clone();
        let mut nan = original.sensors[1].clone();
        nan.rough_pose.pitch_rad = f64::NAN;
        // Beyond what a project file may hold: an edit must not create an unsavable project.
        let mut steep = original.sensors[1].clone();
        steep.rough_pose.pitch_rad = (-95f64).to_radians();
        let mut bad_id = original.points[0].clone();
        bad_id.id = "  ".into();
        let cases = vec![
            Edit::SetSensor {
                index: 1,
                sensor: Box::new(dup),
            },
            Edit::SetSensor {
                index: 1,
                sensor: Box::new(nan),
            },
            Edit::SetSensor {
                index: 1,
                sensor: Box::new(steep),
            },
            Edit::SetSensor {
                index: 99,
                sensor: Box::new(original.sensors[0].clone()),
            },
            Edit::SetPoint {
                index: 0,
                point: bad_id,
            },
            Edit::RemovePoint { index: 99 },
            // The second edit fails: the first must be rolled back.
            Edit::Batch(vec![
                Edit::RemoveSensor { index: 0 },
                Edit::RemoveSensor { index: 99 },
            ]),
        ];
        for edit in cases {
            let mut project = original.clone();
            assert!(
                edit.clone().apply(&mut project).is_err(),
                "{edit:?} was accepted"
            );
            assert_eq!(project, original, "{edit:?}");
        }
    }
}
