//! The in-situ correction of a whole project, next to [`crate::solve::SiteCalibration`].

use crate::model::{InSitu, Method, Project};
use crate::solve::{Observation, SiteCalibration, SiteData, Status, solve_flexible};

use super::{InSituError, InSituReport, JointMember, fit_group};

/// The in-situ outcome of one group of sensors.
#[derive(Debug, Clone, PartialEq)]
pub struct InSituGroup {
    /// The group's sensors (project indices).
    pub sensor_indices: Vec<usize>,
    /// Their ids.
    pub sensors: Vec<String>,
    /// The report, or why no fit could be made.
    pub outcome: Result<InSituReport, InSituError>,
}

/// The groups of `share` (project sensor indices): one per sensor, or one per correction-map
/// name (sensors without one form one group), in order of first appearance. Empty for `Off`.
pub fn in_situ_groups(project: &Project, share: InSitu) -> Vec<Vec<usize>> {
    match share {
        InSitu::Off => Vec::new(),
        InSitu::PerSensor => (0..project.sensors.len()).map(|i| vec![i]).collect(),
        InSitu::PerAntenna => {
            let mut keys: Vec<Option<&str>> = Vec::new();
            let mut groups: Vec<Vec<usize>> = Vec::new();
            for (i, s) in project.sensors.iter().enumerate() {
                let key = s.correction.as_deref();
                match keys.iter().position(|k| *k == key) {
                    Some(g) => groups[g].push(i),
                    None => {
                        keys.push(key);
                        groups.push(vec![i]);
                    }
                }
            }
            groups
        }
    }
}

/// The observations `obs` with the correction applied (the weights `B` stay those of the raw
/// point, as in the joint fit, so a re-solve stays at the joint optimum).
fn corrected_observations(
    obs: &[Observation],
    correction: &crate::correction::RadialCorrection,
) -> Option<Vec<Observation>> {
    obs.iter()
        .map(|o| {
            let aoa = correction.correct_aoa(o.measured).ok()?;
            let mut c = Observation::new(o.point.clone(), o.point_in_world, aoa).ok()?;
            c.std_error_rad = o.std_error_rad;
            c.aggregate = o.aggregate;
            c.angle_from_image = o.angle_from_image;
            Some(c)
        })
        .collect()
}

/// Runs the in-situ fit for every group of `project.settings.in_situ` (nothing when `Off`)
/// from the uncorrected solutions in `cal`, with `terms` radial coefficients. Where a group's
/// correction is used, its sensors' reports in `cal` become the corrected solve (the pose
/// solve on the corrected angles, started at the joint fit's pose: its residuals are against
/// the corrected angles, and its covariance is the marginal one, the correction's uncertainty
/// included); elsewhere they stay.
///
/// A sensor joins its group when its uncorrected solve (flexible method) is `ok`; it uses the
/// points that solve used.
pub fn calibrate_in_situ(
    project: &Project,
    data: &SiteData,
    cal: &mut SiteCalibration,
    terms: usize,
) -> Vec<InSituGroup> {
    let settings = &project.settings;
    let mut out = Vec::new();
    for group in in_situ_groups(project, settings.in_situ) {
        let mut indices = Vec::new();
        let mut members = Vec::new();
        for &i in &group {
            let (Some(sensor), Some(c), Some(d)) = (
                project.sensors.get(i),
                cal.sensors.get(i),
                data.sensors.get(i),
            ) else {
                continue;
            };
            let r = &c.report;
            if settings.method != Method::Flexible || r.status() != Status::Ok {
                continue;
            }
            let observations: Vec<Observation> = d
                .observations
                .iter()
                .filter(|o| r.used_points.contains(&o.point))
                .cloned()
                .collect();
            indices.push(i);
            members.push(JointMember {
                sensor: sensor.id.clone(),
                pose: r.pose,
                fixed: sensor.fixed,
                observations,
            });
        }
        let sensors = group
            .iter()
            .filter_map(|&i| project.sensors.get(i).map(|s| s.id.clone()))
            .collect();
        let mut outcome = fit_group(&members, indices, terms, settings);
        if let Ok(report) = &mut outcome
            && report.used
        {
            apply(report, &members, cal, settings);
        }
        out.push(InSituGroup {
            sensor_indices: group,
            sensors,
            outcome,
        });
    }
    out
}

/// Replaces the group's reports by the corrected solves; when one fails the correction is not
/// used for the group at all.
fn apply(
    report: &mut InSituReport,
    members: &[JointMember],
    cal: &mut SiteCalibration,
    settings: &crate::model::SolverSettings,
) {
    let iterations = report.iterations;
    let mut solved = Vec::with_capacity(members.len());
    for (((m, pose), &i), added) in members
        .iter()
        .zip(&report.poses)
        .zip(&report.sensor_indices)
        .zip(&report.pose_covariance_added)
    {
        let Some(obs) = corrected_observations(&m.observations, &report.correction) else {
            report.used = false;
            report.reason = format!(
                "fitted but not used: a corrected angle of sensor {} is off the image plane",
                m.sensor
            );
            return;
        };
        let mut r = solve_flexible(pose, m.fixed, &obs, settings);
        // The σ of the corrected pose include the correction's uncertainty (marginal).
        for (row, add) in r.covariance.iter_mut().zip(added) {
            for (v, a) in row.iter_mut().zip(add) {
                if v.is_finite() && a.is_finite() {
                    *v += a;
                }
            }
        }
        if r.status() != Status::Ok {
            report.used = false;
            report.reason = format!(
                "fitted but not used: the corrected solve of sensor {} is {}",
                m.sensor,
                r.status().name()
            );
            return;
        }
        solved.push((i, r));
    }
    for (i, mut r) in solved {
        if let Some(c) = cal.sensors.get_mut(i) {
            r.initial_pose = c.report.initial_pose;
            // Steps: the uncorrected solve's, the joint fit's and the (usually zero) re-solve's.
            r.iterations += c.report.iterations + iterations;
            r.initialisation = c.report.initialisation.take();
            r.rejected_points = std::mem::take(&mut c.report.rejected_points);
            c.report = r;
        }
    }
}
