//! Residual and Jacobian of one observation (see the module docs of [`crate::solve`]).

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::geometry::{GeometryError, ImagePoint};

/// How the three rotation columns of the Jacobian are parametrised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RotationParams {
    /// Body-frame rotation vector `δω`, composed as `R · Exp([δω]×)` (Lowe).
    Incremental,
    /// Yaw, pitch, roll added to the angles.
    Euler,
}

/// One observation's image-plane residual (predicted − measured) and its 2 × 6 Jacobian with
/// columns `x, y, z, r₁, r₂, r₃` (`r` per [`RotationParams`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointTerms {
    /// `[û − u, v̂ − v]`.
    pub residual: [f64; 2],
    /// Rows `u`, `v`.
    pub jacobian: [[f64; 6]; 2],
    /// The predicted image point.
    pub predicted: ImagePoint,
}

/// Residual and Jacobian of one point. `world_from_sensor` is `R`; `body_rates` is the matrix `E`
/// of [`crate::geometry::Pose::body_rates_from_angle_rates`] for Euler columns, `None` for
/// incremental rotations. A point with `s_x ≤ 0` is [`GeometryError::BehindSensor`].
#[inline(always)]
pub fn point_terms(
    world_from_sensor: &Matrix3<f64>,
    position_m: &Vector3<f64>,
    body_rates: Option<&Matrix3<f64>>,
    point_in_world: &Vector3<f64>,
    measured: &ImagePoint,
) -> Result<PointTerms, GeometryError> {
    let r = world_from_sensor;
    let s = r.tr_mul(&(point_in_world - position_m));
    if s.x.is_nan() || s.x <= 0.0 {
        return Err(if s.x.is_finite() {
            GeometryError::BehindSensor { x_in_sensor_m: s.x }
        } else {
            GeometryError::NonFinite
        });
    }
    let inv = 1.0 / s.x;
    let (u, v) = (s.y * inv, s.z * inv);
    let c0 = r.column(0);
    let c1 = r.column(1);
    let c2 = r.column(2);
    let mut j = [[0.0; 6]; 2];
    for k in 0..3 {
        j[0][k] = -(c1[k] - u * c0[k]) * inv;
        j[1][k] = -(c2[k] - v * c0[k]) * inv;
    }
    let omega_u = [v, u * v, -(1.0 + u * u)];
    let omega_v = [-u, 1.0 + v * v, -u * v];
    match body_rates {
        None => {
            j[0][3..6].copy_from_slice(&omega_u);
            j[1][3..6].copy_from_slice(&omega_v);
        }
        Some(e) => {
            for k in 0..3 {
                j[0][3 + k] = (0..3).map(|i| omega_u[i] * e[(i, k)]).sum();
                j[1][3 + k] = (0..3).map(|i| omega_v[i] * e[(i, k)]).sum();
            }
        }
    }
    Ok(PointTerms {
        residual: [u - measured.u, v - measured.v],
        jacobian: j,
        predicted: ImagePoint::new(u, v),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Pose, exp_so3};

    /// The analytic Jacobian agrees with central finite differences, for both rotation
    /// parametrisations and a pose with large angles.
    #[test]
    fn jacobian_matches_finite_differences() {
        let pose = Pose::from_deg([0.4, 0.3, 2.2], 35.0, -25.0, 12.0);
        let q = Vector3::new(4.0, 2.5, 0.9);
        let m = ImagePoint::new(0.1, -0.2);
        let r = pose.world_from_sensor_rotation();
        let e = pose.body_rates_from_angle_rates();
        let h = 1e-6;
        let predict = |rot: &Matrix3<f64>, p: &Vector3<f64>| {
            point_terms(rot, p, None, &q, &m).unwrap().residual
        };
        for (mode, rates) in [("incremental", None), ("euler", Some(&e))] {
            let t = point_terms(&r, &pose.position_m, rates, &q, &m).unwrap();
            for col in 0..6 {
                let (plus, minus) = if col < 3 {
                    let mut dp = Vector3::zeros();
                    dp[col] = h;
                    (
                        predict(&r, &(pose.position_m + dp)),
                        predict(&r, &(pose.position_m - dp)),
                    )
                } else if rates.is_none() {
                    let mut w = Vector3::zeros();
                    w[col - 3] = h;
                    (
                        predict(&(r * exp_so3(&w)), &pose.position_m),
                        predict(&(r * exp_so3(&-w)), &pose.position_m),
                    )
                } else {
                    let mut a = pose.to_array();
                    a[col] += h;
                    let rp = Pose::from_array(a).world_from_sensor_rotation();
                    a[col] -= 2.0 * h;
                    let rm = Pose::from_array(a).world_from_sensor_rotation();
                    (
                        predict(&rp, &pose.position_m),
                        predict(&rm, &pose.position_m),
                    )
                };
                for row in 0..2 {
                    let fd = (plus[row] - minus[row]) / (2.0 * h);
                    let an = t.jacobian[row][col];
                    assert!(
                        (fd - an).abs() < 1e-7 * (1.0 + an.abs()),
                        "{mode} row {row} col {col}: fd {fd} analytic {an}"
                    );
                }
            }
        }
    }

    #[test]
    fn behind_is_an_error() {
        let pose = Pose::from_deg([0.0; 3], 0.0, 0.0, 0.0);
        let r = pose.world_from_sensor_rotation();
        let err = point_terms(
            &r,
            &pose.position_m,
            None,
            &Vector3::new(-1.0, 0.0, 0.0),
            &ImagePoint::new(0.0, 0.0),
        );
        assert!(matches!(err, Err(GeometryError::BehindSensor { .. })));
    }
}
