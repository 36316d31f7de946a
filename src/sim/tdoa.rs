//! Simulated TDOA (CONVENTIONS "tdoa.csv"): for a tag at `q` seen by sensors `s₀, s₁, …`, each
//! non-reference sensor `s` against the reference `r = s₀` gives samples
//!
//! ```text
//! tdoa_m = (|p_s − q| + c_s + e_s) − (|p_r − q| + c_r + e_r) + n,   n ~ N(0, σ²)
//! ```
//!
//! with `c` the true cable offsets and `e` a non-line-of-sight excess path: at each sample
//! instant every sensor's arrival is, with probability `nlos_share`, late by a uniform draw in
//! `nlos_excess_m` (so one blocked sensor biases all the differences it is in, as in a real
//! hall). The noise is independent per difference (σ is the TDOA noise the site reports).

use nalgebra::Vector3;

use crate::model::{FixedParams, Project, TdoaColumns, TdoaSeries};

use super::Rng;

/// How simulated TDOA is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TdoaNoise {
    /// Standard deviation of each difference (m of range).
    pub sigma_m: f64,
    /// Samples per (sensor, reference, point).
    pub samples: usize,
    /// Probability that one sensor's arrival at one instant is non-line-of-sight.
    pub nlos_share: f64,
    /// The range of the NLOS excess path (m), drawn uniformly.
    pub nlos_excess_m: (f64, f64),
}

impl Default for TdoaNoise {
    fn default() -> Self {
        Self {
            sigma_m: 0.05,
            samples: 10,
            nlos_share: 0.0,
            nlos_excess_m: (0.5, 3.0),
        }
    }
}

/// The TDOA series of a tag at `point_in_world` (id `point`) heard by `seen_by` (indices into
/// `sensor_ids`, `positions_m`, `cable_offsets_m`, the truth): the first is the reference.
/// Sample `k` of every series is taken at one instant (`time_s[k]` when `times_s` is given).
#[allow(clippy::too_many_arguments)]
pub fn simulate_tdoa(
    rng: &mut Rng,
    sensor_ids: &[String],
    positions_m: &[Vector3<f64>],
    cable_offsets_m: &[f64],
    point: &str,
    point_in_world: &Vector3<f64>,
    seen_by: &[usize],
    noise: &TdoaNoise,
    times_s: Option<&[f64]>,
) -> Vec<TdoaSeries> {
    let Some((&r, others)) = seen_by.split_first() else {
        return Vec::new();
    };
    let mut columns: Vec<TdoaColumns> = others.iter().map(|_| TdoaColumns::default()).collect();
    let excess = |rng: &mut Rng| {
        if noise.nlos_share > 0.0 && rng.uniform() < noise.nlos_share {
            rng.range(noise.nlos_excess_m.0, noise.nlos_excess_m.1)
        } else {
            0.0
        }
    };
    let arrival = |k: usize| (positions_m[k] - point_in_world).norm() + cable_offsets_m[k];
    for i in 0..noise.samples {
        let e_r = excess(rng);
        for (c, &s) in columns.iter_mut().zip(others) {
            let e_s = excess(rng);
            c.tdoa_m
                .push(arrival(s) + e_s - arrival(r) - e_r + noise.sigma_m * rng.normal());
            if let Some(t) = times_s.and_then(|t| t.get(i)) {
                c.time_s.push(*t);
            }
        }
    }
    others
        .iter()
        .zip(columns)
        .map(|(&s, c)| {
            TdoaSeries::with_columns(sensor_ids[s].clone(), sensor_ids[r].clone(), point, c)
        })
        .collect()
}

