use serde::Serialize;

pub use crate::model::Status;

/// Why the geometry cannot determine the pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "degeneracy")]
pub enum Degeneracy {
    /// All used points lie on one line (the sensor can turn about it unseen).
    CollinearPoints,
    /// Some parameter combination has no effect on the residuals.
    RankDeficient {
        /// Numerical rank of the Jacobian.
        rank: usize,
        /// Number of free parameters.
        free: usize,
    },
    /// Several distinct poses explain the points about equally well (few points, or a
    /// near-degenerate layout); found by the automatic initialisation.
    AmbiguousPose {
        /// The poses, `x, y, z` (m), `yaw, pitch, roll` (rad), the reported one first.
        poses: Vec<[f64; 6]>,
        /// The solver's final cost at each.
        costs: Vec<f64>,
    },
    /// The column-scaled Jacobian's condition number exceeds the limit.
    IllConditioned {
        /// The condition number.
        condition_number: f64,
        /// The limit (`SolverSettings::max_condition`).
        limit: f64,
    },
}

/// Why the iteration ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Termination {
    /// The step fell below the tolerance.
    Converged,
    /// `max_iterations` steps were taken without converging.
    MaxIterations,
    /// No step reduced the cost, or the pose became non-finite.
    Diverged {
        /// What happened.
        detail: String,
    },
    /// Too few usable points.
    TooFewPoints {
        /// Points needed for the free parameters.
        needed: usize,
        /// Usable points.
        have: usize,
    },
    /// The points do not determine the free parameters.
    DegenerateGeometry(Degeneracy),
    /// No pose hypothesis explains enough points (automatic initialisation): wrong ids, a bad
    /// survey, or data from another sensor.
    NoConsensus {
        /// Inliers of the best hypothesis.
        best_inliers: usize,
        /// Inliers needed.
        needed: usize,
    },
    /// Too few points are in front of the sensor at the rough pose.
    PointBehindSensor {
        /// The points behind the sensor.
        points: Vec<String>,
    },
}

impl Termination {
    /// The status word this termination implies.
    pub fn status(&self) -> Status {
        match self {
            Self::Converged => Status::Ok,
            Self::MaxIterations | Self::Diverged { .. } => Status::NotConverged,
            Self::TooFewPoints { .. } | Self::PointBehindSensor { .. } => Status::TooFewPoints,
            Self::DegenerateGeometry(_) | Self::NoConsensus { .. } => Status::IllConditioned,
        }
    }

    /// A sentence for an installer.
    pub fn explain(&self) -> String {
        match self {
            Self::Converged => "converged".into(),
            Self::MaxIterations => "did not converge within the iteration limit: check the rough pose".into(),
            Self::Diverged { detail } => format!("diverged: {detail}; check the rough pose"),
            Self::TooFewPoints { needed, have } => {
                format!("too few points: {have} usable, {needed} needed for the free parameters")
            }
            Self::DegenerateGeometry(Degeneracy::CollinearPoints) => {
                "the points are collinear: the sensor could turn about their line unseen; add a point off the line".into()
            }
            Self::DegenerateGeometry(Degeneracy::RankDeficient { rank, free }) => format!(
                "the points determine only {rank} of the {free} free parameters; add points or fix parameters"
            ),
            Self::DegenerateGeometry(Degeneracy::IllConditioned { condition_number, limit }) => format!(
                "ill-conditioned geometry (condition number {condition_number:.3e} > {limit:.0e}): spread the points over the field of view"
            ),
            Self::DegenerateGeometry(Degeneracy::AmbiguousPose { poses, costs }) => {
                let list: Vec<String> = poses
                    .iter()
                    .zip(costs)
                    .map(|(p, c)| {
                        format!(
                            "({:.2}, {:.2}, {:.2}) m, yaw {:.1}°, pitch {:.1}°, roll {:.1}° (cost {c:.2e})",
                            p[0],
                            p[1],
                            p[2],
                            p[3].to_degrees(),
                            p[4].to_degrees(),
                            p[5].to_degrees()
                        )
                    })
                    .collect();
                format!(
                    "{} poses explain the points about equally well: {}; add points spread over the field of view, or type a rough pose to choose",
                    poses.len(),
                    list.join("; ")
                )
            }
            Self::NoConsensus { best_inliers, needed } => format!(
                "no pose explains enough points: the best explains {best_inliers}, {needed} needed; check the point ids, the survey and which sensor the samples are from"
            ),
            Self::PointBehindSensor { points } => format!(
                "points {} are behind the sensor at its rough pose, leaving too few: check the rough yaw/pitch",
                points.join(", ")
            ),
        }
    }
}
