//! The fix: triangulation start, robust Gauss-Newton, covariance and DOP (see the module docs).
//!
//! **When a fix is a fix** (one rule, applied to every fix this crate makes; docs/accuracy.md).
//! Gauss-Newton always ends somewhere; the place is a tag position only if all of these hold,
//! otherwise the fix *fails* ([`FixReport::position_m`] is `None`, and an evaluation counts it
//! as an error larger than any other, never as a number in the percentiles):
//!
//! 1. **It descended.** The last step was accepted by the line search, or the full step was
//!    already negligible: below 1 µm ([`CONVERGED_STEP_M`]), or with a Gauss-Newton decrement
//!    `gᵀH⁻¹g` (the normalised cost it could still gain) below [`NEGLIGIBLE_DECREMENT`]. A line
//!    search that refuses every halving of a step that still promised more ends as
//!    [`FixTermination::NoDescent`], not as converged.
//! 2. **It is not at a sensor.** At least [`FixOptions::min_range_m`] (0.3 m: where an array a
//!    few centimetres wide no longer sees a far-field bearing, and where the bearing of a
//!    point collapses to undefined at 0) from every sensor it used. A fix that collapses onto a
//!    sensor satisfies that sensor's angles trivially — a degenerate solution.
//! 3. **Every sensor it used can see it.** In front of the sensor, and inside its field of view
//!    widened by [`FixOptions::reject_sigmas`] × the sensor's σ (noise may put a measurement
//!    near the edge; a prediction far outside means the rays met behind or beside it).
//! 4. **It is plausibly near.** Within [`FixOptions::max_range_m`] (50 m: beyond the range of
//!    indoor AOA sensors) of every sensor it used, and inside [`FixOptions::site_bounds_m`]
//!    when given (an evaluation passes the box of all sensors and surveyed points grown by
//!    [`SITE_MARGIN_M`] = 10 m on every side).
//! 5. **It is determined.** Its 1-σ position uncertainty `√trace(Σ)` is at most
//!    [`FixOptions::max_sigma_m`] (5 m): a near-horizontal ray cut with a known tag height
//!    lands anywhere along it.

use nalgebra::{Matrix3, Vector3};

use crate::geometry::{Aoa, Fov, Pose, wrap_angle_rad};

/// A calibrated sensor as the locator sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct LocatorSensor {
    /// Sensor id.
    pub id: String,
    /// Its (solved) pose.
    pub pose: Pose,
    /// 1-σ noise of each of its angles (rad).
    pub sigma_rad: f64,
    /// Measurements outside are not used.
    pub fov: Fov,
}

/// One measurement entering the fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Term {
    /// An azimuth/elevation pair measured by `sensor` (index into the sensor list).
    Aoa {
        /// Sensor index.
        sensor: usize,
        /// What it measured.
        measured: Aoa,
    },
    /// A time difference of arrival as range (m): arrival at `sensor` minus arrival at
    /// `reference`, `|x − p_s| − |x − p_r| + offset_m`, where `offset_m` is the difference of
    /// their cable offsets `c_s − c_r` (CONVENTIONS: metres of range).
    Tdoa {
        /// Sensor index.
        sensor: usize,
        /// Reference sensor index.
        reference: usize,
        /// Measured range difference (m).
        measured_m: f64,
        /// Cable offset difference `c_s − c_r` (m).
        offset_m: f64,
        /// 1-σ of the measurement (m).
        sigma_m: f64,
    },
}

impl Term {
    /// The sensor the term belongs to (for TDOA, the non-reference one).
    pub fn sensor(&self) -> usize {
        match self {
            Term::Aoa { sensor, .. } | Term::Tdoa { sensor, .. } => *sensor,
        }
    }

    /// Equations the term adds (2 for an angle pair, 1 for a time difference).
    fn rows(&self) -> usize {
        match self {
            Term::Aoa { .. } => 2,
            Term::Tdoa { .. } => 1,
        }
    }
}

/// A full Gauss-Newton step below this (m) is convergence even if the line search cannot
/// lower the cost further (rounding at the minimum).
pub const CONVERGED_STEP_M: f64 = 1e-6;

