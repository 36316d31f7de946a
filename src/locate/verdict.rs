//! Is a calibrated pose set better than the rough poses as entered? The answer comes only from
//! held-out fixes, and only where the data can tell.
//!
//! Fixes at one place share its multipath (the errors repeat from run to run), so they are not
//! independent samples: the unit of evidence is the place — surveyed positions within
//! [`PLACE_M`] of each other, so that a waypoint walked in two runs is one place, not two. For pose set `A` and the reference
//! `M` ("manual") the differences of their 3D error percentiles, `Δ50 = p50(A) − p50(M)` and
//! `Δ90`, get a 95 % interval from a **cluster bootstrap**: the held-out places are resampled
//! with replacement ([`RESAMPLES`] times, seeded, so a report is reproducible), each
//! resample's fixes (all of each drawn place's fixes, of both sets) give one `Δ50` and `Δ90`,
//! and the 2.5 % and 97.5 % quantiles bound them. A percentile is *lower* when its interval
//! lies below 0, *higher* when above, else *the same*. `A` is **better** when one is lower and
//! neither higher, **worse** when one is higher and neither lower, **similar** when both are
//! the same, **mixed** otherwise. With fewer than [`MIN_POINTS`] places nothing can be told
//! (**too few places**). A failed fix counts as the largest error, so a pose set that loses fixes
//! cannot win on the ones it keeps. Only a better pose set is ever recommended over the rough
//! poses.
//!
//! Each granularity (single samples, time windows, dwells: [`super::Granularity`]) gets its own
//! verdict, from its own fixes only: averaging samples shrinks the noise the bootstrap sees,
//! so a difference hidden per sample can show per dwell (and the sentence says at which
//! granularity it holds). The recommendation is read at the evaluation's first granularity.

use super::{EvalFix, Evaluation, Granularity, MethodAccuracy, Terms};
use crate::stats::Rng;

/// Bootstrap resamples of the points.
pub const RESAMPLES: usize = 400;

/// Below this many held-out places the bootstrap's intervals are too narrow to trust (with 3
/// places all resamples may agree by chance): the verdict is then [`Verdict::TooFewPlaces`].
pub const MIN_POINTS: usize = 5;

/// Surveyed positions this close (m) are one place.
pub const PLACE_M: f64 = 0.02;

/// The bootstrap's seed (fixed: the same evaluation always gives the same verdict).
const SEED: u64 = 0x5eed_b007;

/// How a pose set compares with the reference on the held-out fixes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Lower 3D error at p50 or p90 (95 % interval below 0), and higher at neither.
    Better,
    /// Neither percentile differs beyond what the points' spread allows.
    Similar,
    /// Lower at one percentile, higher at the other.
    Mixed,
    /// Fewer than [`MIN_POINTS`] held-out places: nothing can be told.
    TooFewPlaces,
    /// Higher 3D error at p50 or p90, and lower at neither.
    Worse,
}

impl Verdict {
    /// The word used in tables and JSON.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Better => "better",
            Self::Similar => "similar",
            Self::Mixed => "mixed",
            Self::Worse => "worse",
            Self::TooFewPlaces => "too few places",
        }
    }
}

/// One pose set against the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The pose set.
    pub name: String,
    /// The reference pose set (`manual`).
    pub reference: String,
    /// The granularity of the fixes compared.
    pub granularity: Granularity,
    /// 3D error p50 and p90 of the pose set (m).
    pub xyz_m: [f64; 2],
    /// 3D error p50 and p90 of the reference (m).
    pub reference_xyz_m: [f64; 2],
    /// 95 % intervals of `p50(A) − p50(M)` and `p90(A) − p90(M)` (m) from the cluster
    /// bootstrap; NaN when there were too few places to tell.
    pub difference_interval_m: [[f64; 2]; 2],
    /// Held-out places (distinct surveyed positions) the comparison rests on.
    pub points: usize,
    /// The verdict.
    pub verdict: Verdict,
}

