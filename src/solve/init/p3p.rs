//! The absolute pose from three bearings (P3P), in the form of Lambda Twist (Persson & Nordberg,
//! ECCV 2018): every real solution, up to four. See the module docs of [`super`] for the
//! derivation.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use super::rotation::{kabsch_points, unit};
use crate::geometry::Pose;

/// A P3P solution: `point_in_world = world_from_sensor · point_in_sensor + position_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct P3pSolution {
    /// The rotation `R` (world from sensor).
    pub world_from_sensor: Matrix3<f64>,
    /// The sensor position `p` (m).
    pub position_m: Vector3<f64>,
    /// The depths `λᵢ > 0`: the distances from the sensor to the three points (m).
    pub depths_m: Vector3<f64>,
}

impl P3pSolution {
    /// As a [`Pose`]. Its Euler angles lose the rotation's precision near pitch ±90° (yaw and
    /// roll then turn about one axis): keep [`P3pSolution::world_from_sensor`] where it matters.
    pub fn pose(&self) -> Pose {
        Pose::from_rotation(self.position_m, &self.world_from_sensor)
    }
}

/// Every pose that sees the world points `points_in_world[i]` along the unit bearings
/// `bearings_in_sensor[i]` (sensor frame, anywhere on the sphere; normalised here), with all
/// three points at a positive depth: up to four poses, in no particular order.
///
/// Degenerate input — collinear or coincident world points, a zero or non-finite bearing or
/// point — gives no solutions (an empty list), never a NaN pose. Noise-free input gives the
/// true pose among the solutions to about 10⁻¹¹ of the scene's size (the depths are polished
/// by Gauss-Newton on the three law-of-cosines equations).
pub fn p3p(
    bearings_in_sensor: &[Vector3<f64>; 3],
    points_in_world: &[Vector3<f64>; 3],
) -> Vec<P3pSolution> {
    let mut out = Vec::with_capacity(4);
    let (Some(y0), Some(y1), Some(y2)) = (
        unit(&bearings_in_sensor[0]),
        unit(&bearings_in_sensor[1]),
        unit(&bearings_in_sensor[2]),
    ) else {
        return out;
    };
    let y = [y0, y1, y2];
    let x = points_in_world;
    if !x.iter().all(|p| p.iter().all(|v| v.is_finite())) {
        return out;
    }
    let d01 = x[0] - x[1];
    let d02 = x[0] - x[2];
    let d12 = x[1] - x[2];
    // Collinear or coincident world points: the pose turns freely about their line.
    if d01.cross(&d02).norm() <= 1e-9 * d01.norm() * d02.norm() || d01.norm() == 0.0 {
        return out;
    }
    let a = Distances {
        a01: d01.norm_squared(),
        a02: d02.norm_squared(),
        a12: d12.norm_squared(),
    };
    let c = Cosines {
        c01: y[0].dot(&y[1]),
        c02: y[0].dot(&y[2]),
        c12: y[1].dot(&y[2]),
    };
    for depths in depth_solutions(&a, &c) {
        let s = [y[0] * depths.x, y[1] * depths.y, y[2] * depths.z];
        let Some((r, p)) = kabsch_points(&s, x) else {
            continue;
        };
        let candidate = P3pSolution {
            world_from_sensor: r,
            position_m: p,
            depths_m: depths,
        };
        // Two roots can meet at one solution (a double root of the pencil): keep it once.
        let scale = depths.amax().max(1.0);
        if out
            .iter()
            .all(|o: &P3pSolution| (o.depths_m - depths).amax() > 1e-9 * scale)
        {
            out.push(candidate);
        }
    }
    out
}

/// Squared distances between the world points.
struct Distances {
    a01: f64,
    a02: f64,
    a12: f64,
}

/// Cosines of the angles between the bearings.
struct Cosines {
    c01: f64,
    c02: f64,
    c12: f64,
}

/// The quadratic form `M_ij` with `Λᵀ M_ij Λ = ‖λᵢ yᵢ − λⱼ yⱼ‖² = λᵢ² + λⱼ² − 2 c_ij λᵢ λⱼ`.
fn pair_form(i: usize, j: usize, cij: f64) -> Matrix3<f64> {
    let mut m = Matrix3::zeros();
    m[(i, i)] = 1.0;
    m[(j, j)] = 1.0;
    m[(i, j)] = -cij;
    m[(j, i)] = -cij;
    m
}

