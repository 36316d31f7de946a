//! The thesis's correction map (ch. 5.2.4): a wall mesh's measured directions, triangulated,
//! with the correction `c = true − measured` interpolated linearly inside each triangle.
//!
//! **Building.** The nodes' measured `(az, el)` are triangulated (Delaunay, in degrees, so a
//! degree of azimuth and one of elevation weigh the same — the mesh's own metric). A map must
//! be one-to-one: every triangle's true directions must turn the same way round as its measured
//! ones (positive signed area in both), else the corrected angles would fold over (two measured
//! directions corrected to the same one, a measured direction inside a flipped triangle
//! corrected backwards) and the map is refused ([`MapError::Folds`]).
//!
//! **Applying.** For a measured direction `m` inside triangle `(a, b, c)` with barycentric
//! coordinates `(λa, λb, λc)` the corrected direction is `m + λa c_a + λb c_b + λc c_c` — the
//! linear interpolation of the thesis. Triangles are found through a uniform grid over the
//! hull's bounding box (each cell lists the triangles that overlap it), so a lookup costs a few
//! barycentric tests whatever the mesh size.
//!
//! **Outside the mesh.** The thesis's mesh covered about 85° × 45° of a ±65° × ±50° field of
//! view. Outside the hull of the measured nodes there is no data, and the correction is *held*
//! at its value on the nearest point of the hull's boundary (interpolated along that edge): the
//! correction stays continuous, nothing larger than what was measured is invented, and every such
//! sample is flagged [`Corrected::extrapolated`] and counted in the reports, so nobody takes it
//! for a measured correction.

use super::MapError;
use super::delaunay::{boundary_edges, triangulate};
use crate::model::CorrectionMap;

/// Two measured directions closer than this (deg) are the same node.
const SAME_NODE_DEG: f64 = 1e-6;

/// A corrected direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corrected {
    /// Corrected azimuth (rad).
    pub azimuth_rad: f64,
    /// Corrected elevation (rad).
    pub elevation_rad: f64,
    /// The direction was outside the mesh: the correction is the hull edge's (see module docs).
    pub extrapolated: bool,
}

/// A triangulated, checked correction map, ready to correct samples.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshMap {
    /// The map's name.
    pub name: String,
    /// Measured directions of the nodes (deg).
    measured_deg: Vec<[f64; 2]>,
    /// Corrections of the nodes (rad).
    correction_rad: Vec<[f64; 2]>,
    /// Counter-clockwise triangles.
    triangles: Vec<[usize; 3]>,
    /// The mesh's boundary edges (node pairs, counter-clockwise).
    boundary: Vec<(usize, usize)>,
    /// Per triangle, `(w_b, w_c)` as affine functions of the measured direction (deg):
    /// `w_b = f[0] + f[1] az + f[2] el`, `w_c = f[3] + f[4] az + f[5] el` (precomputed, so a
    /// lookup is a few multiply-adds).
    barycentric_affine: Vec<[f64; 6]>,
    grid: Grid,
}

#[derive(Debug, Clone, PartialEq)]
struct Grid {
    lo: [f64; 2],
    cell: [f64; 2],
    n: [usize; 2],
    cells: Vec<Vec<u32>>,
}

impl Grid {
    fn cell_of(&self, p: [f64; 2]) -> Option<usize> {
        let mut idx = [0usize; 2];
        for k in 0..2 {
            let f = (p[k] - self.lo[k]) / self.cell[k];
            if f.is_nan() || f < 0.0 || f > self.n[k] as f64 {
                return None;
            }
            idx[k] = (f as usize).min(self.n[k] - 1);
        }
        Some(idx[1] * self.n[0] + idx[0])
    }
}

