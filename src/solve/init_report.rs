use serde::Serialize;

use crate::geometry::Pose;

use super::Status;

/// Why the automatic initialisation ran for a sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InitReason {
    /// The sensor has no rough pose (or no rough position or orientation).
    NoRoughPose,
    /// The solve from the typed rough pose failed (behind, diverged, not converged).
    RoughPoseFailed,
    /// The solve from the typed rough pose converged with residuals far above the noise (a
    /// wrong minimum, or systematic errors in the data).
    RoughPoseSuspect,
    /// The user asked for it (initialise automatically, ignoring the rough pose).
    Requested,
}

impl InitReason {
    /// The word used in reports.
    pub const fn name(self) -> &'static str {
        match self {
            Self::NoRoughPose => "no_rough_pose",
            Self::RoughPoseFailed => "rough_pose_failed",
            Self::RoughPoseSuspect => "rough_pose_suspect",
            Self::Requested => "requested",
        }
    }
}

/// One refined solution: where a start led.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RefinedStart {
    /// The solved pose.
    #[serde(skip)]
    pub pose: Pose,
    /// Its verdict.
    pub status: Status,
    /// Points used.
    pub used_points: usize,
    /// Final cost of the solve (the solver's cost, `Σ‖Bᵢ eᵢ‖²`).
    pub cost: f64,
    /// RMS angle residual (rad).
    pub rms_rad: f64,
}

/// What the automatic initialisation did for a sensor ([`super::SolveReport::initialisation`]).
#[derive(Debug, Clone, PartialEq)]
pub struct InitReport {
    /// Why it ran.
    pub reason: InitReason,
    /// True when the report's pose comes from it (`initialised: automatic`); false when the
    /// typed rough pose's result was kept (it was as good) or the initialisation failed.
    pub used: bool,
    /// Why it could not give a pose, if it could not.
    pub failure: Option<String>,
    /// Minimal samples tried (point triples, or pairs with a known position).
    pub samples: usize,
    /// Pose hypotheses scored.
    pub hypotheses: usize,
    /// True if every minimal sample was tried (few points), false for RANSAC.
    pub exhaustive: bool,
    /// Inliers of the best hypothesis, of `usable` points.
    pub inliers: usize,
    /// Points with a usable bearing.
    pub usable: usize,
    /// Inliers a hypothesis needed.
    pub needed_inliers: usize,
    /// Inlier threshold (rad).
    pub threshold_rad: f64,
    /// True when only the rotation was searched (the position is fixed).
    pub rotation_only: bool,
    /// The best automatic start after refinement.
    pub automatic: Option<RefinedStart>,
    /// Where the typed rough pose led, when there was one.
    pub rough: Option<RefinedStart>,
    /// Other refined starts that explain the points about as well as the best (ambiguity).
    pub rivals: Vec<RefinedStart>,
}

impl InitReport {
    /// One line for people: what was done and with which numbers.
    pub fn summary(&self) -> String {
        let search = if self.rotation_only {
            "rotation only (position fixed)"
        } else {
            "full pose"
        };
        let how = if self.exhaustive {
            "every sample"
        } else {
            "RANSAC"
        };
        let mut s = match &self.failure {
            Some(f) => format!(
                "automatic initialisation ({}): {search}, failed within {:.1}°: {f}",
                self.reason.name(),
                self.threshold_rad.to_degrees()
            ),
            None => format!(
                "automatic initialisation ({}): {search}, {} hypotheses from {} samples ({how}), {} of {} points inliers within {:.1}°",
                self.reason.name(),
                self.hypotheses,
                self.samples,
                self.inliers,
                self.usable,
                self.threshold_rad.to_degrees()
            ),
        };
        match (&self.rough, &self.automatic) {
            (Some(r), Some(a)) => s.push_str(&format!(
                "; cost from the rough pose {:.3e} ({}), automatic {:.3e} ({}): {}",
                r.cost,
                r.status,
                a.cost,
                a.status,
                if self.used {
                    "the automatic pose is used"
                } else {
                    "the rough pose's result is kept"
                }
            )),
            (None, Some(a)) => s.push_str(&format!("; cost {:.3e} ({})", a.cost, a.status)),
            _ => {}
        }
        if !self.rivals.is_empty() {
            s.push_str(&format!(
                "; {} other pose(s) explain the points about as well",
                self.rivals.len()
            ));
        }
        s
    }
}
