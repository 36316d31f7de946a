//! Seeded simulation: synthetic AOA samples, the thesis's simulation scenario (ch. 5.2.3), the
//! Cramér-Rao lower bound of a scenario, the Monte Carlo behind `boresight simulate`, and the
//! generator of the embedded example project (the thesis's external experiment, ch. 5.2.5).
//!
//! All randomness comes from [`Rng`], a xoshiro256++ generator seeded through SplitMix64, so a
//! seed gives the same numbers on every platform and with every version of this crate.

mod adjust_input;
mod convergence;
mod crlb;
mod distorted;
mod example;
mod hall;
mod large_site;
mod monte_carlo;
mod scenario;
mod tdoa;

pub use crate::stats::Rng;
pub use adjust_input::{AdjustSiteConfig, adjust_input, perturbed};
pub use convergence::{
    ConvergenceConfig, ConvergenceRow, Outcomes, StartOffset, format_convergence, run_convergence,
};
pub use crlb::{Crlb, fisher_information, norm_quantile};
pub use distorted::{
    DistortedSite, MeshSample, distorted_site, distorted_site_poses, mesh_csv, simulate_mesh,
};
pub use example::{
    EXAMPLE_PROJECT_RON, EXAMPLE_SEED, example_project, example_true_poses,
    generate_example_project,
};
pub use hall::{HallConfig, HallTruth, hall_poses, hall_site};
pub use large_site::{
    SHARED_RANGE_M, large_site, large_site_distorted, large_site_poses, large_site_shared,
    large_site_shared_distorted,
};
pub use monte_carlo::{McConfig, McRow, McStats, format_table, run_monte_carlo};
pub use scenario::{Scenario, thesis_scenario};
pub use tdoa::{TdoaNoise, add_tdoa, simulate_tdoa};

use crate::correction::Distortion;
use crate::geometry::{Aoa, Fov, Pose};
use nalgebra::Vector3;

/// `n` noisy AOA samples of `point_in_world` seen from `pose`: Gaussian noise of `noise_rad` on
/// each angle; with probability `outlier_fraction` a sample is replaced by a uniform draw over
/// the field of view (a gross outlier). `None` if the point is behind the sensor.
pub fn simulate_samples(
    rng: &mut Rng,
    pose: &Pose,
    point_in_world: &Vector3<f64>,
    n: usize,
    noise_rad: f64,
    outlier_fraction: f64,
    fov: &Fov,
) -> Option<(Vec<f64>, Vec<f64>)> {
    simulate_samples_distorted(
        rng,
        pose,
        point_in_world,
        n,
        noise_rad,
        outlier_fraction,
        fov,
        &Distortion::None,
    )
}

/// [`simulate_samples`] by a sensor with a systematic `distortion`: applied to the true AOA
/// before the noise (outliers stay uniform over the field of view).
#[allow(clippy::too_many_arguments)]
pub fn simulate_samples_distorted(
    rng: &mut Rng,
    pose: &Pose,
    point_in_world: &Vector3<f64>,
    n: usize,
    noise_rad: f64,
    outlier_fraction: f64,
    fov: &Fov,
    distortion: &Distortion,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let s = pose.point_in_sensor(point_in_world);
    if s.x <= 0.0 {
        return None;
    }
    let truth = distortion.distort(Aoa::from_point_in_sensor(&s).ok()?);
    let mut az = Vec::with_capacity(n);
    let mut el = Vec::with_capacity(n);
    for _ in 0..n {
        if outlier_fraction > 0.0 && rng.uniform() < outlier_fraction {
            az.push(rng.range(-fov.azimuth_rad, fov.azimuth_rad));
            el.push(rng.range(-fov.elevation_rad, fov.elevation_rad));
        } else {
            az.push(truth.azimuth_rad + noise_rad * rng.normal());
            el.push(truth.elevation_rad + noise_rad * rng.normal());
        }
    }
    Some((az, el))
}
