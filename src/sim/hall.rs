//! The 6-sensor hall of the pseudorange and hybrid calibrations (issue 12): a 20 × 12 m hall,
//! sensors on the walls 2.8–3.8 m up, looking at the hall centre and pitched 25° down; a tag
//! walked through the hall at `walk_points` positions that are not surveyed (1.0–1.6 m above
//! the floor), plus `surveyed_points` surveyed ones that fix the gauge. Each sensor that has
//! the tag in front and inside its field of view hears it: AOA samples
//! ([`super::simulate_samples`]) and TDOA against the first such sensor ([`simulate_tdoa`]),
//! with the true cable offsets (sensor `S1`'s is 0 and held, `fixed: cable_offset`).

use nalgebra::Vector3;

use crate::geometry::{Aoa, Fov, Pose, wrap_angle_rad};
use crate::model::{
    FixedParams, Project, RoughKnown, SampleColumns, SampleSeries, Sensor, SurveyPoint,
};

use super::{Rng, TdoaNoise, simulate_samples, simulate_tdoa};

/// What to simulate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HallConfig {
    /// Sensors (1–6).
    pub sensors: usize,
    /// Tag positions that are not surveyed.
    pub walk_points: usize,
    /// Surveyed tag positions (the gauge; at most 6).
    pub surveyed_points: usize,
    /// AOA samples per (sensor, point) (0: no AOA).
    pub aoa_samples: usize,
    /// AOA noise per angle (rad).
    pub aoa_noise_rad: f64,
    /// TDOA, if any.
    pub tdoa: Option<TdoaNoise>,
    /// Distance of each rough position from the truth (m), in a random direction.
    pub rough_offset_m: f64,
    /// Noise of the rough angles (rad, per angle).
    pub rough_angle_rad: f64,
    /// No rough pose at all (sensors.csv with empty pose cells).
    pub no_rough_pose: bool,
    /// True cable offsets are uniform in ±this (m of range); `S1`'s is 0.
    pub cable_spread_m: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for HallConfig {
    fn default() -> Self {
        Self {
            sensors: 6,
            walk_points: 40,
            surveyed_points: 4,
            aoa_samples: 10,
            aoa_noise_rad: 0.01,
            tdoa: Some(TdoaNoise::default()),
            rough_offset_m: 0.5,
            rough_angle_rad: 0.1,
            no_rough_pose: false,
            cable_spread_m: 5.0,
            seed: 1,
        }
    }
}

/// The truth of a simulated hall.
#[derive(Debug, Clone, PartialEq)]
pub struct HallTruth {
    /// True sensor poses.
    pub poses: Vec<Pose>,
    /// True cable offsets (m).
    pub cable_offsets_m: Vec<f64>,
    /// True tag positions, in the project's point order.
    pub points_m: Vec<Vector3<f64>>,
}

/// The hall's true sensor poses: four corners and the middle of the two long walls.
pub fn hall_poses() -> Vec<Pose> {
    let spots = [
        (0.3, 0.3, 3.0),
        (19.7, 11.7, 3.4),
        (19.7, 0.3, 3.8),
        (0.3, 11.7, 3.2),
        (10.0, 0.3, 3.6),
        (10.0, 11.7, 2.8),
    ];
    let centre = Vector3::new(10.0, 6.0, 1.3);
    spots
        .iter()
        .map(|&(x, y, z)| {
            let p = Vector3::new(x, y, z);
            let d = centre - p;
            Pose::new(p, d.y.atan2(d.x), -25f64.to_radians(), 0.0)
        })
        .collect()
}