/// All positive depth triples `Λ = (λ₀, λ₁, λ₂)` solving the three law-of-cosines equations.
fn depth_solutions(a: &Distances, c: &Cosines) -> Vec<Vector3<f64>> {
    let m01 = pair_form(0, 1, c.c01);
    let m02 = pair_form(0, 2, c.c02);
    let m12 = pair_form(1, 2, c.c12);
    // Two homogeneous conics through every solution ray.
    let d1 = m01 * a.a12 - m12 * a.a01;
    let d2 = m02 * a.a12 - m12 * a.a02;
    let mut found: Vec<Vector3<f64>> = Vec::with_capacity(4);
    let Some((v0, s_a, v_a, s_b, v_b)) = degenerate_member(&d1, &d2) else {
        return found;
    };
    // σa (vaᵀΛ)² + σb (vbᵀΛ)² = 0 with σa σb < 0: the planes vaᵀΛ = ±s vbᵀΛ, s = √(−σb/σa).
    let s = (-s_b / s_a).sqrt();
    for sign in [1.0, -1.0] {
        // The plane (va − sign·s·vb)ᵀΛ = 0 is spanned by v0 and m = s·va + sign·vb.
        let m = v_a * s + v_b * sign;
        // Restrict the better-conditioned of D1, D2 to the plane: q(α, β) for Λ = α v0 + β m.
        let restrict = |d: &Matrix3<f64>| {
            let q = [v0.dot(&(d * v0)), v0.dot(&(d * m)), m.dot(&(d * m))];
            let size = d.norm() * m.norm_squared().max(1.0);
            (q, q.iter().fold(0.0f64, |acc, v| acc.max(v.abs())) / size)
        };
        let (q1, w1) = restrict(&d1);
        let (q2, w2) = restrict(&d2);
        let (q, w) = if w1 >= w2 { (q1, w1) } else { (q2, w2) };
        if w.is_nan() || w <= 1e-14 {
            continue;
        }
        for ray in binary_quadratic_rays(q, &v0, &m) {
            if let Some(depths) = scale_and_polish(&ray, a, c, &[m01, m02, m12]) {
                found.push(depths);
            }
        }
    }
    found
}

/// The degenerate member `D0 = D1 + γ D2` (or `D2` itself, `γ = ∞`) of the pencil that is a
/// pair of real planes — indefinite, eigenvalues `σa σb < 0` besides the zero one — choosing
/// the best conditioned when several are. Returns `(v0, σa, va, σb, vb)`.
#[allow(clippy::type_complexity)]
fn degenerate_member(
    d1: &Matrix3<f64>,
    d2: &Matrix3<f64>,
) -> Option<(Vector3<f64>, f64, Vector3<f64>, f64, Vector3<f64>)> {
    // det(D1 + γ D2) = det D1 + γ tr(adj(D1) D2) + γ² tr(D1 adj(D2)) + γ³ det D2 (3 × 3).
    let adj1 = adjugate(d1);
    let adj2 = adjugate(d2);
    let k0 = d1.determinant();
    let k1 = (adj1 * d2).trace();
    let k2 = (d1 * adj2).trace();
    let k3 = d2.determinant();
    let mut members: Vec<Matrix3<f64>> = real_cubic_roots(k3, k2, k1, k0)
        .into_iter()
        .map(|g| d1 + d2 * g)
        .collect();
    let scale = k0.abs().max(k1.abs()).max(k2.abs()).max(k3.abs());
    if k3.abs() <= 1e-10 * scale {
        // The cubic lost its leading term: D2 itself is (nearly) degenerate.
        members.push(*d2);
    }
    let mut best: Option<(f64, (Vector3<f64>, f64, Vector3<f64>, f64, Vector3<f64>))> = None;
    for d0 in members {
        let norm = d0.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            continue;
        }
        let eig = SymmetricEigen::new(d0 / norm);
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&i, &j| {
            eig.eigenvalues[i]
                .abs()
                .total_cmp(&eig.eigenvalues[j].abs())
        });
        let (i0, ia, ib) = (idx[0], idx[1], idx[2]);
        let (sa, sb) = (eig.eigenvalues[ia], eig.eigenvalues[ib]);
        if sa * sb >= 0.0 {
            continue;
        }
        // How far from a double plane (σa → 0) and how near rank 2 (σ0 → 0) it is.
        let quality = sa.abs().min(sb.abs()) - 10.0 * eig.eigenvalues[i0].abs();
        let entry = (
            eig.eigenvectors.column(i0).into_owned(),
            sb,
            eig.eigenvectors.column(ib).into_owned(),
            sa,
            eig.eigenvectors.column(ia).into_owned(),
        );
        if best.as_ref().is_none_or(|(q, _)| quality > *q) {
            best = Some((quality, entry));
        }
    }
    best.map(|(_, e)| e)
}

