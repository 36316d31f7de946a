//! The project: sensors with their rough and solved poses, surveyed points, raw AOA samples and
//! solver settings. Ids are strings; the order of every list is the order of the file.
//! Everything here is in SI units (metres, radians); degrees exist only in files and on screen.

mod error;
mod fixed;
mod point;
mod project;
mod samples;
mod sensor;

pub use error::ModelError;
pub use fixed::FixedParams;
pub use point::{Role, SurveyPoint};
pub use project::Project;
pub use samples::SampleSeries;
pub use sensor::{Sensor, SolvedPose};
