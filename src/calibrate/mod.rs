//! A project's calibration: the per-sensor AOA calibration ([`crate::solve`]) or one
//! configuration of the site adjustment ([`crate::adjust`], through the one least-squares
//! core [`crate::lsq`]) — TDOA self-calibration, cable offsets, the hybrid, a joint
//! adjustment — chosen by the project's [`crate::model::Adjustment`] setting.
//!
//! This layer turns a project and its aggregated data ([`crate::solve::SiteData`]) into the
//! adjustment's plain-data input and back (see [`site`] for the terms, the configurations, the
//! gauge and the starting values), and writes the solved-pose outputs of CONVENTIONS for it
//! ([`output`]). It sits above `solve`, `adjust` and `locate` (tag fixes give starting values),
//! below the session, the command line and the app, which all call it.

mod output;
mod site;

pub use output::{adjusted_csv, adjusted_json_value};
pub use site::{
    AdjustPhase, DEFAULT_TDOA_SIGMA_M, HUBER_K, MAX_ITERATIONS, MIN_SIGMA_M, MIN_SIGMA_RAD,
    PointAdjusted, RELOCATE_ROUNDS, SensorAdjusted, SiteAdjustError, SiteAdjustment, adjust_site,
    resolve,
};