impl Comparison {
    /// One sentence for the installer, e.g. "flexible is worse than manual per sample on the
    /// held-out fixes (3D p50 200.0 cm vs 100.0 cm, p90 …; 16 places)".
    pub fn sentence(&self) -> String {
        let cm = |v: f64| {
            if v.is_finite() {
                format!("{:.1} cm", 100.0 * v)
            } else {
                "failed".into()
            }
        };
        format!(
            "{} is {} {} {} on the held-out fixes (3D p50 {} vs {}, p90 {} vs {}; {} places)",
            self.name,
            match self.verdict {
                Verdict::Better => "better than".to_owned(),
                Verdict::Similar => "not significantly different from".to_owned(),
                Verdict::Mixed => "better at one percentile and worse at the other than".to_owned(),
                Verdict::Worse => "worse than".to_owned(),
                Verdict::TooFewPlaces =>
                    format!("not to be told apart (fewer than {MIN_POINTS} places) from"),
            },
            self.reference,
            self.granularity.phrase(),
            cm(self.xyz_m[0]),
            cm(self.reference_xyz_m[0]),
            cm(self.xyz_m[1]),
            cm(self.reference_xyz_m[1]),
            self.points,
        )
    }
}

/// A difference (`a − b`) of errors where infinity means failed: equal failures are no
/// difference.
fn difference(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { a - b }
}

/// The ±∞-safe interpolating quantile of [`crate::stats`] (NaN only for no values).
fn quantile(v: &mut [f64], q: f64) -> f64 {
    crate::stats::quantile(v, q).unwrap_or(f64::NAN)
}

/// `-1`: the interval lies below 0; `+1`: above; `0`: it holds 0.
fn order([lo, hi]: [f64; 2]) -> i8 {
    if hi < 0.0 {
        -1
    } else if lo > 0.0 {
        1
    } else {
        0
    }
}

/// Compares the fixes of pose set `a` with those of `reference` (see the module docs; all of
/// one granularity: that of `a`'s first fix, per sample without fixes).
pub fn compare(a: (&str, &[EvalFix]), reference: (&str, &[EvalFix])) -> Comparison {
    // Places: surveyed positions within PLACE_M of one another are one place (the same
    // waypoint surveyed twice, or walked in two runs under two ids).
    let mut points: Vec<nalgebra::Vector3<f64>> = Vec::new();
    let place_of = |points: &[nalgebra::Vector3<f64>], f: &EvalFix| {
        points.iter().position(|p| (p - f.truth).norm() <= PLACE_M)
    };
    for f in a.1.iter().chain(reference.1) {
        if place_of(&points, f).is_none() {
            points.push(f.truth);
        }
    }
    let errors = |fixes: &[EvalFix]| -> Vec<Vec<f64>> {
        let mut per_place = vec![Vec::new(); points.len()];
        for f in fixes {
            if let Some(k) = place_of(&points, f) {
                per_place[k].push(f.error_xyz_m());
            }
        }
        per_place
    };
    let (ea, em) = (errors(a.1), errors(reference.1));
    let quantiles = |per_point: &[Vec<f64>], drawn: &[usize]| -> [f64; 2] {
        let mut v: Vec<f64> = drawn
            .iter()
            .flat_map(|&k| per_point[k].iter().copied())
            .collect();
        if v.is_empty() {
            return [f64::NAN; 2];
        }
        [quantile(&mut v, 0.5), quantile(&mut v, 0.9)]
    };
    let all: Vec<usize> = (0..points.len()).collect();
    let (qa, qm) = (quantiles(&ea, &all), quantiles(&em, &all));
    let mut interval_m = [[f64::NAN; 2]; 2];
    if points.len() >= MIN_POINTS && qa.iter().chain(&qm).all(|q| !q.is_nan()) {
        let mut rng = Rng::new(SEED);
        let mut deltas = [Vec::with_capacity(RESAMPLES), Vec::with_capacity(RESAMPLES)];
        let mut drawn = vec![0; points.len()];
        for _ in 0..RESAMPLES {
            for d in &mut drawn {
                *d = (rng.next_u64() % points.len() as u64) as usize;
            }
            let (ra, rm) = (quantiles(&ea, &drawn), quantiles(&em, &drawn));
            for k in 0..2 {
                let d = difference(ra[k], rm[k]);
                if !d.is_nan() {
                    deltas[k].push(d);
                }
            }
        }
        for k in 0..2 {
            if !deltas[k].is_empty() {
                // The ±∞-safe quantile: a −∞ end (a resample whose reference p90
                // failed) is the answer, not a NaN interpolated towards it.
                interval_m[k] = [
                    quantile(&mut deltas[k], 0.025),
                    quantile(&mut deltas[k], 0.975),
                ];
            }
        }
    }
    let verdict = match (order(interval_m[0]), order(interval_m[1])) {
        _ if interval_m[0][0].is_nan() => Verdict::TooFewPlaces,
        (0, 0) => Verdict::Similar,
        (x, y) if x <= 0 && y <= 0 => Verdict::Better,
        (x, y) if x >= 0 && y >= 0 => Verdict::Worse,
        _ => Verdict::Mixed,
    };
    Comparison {
        name: a.0.to_owned(),
        reference: reference.0.to_owned(),
        granularity: a
            .1
            .first()
            .or(reference.1.first())
            .map_or(Granularity::Sample, |f| f.granularity),
        xyz_m: qa,
        reference_xyz_m: qm,
        difference_interval_m: interval_m,
        points: points.len(),
        verdict,
    }
}

