//! Checks of a [`SiteInput`] before solving.

use std::collections::BTreeSet;

use super::error::AdjustError;
use super::input::{PointKnowledge, SiteInput};

fn finite(what: impl FnOnce() -> String, values: &[f64]) -> Result<(), AdjustError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(AdjustError::NonFinite { what: what() })
    }
}

fn sigma(what: impl FnOnce() -> String, sigma: f64) -> Result<(), AdjustError> {
    if !sigma.is_finite() {
        return Err(AdjustError::NonFinite {
            what: format!("{} σ", what()),
        });
    }
    if sigma <= 0.0 {
        return Err(AdjustError::NonPositiveSigma {
            what: what(),
            sigma,
        });
    }
    Ok(())
}

fn index(
    term: impl Fn() -> String,
    what: &'static str,
    i: usize,
    len: usize,
) -> Result<(), AdjustError> {
    if i < len {
        Ok(())
    } else {
        Err(AdjustError::IndexOutOfRange {
            term: term(),
            what,
            index: i,
            len,
        })
    }
}

/// The number of independent differences among the sensor pairs of one point's TDOA terms:
/// sensors involved − connected groups (the rank of the pairs' incidence matrix).
fn independent_differences(pairs: &[(usize, usize)]) -> usize {
    let nodes: BTreeSet<usize> = pairs.iter().flat_map(|&(a, b)| [a, b]).collect();
    let nodes: Vec<usize> = nodes.into_iter().collect();
    let mut parent: Vec<usize> = (0..nodes.len()).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut joins = 0;
    for &(a, b) in pairs {
        let (Ok(ia), Ok(ib)) = (nodes.binary_search(&a), nodes.binary_search(&b)) else {
            continue;
        };
        let (ra, rb) = (find(&mut parent, ia), find(&mut parent, ib));
        if ra != rb {
            parent[ra] = rb;
            joins += 1;
        }
    }
    joins
}

/// Every check of the input (see [`AdjustError`]).
pub(crate) fn validate(input: &SiteInput) -> Result<(), AdjustError> {
    let (ns, np) = (input.sensors.len(), input.points.len());
    for s in &input.sensors {
        let mut v = s.pose.to_array().to_vec();
        v.push(s.cable_offset_m);
        finite(|| format!("sensor {} pose or cable offset", s.id), &v)?;
        if let Some(x) = s.position_prior_sigma_m {
            sigma(|| format!("sensor {} position prior", s.id), x)?;
        }
        if let Some(x) = s.orientation_prior_sigma_rad {
            sigma(|| format!("sensor {} orientation prior", s.id), x)?;
        }
    }
    for p in &input.points {
        finite(
            || format!("point {} position", p.id),
            p.position_m.as_slice(),
        )?;
        if let PointKnowledge::Prior { sigma_m } = p.knowledge {
            sigma(|| format!("point {} prior", p.id), sigma_m)?;
        }
    }
    let mut aoa_sensors: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); np];
    for (i, t) in input.aoa.iter().enumerate() {
        let name = || format!("aoa[{i}]");
        index(name, "sensor", t.sensor, ns)?;
        index(name, "point", t.point, np)?;
        finite(name, &[t.measured.azimuth_rad, t.measured.elevation_rad])?;
        sigma(name, t.sigma_rad)?;
        aoa_sensors[t.point].insert(t.sensor);
    }
    let mut pairs: Vec<Vec<(usize, usize)>> = vec![Vec::new(); np];
    for (i, t) in input.tdoa.iter().enumerate() {
        let name = || format!("tdoa[{i}]");
        index(name, "sensor", t.sensor, ns)?;
        index(name, "reference", t.reference, ns)?;
        index(name, "point", t.point, np)?;
        if t.sensor == t.reference {
            return Err(AdjustError::SelfReference {
                term: name(),
                sensor: input.sensors[t.sensor].id.clone(),
            });
        }
        finite(name, &[t.tdoa_m])?;
        sigma(name, t.sigma_m)?;
        pairs[t.point].push((t.sensor, t.reference));
    }
    for (i, p) in input.points.iter().enumerate() {
        if p.knowledge != PointKnowledge::Unknown {
            continue;
        }
        let a = aoa_sensors[i].len();
        let t = independent_differences(&pairs[i]);
        if 2 * a + t < 3 {
            return Err(AdjustError::UnderdeterminedPoint {
                point: p.id.clone(),
                aoa_sensors: a,
                tdoa_differences: t,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_count_connected_pairs() {
        assert_eq!(independent_differences(&[(1, 0), (2, 0), (3, 0)]), 3);
        // A repeated and a dependent pair add nothing.
        assert_eq!(
            independent_differences(&[(1, 0), (1, 0), (2, 1), (2, 0)]),
            2
        );
        // Two separate pairs: two differences.
        assert_eq!(independent_differences(&[(1, 0), (3, 2)]), 2);
        assert_eq!(independent_differences(&[]), 0);
    }
}
