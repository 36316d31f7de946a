use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// What a surveyed point is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Used to solve the sensor poses.
    #[default]
    Calibration,
    /// Used only to evaluate positioning accuracy.
    Test,
}

impl Role {
    /// The CSV word.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Calibration => "calibration",
            Self::Test => "test",
        }
    }

    /// Parses the CSV word (case-insensitive).
    pub fn from_name(name: &str) -> Option<Self> {
        match name.to_ascii_lowercase().as_str() {
            "calibration" => Some(Self::Calibration),
            "test" => Some(Self::Test),
            _ => None,
        }
    }
}

/// A surveyed point where the tag was placed.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyPoint {
    /// Unique id, e.g. `P01`.
    pub id: String,
    /// Surveyed position in the world frame; for a point that is not surveyed
    /// (`surveyed == false`) the start value or latest estimate, never truth.
    pub point_in_world: Vector3<f64>,
    /// False for a tag position that was not surveyed (empty `x,y,z` in points.csv): it is
    /// estimated with the sensors by the site adjustment and never used as a known point.
    pub surveyed: bool,
    /// The survey's standard deviation, if known.
    pub sigma_m: Option<f64>,
    /// Calibration or test.
    pub role: Role,
}

impl SurveyPoint {
    /// A surveyed calibration point at `point_in_world` with no σ.
    pub fn surveyed(id: impl Into<String>, point_in_world: Vector3<f64>) -> Self {
        Self {
            id: id.into(),
            point_in_world,
            surveyed: true,
            sigma_m: None,
            role: Role::Calibration,
        }
    }

    /// The surveyed position, or `None` for a point that is not surveyed.
    pub fn surveyed_position(&self) -> Option<Vector3<f64>> {
        self.surveyed.then_some(self.point_in_world)
    }

    /// Checks a point's own values (finite position, finite non-negative sigma). Ids are
    /// checked by the project.
    pub fn check(&self) -> Result<(), super::ModelError> {
        if !self.point_in_world.iter().all(|v| v.is_finite()) {
            return Err(super::ModelError::NonFinite {
                what: format!("point '{}' position", self.id),
            });
        }
        if let Some(sigma) = self.sigma_m
            && !(sigma.is_finite() && sigma >= 0.0)
        {
            return Err(super::ModelError::OutOfRange {
                what: format!("point '{}' sigma (m)", self.id),
                value: sigma,
                range: "[0, inf)",
            });
        }
        Ok(())
    }
}