/// A refused step whose Gauss-Newton decrement (normalised cost still to gain) is below this
/// is convergence: the fix is within a thousandth of its σ of the minimum.
pub const NEGLIGIBLE_DECREMENT: f64 = 1e-6;

/// The margin (m) by which an evaluation grows the box of sensors and surveyed points to bound
/// plausible fixes (rule 4 of the module docs).
pub const SITE_MARGIN_M: f64 = 10.0;

/// Options of a fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixOptions {
    /// Known tag height (m): solve x, y only ("2D mode").
    pub known_z_m: Option<f64>,
    /// Huber threshold on a sensor's normalised residual norm.
    pub huber_k: f64,
    /// A sensor whose normalised residual exceeds this after convergence is rejected.
    pub reject_sigmas: f64,
    /// Gauss-Newton iteration limit.
    pub max_iterations: usize,
    /// A fix nearer than this (m) to a sensor it used is degenerate (rule 2).
    pub min_range_m: f64,
    /// A fix farther than this (m) from a sensor it used is implausible (rule 4).
    pub max_range_m: f64,
    /// A fix outside this box (min and max corner, m) is implausible (rule 4).
    pub site_bounds_m: Option<[Vector3<f64>; 2]>,
    /// A fix whose 1-σ position uncertainty `√trace(Σ)` exceeds this (m) fails (rule 5).
    pub max_sigma_m: f64,
}

impl Default for FixOptions {
    fn default() -> Self {
        Self {
            known_z_m: None,
            huber_k: 1.345,
            reject_sigmas: 5.0,
            max_iterations: 30,
            min_range_m: 0.3,
            max_range_m: 50.0,
            site_bounds_m: None,
            max_sigma_m: 5.0,
        }
    }
}

/// Why a sensor's measurement was not used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorRejection {
    /// A NaN or infinite angle.
    NonFinite,
    /// Outside the sensor's field of view.
    OutsideFov,
    /// The fix lies behind the sensor.
    BehindSensor,
    /// Its residual was this many σ after the robust fit.
    Outlier {
        /// Normalised residual norm.
        sigmas: f64,
    },
}

/// A sensor left out, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RejectedSensor {
    /// Sensor index.
    pub sensor: usize,
    /// Why.
    pub reason: SensorRejection,
}

/// How a fix ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FixTermination {
    /// The step became negligible.
    Converged,
    /// The iteration limit was reached.
    MaxIterations,
    /// Fewer usable sensors than the unknowns need.
    TooFewSensors {
        /// Usable sensors.
        have: usize,
        /// Needed (2 in 3D, 1 with a known height).
        needed: usize,
    },
    /// The rays do not determine the position (parallel, or a singular normal matrix).
    Degenerate,
    /// The line search accepted no step (rule 1 of the module docs): not converged.
    NoDescent,
    /// Gauss-Newton ended where the tag cannot be (rules 2–5 of the module docs).
    Implausible(Implausible),
}

impl FixTermination {
    /// Whether a fix that ended so has a position.
    pub const fn succeeded(self) -> bool {
        matches!(self, Self::Converged | Self::MaxIterations)
    }
}

/// Why the place where Gauss-Newton ended is not a tag position (module docs, rules 2–5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Implausible {
    /// Within [`FixOptions::min_range_m`] of a sensor it used (index, distance in m).
    AtSensor {
        /// Sensor index.
        sensor: usize,
        /// Distance (m).
        range_m: f64,
    },
    /// Behind, or outside the (widened) field of view of, a sensor it used.
    OutsideFov {
        /// Sensor index.
        sensor: usize,
    },
    /// Farther than [`FixOptions::max_range_m`] from a sensor it used.
    BeyondRange {
        /// Sensor index.
        sensor: usize,
        /// Distance (m).
        range_m: f64,
    },
    /// Outside [`FixOptions::site_bounds_m`].
    OutsideSite,
    /// `√trace(Σ)` above [`FixOptions::max_sigma_m`].
    Uncertain {
        /// The 1-σ uncertainty (m).
        sigma_m: f64,
    },
}

