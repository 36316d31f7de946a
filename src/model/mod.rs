//! The project: sensors with their rough and solved poses, surveyed (or unsurveyed) points, raw AOA and TDOA samples and
//! solver settings. Ids are strings; the order of every list is the order of the file.
//! Everything here is in SI units (metres, radians); degrees exist only in files and on screen.

/// The speed of light, for time ↔ range conversions (CONVENTIONS: once, at import).
pub const SPEED_OF_LIGHT_M_PER_S: f64 = 299_792_458.0;

mod aggregate_settings;
mod correction_map;
mod error;
mod fixed;
mod method;
mod point;
mod pose_set;
mod project;
mod rough_known;
mod samples;
mod sensor;
mod settings;
mod status;
mod tdoa;

pub use correction_map::{CorrectionMap, MeshNode};
pub use error::ModelError;
pub use fixed::FixedParams;
pub use point::{Role, SurveyPoint};
pub use project::Project;
pub use rough_known::RoughKnown;
pub use samples::{SampleColumns, SampleSeries};
pub use sensor::{Sensor, SolvedPose};
pub use tdoa::{TdoaColumns, TdoaSeries};

// Value types the solver and the app share (the project holds them; `solve` re-exports them).
pub use aggregate_settings::{AggregateSettings, Aggregator};
pub use method::Method;
pub use pose_set::PoseSet;
pub use settings::{Adjustment, InSitu, Residuals, SolverSettings};
pub use status::Status;
