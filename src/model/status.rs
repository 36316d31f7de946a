//! The verdict on a solved pose, as files and people see it (CONVENTIONS "Solved poses").

use std::fmt;

use serde::{Deserialize, Serialize};

/// The verdict on a solved pose (CONVENTIONS "Solved poses"): anything but `Ok` must not be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Converged, well-conditioned.
    Ok,
    /// The iteration stopped without converging.
    NotConverged,
    /// The geometry does not determine the pose (collinear points, near-singular Jacobian).
    IllConditioned,
    /// Not enough usable points for the free parameters.
    TooFewPoints,
}

impl Status {
    /// The CONVENTIONS word.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::NotConverged => "not_converged",
            Self::IllConditioned => "ill_conditioned",
            Self::TooFewPoints => "too_few_points",
        }
    }

    /// The status in words, for people (the CONVENTIONS word is [`Status::name`]).
    pub const fn words(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::NotConverged => "did not converge",
            Self::IllConditioned => "ill-conditioned",
            Self::TooFewPoints => "too few points",
        }
    }

    /// Parses the CONVENTIONS word.
    pub fn from_name(name: &str) -> Option<Self> {
        [
            Self::Ok,
            Self::NotConverged,
            Self::IllConditioned,
            Self::TooFewPoints,
        ]
        .into_iter()
        .find(|s| s.name() == name)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