/// The result of one fix.
#[derive(Debug, Clone, PartialEq)]
pub struct FixReport {
    /// How it ended.
    pub termination: FixTermination,
    /// The position, when the fix succeeded (converged or hit the iteration limit).
    pub position_m: Option<Vector3<f64>>,
    /// Its covariance (m²) from the angle noise and the geometry; zero row/column for a known z.
    pub covariance_m2: Option<Matrix3<f64>>,
    /// `√trace` of the covariance from the angles alone with 1 rad of angle noise (m/rad);
    /// `None` when the angles alone do not determine the position.
    pub dop: Option<f64>,
    /// Per used sensor: `[azimuth, elevation]` residual (rad), predicted − measured.
    pub residuals_rad: Vec<(usize, [f64; 2])>,
    /// Per used time difference: `(sensor, reference, residual (m))`, predicted − measured.
    pub tdoa_residuals_m: Vec<(usize, usize, f64)>,
    /// Sensors used.
    pub used: Vec<usize>,
    /// Sensors left out.
    pub rejected: Vec<RejectedSensor>,
    /// Gauss-Newton iterations.
    pub iterations: usize,
}

impl FixReport {
    fn failed(termination: FixTermination, rejected: Vec<RejectedSensor>) -> Self {
        Self {
            termination,
            position_m: None,
            covariance_m2: None,
            dop: None,
            residuals_rad: Vec::new(),
            tdoa_residuals_m: Vec::new(),
            used: Vec::new(),
            rejected,
            iterations: 0,
        }
    }
}

/// Least-squares intersection of the measured rays (`None` if they are parallel or too few).
/// With `known_z_m`, only x and y are solved.
pub fn triangulate(
    sensors: &[LocatorSensor],
    terms: &[Term],
    known_z_m: Option<f64>,
) -> Option<Vector3<f64>> {
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for t in terms {
        let Term::Aoa { sensor, measured } = t else {
            continue;
        };
        let s = sensors.get(*sensor)?;
        let d = s.pose.world_from_sensor_rotation() * measured.direction_in_sensor();
        let w = 1.0 / (s.sigma_rad * s.sigma_rad).max(1e-30);
        let m = (Matrix3::identity() - d * d.transpose()) * w;
        a += m;
        b += m * s.pose.position_m;
    }
    match known_z_m {
        None => {
            let eig = a.symmetric_eigen();
            let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
            let well_posed = hi > 0.0 && lo > 1e-10 * hi;
            if !well_posed {
                return None;
            }
            a.try_inverse().map(|inv| inv * b)
        }
        Some(z) => {
            let a2 = nalgebra::Matrix2::new(a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]);
            let b2 = nalgebra::Vector2::new(b[0] - a[(0, 2)] * z, b[1] - a[(1, 2)] * z);
            let det = a2.determinant();
            // Also false for NaN: a NaN determinant is degenerate too.
            let well_posed = det.abs() > 1e-10 * (a2[(0, 0)] * a2[(1, 1)]).abs().max(1e-300);
            if !well_posed {
                return None;
            }
            a2.try_inverse().map(|inv| {
                let xy = inv * b2;
                Vector3::new(xy[0], xy[1], z)
            })
        }
    }
}

/// One linearised term at `x`: residual and Jacobian rows (the first `n`; 2 for an angle pair,
/// 1 for a time difference), and the σ that normalises them.
struct Linear {
    r: [f64; 2],
    j: [Vector3<f64>; 2],
    n: usize,
    sigma: f64,
}

impl Linear {
    /// The normalised residual norm `‖r‖/σ` (the Huber and rejection statistic).
    fn sigmas(&self) -> f64 {
        // One formula for both kinds (a time difference has `r[1] = 0`). Borderline fixes (a
        // ray grazing the floor in 2D mode) are sensitive to its last bit: the TDOA refactor
        // changed 1–4 of 408–663 real-data fixes per method between failed and not.
        (self.r[0] / self.sigma).hypot(self.r[1] / self.sigma)
    }

    /// `(normalised residual, normalised Jacobian row)` pairs.
    fn rows(&self) -> impl Iterator<Item = (f64, Vector3<f64>)> + '_ {
        (0..self.n).map(|k| (self.r[k] / self.sigma, self.j[k] / self.sigma))
    }
}

