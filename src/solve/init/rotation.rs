//! Rotations from matched directions (Wahba's problem, solved by the SVD as in Kabsch's method).
//!
//! For weighted pairs `(aᵢ, bᵢ)` the rotation minimising `Σ ‖R aᵢ − bᵢ‖²` maximises
//! `tr(Rᵀ H)` with `H = Σ bᵢ aᵢᵀ`. With the SVD `H = U Σ Vᵀ` the maximiser over rotations is
//! `R = U diag(1, 1, d) Vᵀ`, `d = sign det(U Vᵀ)`: the `d` keeps `det R = +1` (without it a
//! reflection can win when the data are noisy or planar). `R` is unique while `σ₂ > 0`, i.e.
//! while the directions span at least a plane; with rank-2 `H` (two directions, or three
//! centred points) the third axis follows from the first two and the det fix.

use nalgebra::{Matrix3, Vector3};

use super::{BearingPair, InitError};

/// The tolerance of "(anti)parallel" and "collinear": the sine of the largest angle between
/// directions, or the largest distance off the line relative to the points' extent. 10⁻³ is the
/// one of the flexible solver's collinearity test (1 mm per metre): below it the rotation about
/// the line is decided by noise alone.
pub(crate) const COLLINEAR_TOLERANCE: f64 = 1e-3;

/// `R = U diag(1, 1, d) Vᵀ` from `H = U Σ Vᵀ`; `None` when `σ₂ ≤ 10⁻¹² σ₁` (all directions
/// parallel: the rotation about them is free) or anything is not finite.
pub(crate) fn rotation_from_correlation(h: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    if !h.iter().all(|v| v.is_finite()) {
        return None;
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut s: Vec<f64> = svd.singular_values.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    if s[0] <= 0.0 || s[1] <= 1e-12 * s[0] {
        return None;
    }
    // nalgebra returns the singular values unsorted: the det fix belongs on the smallest.
    let smallest = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(2, |(k, _)| k);
    let mut d = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(smallest, smallest)] = -1.0;
    }
    let r = u * d * v_t;
    r.iter().all(|v| v.is_finite()).then_some(r)
}

/// The rotation `R` (world from sensor) minimising `Σ ‖R sᵢ − wᵢ‖²` over unit directions
/// `sᵢ` (sensor frame) and `wᵢ` (world frame), both normalised here.
///
/// Errors: [`InitError::TooFewPoints`] with fewer than 2 usable pairs (zero or non-finite
/// directions are skipped), [`InitError::Collinear`] when the world directions or the sensor
/// directions are all (anti)parallel within 10⁻³ (sine of the angle) — the rotation about
/// them is then not observable.
pub fn wahba(
    sensor_directions: &[Vector3<f64>],
    world_directions: &[Vector3<f64>],
) -> Result<Matrix3<f64>, InitError> {
    let pairs: Vec<(Vector3<f64>, Vector3<f64>)> = sensor_directions
        .iter()
        .zip(world_directions)
        .filter_map(|(s, w)| Some((unit(s)?, unit(w)?)))
        .collect();
    if pairs.len() < 2 {
        return Err(InitError::TooFewPoints {
            needed: 2,
            have: pairs.len(),
        });
    }
    let sensor: Vec<Vector3<f64>> = pairs.iter().map(|p| p.0).collect();
    let world: Vec<Vector3<f64>> = pairs.iter().map(|p| p.1).collect();
    if all_parallel(&sensor) || all_parallel(&world) {
        return Err(InitError::Collinear);
    }
    let h = pairs
        .iter()
        .fold(Matrix3::zeros(), |h, (s, w)| h + w * s.transpose());
    rotation_from_correlation(&h).ok_or(InitError::Collinear)
}

/// The rotation of a sensor at the known `position_m`: [`wahba`] between the measured
/// bearings and the world directions `(qᵢ − p)/‖qᵢ − p‖`. A point at the sensor position has
/// no direction and is skipped; [`InitError::Collinear`] when all points lie on one line
/// through the sensor.
pub fn rotation_from_known_position(
    pairs: &[BearingPair],
    position_m: &Vector3<f64>,
) -> Result<Matrix3<f64>, InitError> {
    let sensor: Vec<Vector3<f64>> = pairs.iter().map(|p| p.bearing_in_sensor).collect();
    let world: Vec<Vector3<f64>> = pairs
        .iter()
        .map(|p| p.point_in_world - position_m)
        .collect();
    wahba(&sensor, &world)
}

/// The rigid transform `(R, p)` with `wᵢ ≈ R sᵢ + p` for matched point sets (Kabsch on the
/// centred points); `None` when the points are collinear or not finite.
pub(crate) fn kabsch_points(
    sensor: &[Vector3<f64>],
    world: &[Vector3<f64>],
) -> Option<(Matrix3<f64>, Vector3<f64>)> {
    if sensor.len() != world.len() || sensor.is_empty() {
        return None;
    }
    let n = sensor.len() as f64;
    let cs = sensor.iter().sum::<Vector3<f64>>() / n;
    let cw = world.iter().sum::<Vector3<f64>>() / n;
    let h = sensor
        .iter()
        .zip(world)
        .fold(Matrix3::zeros(), |h, (s, w)| {
            h + (w - cw) * (s - cs).transpose()
        });
    let r = rotation_from_correlation(&h)?;
    let p = cw - r * cs;
    p.iter().all(|v| v.is_finite()).then_some((r, p))
}