impl MeshMap {
    /// Triangulates and checks `map` (see the module docs for what is refused).
    pub fn build(map: &CorrectionMap) -> Result<Self, MapError> {
        let nodes = &map.nodes;
        if nodes.len() < 3 {
            return Err(MapError::TooFewNodes { have: nodes.len() });
        }
        let measured_deg: Vec<[f64; 2]> = nodes
            .iter()
            .map(|n| {
                [
                    n.measured_rad[0].to_degrees(),
                    n.measured_rad[1].to_degrees(),
                ]
            })
            .collect();
        if crate::geometry::points_collinear(
            measured_deg
                .iter()
                .map(|p| nalgebra::Vector3::new(p[0], p[1], 0.0)),
        ) {
            return Err(MapError::CollinearNodes);
        }
        // Same measured direction twice: one correction or a contradiction.
        let mut order: Vec<usize> = (0..nodes.len()).collect();
        order.sort_by(|&a, &b| measured_deg[a][0].total_cmp(&measured_deg[b][0]));
        for (k, &a) in order.iter().enumerate() {
            for &b in &order[k + 1..] {
                if measured_deg[b][0] - measured_deg[a][0] > SAME_NODE_DEG {
                    break;
                }
                if (measured_deg[b][1] - measured_deg[a][1]).abs() <= SAME_NODE_DEG {
                    let (first, second) = (a.min(b), a.max(b));
                    return Err(MapError::DuplicateNode { first, second });
                }
            }
        }
        let mut triangles = triangulate(&measured_deg).map_err(MapError::Triangulation)?;
        let true_deg: Vec<[f64; 2]> = nodes
            .iter()
            .map(|n| [n.true_rad[0].to_degrees(), n.true_rad[1].to_degrees()])
            .collect();
        remove_boundary_slivers(&measured_deg, &true_deg, &mut triangles);
        if triangles.is_empty() {
            return Err(MapError::CollinearNodes);
        }
        for t in &triangles {
            let tr = t.map(|k| nodes[k].true_rad);
            let area = (tr[1][0] - tr[0][0]) * (tr[2][1] - tr[0][1])
                - (tr[1][1] - tr[0][1]) * (tr[2][0] - tr[0][0]);
            if area.is_nan() || area <= 0.0 {
                let mut sorted = *t;
                sorted.sort_unstable();
                return Err(MapError::Folds { nodes: sorted });
            }
        }
        let boundary = boundary_edges(&triangles);
        let barycentric_affine = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| measured_deg[k]);
                let det = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
                // w_b = ((x − a_x)(c_y − a_y) − (y − a_y)(c_x − a_x)) / det, w_c likewise.
                let (cy, cx) = ((c[1] - a[1]) / det, (c[0] - a[0]) / det);
                let (by, bx) = ((b[1] - a[1]) / det, (b[0] - a[0]) / det);
                [
                    -a[0] * cy + a[1] * cx,
                    cy,
                    -cx,
                    a[0] * by - a[1] * bx,
                    -by,
                    bx,
                ]
            })
            .collect();
        let grid = build_grid(&measured_deg, &triangles);
        Ok(Self {
            name: map.name.clone(),
            correction_rad: nodes.iter().map(|n| n.correction_rad()).collect(),
            measured_deg,
            triangles,
            boundary,
            barycentric_affine,
            grid,
        })
    }

    /// The triangles (node index triples, counter-clockwise in measured directions).
    pub fn triangles(&self) -> &[[usize; 3]] {
        &self.triangles
    }

    /// The mesh's boundary: node pairs, each running counter-clockwise around the mesh.
    pub fn boundary(&self) -> &[(usize, usize)] {
        &self.boundary
    }

    /// The nodes' measured directions (deg).
    pub fn measured_deg(&self) -> &[[f64; 2]] {
        &self.measured_deg
    }

    /// The nodes' corrections `true − measured` (rad).
    pub fn corrections_rad(&self) -> &[[f64; 2]] {
        &self.correction_rad
    }

    /// Whether a measured direction (rad) lies inside the mesh.
    pub fn covers(&self, azimuth_rad: f64, elevation_rad: f64) -> bool {
        self.locate([azimuth_rad.to_degrees(), elevation_rad.to_degrees()])
            .is_some()
    }

    /// The corrected direction of a measured one (rad). Non-finite input is returned as is
    /// (aggregation drops it).
    pub fn correct(&self, azimuth_rad: f64, elevation_rad: f64) -> Corrected {
        if !(azimuth_rad.is_finite() && elevation_rad.is_finite()) {
            return Corrected {
                azimuth_rad,
                elevation_rad,
                extrapolated: false,
            };
        }
        let p = [azimuth_rad.to_degrees(), elevation_rad.to_degrees()];
        let (c, extrapolated) = match self.locate(p) {
            Some((t, w)) => {
                let tri = self.triangles[t];
                let mut c = [0.0; 2];
                for (wk, &node) in w.iter().zip(&tri) {
                    let ck = self.correction_rad[node];
                    c[0] += wk * ck[0];
                    c[1] += wk * ck[1];
                }
                (c, false)
            }
            None => (self.held_correction(p), true),
        };
        Corrected {
            azimuth_rad: azimuth_rad + c[0],
            elevation_rad: elevation_rad + c[1],
            extrapolated,
        }
    }

    /// The triangle containing `p` (deg) and its barycentric weights.
    fn locate(&self, p: [f64; 2]) -> Option<(usize, [f64; 3])> {
        let cell = self.grid.cell_of(p)?;
        let tol = -1e-12;
        self.grid.cells[cell].iter().find_map(|&t| {
            let w = self.barycentric(t as usize, p);
            (w.iter().all(|&x| x >= tol)).then_some((t as usize, w))
        })
    }

    fn barycentric(&self, t: usize, p: [f64; 2]) -> [f64; 3] {
        let f = &self.barycentric_affine[t];
        let wb = f[0] + f[1] * p[0] + f[2] * p[1];
        let wc = f[3] + f[4] * p[0] + f[5] * p[1];
        [1.0 - wb - wc, wb, wc]
    }

    /// The correction at the point of the hull's boundary nearest to `p` (deg).
    fn held_correction(&self, p: [f64; 2]) -> [f64; 2] {
        let mut best = (f64::INFINITY, [0.0; 2]);
        for &(i, j) in &self.boundary {
            let (a, b) = (self.measured_deg[i], self.measured_deg[j]);
            let d = [b[0] - a[0], b[1] - a[1]];
            let len2 = d[0] * d[0] + d[1] * d[1];
            let s = if len2 > 0.0 {
                (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let q = [a[0] + s * d[0], a[1] + s * d[1]];
            let dist2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if dist2 < best.0 {
                let (ci, cj) = (self.correction_rad[i], self.correction_rad[j]);
                best = (
                    dist2,
                    [(1.0 - s) * ci[0] + s * cj[0], (1.0 - s) * ci[1] + s * cj[1]],
                );
            }
        }
        best.1
    }
}

/// Drops boundary triangles that are slivers — smallest angle under [`SLIVER_DEG`] in the
/// measured or in the true directions — until none is left. The Delaunay triangulation fills
/// the *convex* hull, but a wall grid seen through a lens has curved edges: along them it adds
/// triangles joining three nodes of one grid row, whose true directions are exactly collinear
/// (zero area, which would read as a fold) and which cover directions no mesh row measured.
/// Such triangles are outside the mesh, not part of it. Interior triangles are never dropped,
/// and a boundary triangle that is flipped but not thin is kept, so a real fold is still found.
fn remove_boundary_slivers(
    points: &[[f64; 2]],
    truth: &[[f64; 2]],
    triangles: &mut Vec<[usize; 3]>,
) {
    loop {
        let edges = boundary_edges(triangles);
        let on_boundary = |t: &[usize; 3]| {
            [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
                .iter()
                .any(|e| edges.binary_search(e).is_ok())
        };
        let before = triangles.len();
        triangles.retain(|t| {
            !(on_boundary(t)
                && (min_angle_deg(points, t) < SLIVER_DEG || min_angle_deg(truth, t) < SLIVER_DEG))
        });
        if triangles.len() == before || triangles.is_empty() {
            return;
        }
    }
}

/// Boundary triangles with a smaller angle (deg) are slivers.
const SLIVER_DEG: f64 = 1.0;

fn min_angle_deg(points: &[[f64; 2]], t: &[usize; 3]) -> f64 {
    let p = t.map(|k| points[k]);
    (0..3)
        .map(|k| {
            let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
            let u = [b[0] - a[0], b[1] - a[1]];
            let v = [c[0] - a[0], c[1] - a[1]];
            let cross = (u[0] * v[1] - u[1] * v[0]).abs();
            let dot = u[0] * v[0] + u[1] * v[1];
            cross.atan2(dot).to_degrees()
        })
        .fold(f64::INFINITY, f64::min)
}

fn build_grid(points: &[[f64; 2]], triangles: &[[usize; 3]]) -> Grid {
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let side = ((triangles.len() as f64).sqrt().ceil() as usize).clamp(1, 256);
    let n = [side, side];
    let cell = [
        ((hi[0] - lo[0]) / side as f64).max(1e-12),
        ((hi[1] - lo[1]) / side as f64).max(1e-12),
    ];
    let mut cells = vec![Vec::new(); side * side];
    for (t, tri) in triangles.iter().enumerate() {
        let v = tri.map(|k| points[k]);
        let range = |k: usize| {
            let a = v.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
            let b = v.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
            let i0 = (((a - lo[k]) / cell[k]).floor().max(0.0) as usize).min(n[k] - 1);
            let i1 = (((b - lo[k]) / cell[k]).floor().max(0.0) as usize).min(n[k] - 1);
            (i0, i1)
        };
        let (x0, x1) = range(0);
        let (y0, y1) = range(1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                cells[y * side + x].push(t as u32);
            }
        }
    }
    Grid { lo, cell, n, cells }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::model::MeshNode;

    fn node(m: [f64; 2], t: [f64; 2]) -> MeshNode {
        MeshNode {
            measured_rad: m.map(f64::to_radians),
            true_rad: t.map(f64::to_radians),
            samples: 1,
            spread_rad: [0.0; 2],
        }
    }

    fn map(nodes: Vec<MeshNode>) -> CorrectionMap {
        CorrectionMap {
            name: "m".into(),
            nodes,
            source: None,
        }
    }

    #[test]
    fn a_linear_correction_is_reproduced_exactly_inside_and_held_outside() {
        // c(az, el) = (0.1·az + 1°, −0.05·el): linear, so interpolation is exact.
        let truth = |m: [f64; 2]| [m[0] + 0.1 * m[0] + 1.0, m[1] - 0.05 * m[1]];
        let mut nodes = Vec::new();
        for i in -4..=4 {
            for j in -2..=2 {
                let m = [10.0 * i as f64, 10.0 * j as f64];
                nodes.push(node(m, truth(m)));
            }
        }
        let m = MeshMap::build(&map(nodes)).unwrap();
        let c = m.correct(12.3f64.to_radians(), (-7.7f64).to_radians());
        let t = truth([12.3, -7.7]);
        assert!((c.azimuth_rad.to_degrees() - t[0]).abs() < 1e-9);
        assert!((c.elevation_rad.to_degrees() - t[1]).abs() < 1e-9);
        assert!(!c.extrapolated);
        // Outside (az 55° > 40°): the correction at the nearest edge point (40°, 5°).
        let c = m.correct(55f64.to_radians(), 5f64.to_radians());
        assert!(c.extrapolated);
        let edge = truth([40.0, 5.0]);
        assert!((c.azimuth_rad.to_degrees() - (55.0 + edge[0] - 40.0)).abs() < 1e-9);
        assert!((c.elevation_rad.to_degrees() - (5.0 + edge[1] - 5.0)).abs() < 1e-9);
    }

    #[test]
    fn bad_meshes_are_refused_with_the_reason() {
        assert_eq!(
            MeshMap::build(&map(vec![node([0.0, 0.0], [0.0, 0.0])])),
            Err(MapError::TooFewNodes { have: 1 })
        );
        let line = (0..5)
            .map(|i| node([i as f64, 2.0 * i as f64], [i as f64, 0.0]))
            .collect();
        assert_eq!(MeshMap::build(&map(line)), Err(MapError::CollinearNodes));
        let dup = vec![
            node([0.0, 0.0], [0.0, 0.0]),
            node([10.0, 0.0], [10.0, 0.0]),
            node([0.0, 10.0], [0.0, 10.0]),
            node([10.0, 0.0], [11.0, 0.0]),
        ];
        assert_eq!(
            MeshMap::build(&map(dup)),
            Err(MapError::DuplicateNode {
                first: 1,
                second: 3
            })
        );
        // Node 4's true direction jumps past its neighbour: the map folds.
        let fold = vec![
            node([0.0, 0.0], [0.0, 0.0]),
            node([10.0, 0.0], [10.0, 0.0]),
            node([0.0, 10.0], [0.0, 10.0]),
            node([10.0, 10.0], [10.0, 10.0]),
            node([5.0, 5.0], [15.0, 5.0]),
        ];
        assert!(matches!(
            MeshMap::build(&map(fold)),
            Err(MapError::Folds { .. })
        ));
    }
}
