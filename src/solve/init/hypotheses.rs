//! Hypothesis generation (every minimal sample, or RANSAC), scoring, candidates, ambiguity.

use nalgebra::{Matrix3, Vector3};

use super::p3p::p3p;
use super::refine::refine;
use super::rotation::{all_parallel, rotation_from_correlation, unit};
use super::score::{inliers, msac};
use super::{Ambiguity, BearingPair, Candidate, InitError, InitSettings, Initialisation};
use crate::geometry::Pose;
use crate::stats::Rng;

/// A hypothesis kept in the candidate pool.
#[derive(Debug, Clone, Copy)]
struct Kept {
    r: Matrix3<f64>,
    p: Vector3<f64>,
    cost: f64,
}

/// The initial pose of a sensor from its bearings of surveyed points, with no rough pose.
///
/// Without `known_position` every pose is a P3P solution of three points; with it, the
/// rotation of two directions (Wahba). Up to [`InitSettings::exhaustive_max_points`] usable
/// points every triple (pair) is tried, otherwise RANSAC draws them until 99.9 % confidence
/// (see the module docs). Each hypothesis is scored over all points; the distinct best are
/// refined on their inliers and returned best first, with an [`Ambiguity`] when another one
/// explains the points about as well.
///
/// The candidates are meant as starting poses for [`crate::solve::solve_flexible`], which then
/// weights the points by their noise and reports the uncertainty. Never panics; never returns
/// a non-finite pose.
pub fn initialise(
    pairs: &[BearingPair],
    known_position: Option<Vector3<f64>>,
    settings: &InitSettings,
) -> Result<Initialisation, InitError> {
    let known_position = known_position.filter(|p| p.iter().all(|v| v.is_finite()));
    let sample_size = if known_position.is_some() { 2 } else { 3 };
    // The usable pairs (normalised bearings), and where each came from.
    let (usable, origin): (Vec<BearingPair>, Vec<usize>) = pairs
        .iter()
        .enumerate()
        .filter(|(_, pair)| pair.is_usable())
        .filter(|(_, pair)| known_position.is_none_or(|p| pair.point_in_world != p))
        .map(|(i, pair)| {
            let mut pair = pair.clone();
            pair.bearing_in_sensor = pair.bearing_in_sensor.normalize();
            (pair, i)
        })
        .unzip();
    let n = usable.len();
    if n < sample_size {
        return Err(InitError::TooFewPoints {
            needed: sample_size,
            have: n,
        });
    }
    let collinear = match known_position {
        Some(p) => {
            let dirs: Vec<Vector3<f64>> = usable
                .iter()
                .filter_map(|pair| unit(&(pair.point_in_world - p)))
                .collect();
            all_parallel(&dirs)
        }
        None => crate::geometry::points_collinear(usable.iter().map(|p| p.point_in_world)),
    };
    if collinear {
        return Err(InitError::Collinear);
    }
    let threshold = settings.threshold_rad();
    let needed = settings.needed_inliers(n, sample_size);
    let mut search = Search {
        pairs: &usable,
        known_position,
        threshold,
        settings,
        pool: Vec::with_capacity(settings.max_candidates.max(1) + 1),
        hypotheses: 0,
        samples: 0,
        best_count: 0,
    };
    let exhaustive = n <= settings.exhaustive_max_points.max(sample_size);
    if exhaustive {
        for i in 0..n {
            for j in i + 1..n {
                if sample_size == 2 {
                    search.try_sample(&[i, j]);
                    continue;
                }
                for k in j + 1..n {
                    search.try_sample(&[i, j, k]);
                }
            }
        }
    } else {
        search.ransac(sample_size);
    }
    let (samples, hypotheses) = (search.samples, search.hypotheses);
    let pool = std::mem::take(&mut search.pool);
    let mut candidates =
        finish_candidates(pool, &usable, &origin, known_position, threshold, settings);
    candidates.retain(|c| c.inlier_count() >= needed);
    let best_inliers = search
        .best_count
        .max(candidates.first().map_or(0, Candidate::inlier_count));
    let Some(best) = candidates.first().cloned() else {
        return Err(InitError::NoConsensus {
            best_inliers,
            needed,
        });
    };
    let floor = best.inlier_count() as f64 * settings.noise_rad.abs().min(1.0).powi(2);
    let ratio = if settings.ambiguity_cost_ratio.is_finite() {
        settings.ambiguity_cost_ratio.max(1.0)
    } else {
        1.5
    };
    let rivals: Vec<Candidate> = candidates
        .iter()
        .skip(1)
        .filter(|c| c.inlier_count() >= best.inlier_count() && c.cost <= ratio * best.cost + floor)
        .cloned()
        .collect();
    let ambiguity = (!rivals.is_empty()).then(|| Ambiguity {
        best: best.clone(),
        rivals,
    });
    Ok(Initialisation {
        best,
        candidates,
        ambiguity,
        samples,
        hypotheses,
        exhaustive,
        needed_inliers: needed,
        threshold_rad: threshold,
    })
}

