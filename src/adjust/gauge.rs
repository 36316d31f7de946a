//! Naming what a site adjustment leaves undetermined.
//!
//! The candidate freedoms of a site — one common change of every solved cable offset, a
//! translation along each world axis, a small rotation about each world axis through the
//! centroid (`p ← p + ε a × (p − c̄)`, a rotation `R ← Exp(ε a) R`, i.e. `δω = Rᵀ a` or
//! `dθ = E⁻¹ Rᵀ a`), and a scale about the centroid — are written as directions of the
//! parameters and tested against the null space of the normal matrix. Null directions none of
//! them explains are listed by their largest components.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::lsq::Analysis;

use super::problem::{RotationMode, SiteProblem};
use super::report::{Undetermined, UndeterminedKind};

const AXES: [&str; 3] = ["x", "y", "z"];

enum Candidate {
    Offset,
    Translation(usize),
    Rotation(usize),
    Scale,
}

fn direction(problem: &SiteProblem<'_>, analysis: &Analysis, c: &Candidate) -> DVector<f64> {
    let n = analysis.parameter_count;
    let mut v = DVector::zeros(n);
    let st = &problem.state;
    let count = (st.sensors.len() + st.points.len()).max(1) as f64;
    let centroid = (st
        .sensors
        .iter()
        .map(|s| s.position_m)
        .sum::<Vector3<f64>>()
        + st.points.iter().sum::<Vector3<f64>>())
        / count;
    let motion = |x: &Vector3<f64>| -> Vector3<f64> {
        match c {
            Candidate::Offset => Vector3::zeros(),
            Candidate::Translation(a) => Vector3::ith(*a, 1.0),
            Candidate::Rotation(a) => Vector3::<f64>::ith(*a, 1.0).cross(&(x - centroid)),
            Candidate::Scale => x - centroid,
        }
    };
    for (i, layout) in problem.sensors.iter().enumerate() {
        let Some(b) = layout.block else { continue };
        let o = analysis.block_offsets[b];
        let s = &st.sensors[i];
        let dp = motion(&s.position_m);
        let drot = match (c, layout.mode) {
            (Candidate::Rotation(a), RotationMode::Incremental) => {
                s.rotation.transpose() * Vector3::ith(*a, 1.0)
            }
            (Candidate::Rotation(a), RotationMode::Euler) => problem
                .pose(i)
                .body_rates_from_angle_rates()
                .try_inverse()
                .map_or(Vector3::zeros(), |e| {
                    e * s.rotation.transpose() * Vector3::ith(*a, 1.0)
                }),
            _ => Vector3::zeros(),
        };
        for (k, &col) in layout.cols.iter().enumerate() {
            v[o + k] = match col {
                0..=2 => dp[col],
                3..=5 => drot[col - 3],
                _ => f64::from(u8::from(matches!(c, Candidate::Offset))),
            };
        }
    }
    for (p, b) in problem.point_blocks.iter().enumerate() {
        if let Some(b) = b {
            let o = analysis.block_offsets[*b];
            let dq = motion(&st.points[p]);
            for k in 0..3 {
                v[o + k] = dq[k];
            }
        }
    }
    v
}

/// The freedoms the data leave, named.
pub(crate) fn undetermined(problem: &SiteProblem<'_>, analysis: &Analysis) -> Vec<Undetermined> {
    let nullity = analysis.null_basis_scaled.ncols();
    if nullity == 0 {
        return Vec::new();
    }
    let mut candidates = vec![Candidate::Offset];
    candidates.extend((0..3).map(Candidate::Translation));
    candidates.extend((0..3).map(Candidate::Rotation));
    candidates.push(Candidate::Scale);
    let mut out = Vec::new();
    let mut matched: Vec<DVector<f64>> = Vec::new();
    for c in &candidates {
        let v = direction(problem, analysis, c);
        if v.norm() == 0.0 || !analysis.null_space_contains(&v) {
            continue;
        }
        matched.push(v.component_div(&analysis.scale));
        let kind = match c {
            Candidate::Offset => UndeterminedKind::CommonCableOffset,
            Candidate::Translation(a) => UndeterminedKind::Translation { axis: *a },
            Candidate::Rotation(a) => UndeterminedKind::Rotation { axis: *a },
            Candidate::Scale => UndeterminedKind::Scale,
        };
        let message = match c {
            Candidate::Offset => {
                "the common cable offset: fix one sensor's cable_offset".to_string()
            }
            Candidate::Translation(a) => format!(
                "the site's translation along {}: survey ≥ 3 non-collinear points or fix sensor positions",
                AXES[*a]
            ),
            Candidate::Rotation(a) => format!(
                "the site's rotation about {}: survey ≥ 3 non-collinear points or fix sensor positions",
                AXES[*a]
            ),
            Candidate::Scale => {
                "the site's scale: survey points or fix sensor positions (AOA alone has no length)"
                    .to_string()
            }
        };
        out.push(Undetermined { kind, message });
    }
    // The null directions the named freedoms leave: the null basis with their span
    // projected out (scaled coordinates), by SVD.
    let mut rest = analysis.null_basis_scaled.clone();
    if !matched.is_empty() {
        let q = DMatrix::from_columns(&matched).qr().q();
        rest -= &q * (q.transpose() * &rest);
    }
    let svd = rest.svd(true, false);
    if let Some(u) = svd.u {
        for (c, &sv) in svd.singular_values.iter().enumerate() {
            if sv <= 1e-4 {
                continue;
            }
            let dir = analysis.describe_scaled(&u.column(c).into_owned());
            let parameters: Vec<String> = dir
                .components
                .iter()
                .take(6)
                .map(|c| c.name.clone())
                .collect();
            out.push(Undetermined {
                message: format!(
                    "not determined by the data: a combination of {}",
                    parameters.join(", ")
                ),
                kind: UndeterminedKind::Other { parameters },
            });
        }
    }
    out
}
