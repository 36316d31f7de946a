//! What a site adjustment found out, and the marginal covariances (also the CRLB's form).

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::geometry::Pose;
use crate::lsq::{Analysis, LsqReport};

use super::problem::{RotationMode, SiteProblem};

/// 7 × 7 covariance over `x, y, z, yaw, pitch, roll, cable offset` (m, rad, m).
pub type Matrix7 = SMatrix<f64, 7, 7>;

/// One sensor's marginal uncertainty (a-priori σ of the terms; multiply variances by
/// [`LsqReport::variance_factor`] for the a-posteriori ones).
#[derive(Debug, Clone, PartialEq)]
pub struct SensorCovariance {
    /// σ of `x, y, z, yaw, pitch, roll` (m, rad); `None` where held or undetermined.
    pub sigma: [Option<f64>; 6],
    /// σ of the cable offset (m); `None` where held or undetermined.
    pub sigma_cable_offset_m: Option<f64>,
    /// The covariance of `x, y, z, yaw, pitch, roll, c` (zero rows and columns for held
    /// parameters); `None` when any free parameter of the sensor is undetermined.
    pub covariance: Option<Matrix7>,
}

/// One estimated point's marginal uncertainty.
#[derive(Debug, Clone, PartialEq)]
pub struct PointCovariance {
    /// σ of `x, y, z` (m); `None` where undetermined.
    pub sigma_m: [Option<f64>; 3],
    /// The 3 × 3 covariance; `None` when any coordinate is undetermined.
    pub covariance: Option<Matrix3<f64>>,
}

/// The marginal covariances of every sensor and estimated point.
#[derive(Debug, Clone, PartialEq)]
pub struct Covariances {
    /// Per input sensor.
    pub sensors: Vec<SensorCovariance>,
    /// Per input point; `None` for surveyed (held) points.
    pub points: Vec<Option<PointCovariance>>,
}

/// One sensor's result.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorResult {
    /// Sensor id.
    pub id: String,
    /// The solved pose (Euler angles per CONVENTIONS).
    pub pose: Pose,
    /// The solved (or held) cable offset (m).
    pub cable_offset_m: f64,
    /// Its uncertainty.
    pub covariance: SensorCovariance,
}

/// One point's result.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// Point id.
    pub id: String,
    /// The solved (or surveyed) position.
    pub position_m: Vector3<f64>,
    /// True if the position was estimated (unknown or prior point).
    pub estimated: bool,
    /// Its uncertainty (`None` for surveyed points).
    pub covariance: Option<PointCovariance>,
}

/// What kind of freedom the data leave.
#[derive(Debug, Clone, PartialEq)]
pub enum UndeterminedKind {
    /// Every solved cable offset can change together.
    CommonCableOffset,
    /// The whole site can move along a world axis (0 = x, 1 = y, 2 = z).
    Translation {
        /// The axis.
        axis: usize,
    },
    /// The whole site can turn about a world axis (0 = x, 1 = y, 2 = z).
    Rotation {
        /// The axis.
        axis: usize,
    },
    /// The whole site can grow or shrink about its centroid.
    Scale,
    /// Another null direction; its largest components.
    Other {
        /// Parameter names, largest share first.
        parameters: Vec<String>,
    },
}

/// A freedom the data do not determine, with what to do about it.
#[derive(Debug, Clone, PartialEq)]
pub struct Undetermined {
    /// What moves.
    pub kind: UndeterminedKind,
    /// A sentence for the user, e.g. "the common cable offset: fix one sensor's cable_offset".
    pub message: String,
}

/// Everything a site adjustment found out.
#[derive(Debug, Clone, PartialEq)]
pub struct AdjustReport {
    /// The least-squares report (termination, iterations, cost history, dof, variance
    /// factor, rank, condition, null directions, covariance blocks).
    pub lsq: LsqReport,
    /// Per input sensor.
    pub sensors: Vec<SensorResult>,
    /// Per input point.
    pub points: Vec<PointResult>,
    /// Per AOA term: predicted − measured azimuth (wrapped) and elevation (rad).
    pub aoa_residuals_rad: Vec<[f64; 2]>,
    /// Per TDOA term: predicted − measured (m).
    pub tdoa_residuals_m: Vec<f64>,
    /// What the data leave free (empty when everything is determined).
    pub undetermined: Vec<Undetermined>,
}

impl AdjustReport {
    /// True if the iteration converged and everything is determined.
    pub fn ok(&self) -> bool {
        self.lsq.termination.converged() && self.undetermined.is_empty()
    }
}

/// The marginal covariances at the problem's state from an analysis.
pub(crate) fn covariances(problem: &SiteProblem<'_>, analysis: &Analysis) -> Covariances {
    let sensors = (0..problem.input.sensors.len())
        .map(|i| sensor_covariance(problem, analysis, i))
        .collect();
    let points = problem
        .point_blocks
        .iter()
        .map(|b| {
            b.map(|b| {
                let sigma_m = [0, 1, 2].map(|k| analysis.sigma(b, k));
                let covariance = analysis
                    .covariance(b)
                    .map(|c| Matrix3::from_fn(|r, k| c[(r, k)]));
                PointCovariance {
                    sigma_m,
                    covariance,
                }
            })
        })
        .collect();
    Covariances { sensors, points }
}

fn sensor_covariance(problem: &SiteProblem<'_>, analysis: &Analysis, i: usize) -> SensorCovariance {
    let layout = &problem.sensors[i];
    let Some(b) = layout.block else {
        return SensorCovariance {
            sigma: [None; 6],
            sigma_cable_offset_m: None,
            covariance: Some(Matrix7::zeros()),
        };
    };
    let block = &analysis.covariance_blocks[b];
    let mut c7 = Matrix7::zeros();
    let mut det = [false; 7];
    let mut free = [false; 7];
    for (a, &ca) in layout.cols.iter().enumerate() {
        free[ca] = true;
        det[ca] = analysis.determined[b][a];
        for (k, &ck) in layout.cols.iter().enumerate() {
            c7[(ca, ck)] = block[(a, k)];
        }
    }
    if layout.mode == RotationMode::Incremental {
        // dθ = E⁻¹ δω at the solved angles.
        let pose = problem.pose(i);
        let e_inv = pose
            .body_rates_from_angle_rates()
            .try_inverse()
            .unwrap_or_else(|| Matrix3::from_element(f64::NAN));
        let mut t = Matrix7::identity();
        t.fixed_view_mut::<3, 3>(3, 3).copy_from(&e_inv);
        c7 = t * c7 * t.transpose();
        let all = det[3] && det[4] && det[5] && e_inv.iter().all(|v| v.is_finite());
        for d in &mut det[3..6] {
            *d = all;
        }
    }
    let sig = |k: usize| {
        (free[k] && det[k] && c7[(k, k)].is_finite()).then(|| c7[(k, k)].max(0.0).sqrt())
    };
    let all_det = (0..7).all(|k| !free[k] || det[k]) && c7.iter().all(|v| v.is_finite());
    SensorCovariance {
        sigma: [0, 1, 2, 3, 4, 5].map(sig),
        sigma_cable_offset_m: sig(6),
        covariance: all_det.then_some(c7),
    }
}
