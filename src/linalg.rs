#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas
//! Small dense symmetric linear algebra for the ≤ 6×6 normal matrices of the pose solver, on
//! the stack: a cyclic Jacobi eigen-decomposition (accurate to a few ulps relative to the largest
//! eigenvalue; it gives the pseudo-inverse, since the SVD `J = U S Vᵀ` has `JᵀJ = V S² Vᵀ`, and the
//! singular values and covariances), and a Cholesky solve for the full-rank case, where it gives
//! the same solution at a tenth of the cost.

/// Largest matrix handled.
pub const MAX_N: usize = 6;

/// A symmetric matrix stored densely; only the leading `n × n` block is used.
pub type Sym = [[f64; MAX_N]; MAX_N];

/// Eigenvalues (unsorted) and eigenvectors (columns of `vectors`) of the leading `n × n` block.
#[derive(Debug, Clone, Copy)]
pub struct SymEigen {
    /// Size of the problem.
    pub n: usize,
    /// Eigenvalues, `values[i]` for column `i` of `vectors`.
    pub values: [f64; MAX_N],
    /// Orthonormal eigenvectors as columns.
    pub vectors: Sym,
}

/// Cyclic Jacobi eigen-decomposition of the symmetric leading block `a[..n][..n]`.
pub fn sym_eigen(a: &Sym, n: usize) -> SymEigen {
    jacobi(a, n, true)
}

/// The eigenvalues only (`vectors` is left as the identity): nalgebra's Householder
/// tridiagonalisation and implicit QR on a stack matrix of the exact size, about twice as fast
/// as Jacobi sweeps when no vectors are needed.
pub fn sym_eigenvalues(a: &Sym, n: usize) -> SymEigen {
    macro_rules! fixed {
        ($k:literal) => {{
            let m = nalgebra::SMatrix::<f64, $k, $k>::from_fn(|r, c| a[r][c]);
            let ev = m.symmetric_eigenvalues();
            let mut values = [0.0; MAX_N];
            for i in 0..$k {
                values[i] = ev[i];
            }
            values
        }};
    }
    let values = match n {
        1 => [a[0][0], 0.0, 0.0, 0.0, 0.0, 0.0],
        2 => fixed!(2),
        3 => fixed!(3),
        4 => fixed!(4),
        5 => fixed!(5),
        6 => fixed!(6),
        _ => return jacobi(a, n, false),
    };
    let mut vectors = [[0.0; MAX_N]; MAX_N];
    for (i, row) in vectors.iter_mut().enumerate().take(n) {
        row[i] = 1.0;
    }
    SymEigen { n, values, vectors }
}