/// The rays `Λ = α v0 + β m` with `q₀ α² + 2 q₁ α β + q₂ β² = 0` (numerically stable roots; a
/// slightly negative discriminant, from rounding at a double root, counts as zero).
fn binary_quadratic_rays(q: [f64; 3], v0: &Vector3<f64>, m: &Vector3<f64>) -> Vec<Vector3<f64>> {
    let [q0, q1, q2] = q;
    let mut disc = q1 * q1 - q0 * q2;
    if disc < 0.0 {
        if disc < -1e-10 * (q1 * q1 + (q0 * q2).abs()) {
            return Vec::new();
        }
        disc = 0.0;
    }
    // Solve for the ratio whose leading coefficient is the larger.
    let (lead, mid, tail, alpha_over_beta) = if q0.abs() >= q2.abs() {
        (q0, q1, q2, true)
    } else {
        (q2, q1, q0, false)
    };
    if lead == 0.0 {
        return Vec::new();
    }
    // lead t² + 2 mid t + tail = 0.
    let sign = if mid >= 0.0 { 1.0 } else { -1.0 };
    let big = -(mid + sign * disc.sqrt());
    let mut roots = vec![big / lead];
    if big != 0.0 {
        roots.push(tail / big);
    }
    roots
        .into_iter()
        .filter(|t| t.is_finite())
        .map(|t| {
            if alpha_over_beta {
                v0 * t + m
            } else {
                v0 + m * t
            }
        })
        .collect()
}

/// Scales a solution ray to the distances, makes the depths positive (or rejects the ray) and
/// polishes them by Gauss-Newton on `λᵢ² + λⱼ² − 2 c_ij λᵢ λⱼ = a_ij`.
fn scale_and_polish(
    ray: &Vector3<f64>,
    a: &Distances,
    c: &Cosines,
    forms: &[Matrix3<f64>; 3],
) -> Option<Vector3<f64>> {
    let targets = [a.a01, a.a02, a.a12];
    // Scale with the pair of the longest distance (the best conditioned of the three).
    let k = (0..3).max_by(|&i, &j| targets[i].total_cmp(&targets[j]))?;
    let form_value = ray.dot(&(forms[k] * ray));
    if form_value.is_nan() || form_value <= 0.0 {
        return None;
    }
    let mut l = ray * (targets[k] / form_value).sqrt();
    if l.sum() < 0.0 {
        l = -l;
    }
    if !l.iter().all(|v| *v > 0.0) {
        return None;
    }
    let residual = |l: &Vector3<f64>| {
        Vector3::new(
            l.x * l.x + l.y * l.y - 2.0 * c.c01 * l.x * l.y - a.a01,
            l.x * l.x + l.z * l.z - 2.0 * c.c02 * l.x * l.z - a.a02,
            l.y * l.y + l.z * l.z - 2.0 * c.c12 * l.y * l.z - a.a12,
        )
    };
    let mut r = residual(&l);
    for _ in 0..5 {
        let j = Matrix3::new(
            2.0 * (l.x - c.c01 * l.y),
            2.0 * (l.y - c.c01 * l.x),
            0.0,
            2.0 * (l.x - c.c02 * l.z),
            0.0,
            2.0 * (l.z - c.c02 * l.x),
            0.0,
            2.0 * (l.y - c.c12 * l.z),
            2.0 * (l.z - c.c12 * l.y),
        );
        let Some(step) = j.lu().solve(&r) else {
            break;
        };
        let next = l - step;
        let r_next = residual(&next);
        if r_next.norm().is_nan() || r_next.norm() >= r.norm() {
            break;
        }
        l = next;
        r = r_next;
    }
    (l.iter().all(|v| *v > 0.0 && v.is_finite())).then_some(l)
}

