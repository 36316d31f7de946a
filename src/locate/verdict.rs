//! Is a calibrated pose set better than the rough poses as entered? The answer comes only from
//! held-out fixes. Each of the 3D error's 50th and 90th percentiles of pose set `A` is called
//! lower, the same (within [`SIMILAR`], relative) or higher than the reference `M`'s
//! ("manual"). `A` is **better** when one is lower and neither higher, **worse** when one is
//! higher and neither lower, **similar** when both are the same, and **mixed** otherwise. Only a
//! better pose set is ever recommended over the rough poses. A failed fix counts as the largest error, so a pose set that
//! loses fixes cannot win on the ones it keeps.
//!
//! Fixes at one point share its multipath and are not independent, so small differences are
//! not evidence; the 5 % band keeps noise from being reported as an improvement.

use super::{Evaluation, MethodAccuracy};

/// Relative difference below which two percentiles are called the same.
pub const SIMILAR: f64 = 0.05;

/// How a pose set compares with the reference on the held-out fixes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Lower 3D error at p50 or p90, and higher at neither.
    Better,
    /// Within 5 % at p50 and p90.
    Similar,
    /// Lower at one percentile, higher at the other.
    Mixed,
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
    /// 3D error p50 and p90 of the pose set (m).
    pub xyz_m: [f64; 2],
    /// 3D error p50 and p90 of the reference (m).
    pub reference_xyz_m: [f64; 2],
    /// The verdict.
    pub verdict: Verdict,
}

impl Comparison {
    /// One sentence for the installer, e.g. "flexible is worse than manual on the held-out
    /// fixes (3D p50 130.2 cm vs 86.0 cm, p90 …)".
    pub fn sentence(&self) -> String {
        let cm = |v: f64| {
            if v.is_finite() {
                format!("{:.1} cm", 100.0 * v)
            } else {
                "failed".into()
            }
        };
        format!(
            "{} is {} than {} on the held-out fixes (3D p50 {} vs {}, p90 {} vs {})",
            self.name,
            match self.verdict {
                Verdict::Better => "better",
                Verdict::Similar => "no better",
                Verdict::Mixed => "not clearly better",
                Verdict::Worse => "worse",
            },
            self.reference,
            cm(self.xyz_m[0]),
            cm(self.reference_xyz_m[0]),
            cm(self.xyz_m[1]),
            cm(self.reference_xyz_m[1]),
        )
    }
}

/// `-1` lower, `0` within [`SIMILAR`], `+1` higher (infinite = failed is the largest).
fn order(a: f64, reference: f64) -> i8 {
    match (a.is_finite(), reference.is_finite()) {
        (false, false) => 0,
        (false, true) => 1,
        (true, false) => -1,
        (true, true) => {
            let scale = a.abs().max(reference.abs());
            if scale == 0.0 || (a - reference).abs() <= SIMILAR * scale {
                0
            } else if a < reference {
                -1
            } else {
                1
            }
        }
    }
}

/// Compares `m` with `reference` (see the module docs).
pub fn compare(m: &MethodAccuracy, reference: &MethodAccuracy) -> Comparison {
    let a = [m.xyz_m[0], m.xyz_m[1]];
    let r = [reference.xyz_m[0], reference.xyz_m[1]];
    let verdict = match (order(a[0], r[0]), order(a[1], r[1])) {
        (0, 0) => Verdict::Similar,
        (x, y) if x <= 0 && y <= 0 => Verdict::Better,
        (x, y) if x >= 0 && y >= 0 => Verdict::Worse,
        _ => Verdict::Mixed,
    };
    Comparison {
        name: m.name.clone(),
        reference: reference.name.clone(),
        xyz_m: a,
        reference_xyz_m: r,
        verdict,
    }
}

impl Evaluation {
    /// Every other pose set compared with the rough poses ("manual"); empty without them.
    pub fn comparisons(&self) -> Vec<Comparison> {
        let Some(manual) = self.methods.iter().find(|m| m.name == "manual") else {
            return Vec::new();
        };
        self.methods
            .iter()
            .filter(|m| m.name != "manual" && m.fixes > 0)
            .map(|m| compare(m, manual))
            .collect()
    }

    /// The pose set to use: among those [`Verdict::Better`] than the rough poses, the one with
    /// the lowest 3D p90 (ties: lower p50); the rough poses ("manual") when none is better.
    /// `None` without rough poses to compare with.
    pub fn recommended(&self) -> Option<&MethodAccuracy> {
        let manual = self.methods.iter().find(|m| m.name == "manual")?;
        let key = |m: &MethodAccuracy| (m.xyz_m[1], m.xyz_m[0]);
        Some(
            self.methods
                .iter()
                .filter(|m| m.name != "manual" && m.fixes > 0)
                .filter(|m| compare(m, manual).verdict == Verdict::Better)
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

    fn m(name: &str, p50: f64, p90: f64) -> MethodAccuracy {
        MethodAccuracy {
            name: name.into(),
            fixes: 10,
            failed: 0,
            xy_m: [p50, p90, p90],
            xyz_m: [p50, p90, p90],
        }
    }

    #[test]
    fn verdicts() {
        let r = m("manual", 1.0, 2.0);
        assert_eq!(compare(&m("a", 0.5, 1.0), &r).verdict, Verdict::Better);
        assert_eq!(compare(&m("a", 1.02, 1.0), &r).verdict, Verdict::Better);
        assert_eq!(compare(&m("a", 1.02, 2.05), &r).verdict, Verdict::Similar);
        assert_eq!(compare(&m("a", 0.5, 3.0), &r).verdict, Verdict::Mixed);
        assert_eq!(compare(&m("a", 1.5, 2.5), &r).verdict, Verdict::Worse);
        assert_eq!(
            compare(&m("a", 0.5, f64::INFINITY), &r).verdict,
            Verdict::Mixed
        );
        assert_eq!(
            compare(&m("a", f64::INFINITY, f64::INFINITY), &r).verdict,
            Verdict::Worse
        );
        let s = compare(&m("flexible", 1.302, 2.0), &m("manual", 0.86, 1.5)).sentence();
        assert_eq!(
            s,
            "flexible is worse than manual on the held-out fixes (3D p50 130.2 cm vs 86.0 cm, \
             p90 200.0 cm vs 150.0 cm)"
        );
    }
}