fn jacobi(a: &Sym, n: usize, with_vectors: bool) -> SymEigen {
    let n = n.min(MAX_N);
    let mut m = *a;
    let mut v = [[0.0; MAX_N]; MAX_N];
    for (i, row) in v.iter_mut().enumerate().take(n) {
        row[i] = 1.0;
    }
    for _sweep in 0..60 {
        let mut off = 0.0;
        let mut diag = 0.0;
        for i in 0..n {
            diag += m[i][i] * m[i][i];
            for j in (i + 1)..n {
                off += m[i][j] * m[i][j];
            }
        }
        // Off-diagonal mass at round-off level of the diagonal: done.
        if off <= 1e-30 * diag || off == 0.0 {
            break;
        }
        for p in 0..n {
            for q in (p + 1)..n {
                let apq = m[p][q];
                // An element negligible next to both diagonal entries is set to zero (it would
                // not change them in floating point).
                if apq.abs() <= 1e-18 * (m[p][p].abs() + m[q][q].abs()) {
                    m[p][q] = 0.0;
                    m[q][p] = 0.0;
                    continue;
                }
                // The rotation that zeroes m[p][q] (Rutishauser's stable form).
                let theta = (m[q][q] - m[p][p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                let tau = s / (1.0 + c);
                m[p][p] -= t * apq;
                m[q][q] += t * apq;
                m[p][q] = 0.0;
                m[q][p] = 0.0;
                for k in 0..n {
                    if k == p || k == q {
                        continue;
                    }
                    let (g, h) = (m[k][p], m[k][q]);
                    let kp = g - s * (h + g * tau);
                    let kq = h + s * (g - h * tau);
                    m[k][p] = kp;
                    m[p][k] = kp;
                    m[k][q] = kq;
                    m[q][k] = kq;
                }
                if with_vectors {
                    for row in v.iter_mut().take(n) {
                        let (g, h) = (row[p], row[q]);
                        row[p] = g - s * (h + g * tau);
                        row[q] = h + s * (g - h * tau);
                    }
                }
            }
        }
    }
    let mut values = [0.0; MAX_N];
    for (i, value) in values.iter_mut().enumerate().take(n) {
        *value = m[i][i];
    }
    SymEigen {
        n,
        values,
        vectors: v,
    }
}

impl SymEigen {
    /// The largest eigenvalue.
    pub fn max_value(&self) -> f64 {
        self.values[..self.n]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The smallest eigenvalue.
    pub fn min_value(&self) -> f64 {
        self.values[..self.n]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// Applies the pseudo-inverse `Σ_{λᵢ > cutoff} vᵢ vᵢᵀ / λᵢ` to `b`; returns the result and
    /// the number of eigenvalues kept (the numerical rank).
    pub fn pinv_apply(&self, b: &[f64; MAX_N], cutoff: f64) -> ([f64; MAX_N], usize) {
        let mut x = [0.0; MAX_N];
        let mut rank = 0;
        for i in 0..self.n {
            let lambda = self.values[i];
            if lambda <= cutoff {
                continue;
            }
            rank += 1;
            let dot: f64 = (0..self.n).map(|k| self.vectors[k][i] * b[k]).sum();
            let scale = dot / lambda;
            for (k, xk) in x.iter_mut().enumerate().take(self.n) {
                *xk += scale * self.vectors[k][i];
            }
        }
        (x, rank)
    }

    /// The pseudo-inverse matrix with eigenvalues at or below `cutoff` dropped.
    pub fn pinv(&self, cutoff: f64) -> Sym {
        let mut out = [[0.0; MAX_N]; MAX_N];
        for i in 0..self.n {
            let lambda = self.values[i];
            if lambda <= cutoff {
                continue;
            }
            for r in 0..self.n {
                for c in 0..self.n {
                    out[r][c] += self.vectors[r][i] * self.vectors[c][i] / lambda;
                }
            }
        }
        out
    }

    /// Eigenvalues sorted from largest to smallest.
    pub fn sorted_values_desc(&self) -> Vec<f64> {
        let mut v = self.values[..self.n].to_vec();
        v.sort_by(|a, b| b.total_cmp(a));
        v
    }
}

/// The Cholesky factor `L` (`a = L Lᵀ`) of the symmetric positive definite leading `n × n`
/// block. `None` if a pivot falls to `min_pivot` or below (the matrix is singular or nearly so
/// at that scale), so the caller can fall back to the pseudo-inverse.
pub fn cholesky(a: &Sym, n: usize, min_pivot: f64) -> Option<Sym> {
    let n = n.min(MAX_N);
    let mut l = [[0.0; MAX_N]; MAX_N];
    for j in 0..n {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= min_pivot {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in (j + 1)..n {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / d;
        }
    }
    Some(l)
}

/// Solves `a x = b` by the square-root-free Cholesky `a = L D Lᵀ`; `None` if a pivot of `D`
/// falls to `min_pivot` or below, as for [`cholesky`].
pub fn cholesky_solve(a: &Sym, n: usize, b: &[f64; MAX_N], min_pivot: f64) -> Option<[f64; MAX_N]> {
    let n = n.min(MAX_N);
    let mut l = [[0.0; MAX_N]; MAX_N];
    let mut d = [0.0; MAX_N];
    let mut inv_d = [0.0; MAX_N];
    for j in 0..n {
        let mut dj = a[j][j];
        for k in 0..j {
            dj -= l[j][k] * l[j][k] * d[k];
        }
        if dj.is_nan() || dj <= min_pivot {
            return None;
        }
        d[j] = dj;
        inv_d[j] = 1.0 / dj;
        for i in (j + 1)..n {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k] * d[k];
            }
            l[i][j] = s * inv_d[j];
        }
    }
    let mut y = [0.0; MAX_N];
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s;
    }
    let mut x = [0.0; MAX_N];
    for i in (0..n).rev() {
        let mut s = y[i] * inv_d[i];
        for k in (i + 1)..n {
            s -= l[k][i] * x[k];
        }
        x[i] = s;
    }
    Some(x)
}

/// The inverse of the leading block by Cholesky; `None` as for [`cholesky`].
pub fn cholesky_inverse(a: &Sym, n: usize, min_pivot: f64) -> Option<Sym> {
    let l = cholesky(a, n, min_pivot)?;
    // inv = L⁻ᵀ L⁻¹: invert the triangle, then multiply.
    let mut li = [[0.0; MAX_N]; MAX_N];
    for j in 0..n {
        li[j][j] = 1.0 / l[j][j];
        for i in (j + 1)..n {
            let mut s = 0.0;
            for k in j..i {
                s -= l[i][k] * li[k][j];
            }
            li[i][j] = s / l[i][i];
        }
    }
    let mut inv = [[0.0; MAX_N]; MAX_N];
    for r in 0..n {
        for c in r..n {
            let s: f64 = (c..n).map(|k| li[k][r] * li[k][c]).sum();
            inv[r][c] = s;
            inv[c][r] = s;
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_nalgebra_on_a_random_spd_matrix() {
        let b = nalgebra::SMatrix::<f64, 9, 6>::from_fn(|r, c| {
            ((r * 7 + c * 13) as f64 * 0.37).sin() + if r == c { 2.0 } else { 0.0 }
        });
        let n = b.transpose() * b;
        let mut a = [[0.0; MAX_N]; MAX_N];
        for r in 0..6 {
            for c in 0..6 {
                a[r][c] = n[(r, c)];
            }
        }
        let ours = sym_eigen(&a, 6);
        let mut theirs: Vec<f64> = n.symmetric_eigen().eigenvalues.iter().copied().collect();
        theirs.sort_by(|a, b| b.total_cmp(a));
        for (x, y) in ours.sorted_values_desc().iter().zip(&theirs) {
            assert!((x - y).abs() < 1e-12 * theirs[0], "{x} vs {y}");
        }
        // V Λ Vᵀ reconstructs the matrix, and the pseudo-inverse is the inverse.
        let inv = ours.pinv(0.0);
        for r in 0..6 {
            for c in 0..6 {
                let rec: f64 = (0..6)
                    .map(|i| ours.vectors[r][i] * ours.values[i] * ours.vectors[c][i])
                    .sum();
                assert!((rec - a[r][c]).abs() < 1e-11 * theirs[0]);
                let id: f64 = (0..6).map(|k| inv[r][k] * a[k][c]).sum();
                assert!((id - if r == c { 1.0 } else { 0.0 }).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn cholesky_agrees_with_the_pseudo_inverse_on_full_rank() {
        let b = nalgebra::SMatrix::<f64, 12, 5>::from_fn(|r, c| {
            ((r * 5 + c * 11) as f64 * 0.73).cos() + if r == c { 1.5 } else { 0.0 }
        });
        let n = b.transpose() * b;
        let mut a = [[0.0; MAX_N]; MAX_N];
        for r in 0..5 {
            for c in 0..5 {
                a[r][c] = n[(r, c)];
            }
        }
        let rhs = [1.0, -2.0, 0.5, 3.0, -1.0, 0.0];
        let x = cholesky_solve(&a, 5, &rhs, 1e-12).unwrap();
        let inv = cholesky_inverse(&a, 5, 1e-12).unwrap();
        let pinv = sym_eigen(&a, 5).pinv(0.0);
        for r in 0..5 {
            for c in 0..5 {
                assert!((inv[r][c] - pinv[r][c]).abs() < 1e-10 * (1.0 + pinv[r][c].abs()));
            }
        }
        let only = sym_eigenvalues(&a, 5).sorted_values_desc();
        let both = sym_eigen(&a, 5).sorted_values_desc();
        for (x, y) in only.iter().zip(&both) {
            assert!((x - y).abs() < 1e-12 * both[0], "{x} vs {y}");
        }
        let (y, rank) = sym_eigen(&a, 5).pinv_apply(&rhs, 0.0);
        assert_eq!(rank, 5);
        for i in 0..5 {
            assert!(
                (x[i] - y[i]).abs() < 1e-10 * (1.0 + y[i].abs()),
                "{i}: {} vs {}",
                x[i],
                y[i]
            );
        }
        // A singular matrix is refused.
        let mut s = a;
        s[4] = s[3];
        for r in 0..5 {
            s[r][4] = s[r][3];
        }
        assert!(cholesky_solve(&s, 5, &rhs, 1e-9 * s[0][0]).is_none());
    }

    #[test]
    fn eigenvalues_match_nalgebra_for_every_size() {
        for n in 1..=6 {
            for seed in 0..20 {
                let b = nalgebra::DMatrix::<f64>::from_fn(n + 3, n, |r, c| {
                    ((r * 31 + c * 17 + seed * 7) as f64 * 0.61).sin()
                        * (1.0 + (c * seed) as f64 % 5.0)
                });
                let full = b.transpose() * &b;
                let mut a = [[0.0; MAX_N]; MAX_N];
                for r in 0..n {
                    for c in 0..n {
                        a[r][c] = full[(r, c)];
                    }
                }
                let mut theirs: Vec<f64> = full
                    .clone()
                    .symmetric_eigen()
                    .eigenvalues
                    .iter()
                    .copied()
                    .collect();
                theirs.sort_by(|x, y| y.total_cmp(x));
                let ours = sym_eigenvalues(&a, n).sorted_values_desc();
                for (x, y) in ours.iter().zip(&theirs) {
                    assert!(
                        (x - y).abs() <= 1e-12 * theirs[0].abs().max(1e-300),
                        "n {n} seed {seed}: {ours:?} vs {theirs:?}"
                    );
                }
            }
        }
        // Diagonal and rank-deficient inputs.
        let mut a = [[0.0; MAX_N]; MAX_N];
        a[0][0] = 3.0;
        a[2][2] = 1.0;
        assert_eq!(
            sym_eigenvalues(&a, 3).sorted_values_desc(),
            vec![3.0, 1.0, 0.0]
        );
    }

    #[test]
    fn pinv_drops_null_space() {
        let mut a = [[0.0; MAX_N]; MAX_N];
        a[0][0] = 4.0;
        a[1][1] = 0.0;
        let e = sym_eigen(&a, 2);
        let (x, rank) = e.pinv_apply(&[8.0, 5.0, 0.0, 0.0, 0.0, 0.0], 1e-12);
        assert_eq!(rank, 1);
        assert!((x[0] - 2.0).abs() < 1e-15 && x[1] == 0.0);
    }
}