fn linearise(
    sensors: &[LocatorSensor],
    t: &Term,
    x: &Vector3<f64>,
) -> Result<Linear, SensorRejection> {
    let (sensor, measured) = match t {
        Term::Aoa { sensor, measured } => (sensor, measured),
        Term::Tdoa {
            sensor,
            reference,
            measured_m,
            offset_m,
            sigma_m,
        } => {
            // ∂|x − p|/∂x = (x − p)/|x − p|: the unit vector from the sensor to the tag.
            let (ds, dr) = (
                x - sensors[*sensor].pose.position_m,
                x - sensors[*reference].pose.position_m,
            );
            let (ns, nr) = (ds.norm(), dr.norm());
            if !(ns > 0.0 && nr > 0.0) {
                return Err(SensorRejection::NonFinite);
            }
            return Ok(Linear {
                r: [ns - nr + offset_m - measured_m, 0.0],
                j: [ds / ns - dr / nr, Vector3::zeros()],
                n: 1,
                sigma: *sigma_m,
            });
        }
    };
    let s = &sensors[*sensor];
    let rt = s.pose.world_from_sensor_rotation().transpose();
    let p = rt * (x - s.pose.position_m);
    if p.x <= 0.0 {
        return Err(SensorRejection::BehindSensor);
    }
    let predicted = Aoa::from_point_in_sensor(&p).map_err(|_| SensorRejection::BehindSensor)?;
    let h2 = p.x * p.x + p.y * p.y;
    let h = h2.sqrt();
    let rho2 = h2 + p.z * p.z;
    let d_az = Vector3::new(-p.y / h2, p.x / h2, 0.0);
    let d_el = Vector3::new(-p.x * p.z / (h * rho2), -p.y * p.z / (h * rho2), h / rho2);
    Ok(Linear {
        r: [
            wrap_angle_rad(predicted.azimuth_rad - measured.azimuth_rad),
            predicted.elevation_rad - measured.elevation_rad,
        ],
        // Row vectors in the world frame: (∂a/∂s) Rᵀ = (R ∂a/∂sᵀ)ᵀ.
        j: [rt.transpose() * d_az, rt.transpose() * d_el],
        n: 2,
        sigma: s.sigma_rad,
    })
}

fn huber_weight(norm: f64, k: f64) -> f64 {
    if norm <= k { 1.0 } else { k / norm }
}

/// The Huber loss of a term's normalised residual norm `n`: `n²/2` up to `k`, `k n − k²/2`
/// beyond. Its gradient is the IRLS one, `w(n) Σ r J` with `w = min(1, k/n)`, so the
/// Gauss-Newton step on the weighted normal equations descends it and the line search tests
/// the objective the step minimises (a weighted sum `w n²` is not that objective: mixing
/// inliers and down-weighted terms, its steps were refused away from the minimum).
fn huber_cost(n: f64, k: f64) -> f64 {
    if n <= k {
        0.5 * n * n
    } else {
        k * n - 0.5 * k * k
    }
}