/// The state of the hypothesis search.
struct Search<'a> {
    pairs: &'a [BearingPair],
    known_position: Option<Vector3<f64>>,
    threshold: f64,
    settings: &'a InitSettings,
    pool: Vec<Kept>,
    hypotheses: usize,
    samples: usize,
    best_count: usize,
}

impl Search<'_> {
    /// Solves one minimal sample and scores every solution.
    fn try_sample(&mut self, sample: &[usize]) {
        self.samples += 1;
        match self.known_position {
            Some(p) => {
                let h = sample.iter().fold(Matrix3::zeros(), |h, &i| {
                    let pair = &self.pairs[i];
                    let w = unit(&(pair.point_in_world - p)).unwrap_or_default();
                    h + w * pair.bearing_in_sensor.transpose()
                });
                if let Some(r) = rotation_from_correlation(&h) {
                    self.score(r, p);
                }
            }
            None => {
                let (y, x): (Vec<Vector3<f64>>, Vec<Vector3<f64>>) = sample
                    .iter()
                    .map(|&i| {
                        (
                            self.pairs[i].bearing_in_sensor,
                            self.pairs[i].point_in_world,
                        )
                    })
                    .unzip();
                let (Ok(y), Ok(x)) = (
                    <[Vector3<f64>; 3]>::try_from(y),
                    <[Vector3<f64>; 3]>::try_from(x),
                ) else {
                    return;
                };
                for sol in p3p(&y, &x) {
                    self.score(sol.world_from_sensor, sol.position_m);
                }
            }
        }
    }

    /// Scores a hypothesis and keeps it when it is among the distinct best.
    fn score(&mut self, r: Matrix3<f64>, p: Vector3<f64>) {
        if !(r.iter().all(|v| v.is_finite()) && p.iter().all(|v| v.is_finite())) {
            return;
        }
        self.hypotheses += 1;
        let (cost, count) = msac(&r, &p, self.pairs, self.threshold);
        self.best_count = self.best_count.max(count);
        insert_distinct(&mut self.pool, Kept { r, p, cost }, self.settings);
    }

    /// RANSAC with the adaptive stopping rule `N = ln(1 − c) / ln(1 − wᵐ)`.
    fn ransac(&mut self, sample_size: usize) {
        let n = self.pairs.len();
        let mut rng = Rng::new(self.settings.seed);
        let confidence = if self.settings.confidence.is_finite() {
            self.settings.confidence.clamp(0.0, 1.0 - 1e-12)
        } else {
            0.999
        };
        let max_samples = self.settings.max_samples.max(1);
        let mut required = max_samples;
        let mut counted_for = 0;
        while self.samples < required.min(max_samples) {
            let mut sample = [0usize; 3];
            let mut k = 0;
            while k < sample_size {
                let i = ((rng.uniform() * n as f64) as usize).min(n - 1);
                if !sample[..k].contains(&i) {
                    sample[k] = i;
                    k += 1;
                }
            }
            self.try_sample(&sample[..sample_size]);
            if self.best_count > counted_for {
                counted_for = self.best_count;
                required = required_samples(counted_for, n, sample_size, confidence);
            }
        }
    }
}

/// The samples needed to draw, with confidence `confidence`, one all-inlier sample of
/// `sample_size` when `inliers` of `n` points are inliers.
pub(crate) fn required_samples(
    inliers: usize,
    n: usize,
    sample_size: usize,
    confidence: f64,
) -> usize {
    if n == 0 {
        return 0;
    }
    let w = (inliers as f64 / n as f64).clamp(0.0, 1.0);
    let all_inlier = w.powi(sample_size as i32);
    if all_inlier >= 1.0 {
        return 1;
    }
    if all_inlier <= 0.0 {
        return usize::MAX;
    }
    let needed = (1.0 - confidence).ln() / (-all_inlier).ln_1p();
    if needed.is_finite() {
        needed.ceil().max(1.0) as usize
    } else {
        usize::MAX
    }
}

/// True if two poses are within the distinctness limits of `settings`.
fn same_pose(
    a: (&Matrix3<f64>, &Vector3<f64>),
    b: (&Matrix3<f64>, &Vector3<f64>),
    settings: &InitSettings,
) -> bool {
    if (a.1 - b.1).norm() > settings.distinct_position_m {
        return false;
    }
    // The rotation angle θ of aᵀb has tr = 1 + 2 cos θ.
    let trace = (a.0.transpose() * b.0).trace();
    let cos = ((trace - 1.0) / 2.0).clamp(-1.0, 1.0);
    cos >= settings
        .distinct_angle_rad
        .clamp(0.0, std::f64::consts::PI)
        .cos()
}

