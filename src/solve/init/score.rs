//! Scoring a pose hypothesis over all points: bearing angle errors, inliers, MSAC cost.

use nalgebra::{Matrix3, Vector3};

use super::BearingPair;

/// The angle (rad, in [0, π]) between the bearing predicted by `(r, p)` for `pair` and the
/// measured one; π for a point at the sensor position.
pub(crate) fn angle_error(r: &Matrix3<f64>, p: &Vector3<f64>, pair: &BearingPair) -> f64 {
    let s = r.tr_mul(&(pair.point_in_world - p));
    let b = &pair.bearing_in_sensor;
    let cross = s.cross(b).norm();
    let dot = s.dot(b);
    if cross == 0.0 && dot <= 0.0 {
        return std::f64::consts::PI;
    }
    // atan2 keeps small angles accurate (acos of a dot product would not).
    cross.atan2(dot)
}

/// `(Σ min(θᵢ², T²), number of θᵢ < T)` over `pairs`.
pub(crate) fn msac(
    r: &Matrix3<f64>,
    p: &Vector3<f64>,
    pairs: &[BearingPair],
    t: f64,
) -> (f64, usize) {
    let t2 = t * t;
    pairs.iter().fold((0.0, 0), |(cost, n), pair| {
        let e = angle_error(r, p, pair);
        if e < t {
            (cost + e * e, n + 1)
        } else {
            (cost + t2, n)
        }
    })
}

/// The indices of the inliers and the RMS of their angle errors.
pub(crate) fn inliers(
    r: &Matrix3<f64>,
    p: &Vector3<f64>,
    pairs: &[BearingPair],
    t: f64,
) -> (Vec<usize>, f64) {
    let mut idx = Vec::with_capacity(pairs.len());
    let mut sum = 0.0;
    for (i, pair) in pairs.iter().enumerate() {
        let e = angle_error(r, p, pair);
        if e < t {
            idx.push(i);
            sum += e * e;
        }
    }
    let rms = if idx.is_empty() {
        0.0
    } else {
        (sum / idx.len() as f64).sqrt()
    };
    (idx, rms)
}