/// Locates the tag from `terms` (each naming a sensor of `sensors`).
pub fn locate(sensors: &[LocatorSensor], terms: &[Term], options: &FixOptions) -> FixReport {
    let mut rejected = Vec::new();
    let mut active: Vec<Term> = Vec::new();
    for t in terms {
        if let Term::Tdoa {
            sensor,
            reference,
            measured_m,
            offset_m,
            sigma_m,
        } = t
        {
            if sensors.get(*sensor).is_none() || sensors.get(*reference).is_none() {
                continue;
            }
            if [*measured_m, *offset_m, *sigma_m]
                .iter()
                .all(|v| v.is_finite())
                && *sigma_m > 0.0
            {
                active.push(*t);
            } else {
                rejected.push(RejectedSensor {
                    sensor: *sensor,
                    reason: SensorRejection::NonFinite,
                });
            }
            continue;
        }
        let Term::Aoa { sensor, measured } = t else {
            continue;
        };
        let Some(s) = sensors.get(*sensor) else {
            continue;
        };
        if !(measured.azimuth_rad.is_finite() && measured.elevation_rad.is_finite()) {
            rejected.push(RejectedSensor {
                sensor: *sensor,
                reason: SensorRejection::NonFinite,
            });
        } else if !measured.within(&s.fov) {
            rejected.push(RejectedSensor {
                sensor: *sensor,
                reason: SensorRejection::OutsideFov,
            });
        } else {
            active.push(*t);
        }
    }
    let needed = if options.known_z_m.is_some() { 1 } else { 2 };
    let free = if options.known_z_m.is_some() { 2 } else { 3 };
    let rows = |active: &[Term]| active.iter().map(Term::rows).sum::<usize>();
    let sensors_in = |active: &[Term]| {
        let mut ids: Vec<usize> = active
            .iter()
            .flat_map(|t| match t {
                Term::Aoa { sensor, .. } => [Some(*sensor), None],
                Term::Tdoa {
                    sensor, reference, ..
                } => [Some(*sensor), Some(*reference)],
            })
            .flatten()
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    };
    let too_few = |active: &[Term], rejected: Vec<RejectedSensor>| {
        FixReport::failed(
            FixTermination::TooFewSensors {
                have: sensors_in(active).len(),
                needed,
            },
            rejected,
        )
    };
    if rows(&active) < free {
        return too_few(&active, rejected);
    }
    let aoa_terms = active
        .iter()
        .filter(|t| matches!(t, Term::Aoa { .. }))
        .count();
    let mut x = match triangulate(sensors, &active, options.known_z_m) {
        Some(x) => x,
        // Enough rays that should have crossed: they are parallel.
        None if aoa_terms >= needed => {
            return FixReport::failed(FixTermination::Degenerate, rejected);
        }
        // Time differences carry the fix: start where the sensors' boresights meet (least
        // squares, as measured rays are triangulated: the volume they were aimed at), or at
        // their centroid when the boresights are parallel. The centroid of sensors mounted at
        // one height lies on the plane that mirrors the TDOA solutions, from where the fit may
        // fall to the wrong side.
        None => {
            let ids = sensors_in(&active);
            let aimed: Vec<Term> = ids
                .iter()
                .map(|&i| Term::Aoa {
                    sensor: i,
                    measured: Aoa::new(0.0, 0.0),
                })
                .collect();
            let start = triangulate(sensors, &aimed, options.known_z_m)
                .filter(|x| x.iter().all(|v| v.is_finite()));
            start.unwrap_or_else(|| {
                let mut c = ids
                    .iter()
                    .map(|&i| sensors[i].pose.position_m)
                    .sum::<Vector3<f64>>()
                    / ids.len().max(1) as f64;
                if let Some(z) = options.known_z_m {
                    c.z = z;
                }
                c
            })
        }
    };
    let mut iterations = 0;
    loop {
        // Robust Gauss-Newton from x over the active terms.
        let mut termination = FixTermination::MaxIterations;
        let mut bad: Option<(usize, SensorRejection)> = None;
        for _ in 0..options.max_iterations {
            iterations += 1;
            let mut h = Matrix3::zeros();
            let mut g = Vector3::zeros();
            let mut cost = 0.0;
            for (k, t) in active.iter().enumerate() {
                match linearise(sensors, t, &x) {
                    Ok(l) => {
                        let w = huber_weight(l.sigmas(), options.huber_k);
                        for (r, j) in l.rows() {
                            h += w * j * j.transpose();
                            g += w * j * r;
                        }
                        cost += huber_cost(l.sigmas(), options.huber_k);
                    }
                    Err(reason) => bad = Some((k, reason)),
                }
            }
            if bad.is_some() {
                break;
            }
            if free == 2 {
                h[(2, 2)] = 1.0;
                h[(0, 2)] = 0.0;
                h[(2, 0)] = 0.0;
                h[(1, 2)] = 0.0;
                h[(2, 1)] = 0.0;
                g[2] = 0.0;
            }
            let Some(inv) = h.try_inverse() else {
                return FixReport::failed(FixTermination::Degenerate, rejected);
            };
            let step = -(inv * g);
            // Step halving: never accept a step that raises the (robust) cost.
            let mut scale = 1.0;
            let mut accepted = false;
            for _ in 0..10 {
                let trial = x + step * scale;
                let c: Option<f64> = active.iter().try_fold(0.0, |acc, t| {
                    linearise(sensors, t, &trial)
                        .ok()
                        .map(|l| acc + huber_cost(l.sigmas(), options.huber_k))
                });
                if c.is_some_and(|c| c <= cost * (1.0 + 1e-12) + 1e-300) {
                    x = trial;
                    accepted = true;
                    break;
                }
                scale *= 0.5;
            }
            if !accepted {
                // Rule 1: a refused step is convergence only if it was negligible anyway: a
                // step under 1 µm, or a Gauss-Newton decrement `gᵀH⁻¹g = −g·step` (the cost
                // it could still gain, in units of σ²) below `NEGLIGIBLE_DECREMENT`.
                let decrement = -g.dot(&step);
                termination = if step.norm() < CONVERGED_STEP_M || decrement < NEGLIGIBLE_DECREMENT
                {
                    FixTermination::Converged
                } else {
                    FixTermination::NoDescent
                };
                break;
            }
            if (step * scale).norm() < 1e-9 {
                termination = FixTermination::Converged;
                break;
            }
        }
        if let Some((k, reason)) = bad {
            let t = active.remove(k);
            rejected.push(RejectedSensor {
                sensor: t.sensor(),
                reason,
            });
            if rows(&active) < free {
                return too_few(&active, rejected);
            }
            continue;
        }
        // Reject the worst outlier, if any, and fit again without it.
        let worst = active
            .iter()
            .enumerate()
            .filter_map(|(k, t)| linearise(sensors, t, &x).ok().map(|l| (k, l.sigmas())))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((k, sigmas)) = worst
            && sigmas > options.reject_sigmas
            && rows(&active) - active[k].rows() >= free
        {
            let t = active.remove(k);
            rejected.push(RejectedSensor {
                sensor: t.sensor(),
                reason: SensorRejection::Outlier { sigmas },
            });
            continue;
        }
        if termination == FixTermination::NoDescent {
            let mut r = FixReport::failed(termination, rejected);
            r.iterations = iterations;
            return r;
        }
        let report = finish(sensors, &active, x, termination, rejected, iterations, free);
        return match implausible(sensors, &report, x, options) {
            Some(why) => {
                let mut r = FixReport::failed(FixTermination::Implausible(why), report.rejected);
                r.iterations = iterations;
                r
            }
            None => report,
        };
    }
}

