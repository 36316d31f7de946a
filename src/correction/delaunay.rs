//! Delaunay triangulation of points in the plane (Bowyer–Watson).
//!
//! Points are inserted one by one into a triangulation that starts as one huge triangle
//! containing them all. Each new point removes the triangles whose circumcircle contains it
//! (the *cavity*, which is star-shaped around the point) and joins the point to the cavity's
//! boundary edges. Triangles with a vertex of the starting triangle are dropped at the end, so
//! the result covers the convex hull of the points. Cocircular points (a regular mesh is full
//! of them) are handled by counting a point *on* a circumcircle as outside; if rounding then
//! makes a cavity that is not star-shaped (a new triangle of zero or negative area), the
//! insertion is redone with points on the circle counted as inside. The result is checked: every
//! triangle counter-clockwise with positive area, and their areas summing to what their boundary
//! encloses (no overlaps). With a finite starting triangle a few slivers along a nearly straight
//! stretch of the hull can be missing; callers that care use [`boundary_edges`], not the hull.
//! `O(n²)` for `n` points — a wall mesh has tens to a few hundred nodes.

/// Triangles as counter-clockwise index triples into `points`.
pub fn triangulate(points: &[[f64; 2]]) -> Result<Vec<[usize; 3]>, String> {
    let n = points.len();
    if n < 3 {
        return Err(format!("{n} points"));
    }
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-9);
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let big = 1e3 * span;
    let mut all: Vec<[f64; 2]> = points.to_vec();
    all.push([centre[0] - big, centre[1] - big]);
    all.push([centre[0] + big, centre[1] - big]);
    all.push([centre[0], centre[1] + big]);
    let mut triangles: Vec<[usize; 3]> = vec![[n, n + 1, n + 2]];
    let eps = 1e-12 * span.powi(4).max(f64::MIN_POSITIVE);
    for i in 0..n {
        let strict = insert(&all, &mut triangles, i, eps);
        if !strict {
            // Redo with points on a circumcircle counted as inside.
            let ok = insert(&all, &mut triangles, i, -eps);
            if !ok {
                return Err(format!("point #{} could not be inserted", i + 1));
            }
        }
    }
    triangles.retain(|t| t.iter().all(|&v| v < n));
    check(points, &triangles)?;
    Ok(triangles)
}

/// Inserts point `i`; `false` (and nothing changed) if the cavity was not star-shaped.
fn insert(all: &[[f64; 2]], triangles: &mut Vec<[usize; 3]>, i: usize, eps: f64) -> bool {
    let p = all[i];
    let mut cavity: Vec<usize> = (0..triangles.len())
        .filter(|&t| in_circle(all, &triangles[t], p) > eps)
        .collect();
    if let Some(t) = (0..triangles.len()).find(|&t| contains(all, &triangles[t], p))
        && !cavity.contains(&t)
    {
        cavity.push(t);
    }
    // Boundary edges: those of cavity triangles not shared by two of them.
    let mut edges: Vec<(usize, usize)> = Vec::new();
    for &t in &cavity {
        let [a, b, c] = triangles[t];
        for (u, v) in [(a, b), (b, c), (c, a)] {
            if let Some(k) = edges.iter().position(|&(x, y)| x == v && y == u) {
                edges.swap_remove(k);
            } else {
                edges.push((u, v));
            }
        }
    }
    let new: Vec<[usize; 3]> = edges.iter().map(|&(u, v)| [u, v, i]).collect();
    if new.iter().any(|t| area2(all, t) <= 0.0) {
        return false;
    }
    cavity.sort_unstable();
    for &t in cavity.iter().rev() {
        triangles.swap_remove(t);
    }
    triangles.extend(new);
    true
}

/// Twice the signed area (positive = counter-clockwise).
fn area2(pts: &[[f64; 2]], t: &[usize; 3]) -> f64 {
    let [a, b, c] = t.map(|k| pts[k]);
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn contains(pts: &[[f64; 2]], t: &[usize; 3], p: [f64; 2]) -> bool {
    let [a, b, c] = t.map(|k| pts[k]);
    let s =
        |u: [f64; 2], v: [f64; 2]| (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]);
    s(a, b) >= 0.0 && s(b, c) >= 0.0 && s(c, a) >= 0.0
}

