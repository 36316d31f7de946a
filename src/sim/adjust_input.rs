//! Seeded sites for the site adjustment (tests, Monte Carlo, benches).
//!
//! * Six sensors (`sensors == 6`): a hall of `hall_m` (default 20 × 12 × 4 m) with the
//!   sensors near the ceiling at varied heights (3.2–3.9 m) in the corners and the middle of
//!   the long walls, each looking at the hall's centre at 1 m height.
//! * More sensors: a grid with 10 m spacing, 20 columns, 3.5 ± 0.3 m high, each looking
//!   down 45° in a random direction; a tag sees the sensors within `visible_radius_m`.
//!
//! Tags stand at uniform random positions 0.2–2 m above the floor. Terms: an AOA pair per
//! (visible sensor, point) when `aoa_sigma_rad` is given, a TDOA per visible sensor against
//! the point's first visible sensor when `tdoa_sigma_m` is given; noise is Gaussian with those
//! σ. The returned input holds the **true** values as start values (so [`crate::adjust::crlb`]
//! of it is the Cramér-Rao bound); [`perturbed`] gives rough start values.

use nalgebra::Vector3;

use crate::adjust::{
    AdjustOptions, AdjustPoint, AdjustSensor, AoaTerm, PointKnowledge, SiteInput, TdoaTerm,
};
use crate::geometry::{Aoa, Pose, exp_so3};
use crate::model::FixedParams;

use super::Rng;

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct AdjustSiteConfig {
    /// Number of sensors (6 = the hall layout).
    pub sensors: usize,
    /// Unknown tag positions.
    pub tags: usize,
    /// Surveyed points (held exactly), seen like tags.
    pub surveyed: usize,
    /// TDOA noise σ (m), `None` = no TDOA terms.
    pub tdoa_sigma_m: Option<f64>,
    /// AOA noise σ (rad), `None` = no AOA terms.
    pub aoa_sigma_rad: Option<f64>,
    /// A point sees the sensors within this horizontal distance (`None` = all).
    pub visible_radius_m: Option<f64>,
    /// The hall size for the six-sensor layout.
    pub hall_m: [f64; 3],
}

impl Default for AdjustSiteConfig {
    fn default() -> Self {
        Self {
            sensors: 6,
            tags: 40,
            surveyed: 4,
            tdoa_sigma_m: Some(0.05),
            aoa_sigma_rad: None,
            visible_radius_m: None,
            hall_m: [20.0, 12.0, 4.0],
        }
    }
}

fn look_at(p: Vector3<f64>, target: Vector3<f64>) -> Pose {
    let d = target - p;
    let yaw = d.y.atan2(d.x);
    let pitch = d.z.atan2(d.x.hypot(d.y));
    Pose::new(p, yaw, pitch, 0.0)
}