/// Every pose set of `methods` but "manual" compared with it on `fixes`, each at its own
/// granularity against the "manual" row of the same granularity (see the module docs); none
/// at a granularity without rough poses.
pub fn compare_with_manual(methods: &[MethodAccuracy], fixes: &[EvalFix]) -> Vec<Comparison> {
    // Angle fixes only: the verdict is on the `aoa` rows (docs/accuracy.md).
    let of = |name: &str, g: Granularity| -> Vec<EvalFix> {
        fixes
            .iter()
            .filter(|f| f.method == name && f.granularity == g && f.terms == Terms::Aoa)
            .cloned()
            .collect()
    };
    let methods: Vec<&MethodAccuracy> = methods.iter().filter(|m| m.terms == Terms::Aoa).collect();
    let mut out = Vec::new();
    let mut seen: Vec<Granularity> = Vec::new();
    for g in methods.iter().map(|m| m.granularity) {
        if seen.contains(&g) {
            continue;
        }
        seen.push(g);
        if !methods
            .iter()
            .any(|m| m.name == "manual" && m.granularity == g)
        {
            continue;
        }
        let manual = of("manual", g);
        out.extend(
            methods
                .iter()
                .filter(|m| m.granularity == g && m.name != "manual" && m.fixes > 0)
                .map(|m| {
                    let mut c = compare((&m.name, &of(&m.name, g)), ("manual", &manual));
                    c.granularity = g;
                    c
                }),
        );
    }
    out
}

impl Evaluation {
    /// Every other pose set compared with the rough poses ("manual") on the same held-out
    /// places, at every granularity (computed once, with the evaluation); empty without rough
    /// poses.
    pub fn comparisons(&self) -> &[Comparison] {
        &self.versus_manual
    }

    /// The granularity the recommendation is read at: the first evaluated (per sample when
    /// there is none).
    pub fn primary(&self) -> Granularity {
        self.granularities
            .first()
            .copied()
            .unwrap_or(Granularity::Sample)
    }

    /// The comparisons at granularity `g`.
    pub fn comparisons_at(&self, g: Granularity) -> impl Iterator<Item = &Comparison> {
        self.versus_manual
            .iter()
            .filter(move |c| c.granularity == g)
    }

    /// The method rows at granularity `g` made from the angles ([`Terms::Aoa`]: every row of a
    /// project without TDOA; [`Evaluation::rows_at`] for the others).
    pub fn methods_at(&self, g: Granularity) -> impl Iterator<Item = &MethodAccuracy> + Clone {
        self.rows_at(g, Terms::Aoa)
    }

    /// The method rows at granularity `g` made from `terms`.
    pub fn rows_at(
        &self,
        g: Granularity,
        terms: Terms,
    ) -> impl Iterator<Item = &MethodAccuracy> + Clone {
        self.methods
            .iter()
            .filter(move |m| m.granularity == g && m.terms == terms)
    }