/// Rules 2–5 of the module docs on a finished fix at `x` (`None`: it is a fix).
fn implausible(
    sensors: &[LocatorSensor],
    report: &FixReport,
    x: Vector3<f64>,
    options: &FixOptions,
) -> Option<Implausible> {
    report.position_m?;
    for &k in &report.used {
        let s = &sensors[k];
        let range_m = (x - s.pose.position_m).norm();
        if range_m.is_nan() || range_m < options.min_range_m {
            return Some(Implausible::AtSensor { sensor: k, range_m });
        }
        if range_m > options.max_range_m {
            return Some(Implausible::BeyondRange { sensor: k, range_m });
        }
    }
    for &(k, _) in &report.residuals_rad {
        let s = &sensors[k];
        let widen = options.reject_sigmas * s.sigma_rad;
        let fov = Fov {
            azimuth_rad: s.fov.azimuth_rad + widen,
            elevation_rad: s.fov.elevation_rad + widen,
        };
        let p = s.pose.point_in_sensor(&x);
        let visible = p.x > 0.0 && Aoa::from_point_in_sensor(&p).is_ok_and(|a| a.within(&fov));
        if !visible {
            return Some(Implausible::OutsideFov { sensor: k });
        }
    }
    if let Some([lo, hi]) = options.site_bounds_m
        && (0..3).any(|i| !(x[i] >= lo[i] && x[i] <= hi[i]))
    {
        return Some(Implausible::OutsideSite);
    }
    let sigma_m = report
        .covariance_m2
        .map_or(f64::INFINITY, |c| c.trace().max(0.0).sqrt());
    if sigma_m.is_nan() || sigma_m > options.max_sigma_m {
        return Some(Implausible::Uncertain { sigma_m });
    }
    None
}

