//! A small damped Gauss-Newton on the bearing errors of a candidate's inliers.
//!
//! The residual of point `i` is its gnomonic (tangent-plane) offset from the measured bearing
//! `bᵢ`: `rᵢ = T sᵢ / (bᵢ · sᵢ)` with `sᵢ = Rᵀ(qᵢ − p)` and `T` the rows of an orthonormal
//! basis `t₁, t₂ ⟂ bᵢ` — the two components of the angle error to first order (`tan θ`), and
//! growing without bound towards 90°, so a step can never trade a point for its mirror image.
//! With the pose perturbed as in the flexible solver (`p ← p + δp`, `R ← R Exp([δω]×)`):
//! `∂rᵢ/∂sᵢ = (T − rᵢ bᵢᵀ)/(bᵢ · sᵢ)`, `∂s/∂δp = −Rᵀ`, `∂s/∂δω = [s]×`.

use nalgebra::{Matrix2x3, Matrix3, Matrix6, SMatrix, Vector2, Vector3, Vector6};

use super::BearingPair;
use crate::geometry::exp_so3;

/// Below this cosine between predicted and measured bearing a step is refused.
const MIN_COSINE: f64 = 0.1;

/// The pose `(R, p)` refined on `pairs[idx]` (only `R` when `rotation_only`); the input pose
/// when no step lowers the cost.
pub(crate) fn refine(
    r0: &Matrix3<f64>,
    p0: &Vector3<f64>,
    pairs: &[BearingPair],
    idx: &[usize],
    rotation_only: bool,
) -> (Matrix3<f64>, Vector3<f64>) {
    let bases: Vec<(Vector3<f64>, Vector3<f64>, Matrix2x3<f64>)> = idx
        .iter()
        .filter_map(|&i| pairs.get(i))
        .map(|pair| {
            let b = pair.bearing_in_sensor;
            let helper = if b.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            let t1 = b.cross(&helper).normalize();
            let t2 = b.cross(&t1);
            (
                pair.point_in_world,
                b,
                Matrix2x3::from_rows(&[t1.transpose(), t2.transpose()]),
            )
        })
        .collect();
    let cost = |r: &Matrix3<f64>, p: &Vector3<f64>| -> Option<f64> {
        let mut c = 0.0;
        for (q, b, t) in &bases {
            let s = r.tr_mul(&(q - p));
            let bs = b.dot(&s);
            if bs.is_nan() || bs <= MIN_COSINE * s.norm() {
                return None;
            }
            c += (t * s / bs).norm_squared();
        }
        Some(c)
    };
    let (mut r, mut p) = (*r0, *p0);
    let Some(mut c) = cost(&r, &p) else {
        return (r, p);
    };
    let mut damping = 1e-9;
    for _ in 0..20 {
        let mut a = Matrix6::<f64>::zeros();
        let mut g = Vector6::<f64>::zeros();
        for (q, b, t) in &bases {
            let s = r.tr_mul(&(q - p));
            let bs = b.dot(&s);
            let res: Vector2<f64> = t * s / bs;
            let dr_ds: Matrix2x3<f64> = (t - res * b.transpose()) / bs;
            let mut j = SMatrix::<f64, 2, 6>::zeros();
            if !rotation_only {
                j.fixed_view_mut::<2, 3>(0, 0)
                    .copy_from(&(-dr_ds * r.transpose()));
            }
            j.fixed_view_mut::<2, 3>(0, 3)
                .copy_from(&(dr_ds * s.cross_matrix()));
            a += j.transpose() * j;
            g += j.transpose() * res;
        }
        if rotation_only {
            for k in 0..3 {
                a[(k, k)] = 1.0;
            }
        }
        let mut improved = false;
        while damping < 1e6 {
            let mut damped = a;
            for k in 0..6 {
                damped[(k, k)] += damping * a[(k, k)].max(1e-12);
            }
            let Some(step) = damped.cholesky().map(|ch| ch.solve(&(-g))) else {
                damping *= 100.0;
                continue;
            };
            if !step.iter().all(|v| v.is_finite()) {
                damping *= 100.0;
                continue;
            }
            let p_new = p + step.fixed_rows::<3>(0);
            let r_new = r * exp_so3(&step.fixed_rows::<3>(3).into_owned());
            match cost(&r_new, &p_new) {
                Some(c_new) if c_new < c => {
                    let small = step.norm() < 1e-12 * (1.0 + p.norm());
                    let flat = c - c_new <= 1e-14 * c;
                    (r, p, c) = (r_new, p_new, c_new);
                    damping = (damping / 10.0).max(1e-12);
                    improved = !(small || flat);
                    break;
                }
                _ => damping *= 100.0,
            }
        }
        if !improved {
            break;
        }
    }
    (r, p)
}