/// Positive when `p` lies inside the circumcircle of the counter-clockwise triangle `t`.
fn in_circle(pts: &[[f64; 2]], t: &[usize; 3], p: [f64; 2]) -> f64 {
    let [a, b, c] = t.map(|k| [pts[k][0] - p[0], pts[k][1] - p[1]]);
    let la = a[0] * a[0] + a[1] * a[1];
    let lb = b[0] * b[0] + b[1] * b[1];
    let lc = c[0] * c[0] + c[1] * c[1];
    a[0] * (b[1] * lc - lb * c[1]) - a[1] * (b[0] * lc - lb * c[0])
        + la * (b[0] * c[1] - b[1] * c[0])
}

/// The convex hull (counter-clockwise, Andrew's monotone chain), for the tests' triangle counts.
#[cfg(test)]
fn convex_hull(points: &[[f64; 2]]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len()).collect();
    idx.sort_by(|&a, &b| {
        points[a][0]
            .total_cmp(&points[b][0])
            .then(points[a][1].total_cmp(&points[b][1]))
    });
    let cross = |o: usize, a: usize, b: usize| {
        let (o, a, b) = (points[o], points[a], points[b]);
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<usize> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let order: Box<dyn Iterator<Item = &usize>> = if pass == 0 {
            Box::new(idx.iter())
        } else {
            Box::new(idx.iter().rev())
        };
        for &i in order {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], i) <= 0.0
            {
                hull.pop();
            }
            hull.push(i);
        }
        hull.pop();
    }
    hull
}

/// The edges used by exactly one triangle, each as it runs counter-clockwise in its triangle.
pub fn boundary_edges(triangles: &[[usize; 3]]) -> Vec<(usize, usize)> {
    let mut count: std::collections::HashMap<(usize, usize), (usize, (usize, usize))> =
        std::collections::HashMap::new();
    for t in triangles {
        for (u, v) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            count.entry((u.min(v), u.max(v))).or_insert((0, (u, v))).0 += 1;
        }
    }
    let mut edges: Vec<(usize, usize)> = count
        .into_values()
        .filter(|(n, _)| *n == 1)
        .map(|(_, e)| e)
        .collect();
    edges.sort_unstable();
    edges
}

/// Every triangle counter-clockwise with area, and no two overlapping: the triangles' areas
/// sum to the area their boundary encloses.
fn check(points: &[[f64; 2]], triangles: &[[usize; 3]]) -> Result<(), String> {
    if triangles.is_empty() {
        return Err("no triangle".into());
    }
    if let Some(t) = triangles.iter().find(|t| area2(points, t) <= 0.0) {
        return Err(format!("triangle {t:?} has no area"));
    }
    let total: f64 = triangles.iter().map(|t| area2(points, t)).sum();
    let enclosed: f64 = boundary_edges(triangles)
        .iter()
        .map(|&(i, j)| {
            let (a, b) = (points[i], points[j]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum();
    if (total - enclosed).abs() > 1e-9 * total.abs().max(1e-300) {
        return Err(format!(
            "triangles overlap: their areas sum to {:.6}, their boundary encloses {:.6}",
            total / 2.0,
            enclosed / 2.0
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::stats::Rng;

    fn is_delaunay(points: &[[f64; 2]], triangles: &[[usize; 3]]) -> bool {
        triangles.iter().all(|t| {
            (0..points.len())
                .filter(|k| !t.contains(k))
                .all(|k| in_circle(points, t, points[k]) <= 1e-9)
        })
    }

    #[test]
    fn a_square_grid_with_cocircular_points_is_covered_exactly() {
        let mut points = Vec::new();
        for i in 0..9 {
            for j in 0..5 {
                points.push([-40.0 + 10.0 * i as f64, -20.0 + 10.0 * j as f64]);
            }
        }
        let t = triangulate(&points).unwrap();
        // A triangulation of n points with h on the hull's boundary (24 here: the grid's
        // edge, collinear ones included) has 2n − h − 2 triangles.
        assert_eq!(convex_hull(&points).len(), 4);
        assert_eq!(t.len(), 2 * points.len() - 24 - 2);
        assert!(is_delaunay(&points, &t));
    }

    #[test]
    fn random_points_give_a_delaunay_triangulation() {
        let mut rng = Rng::new(7);
        for _ in 0..20 {
            let points: Vec<[f64; 2]> = (0..40)
                .map(|_| [rng.range(-60.0, 60.0), rng.range(-30.0, 30.0)])
                .collect();
            let t = triangulate(&points).unwrap();
            let h = convex_hull(&points).len();
            assert_eq!(t.len(), 2 * points.len() - h - 2);
            assert!(is_delaunay(&points, &t));
        }
    }

    #[test]
    fn collinear_points_have_no_triangulation() {
        let points = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]];
        assert!(triangulate(&points).is_err());
    }
}