/// Keeps `new` in the pool of at most `max_candidates` distinct hypotheses of lowest cost.
fn insert_distinct(pool: &mut Vec<Kept>, new: Kept, settings: &InitSettings) {
    if let Some(same) = pool
        .iter_mut()
        .find(|k| same_pose((&k.r, &k.p), (&new.r, &new.p), settings))
    {
        if new.cost < same.cost {
            *same = new;
        }
        return;
    }
    let capacity = settings.max_candidates.max(1);
    if pool.len() < capacity {
        pool.push(new);
        return;
    }
    if let Some(worst) = pool
        .iter_mut()
        .max_by(|a, b| a.cost.total_cmp(&b.cost))
        .filter(|w| new.cost < w.cost)
    {
        *worst = new;
    }
}

/// Refines the pool on each one's inliers, merges what became the same pose, and builds the
/// candidates, lowest cost first.
fn finish_candidates(
    pool: Vec<Kept>,
    pairs: &[BearingPair],
    origin: &[usize],
    known_position: Option<Vector3<f64>>,
    threshold: f64,
    settings: &InitSettings,
) -> Vec<Candidate> {
    let sample_size = if known_position.is_some() { 2 } else { 3 };
    let mut finished: Vec<Kept> = Vec::with_capacity(pool.len());
    let mut refined_flags: Vec<bool> = Vec::with_capacity(pool.len());
    for kept in pool {
        let (mut r, mut p, mut cost) = (kept.r, kept.p, kept.cost);
        let mut refined = false;
        if settings.refine {
            let (mut idx, _) = inliers(&r, &p, pairs, threshold);
            // Refine, re-select the inliers at the refined pose, and again while they change.
            for _ in 0..3 {
                if idx.len() < sample_size {
                    break;
                }
                let (r_new, p_new) = refine(&r, &p, pairs, &idx, known_position.is_some());
                let p_new = known_position.unwrap_or(p_new);
                let (cost_new, _) = msac(&r_new, &p_new, pairs, threshold);
                if cost_new.is_nan() || cost_new > cost {
                    break;
                }
                (r, p, cost) = (r_new, p_new, cost_new);
                refined = true;
                let (idx_new, _) = inliers(&r, &p, pairs, threshold);
                if idx_new == idx {
                    break;
                }
                idx = idx_new;
            }
        }
        let merged = finished
            .iter()
            .position(|k| same_pose((&k.r, &k.p), (&r, &p), settings));
        match merged {
            Some(m) if finished[m].cost <= cost => {}
            Some(m) => {
                finished[m] = Kept { r, p, cost };
                refined_flags[m] = refined;
            }
            None => {
                finished.push(Kept { r, p, cost });
                refined_flags.push(refined);
            }
        }
    }
    let mut out: Vec<Candidate> = finished
        .into_iter()
        .zip(refined_flags)
        .filter_map(|(k, refined)| {
            let pose = Pose::from_rotation(k.p, &k.r);
            if !pose.is_finite() {
                return None;
            }
            let (idx, rms) = inliers(&k.r, &k.p, pairs, threshold);
            Some(Candidate {
                pose,
                world_from_sensor: k.r,
                inlier_points: idx.iter().map(|&i| pairs[i].point.clone()).collect(),
                inliers: idx.iter().map(|&i| origin[i]).collect(),
                cost: k.cost,
                rms_rad: rms,
                refined,
            })
        })
        .collect();
    out.sort_by(|a, b| {
        a.cost
            .total_cmp(&b.cost)
            .then(b.inlier_count().cmp(&a.inlier_count()))
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stopping_rule_matches_the_formula() {
        // w = 0.5, m = 3: ln(0.001) / ln(1 − 0.125) = 51.7 → 52.
        assert_eq!(required_samples(5, 10, 3, 0.999), 52);
        // w = 0.7, m = 2: ln(0.001) / ln(0.51) = 10.3 → 11.
        assert_eq!(required_samples(7, 10, 2, 0.999), 11);
        assert_eq!(required_samples(10, 10, 3, 0.999), 1);
        assert_eq!(required_samples(0, 10, 3, 0.999), usize::MAX);
    }

    #[test]
    fn needed_inliers_rule() {
        let s = InitSettings::default();
        assert_eq!(s.needed_inliers(3, 3), 3);
        assert_eq!(s.needed_inliers(4, 3), 4);
        assert_eq!(s.needed_inliers(5, 3), 4);
        assert_eq!(s.needed_inliers(15, 3), 8);
        assert_eq!(s.needed_inliers(2, 2), 2);
        assert_eq!(s.needed_inliers(3, 2), 3);
        assert_eq!(s.needed_inliers(10, 2), 5);
    }
}
