use thiserror::Error;

/// An inconsistency inside a project (found when a project is loaded, imported or edited).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// Two sensors share an id.
    #[error("sensor id '{0}' is used twice")]
    DuplicateSensor(String),
    /// Two points share an id.
    #[error("point id '{0}' is used twice")]
    DuplicatePoint(String),
    /// An id is empty.
    #[error("an empty {0} id")]
    EmptyId(&'static str),
    /// Samples name a sensor the project does not have.
    #[error("samples refer to unknown sensor '{0}'")]
    UnknownSensor(String),
    /// Samples name a point the project does not have.
    #[error("samples refer to unknown point '{0}'")]
    UnknownPoint(String),
    /// A number that must be finite is not.
    #[error("{what} is not a finite number")]
    NonFinite {
        /// Which value.
        what: String,
    },
    /// A number outside its allowed range.
    #[error("{what} = {value} is outside {range}")]
    OutOfRange {
        /// Which value.
        what: String,
        /// The value as given.
        value: f64,
        /// The allowed range, for the message.
        range: &'static str,
    },
    /// A `fixed` list naming something that is not a pose parameter.
    #[error("sensor '{sensor}' fixed: {message}")]
    BadFixed {
        /// Sensor id.
        sensor: String,
        /// What is wrong.
        message: String,
    },
    /// An `unknown` list (parts of the rough pose not given) naming something else.
    #[error("sensor '{sensor}' unknown: {message}")]
    BadUnknown {
        /// Sensor id.
        sensor: String,
        /// What is wrong.
        message: String,
    },
    /// Two correction maps share a name.
    #[error("correction map name '{0}' is used twice")]
    DuplicateMap(String),
    /// A sensor names a correction map the project does not have.
    #[error("sensor '{sensor}' uses correction map '{map}', which the project does not have")]
    UnknownMap {
        /// Sensor id.
        sensor: String,
        /// The missing map's name.
        map: String,
    },
    /// A correction map that cannot correct anything (too few nodes, folds over, ...).
    #[error("correction map '{map}': {message}")]
    BadMap {
        /// The map's name.
        map: String,
        /// Why.
        message: String,
    },
    /// A solver setting outside its range.
    #[error("settings: {0}")]
    BadSetting(String),
    /// A TDOA series that is malformed (a sensor as its own reference, non-finite values).
    #[error("TDOA of sensor '{sensor}' against '{reference}' at point '{point}': {detail}")]
    BadTdoa {
        /// Sensor id.
        sensor: String,
        /// Reference sensor id.
        reference: String,
        /// Point id.
        point: String,
        /// What is wrong.
        detail: String,
    },
    /// A sample series whose columns differ in length.
    #[error("samples of sensor '{sensor}' at point '{point}': {detail}")]
    BadSeries {
        /// Sensor id.
        sensor: String,
        /// Point id.
        point: String,
        /// What is wrong.
        detail: String,
    },
}