/// The unit vector along `v`, `None` for a zero or non-finite `v`.
pub(crate) fn unit(v: &Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (n.is_finite() && n > 0.0).then(|| v / n)
}

/// True if all (unit) directions are parallel or antiparallel to each other within
/// [`COLLINEAR_TOLERANCE`] (an empty or one-element list is).
pub(crate) fn all_parallel(directions: &[Vector3<f64>]) -> bool {
    let Some(first) = directions.first() else {
        return true;
    };
    directions
        .iter()
        .all(|d| d.cross(first).norm() < COLLINEAR_TOLERANCE)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geometry::exp_so3;
    use crate::stats::Rng;

    /// The angle of `aᵀ b`, accurate near 0 (atan2 of the skew part over the trace; the acos
    /// of the trace alone bottoms out at √(2ε) ≈ 2 · 10⁻⁸).
    pub(crate) fn rotation_angle(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
        let m = a.transpose() * b;
        let w = Vector3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        );
        (0.5 * w.norm()).atan2(0.5 * (m.trace() - 1.0))
    }

    fn random_unit(rng: &mut Rng) -> Vector3<f64> {
        loop {
            let v = Vector3::new(rng.normal(), rng.normal(), rng.normal());
            if v.norm() > 1e-3 {
                return v.normalize();
            }
        }
    }

    fn random_rotation(rng: &mut Rng) -> Matrix3<f64> {
        exp_so3(&(random_unit(rng) * rng.range(0.0, std::f64::consts::PI)))
    }

    #[test]
    fn exact_directions_give_the_rotation_back() {
        let mut rng = Rng::new(11);
        for trial in 0..300 {
            let r = random_rotation(&mut rng);
            let n = 2 + trial % 5;
            let s: Vec<Vector3<f64>> = (0..n).map(|_| random_unit(&mut rng)).collect();
            // Nearly parallel directions fix the rotation about them only to ε / sin²(angle).
            if s.iter().all(|d| d.cross(&s[0]).norm() < 0.1) {
                continue;
            }
            // Unnormalised world directions: wahba normalises them.
            let w: Vec<Vector3<f64>> = s.iter().map(|s| r * s * rng.range(0.5, 9.0)).collect();
            let est = wahba(&s, &w).unwrap();
            let err = rotation_angle(&est, &r);
            assert!(err < 1e-10, "trial {trial}: {err}");
            assert!((est.determinant() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn noisy_directions_are_least_squares_and_proper() {
        // The estimate is a rotation and no nearby rotation has a lower cost.
        let mut rng = Rng::new(12);
        for _ in 0..50 {
            let r = random_rotation(&mut rng);
            let s: Vec<Vector3<f64>> = (0..6).map(|_| random_unit(&mut rng)).collect();
            let w: Vec<Vector3<f64>> = s
                .iter()
                .map(|s| (r * s + 0.05 * random_unit(&mut rng)).normalize())
                .collect();
            let est = wahba(&s, &w).unwrap();
            assert!((est.determinant() - 1.0).abs() < 1e-12);
            let cost = |m: &Matrix3<f64>| -> f64 {
                s.iter()
                    .zip(&w)
                    .map(|(s, w)| (m * s - w).norm_squared())
                    .sum()
            };
            let c0 = cost(&est);
            for _ in 0..20 {
                let nudged = est * exp_so3(&(random_unit(&mut rng) * 1e-3));
                assert!(cost(&nudged) >= c0 - 1e-15);
            }
        }
    }

    #[test]
    fn parallel_directions_are_degenerate() {
        let s = [Vector3::x(), -Vector3::x(), Vector3::x() * 2.0];
        let w = [Vector3::y(), Vector3::z(), Vector3::x()];
        assert_eq!(wahba(&s, &w), Err(InitError::Collinear));
        assert_eq!(wahba(&w, &s), Err(InitError::Collinear));
        assert_eq!(
            wahba(&[Vector3::x()], &[Vector3::y()]),
            Err(InitError::TooFewPoints { needed: 2, have: 1 })
        );
        // A zero direction does not count.
        assert_eq!(
            wahba(
                &[Vector3::x(), Vector3::zeros()],
                &[Vector3::y(), Vector3::z()]
            ),
            Err(InitError::TooFewPoints { needed: 2, have: 1 })
        );
    }

    #[test]
    fn kabsch_recovers_a_rigid_transform_from_three_points() {
        let mut rng = Rng::new(13);
        for _ in 0..200 {
            let r = random_rotation(&mut rng);
            let p = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 5.0;
            let s: Vec<Vector3<f64>> = (0..3).map(|_| random_unit(&mut rng) * 4.0).collect();
            let w: Vec<Vector3<f64>> = s.iter().map(|s| r * s + p).collect();
            let (re, pe) = kabsch_points(&s, &w).unwrap();
            assert!((re - r).abs().max() < 1e-10);
            assert!((pe - p).norm() < 1e-9);
        }
    }
}
