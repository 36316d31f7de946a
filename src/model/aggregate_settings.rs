//! How the raw samples of a (sensor, point) pair become one measurement: the settings the
//! project holds (the estimators themselves are in [`crate::aggregate`]).

use serde::{Deserialize, Serialize};

/// How the samples of a pair become one measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Aggregator {
    /// The thesis's median filter.
    Median,
    /// Huber M-estimate (robust and ~95 % efficient). The default.
    #[default]
    Huber,
}

impl Aggregator {
    /// The word used on the command line and in files.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Median => "median",
            Self::Huber => "huber",
        }
    }
}

/// Aggregation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AggregateSettings {
    /// Which estimator.
    pub aggregator: Aggregator,
    /// Samples beyond this many robust σ from the median are dropped as gross outliers.
    pub outlier_cutoff: f64,
    /// Huber tuning constant in robust σ.
    pub huber_k: f64,
}

impl Default for AggregateSettings {
    fn default() -> Self {
        Self {
            aggregator: Aggregator::Huber,
            outlier_cutoff: 5.0,
            huber_k: 1.345,
        }
    }
}