/// A simulated site (true values as start values, noisy measurements). Every sensor is free;
/// the orientation is solved when there are AOA terms, cable offsets when there are TDOA
/// terms (sensor 0's held at its true value, 0).
pub fn adjust_input(config: &AdjustSiteConfig, rng: &mut Rng) -> SiteInput {
    let [l, w, h] = config.hall_m;
    let mut poses = Vec::new();
    let (extent_x, extent_y);
    if config.sensors == 6 {
        let centre = Vector3::new(l / 2.0, w / 2.0, 1.0);
        for (x, y, z) in [
            (0.3, 0.3, 3.6),
            (l - 0.3, 0.3, 3.9),
            (l - 0.3, w - 0.3, 3.4),
            (0.3, w - 0.3, 3.8),
            (l / 2.0, 0.3, 3.2),
            (l / 2.0, w - 0.3, 3.7),
        ] {
            poses.push(look_at(Vector3::new(x, y, f64::min(z, h - 0.1)), centre));
        }
        (extent_x, extent_y) = (l, w);
    } else {
        let cols = 20;
        for i in 0..config.sensors {
            let (cx, cy) = ((i % cols) as f64 * 10.0, (i / cols) as f64 * 10.0);
            let p = Vector3::new(cx, cy, 3.5 + rng.range(-0.3, 0.3));
            poses.push(Pose::new(
                p,
                rng.range(-3.1, 3.1),
                -std::f64::consts::FRAC_PI_4,
                0.0,
            ));
        }
        extent_x = (cols.min(config.sensors) - 1) as f64 * 10.0;
        extent_y = ((config.sensors - 1) / cols) as f64 * 10.0;
    }
    let has_tdoa = config.tdoa_sigma_m.is_some();
    let sensors: Vec<AdjustSensor> = poses
        .iter()
        .enumerate()
        .map(|(i, pose)| AdjustSensor {
            id: format!("S{}", i + 1),
            pose: *pose,
            fixed: FixedParams::NONE,
            solve_orientation: config.aoa_sigma_rad.is_some(),
            cable_offset_m: if i == 0 || !has_tdoa {
                0.0
            } else {
                rng.range(-3.0, 3.0)
            },
            solve_cable_offset: has_tdoa && i != 0,
            position_prior_sigma_m: None,
            orientation_prior_sigma_rad: None,
        })
        .collect();
    let mut points = Vec::new();
    for i in 0..config.surveyed + config.tags {
        let q = Vector3::new(
            rng.range(0.0, extent_x.max(1.0)),
            rng.range(0.0, extent_y.max(1.0)),
            rng.range(0.2, 2.0),
        );
        let surveyed = i < config.surveyed;
        points.push(AdjustPoint {
            id: if surveyed {
                format!("P{}", i + 1)
            } else {
                format!("T{}", i + 1 - config.surveyed)
            },
            position_m: q,
            knowledge: if surveyed {
                PointKnowledge::Surveyed
            } else {
                PointKnowledge::Unknown
            },
        });
    }
    let mut aoa = Vec::new();
    let mut tdoa = Vec::new();
    for (j, point) in points.iter().enumerate() {
        let q = point.position_m;
        let visible: Vec<usize> = (0..sensors.len())
            .filter(|&s| {
                config
                    .visible_radius_m
                    .is_none_or(|r| (sensors[s].pose.position_m - q).xy().norm() <= r)
            })
            .collect();
        if let Some(sigma) = config.aoa_sigma_rad {
            for &s in &visible {
                let Ok(t) = Aoa::from_point_in_sensor(&sensors[s].pose.point_in_sensor(&q)) else {
                    continue;
                };
                aoa.push(AoaTerm {
                    sensor: s,
                    point: j,
                    measured: Aoa::new(
                        t.azimuth_rad + sigma * rng.normal(),
                        t.elevation_rad + sigma * rng.normal(),
                    ),
                    sigma_rad: sigma,
                });
            }
        }
        if let (Some(sigma), Some(&r)) = (config.tdoa_sigma_m, visible.first()) {
            let range =
                |s: usize| (sensors[s].pose.position_m - q).norm() + sensors[s].cable_offset_m;
            for &s in &visible[1..] {
                tdoa.push(TdoaTerm {
                    sensor: s,
                    reference: r,
                    point: j,
                    tdoa_m: range(s) - range(r) + sigma * rng.normal(),
                    sigma_m: sigma,
                });
            }
        }
    }
    SiteInput {
        sensors,
        points,
        aoa,
        tdoa,
        options: AdjustOptions::default(),
    }
}

/// Rough start values: every solved sensor position and unknown point moved `offset_m` in a
/// random direction, solved orientations turned `angle_rad` about a random axis, solved cable
/// offsets started at 0.
pub fn perturbed(input: &SiteInput, offset_m: f64, angle_rad: f64, rng: &mut Rng) -> SiteInput {
    let mut out = input.clone();
    let direction = |rng: &mut Rng| {
        let v = Vector3::new(rng.normal(), rng.normal(), rng.normal());
        v / v.norm().max(1e-12)
    };
    for s in &mut out.sensors {
        if s.fixed.position_free() {
            s.pose.position_m += direction(rng) * offset_m;
        }
        if s.solve_orientation {
            let r = s.pose.world_from_sensor_rotation() * exp_so3(&(direction(rng) * angle_rad));
            s.pose = Pose::from_rotation(s.pose.position_m, &r);
        }
        if s.solve_cable_offset {
            s.cable_offset_m = 0.0;
        }
    }
    for p in &mut out.points {
        if p.knowledge == PointKnowledge::Unknown {
            p.position_m += direction(rng) * offset_m;
        }
    }
    out
}