/// A simulated hall and its truth.
pub fn hall_site(config: &HallConfig) -> (Project, HallTruth) {
    let mut rng = Rng::new(config.seed);
    let truth_poses: Vec<Pose> = hall_poses().into_iter().take(config.sensors).collect();
    let n = truth_poses.len();
    let ids: Vec<String> = (1..=n).map(|k| format!("S{k}")).collect();
    let cable: Vec<f64> = (0..n)
        .map(|k| {
            if k == 0 {
                0.0
            } else {
                rng.range(-config.cable_spread_m, config.cable_spread_m)
            }
        })
        .collect();
    let mut project = Project {
        name: format!("simulated hall, {n} sensors"),
        ..Project::default()
    };
    for (k, truth) in truth_poses.iter().enumerate() {
        let dir = loop {
            let v = Vector3::new(rng.normal(), rng.normal(), rng.normal());
            if v.norm() > 1e-6 {
                break v.normalize();
            }
        };
        let rough = Pose::new(
            truth.position_m + dir * config.rough_offset_m,
            truth.yaw_rad + config.rough_angle_rad * rng.normal(),
            truth.pitch_rad + config.rough_angle_rad * rng.normal(),
            truth.roll_rad + config.rough_angle_rad * rng.normal(),
        );
        let mut s = Sensor::new(ids[k].clone(), rough);
        if config.no_rough_pose {
            s.rough_pose = Pose::new(Vector3::zeros(), 0.0, 0.0, 0.0);
            s.rough_known = RoughKnown::NONE;
        }
        if config.tdoa.is_some() {
            s.cable_offset_m = Some(0.0);
            if k == 0 {
                s.fixed = FixedParams::NONE.with_cable_offset(true);
            }
        }
        project.sensors.push(s);
    }
    let surveyed = [
        Vector3::new(4.0, 3.0, 0.0),
        Vector3::new(16.0, 3.5, 1.5),
        Vector3::new(15.0, 9.0, 0.2),
        Vector3::new(5.0, 8.5, 1.2),
        Vector3::new(10.0, 6.0, 0.0),
        Vector3::new(8.0, 4.0, 2.0),
    ];
    let mut points = Vec::new();
    for (k, q) in surveyed.iter().take(config.surveyed_points).enumerate() {
        points.push((SurveyPoint::surveyed(format!("P{}", k + 1), *q), *q));
    }
    for k in 0..config.walk_points {
        let q = Vector3::new(
            rng.range(2.0, 18.0),
            rng.range(2.0, 10.0),
            rng.range(1.0, 1.6),
        );
        let mut p = SurveyPoint::surveyed(format!("W{:02}", k + 1), Vector3::zeros());
        p.surveyed = false;
        points.push((p, q));
    }
    let fov = Fov::default();
    let positions: Vec<Vector3<f64>> = truth_poses.iter().map(|p| p.position_m).collect();
    for (p, q) in &points {
        let seen_by: Vec<usize> = truth_poses
            .iter()
            .enumerate()
            .filter(|(_, pose)| {
                let s = pose.point_in_sensor(q);
                s.x > 0.0 && Aoa::from_point_in_sensor(&s).is_ok_and(|a| a.within(&fov))
            })
            .map(|(k, _)| k)
            .collect();
        if config.aoa_samples > 0 {
            for &k in &seen_by {
                if let Some((az, el)) = simulate_samples(
                    &mut rng,
                    &truth_poses[k],
                    q,
                    config.aoa_samples,
                    config.aoa_noise_rad,
                    0.0,
                    &fov,
                ) {
                    let az = az.into_iter().map(wrap_angle_rad).collect();
                    project.samples.push(SampleSeries::with_columns(
                        ids[k].clone(),
                        p.id.clone(),
                        SampleColumns {
                            azimuth_rad: az,
                            elevation_rad: el,
                            time_s: Vec::new(),
                        },
                    ));
                }
            }
        }
        if let Some(noise) = &config.tdoa {
            project.tdoa.extend(simulate_tdoa(
                &mut rng, &ids, &positions, &cable, &p.id, q, &seen_by, noise, None,
            ));
        }
    }
    let truth = HallTruth {
        poses: truth_poses,
        cable_offsets_m: cable,
        points_m: points.iter().map(|(_, q)| *q).collect(),
    };
    project.points = points.into_iter().map(|(p, _)| p).collect();
    (project, truth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hall_is_a_valid_project_where_every_tag_is_heard_by_four_or_more() {
        let (project, truth) = hall_site(&HallConfig::default());
        project.validate().unwrap();
        assert_eq!(project.points.len(), 44);
        assert_eq!(truth.points_m.len(), 44);
        assert_eq!(project.points.iter().filter(|p| !p.surveyed).count(), 40);
        for p in &project.points {
            let heard = project.tdoa.iter().filter(|t| t.point == p.id).count();
            assert!(heard >= 3, "{} heard by {} differences", p.id, heard);
        }
        assert!(project.sensors[0].fixed.cable_offset_fixed());
        assert_eq!(truth.cable_offsets_m[0], 0.0);
    }
}