/// Adds simulated TDOA to any simulated `project` whose true sensor positions are
/// `positions_m` (project order) and whose surveyed points are at their true positions: at each
/// point, the sensors with AOA samples of it hear it, the first of them (project order) is the
/// reference. Cable offsets are drawn uniformly in ±`cable_spread_m` (the first sensor's is 0
/// and held: `fixed: cable_offset`); the sensors' given offsets are set to 0 (unknown, to be
/// calibrated). Returns the true cable offsets.
pub fn add_tdoa(
    project: &mut Project,
    positions_m: &[Vector3<f64>],
    cable_spread_m: f64,
    noise: &TdoaNoise,
    seed: u64,
) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let n = project.sensors.len().min(positions_m.len());
    let cable: Vec<f64> = (0..n)
        .map(|k| {
            if k == 0 {
                0.0
            } else {
                rng.range(-cable_spread_m, cable_spread_m)
            }
        })
        .collect();
    let ids: Vec<String> = project.sensors.iter().map(|s| s.id.clone()).collect();
    let index: std::collections::HashMap<&str, usize> = ids
        .iter()
        .enumerate()
        .map(|(k, id)| (id.as_str(), k))
        .collect();
    let mut heard: std::collections::HashMap<&str, Vec<usize>> = Default::default();
    for s in &project.samples {
        if let Some(&k) = index.get(s.sensor.as_str())
            && k < n
        {
            heard.entry(s.point.as_str()).or_default().push(k);
        }
    }
    let mut series = Vec::new();
    for p in project.points.iter().filter(|p| p.surveyed) {
        let Some(seen) = heard.get_mut(p.id.as_str()) else {
            continue;
        };
        seen.sort_unstable();
        seen.dedup();
        series.extend(simulate_tdoa(
            &mut rng,
            &ids,
            positions_m,
            &cable,
            &p.id,
            &p.point_in_world,
            seen,
            noise,
            None,
        ));
    }
    project.tdoa = series;
    for (k, s) in project.sensors.iter_mut().enumerate().take(n) {
        s.cable_offset_m = Some(0.0);
        if k == 0 {
            s.fixed = s.fixed.union(FixedParams::CABLE_OFFSET);
        }
    }
    cable
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clean_tdoa_is_the_conventions_model_and_noise_has_its_sigma() {
        let ids: Vec<String> = ["A", "B"].iter().map(|s| s.to_string()).collect();
        let p = [Vector3::new(0.0, 0.0, 3.0), Vector3::new(10.0, 0.0, 3.0)];
        let c = [0.0, 2.5];
        let q = Vector3::new(2.0, 1.0, 1.0);
        let exact = (p[1] - q).norm() + 2.5 - (p[0] - q).norm();
        let mut rng = Rng::new(1);
        let clean = TdoaNoise {
            sigma_m: 0.0,
            samples: 3,
            ..TdoaNoise::default()
        };
        let t = simulate_tdoa(&mut rng, &ids, &p, &c, "P", &q, &[0, 1], &clean, None);
        assert_eq!(t.len(), 1);
        assert_eq!((t[0].sensor.as_str(), t[0].reference.as_str()), ("B", "A"));
        assert!(t[0].tdoa_m().iter().all(|v| (v - exact).abs() < 1e-12));
        let noisy = TdoaNoise {
            samples: 20_000,
            ..TdoaNoise::default()
        };
        let t = simulate_tdoa(&mut rng, &ids, &p, &c, "P", &q, &[0, 1], &noisy, None);
        let v = t[0].tdoa_m();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        assert!((mean - exact).abs() < 0.002, "{mean} vs {exact}");
        assert!((sd - 0.05).abs() < 0.002, "{sd}");
        let nlos = TdoaNoise {
            sigma_m: 0.0,
            samples: 10_000,
            nlos_share: 0.1,
            ..TdoaNoise::default()
        };
        let t = simulate_tdoa(&mut rng, &ids, &p, &c, "P", &q, &[0, 1], &nlos, None);
        let late = t[0].tdoa_m().iter().filter(|v| **v > exact + 0.4).count();
        let early = t[0].tdoa_m().iter().filter(|v| **v < exact - 0.4).count();
        // Each side's arrival is late with probability 0.1 (both late: ~1 %, mostly not ±0.4).
        assert!(
            (800..1000).contains(&late) && (800..1000).contains(&early),
            "{late} {early}"
        );
    }
}