/// The adjugate (transposed cofactor matrix) of a 3 × 3 matrix.
fn adjugate(m: &Matrix3<f64>) -> Matrix3<f64> {
    let c = |r0: usize, r1: usize, c0: usize, c1: usize| {
        m[(r0, c0)] * m[(r1, c1)] - m[(r0, c1)] * m[(r1, c0)]
    };
    Matrix3::new(
        c(1, 2, 1, 2),
        -c(0, 2, 1, 2),
        c(0, 1, 1, 2),
        -c(1, 2, 0, 2),
        c(0, 2, 0, 2),
        -c(0, 1, 0, 2),
        c(1, 2, 0, 1),
        -c(0, 2, 0, 1),
        c(0, 1, 0, 1),
    )
}

/// The real roots of `k3 x³ + k2 x² + k1 x + k0` (Cardano / Viète, each polished by Newton).
/// A vanishing leading coefficient falls back to the quadratic.
pub(crate) fn real_cubic_roots(k3: f64, k2: f64, k1: f64, k0: f64) -> Vec<f64> {
    let scale = k3.abs().max(k2.abs()).max(k1.abs()).max(k0.abs());
    if !(scale > 0.0 && scale.is_finite()) {
        return Vec::new();
    }
    let (k3, k2, k1, k0) = (k3 / scale, k2 / scale, k1 / scale, k0 / scale);
    let mut roots = Vec::with_capacity(3);
    if k3.abs() <= 1e-14 {
        real_quadratic_roots(k2, k1, k0, &mut roots);
    } else {
        // x³ + b x² + c x + d; x = t − b/3 gives t³ + p t + q.
        let (b, c, d) = (k2 / k3, k1 / k3, k0 / k3);
        let p = c - b * b / 3.0;
        let q = 2.0 * b * b * b / 27.0 - b * c / 3.0 + d;
        let shift = -b / 3.0;
        let disc = q * q / 4.0 + p * p * p / 27.0;
        if disc > 0.0 {
            let u = (-q / 2.0 - q.signum() * disc.sqrt()).cbrt();
            let t = if u == 0.0 { 0.0 } else { u - p / (3.0 * u) };
            roots.push(t + shift);
        } else if p == 0.0 {
            roots.push(shift);
        } else {
            let r = 2.0 * (-p / 3.0).sqrt();
            let phi = ((3.0 * q / (p * r)).clamp(-1.0, 1.0)).acos() / 3.0;
            for k in 0..3 {
                roots.push(r * (phi - std::f64::consts::TAU * k as f64 / 3.0).cos() + shift);
            }
        }
    }
    let f = |x: f64| ((k3 * x + k2) * x + k1) * x + k0;
    let df = |x: f64| (3.0 * k3 * x + 2.0 * k2) * x + k1;
    for x in &mut roots {
        for _ in 0..4 {
            let (fx, dfx) = (f(*x), df(*x));
            if dfx == 0.0 {
                break;
            }
            let next = *x - fx / dfx;
            if f(next).is_nan() || f(next).abs() >= fx.abs() {
                break;
            }
            *x = next;
        }
    }
    roots.retain(|x| x.is_finite());
    roots
}