fn finish(
    sensors: &[LocatorSensor],
    active: &[Term],
    x: Vector3<f64>,
    termination: FixTermination,
    rejected: Vec<RejectedSensor>,
    iterations: usize,
    free: usize,
) -> FixReport {
    let mut info = Matrix3::zeros();
    let mut unit = Matrix3::zeros();
    let mut residuals = Vec::new();
    let mut tdoa_residuals = Vec::new();
    let mut used = Vec::new();
    for t in active {
        if let Ok(l) = linearise(sensors, t, &x) {
            for (_, j) in l.rows() {
                info += j * j.transpose();
            }
            match t {
                Term::Aoa { sensor, .. } => {
                    for j in &l.j {
                        unit += j * j.transpose();
                    }
                    residuals.push((*sensor, l.r));
                }
                Term::Tdoa {
                    sensor, reference, ..
                } => tdoa_residuals.push((*sensor, *reference, l.r[0])),
            }
            if !used.contains(&t.sensor()) {
                used.push(t.sensor());
            }
        }
    }
    let invert = |m: Matrix3<f64>| -> Option<Matrix3<f64>> {
        if free == 3 {
            m.try_inverse()
        } else {
            let m2 = nalgebra::Matrix2::new(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
            m2.try_inverse().map(|i| {
                Matrix3::new(
                    i[(0, 0)],
                    i[(0, 1)],
                    0.0,
                    i[(1, 0)],
                    i[(1, 1)],
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                )
            })
        }
    };
    let covariance = invert(info);
    let dop = invert(unit).map(|c| c.trace().max(0.0).sqrt());
    if covariance.is_none() {
        return FixReport::failed(FixTermination::Degenerate, rejected);
    }
    FixReport {
        termination,
        position_m: Some(x),
        covariance_m2: covariance,
        dop,
        residuals_rad: residuals,
        tdoa_residuals_m: tdoa_residuals,
        used,
        rejected,
        iterations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two sensors 10 m apart at 2.5 m height facing each other (σ 0.01 rad).
    fn facing_pair(sigma_rad: f64) -> Vec<LocatorSensor> {
        [([0.0, 0.0, 2.5], 0.0), ([10.0, 0.0, 2.5], 180.0)]
            .iter()
            .enumerate()
            .map(|(i, (at, yaw))| LocatorSensor {
                id: format!("S{i}"),
                pose: Pose::from_deg(*at, *yaw, 0.0, 0.0),
                sigma_rad,
                fov: Fov::default(),
            })
            .collect()
    }

    /// The exact measurements of `x` by each sensor.
    fn seen(sensors: &[LocatorSensor], x: &Vector3<f64>) -> Vec<Term> {
        sensors
            .iter()
            .enumerate()
            .map(|(k, s)| Term::Aoa {
                sensor: k,
                measured: Aoa::from_point_in_sensor(&s.pose.point_in_sensor(x)).unwrap(),
            })
            .collect()
    }

    /// Rules 2–4 on places Gauss-Newton may end at: the same fix is accepted in the room and
    /// refused at a sensor, outside a sensor's view, beyond the range or outside the site.
    #[test]
    fn a_place_at_a_sensor_or_out_of_view_is_not_a_fix() {
        let sensors = facing_pair(0.01);
        let terms = seen(&sensors, &Vector3::new(5.0, 1.0, 1.0));
        let options = FixOptions::default();
        let at = |x: Vector3<f64>, options: &FixOptions| {
            let r = finish(&sensors, &terms, x, FixTermination::Converged, vec![], 1, 3);
            implausible(&sensors, &r, x, options)
        };
        assert_eq!(at(Vector3::new(5.0, 1.0, 1.0), &options), None);
        assert!(matches!(
            at(Vector3::new(0.1, 0.05, 2.5), &options),
            Some(Implausible::AtSensor { sensor: 0, .. })
        ));
        // In front of both, but 80° to the side of S1 (its view is ±65°).
        assert!(matches!(
            at(Vector3::new(9.0, 6.0, 2.5), &options),
            Some(Implausible::OutsideFov { sensor: 1 })
        ));
        let bounded = FixOptions {
            site_bounds_m: Some([Vector3::new(-1.0, -1.0, 0.0), Vector3::new(11.0, 0.5, 3.0)]),
            ..options
        };
        assert_eq!(
            at(Vector3::new(5.0, 1.0, 1.0), &bounded),
            Some(Implausible::OutsideSite)
        );
    }

    /// Rays that meet 80 m away, and rays too noisy to place the tag, fail the fix through
    /// `locate` itself; the same geometry with the tag in the room is a fix.
    #[test]
    fn far_or_undetermined_fixes_fail() {
        let options = FixOptions::default();
        let sensors = facing_pair(0.01);
        let room = locate(
            &sensors,
            &seen(&sensors, &Vector3::new(5.0, 1.0, 1.0)),
            &options,
        );
        assert_eq!(room.termination, FixTermination::Converged);
        // Two sensors side by side, looking the same way: their rays cross far ahead.
        let side: Vec<LocatorSensor> = [[0.0, 0.0, 2.5], [0.0, 2.0, 2.5]]
            .iter()
            .enumerate()
            .map(|(i, at)| LocatorSensor {
                id: format!("S{i}"),
                pose: Pose::from_deg(*at, 0.0, 0.0, 0.0),
                sigma_rad: 0.001,
                fov: Fov::default(),
            })
            .collect();
        let far = locate(&side, &seen(&side, &Vector3::new(80.0, 1.0, 2.0)), &options);
        assert!(
            matches!(
                far.termination,
                FixTermination::Implausible(Implausible::BeyondRange { .. })
            ),
            "{far:?}"
        );
        assert_eq!(far.position_m, None);
        let noisy = facing_pair(0.5);
        let vague = locate(
            &noisy,
            &seen(&noisy, &Vector3::new(5.0, 1.0, 1.0)),
            &options,
        );
        assert!(
            matches!(
                vague.termination,
                FixTermination::Implausible(Implausible::Uncertain { sigma_m }) if sigma_m > 5.0
            ),
            "{vague:?}"
        );
    }

    /// The analytic Jacobian rows of both kinds of term equal central finite differences of
    /// their residuals.
    #[test]
    fn jacobians_match_finite_differences() {
        let sensors: Vec<LocatorSensor> = [
            ([0.5, 0.4, 2.3], 25.0, -15.0, 3.0),
            ([10.0, 4.5, 2.5], -150.0, -20.0, -2.0),
        ]
        .iter()
        .enumerate()
        .map(|(i, (at, yaw, pitch, roll))| LocatorSensor {
            id: format!("S{i}"),
            pose: Pose::from_deg(*at, *yaw, *pitch, *roll),
            sigma_rad: 0.01,
            fov: Fov::default(),
        })
        .collect();
        let x = Vector3::new(4.0, 2.2, 0.9);
        let terms = [
            Term::Aoa {
                sensor: 0,
                measured: Aoa::new(0.1, -0.2),
            },
            Term::Aoa {
                sensor: 1,
                measured: Aoa::new(-0.05, -0.3),
            },
            Term::Tdoa {
                sensor: 1,
                reference: 0,
                measured_m: 0.4,
                offset_m: 1.3,
                sigma_m: 0.1,
            },
        ];
        let h = 1e-6;
        for t in &terms {
            let l = linearise(&sensors, t, &x).unwrap();
            for axis in 0..3 {
                let mut d = Vector3::zeros();
                d[axis] = h;
                let (lp, lm) = (
                    linearise(&sensors, t, &(x + d)).unwrap(),
                    linearise(&sensors, t, &(x - d)).unwrap(),
                );
                for k in 0..l.n {
                    let fd = (lp.r[k] - lm.r[k]) / (2.0 * h);
                    assert!(
                        (fd - l.j[k][axis]).abs() < 1e-6,
                        "{t:?} row {k} axis {axis}: {fd} vs {}",
                        l.j[k][axis]
                    );
                }
            }
        }
    }
}
