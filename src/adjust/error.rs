//! Bad input to a site adjustment (found before solving).

/// Why a site adjustment cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AdjustError {
    /// A term names a sensor or point that does not exist.
    #[error("{term}: {what} index {index} is out of range (there are {len})")]
    IndexOutOfRange {
        /// The term, e.g. `tdoa[3]`.
        term: String,
        /// `sensor`, `reference` or `point`.
        what: &'static str,
        /// The index given.
        index: usize,
        /// How many there are.
        len: usize,
    },
    /// A TDOA term whose sensor is its own reference.
    #[error("{term}: sensor {sensor} is its own reference")]
    SelfReference {
        /// The term.
        term: String,
        /// The sensor id.
        sensor: String,
    },
    /// A value is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// What, e.g. `sensor S3 pose`.
        what: String,
    },
    /// A σ is zero or negative.
    #[error("{what}: σ must be > 0 (got {sigma})")]
    NonPositiveSigma {
        /// Where.
        what: String,
        /// The value.
        sigma: f64,
    },
    /// An unknown point without enough measurements to be determined.
    #[error(
        "point {point} is unknown but has {aoa_sensors} AOA sensor(s) and {tdoa_differences} \
         independent TDOA difference(s): it needs 3 constraints (2 per AOA sensor, 1 per \
         difference), e.g. ≥ 4 TDOA sensors or ≥ 2 AOA sensors"
    )]
    UnderdeterminedPoint {
        /// The point id.
        point: String,
        /// Distinct sensors with AOA terms of it.
        aoa_sensors: usize,
        /// Independent TDOA differences (sensors in its TDOA terms − connected groups).
        tdoa_differences: usize,
    },
    /// No parameter is estimated.
    #[error("nothing to estimate: every sensor parameter, cable offset and point is held")]
    NothingToEstimate,
    /// The least-squares core refused the problem (an internal inconsistency).
    #[error("least-squares core: {0}")]
    Lsq(#[from] crate::lsq::LsqError),
}