/// Real roots of `a x² + b x + c` (stable form), appended to `out`.
fn real_quadratic_roots(a: f64, b: f64, c: f64, out: &mut Vec<f64>) {
    if a == 0.0 {
        if b != 0.0 {
            out.push(-c / b);
        }
        return;
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return;
    }
    let big = -0.5 * (b + if b >= 0.0 { 1.0 } else { -1.0 } * disc.sqrt());
    out.push(big / a);
    if big != 0.0 {
        out.push(c / big);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::exp_so3;
    use crate::solve::init::rotation::tests::rotation_angle;
    use crate::stats::Rng;

    fn random_unit(rng: &mut Rng) -> Vector3<f64> {
        loop {
            let v = Vector3::new(rng.normal(), rng.normal(), rng.normal());
            if v.norm() > 1e-3 {
                return v.normalize();
            }
        }
    }

    #[test]
    fn cubic_roots_match_known_factors() {
        // (x − 1)(x + 2)(x − 3) = x³ − 2x² − 5x + 6.
        let mut r = real_cubic_roots(1.0, -2.0, -5.0, 6.0);
        r.sort_by(f64::total_cmp);
        assert_eq!(r.len(), 3);
        for (got, want) in r.iter().zip([-2.0, 1.0, 3.0]) {
            assert!((got - want).abs() < 1e-13, "{got} vs {want}");
        }
        // (x − 2)(x² + 1): one real root.
        let r = real_cubic_roots(1.0, -2.0, 1.0, -2.0);
        assert_eq!(r.len(), 1);
        assert!((r[0] - 2.0).abs() < 1e-13);
        // Degenerate to a quadratic: 2x² − 8 = 0.
        let mut r = real_cubic_roots(0.0, 2.0, 0.0, -8.0);
        r.sort_by(f64::total_cmp);
        assert!((r[0] + 2.0).abs() < 1e-13 && (r[1] - 2.0).abs() < 1e-13);
        assert!(real_cubic_roots(0.0, 0.0, 0.0, 0.0).is_empty());
    }

    /// Random poses (any orientation), points all around the sensor (bearings on the whole
    /// sphere): the true pose is among the solutions, and every solution reproduces the three
    /// bearings and the points' positive depths.
    #[test]
    fn noise_free_random_geometries() {
        let mut rng = Rng::new(2024);
        let mut worst_truth = 0.0f64;
        let mut worst_reprojection = 0.0f64;
        let mut counts = [0usize; 5];
        let trials = 1000;
        for trial in 0..trials {
            let r = exp_so3(&(random_unit(&mut rng) * rng.range(0.0, std::f64::consts::PI)));
            let p = Vector3::new(
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0),
                rng.range(0.0, 4.0),
            );
            let s: [Vector3<f64>; 3] =
                std::array::from_fn(|_| random_unit(&mut rng) * rng.range(0.5, 12.0));
            let x: [Vector3<f64>; 3] = std::array::from_fn(|i| r * s[i] + p);
            let y: [Vector3<f64>; 3] = std::array::from_fn(|i| s[i].normalize());
            // Skip triples that are nearly collinear (the problem itself is then unstable).
            let area = (x[0] - x[1]).cross(&(x[0] - x[2])).norm();
            if area
                < 0.05
                    * (x[0] - x[1])
                        .norm_squared()
                        .max((x[0] - x[2]).norm_squared())
            {
                continue;
            }
            let sols = p3p(&y, &x);
            counts[sols.len()] += 1;
            let best = sols
                .iter()
                .map(|sol| {
                    let dr = rotation_angle(&sol.world_from_sensor, &r);
                    let dp = (sol.position_m - p).norm() / p.norm().max(1.0);
                    dr.max(dp)
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < 1e-9,
                "trial {trial}: truth not found ({best:e}, {} solutions)",
                sols.len()
            );
            worst_truth = worst_truth.max(best);
            for sol in &sols {
                assert!((sol.world_from_sensor.determinant() - 1.0).abs() < 1e-12);
                for i in 0..3 {
                    let seen = sol.world_from_sensor.transpose() * (x[i] - sol.position_m);
                    let angle = seen.normalize().cross(&y[i]).norm();
                    assert!(
                        seen.dot(&y[i]) > 0.0,
                        "trial {trial}: point behind the bearing"
                    );
                    worst_reprojection = worst_reprojection.max(angle);
                }
            }
        }
        eprintln!(
            "worst truth error {worst_truth:e}, worst bearing error {worst_reprojection:e}, solution counts {counts:?}"
        );
        assert!(worst_reprojection < 1e-8, "{worst_reprojection:e}");
        assert!(counts[0] == 0, "{counts:?}");
    }

    #[test]
    fn degenerate_triples_give_nothing() {
        let y = [Vector3::x(), Vector3::y(), Vector3::z()];
        let collinear = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(3.0, 0.0, 0.0),
        ];
        assert!(p3p(&y, &collinear).is_empty());
        let coincident = [Vector3::new(1.0, 0.0, 0.0); 3];
        assert!(p3p(&y, &coincident).is_empty());
        let ok = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
        ];
        assert!(p3p(&[Vector3::x(), Vector3::zeros(), Vector3::z()], &ok).is_empty());
        assert!(
            p3p(
                &[Vector3::x(), Vector3::new(f64::NAN, 0.0, 0.0), Vector3::z()],
                &ok
            )
            .is_empty()
        );
        // The bearings from the origin to the three unit points: the origin pose is found.
        let sols = p3p(&y, &ok);
        assert!(
            sols.iter()
                .any(|s| s.position_m.norm() < 1e-12 && s.pose().yaw_rad.abs() < 1e-12)
        );
    }
}
