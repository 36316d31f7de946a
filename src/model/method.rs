//! Which calibration method produced a pose.

use serde::{Deserialize, Serialize};

/// Which calibration method produced a pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// The thesis's flexible calibration: all free parameters from all points (ch. 5.2).
    #[default]
    Flexible,
    /// Ubisense "single point": position as entered, yaw and pitch from the point nearest the
    /// boresight (ch. 4.2.4).
    SinglePoint,
    /// Ubisense "multi-point median": single point at every point, median of yaw and pitch.
    MultiPointMedian,
}

impl Method {
    /// All methods.
    pub const ALL: [Method; 3] = [Self::Flexible, Self::SinglePoint, Self::MultiPointMedian];

    /// The command-line / file word.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Flexible => "flexible",
            Self::SinglePoint => "single-point",
            Self::MultiPointMedian => "multi-point-median",
        }
    }

    /// Parses the command-line word.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}
