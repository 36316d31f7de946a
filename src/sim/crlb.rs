#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas
//! The Cramér-Rao lower bound of a single-sensor calibration.
//!
//! With `N` samples per point, independent Gaussian noise `σ` on azimuth and elevation, the
//! Fisher information of the pose `θ = (p, δω)` (position and a body-frame rotation vector) is
//!
//! ```text
//! F = (N / σ²) Σᵢ Aᵢᵀ Aᵢ,    Aᵢ = ∂(azᵢ, elᵢ)/∂θ = ∂(az, el)/∂(u, v) · ∂(u, v)/∂θ
//! ```
//!
//! with `az = atan u`, `el = atan2(v, √(1+u²))`. Any unbiased estimator has covariance ≥ `F⁻¹`;
//! the bound on the position error is the `x, y, z` block, on the orientation error
//! (the angle of `R_trueᵀ R_est`) the `δω` block. The 95th percentile of the error *norm* of a
//! zero-mean Gaussian with covariance `C` is found by seeded sampling of `Σ λᵢ zᵢ²`.

use nalgebra::{Matrix3, Matrix6, Vector3};

use crate::geometry::Pose;
use crate::solve::point_terms;

use super::Rng;

/// The Fisher information of `(x, y, z, δω)` (metres, radians), or `None` if a point is behind.
pub fn fisher_information(
    pose: &Pose,
    points: &[Vector3<f64>],
    noise_rad: f64,
    samples_per_point: usize,
) -> Option<Matrix6<f64>> {
    let r = pose.world_from_sensor_rotation();
    let mut f = Matrix6::zeros();
    let w = samples_per_point as f64 / (noise_rad * noise_rad);
    for q in points {
        let s = pose.point_in_sensor(q);
        let truth = crate::geometry::ImagePoint::from_point_in_sensor(&s).ok()?;
        let t = point_terms(&r, &pose.position_m, None, q, &truth).ok()?;
        let a = truth.angle_jacobian();
        let mut rows = [[0.0; 6]; 2];
        for (i, row) in rows.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                *cell = a[i][0] * t.jacobian[0][c] + a[i][1] * t.jacobian[1][c];
            }
        }
        for row in &rows {
            for i in 0..6 {
                for j in 0..6 {
                    f[(i, j)] += w * row[i] * row[j];
                }
            }
        }
    }
    Some(f)
}

/// The bound for one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Crlb {
    /// `F⁻¹` over `(x, y, z, δω)`.
    pub covariance: Matrix6<f64>,
}

impl Crlb {
    /// The bound, if the Fisher information is invertible.
    pub fn new(
        pose: &Pose,
        points: &[Vector3<f64>],
        noise_rad: f64,
        samples_per_point: usize,
    ) -> Option<Self> {
        let f = fisher_information(pose, points, noise_rad, samples_per_point)?;
        f.try_inverse().map(|covariance| Self { covariance })
    }

    /// The position block.
    pub fn position(&self) -> Matrix3<f64> {
        self.covariance.fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// The orientation block (body rotation vector).
    pub fn orientation(&self) -> Matrix3<f64> {
        self.covariance.fixed_view::<3, 3>(3, 3).into_owned()
    }

    /// 95th percentile of the position error norm (m).
    pub fn position_p95_m(&self) -> f64 {
        norm_quantile(&self.position(), 0.95, 200_000, 1)
    }

    /// 95th percentile of the orientation error angle (rad).
    pub fn orientation_p95_rad(&self) -> f64 {
        norm_quantile(&self.orientation(), 0.95, 200_000, 2)
    }
}

/// The `q`-quantile of `‖e‖` for `e ~ N(0, covariance)`, by `draws` seeded samples.
pub fn norm_quantile(covariance: &Matrix3<f64>, q: f64, draws: usize, seed: u64) -> f64 {
    let eig = covariance.symmetric_eigen();
    let lambdas: Vec<f64> = eig.eigenvalues.iter().map(|l| l.max(0.0)).collect();
    let mut rng = Rng::new(seed);
    let mut norms: Vec<f64> = (0..draws.max(1))
        .map(|_| {
            lambdas
                .iter()
                .map(|l| l * rng.normal().powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    // `draws.max(1)` values, all finite: never empty.
    crate::stats::quantile(&mut norms, q).unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn norm_quantile_of_a_unit_gaussian() {
        // ‖e‖ of a 3-D unit Gaussian is χ with 3 dof: its 95 % point is 2.7955.
        let q = norm_quantile(&Matrix3::identity(), 0.95, 400_000, 5);
        assert!((q - 2.7955).abs() < 0.01, "{q}");
    }

    #[test]
    fn bound_scales_with_noise() {
        let s = super::super::thesis_scenario(15);
        let a = Crlb::new(&s.true_pose, &s.points, 0.01, 100).unwrap();
        let b = Crlb::new(&s.true_pose, &s.points, 0.02, 100).unwrap();
        let ratio = b.position_p95_m() / a.position_p95_m();
        assert!((ratio - 2.0).abs() < 0.02, "{ratio}");
    }
}