    /// The angle fixes ([`Terms::Aoa`]) of pose set `method` at granularity `g`.
    pub fn fixes_of<'a>(
        &'a self,
        method: &'a str,
        g: Granularity,
    ) -> impl Iterator<Item = &'a EvalFix> + Clone {
        self.fixes_with(method, g, Terms::Aoa)
    }

    /// The fixes of pose set `method` at granularity `g` made from `terms`.
    pub fn fixes_with<'a>(
        &'a self,
        method: &'a str,
        g: Granularity,
        terms: Terms,
    ) -> impl Iterator<Item = &'a EvalFix> + Clone {
        self.fixes
            .iter()
            .filter(move |f| f.granularity == g && f.method == method && f.terms == terms)
    }

    /// `Some(places)` when there are comparisons and every one had too few held-out places to
    /// tell anything (then "keep the rough poses" would be a guess too: add test points).
    pub fn too_few_places(&self) -> Option<usize> {
        if self.not_evaluated.is_some() {
            return None;
        }
        let c: Vec<&Comparison> = self.comparisons_at(self.primary()).collect();
        (!c.is_empty() && c.iter().all(|c| c.verdict == Verdict::TooFewPlaces))
            .then(|| c.iter().map(|c| c.points).max().unwrap_or(0))
    }

    /// The pose set to use: among those [`Verdict::Better`] than the rough poses at the first
    /// granularity ([`Evaluation::primary`]), the one with the lowest 3D p90 there (ties: lower
    /// p50); the rough poses ("manual") when none is better.
    /// `None` without rough poses to compare with, and when nothing could be evaluated
    /// ([`Evaluation::not_evaluated`]): no fixes are no evidence for the rough poses either.
    pub fn recommended(&self) -> Option<&MethodAccuracy> {
        if self.not_evaluated.is_some() {
            return None;
        }
        let g = self.primary();
        let manual = self.methods_at(g).find(|m| m.name == "manual")?;
        let better: Vec<String> = self
            .comparisons_at(g)
            .filter(|c| c.verdict == Verdict::Better)
            .map(|c| c.name.clone())
            .collect();
        let key = |m: &MethodAccuracy| (m.xyz_m[1], m.xyz_m[0]);
        Some(
            self.methods_at(g)
                .filter(|m| better.contains(&m.name))
                .min_by(|a, b| {
                    key(a)
                        .partial_cmp(&key(b))
                        .unwrap_or(std::cmp::Ordering::Equal)
                })
                .unwrap_or(manual),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// `n` fixes at each of `points` points with errors `error(point, k)` along x.
    fn fixes(
        method: &str,
        points: usize,
        n: usize,
        error: impl Fn(usize, usize) -> f64,
    ) -> Vec<EvalFix> {
        let mut out = Vec::new();
        for p in 0..points {
            for k in 0..n {
                let e = error(p, k);
                out.push(EvalFix {
                    method: method.into(),
                    point: format!("P{p:02}"),
                    time_s: None,
                    truth: Vector3::new(p as f64, 0.0, 0.0),
                    estimate: e.is_finite().then(|| Vector3::new(p as f64 + e, 0.0, 0.0)),
                    sensors_used: Vec::new(),
                    termination: if e.is_finite() {
                        crate::locate::FixTermination::Converged
                    } else {
                        crate::locate::FixTermination::NoDescent
                    },
                    granularity: Granularity::Sample,
                    terms: Terms::Aoa,
                });
            }
        }
        out
    }

    fn verdict(a: &[EvalFix], m: &[EvalFix]) -> Comparison {
        compare(("a", a), ("manual", m))
    }

    /// Per-point offsets that differ from point to point (multipath), plus a small spread.
    fn site(p: usize, k: usize) -> f64 {
        0.5 + 0.4 * ((p * 7919 % 13) as f64 / 13.0) + 0.01 * k as f64
    }

    #[test]
    fn a_clear_improvement_is_better_and_a_clear_loss_worse() {
        let m = fixes("manual", 12, 20, site);
        let good = fixes("a", 12, 20, |p, k| 0.5 * site(p, k));
        let bad = fixes("a", 12, 20, |p, k| 1.6 * site(p, k));
        let c = verdict(&good, &m);
        assert_eq!(c.verdict, Verdict::Better, "{c:?}");
        assert!(c.difference_interval_m[0][1] < 0.0);
        assert_eq!(verdict(&bad, &m).verdict, Verdict::Worse);
        assert_eq!(c.points, 12);
    }

    /// Moving the error from one point to another changes no percentile's evidence: the
    /// same errors at other points are "similar", not "better".
    #[test]
    fn noise_between_points_is_not_an_improvement() {
        let m = fixes("manual", 12, 20, site);
        let shuffled = fixes("a", 12, 20, |p, k| site((p + 5) % 12, k) * 0.98);
        assert_eq!(verdict(&shuffled, &m).verdict, Verdict::Similar);
    }

    #[test]
    fn few_places_cannot_tell_and_failures_count_as_large() {
        let m = fixes("manual", 4, 50, site);
        let good = fixes("a", 4, 50, |p, k| 0.1 * site(p, k));
        let c = verdict(&good, &m);
        assert_eq!(c.verdict, Verdict::TooFewPlaces);
        assert!(c.difference_interval_m[0][0].is_nan());
        let m = fixes("manual", 12, 20, site);
        // Better at the median, but 30 % of its fixes fail: worse at p90.
        let failing = fixes("a", 12, 20, |p, k| {
            if k % 10 < 3 {
                f64::INFINITY
            } else {
                0.5 * site(p, k)
            }
        });
        let c = verdict(&failing, &m);
        assert_eq!(c.verdict, Verdict::Mixed, "{c:?}");
    }

    /// The same waypoint walked in two runs (two point ids, surveyed 5 mm apart across a
    /// centimetre boundary) is one place.
    #[test]
    fn repeated_waypoints_are_one_place() {
        let mut m = fixes("manual", 4, 10, site);
        let mut a = fixes("a", 4, 10, |p, k| 0.5 * site(p, k));
        for f in m.clone().iter().chain(&a.clone()) {
            let mut again = f.clone();
            again.point = format!("{}-run2", f.point);
            again.truth.x += 0.005;
            if f.method == "manual" {
                m.push(again);
            } else {
                a.push(again);
            }
        }
        assert_eq!(verdict(&a, &m).points, 4);
    }

    #[test]
    fn differences_against_failed_fixes_are_ends_never_nan() {
        let mut d = vec![f64::NEG_INFINITY, -1.0, 0.5, 2.0];
        assert_eq!(quantile(&mut d, 0.025), f64::NEG_INFINITY);
        assert!((quantile(&mut d, 0.975) - 1.8875).abs() < 1e-12);
    }

    /// A resample where the reference's p90 is a failed fix gives a difference of −∞; the
    /// interval's quantile must not interpolate between −∞ and a finite value (NaN), which read
    /// as "too few places" though there were enough (issue 8 item 3). Scans failure patterns so
    /// that some put the 2.5 % quantile exactly on that boundary.
    #[test]
    fn failed_reference_fixes_never_make_the_interval_nan() {
        let mut boundary_hit = false;
        for failing_places in 1..=4 {
            for failing in 1..=20 {
                let m = fixes("manual", 12, 20, |p, k| {
                    if p < failing_places && k < failing {
                        f64::INFINITY
                    } else {
                        site(p, k)
                    }
                });
                let a = fixes("a", 12, 20, |p, k| 0.9 * site(p, k));
                let c = verdict(&a, &m);
                assert_ne!(
                    c.verdict,
                    Verdict::TooFewPlaces,
                    "{failing_places} places with {failing} failures: {c:?}"
                );
                for [lo, hi] in c.difference_interval_m {
                    assert!(!lo.is_nan() && !hi.is_nan(), "{c:?}");
                    boundary_hit |= lo == f64::NEG_INFINITY;
                }
            }
        }
        assert!(boundary_hit, "some pattern reaches a −∞ end");
    }

    #[test]
    fn the_sentence_says_what_was_compared() {
        let m = fixes("manual", 5, 10, |_, _| 1.0);
        let a = fixes("a", 5, 10, |_, _| 2.0);
        let c = compare(("flexible", &a), ("manual", &m));
        assert_eq!(c.verdict, Verdict::Worse);
        assert_eq!(
            c.sentence(),
            "flexible is worse than manual per sample on the held-out fixes (3D p50 200.0 cm vs \
             100.0 cm, p90 200.0 cm vs 100.0 cm; 5 places)"
        );
    }
}
