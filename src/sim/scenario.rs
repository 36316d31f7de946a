//! The thesis's simulation scenario (ch. 5.2.3), as laid out here.
//!
//! The thesis gives: one sensor in a corner at 2.3 m, pitch −20°, calibration points at tag
//! height 0.91 m over an 11 × 5 m area, 15 points reduced "from the edges" to 7, 4 and 3 "so that
//! the points filled the image plane as widely as possible". Its figure is lost, so the layout
//! used here is:
//!
//! * sensor at (0, 0, 2.3) m, yaw 24.44° (towards the area centre (5.5, 2.5)), pitch −20°, roll 0;
//! * 15 points: the 5 × 3 grid x ∈ {1, 3.25, 5.5, 7.75, 10} m, y ∈ {0.5, 2.5, 4.5} m, z = 0.91 m
//!   (the points spread over the whole area);
//! * 7 points: the four grid corners and the middle column (5.5, 0.5 | 2.5 | 4.5);
//! * 4 points: the four corners;
//! * 3 points: the corners (1, 0.5), (10, 0.5) and (1, 4.5).
//!
//! All points are inside the ±65° × ±50° field of view.

use nalgebra::Vector3;

use crate::geometry::{Fov, Pose};

/// A single-sensor simulation scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name for reports.
    pub name: String,
    /// The true pose.
    pub true_pose: Pose,
    /// Calibration points.
    pub points: Vec<Vector3<f64>>,
    /// Field of view.
    pub fov: Fov,
}

/// The thesis scenario with 15, 7, 4 or 3 points (other counts: the first `n` of the grid).
pub fn thesis_scenario(points: usize) -> Scenario {
    let xs = [1.0, 3.25, 5.5, 7.75, 10.0];
    let ys = [0.5, 2.5, 4.5];
    let z = 0.91;
    let p = |x: f64, y: f64| Vector3::new(x, y, z);
    let list: Vec<Vector3<f64>> = match points {
        7 => vec![
            p(1.0, 0.5),
            p(10.0, 0.5),
            p(1.0, 4.5),
            p(10.0, 4.5),
            p(5.5, 0.5),
            p(5.5, 2.5),
            p(5.5, 4.5),
        ],
        4 => vec![p(1.0, 0.5), p(10.0, 0.5), p(1.0, 4.5), p(10.0, 4.5)],
        3 => vec![p(1.0, 0.5), p(10.0, 0.5), p(1.0, 4.5)],
        n => xs
            .iter()
            .flat_map(|&x| ys.iter().map(move |&y| p(x, y)))
            .take(n.min(15))
            .collect(),
    };
    let yaw_deg = 2.5f64.atan2(5.5).to_degrees();
    Scenario {
        name: format!("thesis corner sensor, {} points", list.len()),
        true_pose: Pose::from_deg([0.0, 0.0, 2.3], yaw_deg, -20.0, 0.0),
        points: list,
        fov: Fov::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Aoa;

    #[test]
    fn every_point_is_in_view() {
        for n in [15, 7, 4, 3] {
            let s = thesis_scenario(n);
            assert_eq!(s.points.len(), n);
            for q in &s.points {
                let aoa = Aoa::from_point_in_sensor(&s.true_pose.point_in_sensor(q)).unwrap();
                assert!(aoa.within(&s.fov), "{q:?}: {aoa:?}");
            }
        }
    }
}
