use crate::aggregate::AggregateSettings;

use super::Method;

/// Everything that controls aggregation and solving.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Calibration method.
    pub method: Method,
    /// How raw samples become one measurement per (sensor, point).
    pub aggregation: AggregateSettings,
    /// Gauss-Newton step limit.
    pub max_iterations: usize,
    /// Converged when the position step is below this (m) …
    pub step_tolerance_m: f64,
    /// … and the rotation step below this (rad).
    pub step_tolerance_rad: f64,
    /// Poses whose column-scaled Jacobian has a larger condition number are `ill_conditioned`.
    pub max_condition: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            method: Method::Flexible,
            aggregation: AggregateSettings::default(),
            max_iterations: 50,
            step_tolerance_m: 1e-7,
            step_tolerance_rad: 1e-8,
            max_condition: 1e4,
        }
    }
}
