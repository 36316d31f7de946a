//! Position epochs: which samples of different sensors form one fix.
//!
//! With times, samples of a point are merged in time order and an epoch collects at most one
//! sample per sensor within `tolerance_s` of the epoch's first sample. Without times (as in
//! simulations), the k-th samples of each sensor at the point form the k-th epoch, for as long
//! as at least `min_bearings` sensors have a k-th sample (series of unequal length do not make
//! one-sensor "epochs" that no real system would have produced; timed epochs are all kept, and
//! one a fix cannot use is a real failure).

use crate::geometry::Aoa;
use crate::model::SampleSeries;

/// The samples of one fix.
#[derive(Debug, Clone, PartialEq)]
pub struct Epoch {
    /// Point id.
    pub point: String,
    /// Time of the epoch's first sample, if the samples have times.
    pub time_s: Option<f64>,
    /// `(sensor id, measured AOA)`, one per sensor.
    pub bearings: Vec<(String, Aoa)>,
}

/// Groups the series of one point (any sensors) into epochs.
pub fn form_epochs(
    point: &str,
    series: &[&SampleSeries],
    tolerance_s: f64,
    min_bearings: usize,
) -> Vec<Epoch> {
    let timed = series.iter().all(|s| s.time_s().len() == s.len());
    let mut epochs = Vec::new();
    if timed {
        let mut samples: Vec<(f64, &str, Aoa)> = series
            .iter()
            .flat_map(|s| {
                s.time_s()
                    .iter()
                    .zip(s.azimuth_rad().iter().zip(s.elevation_rad()))
                    .map(move |(t, (a, e))| (*t, s.sensor.as_str(), Aoa::new(*a, *e)))
            })
            .filter(|(t, _, _)| t.is_finite())
            .collect();
        samples.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut current: Option<Epoch> = None;
        for (t, sensor, aoa) in samples {
            let start_new = match &current {
                None => true,
                Some(e) => {
                    e.time_s.is_some_and(|t0| t - t0 > tolerance_s)
                        || e.bearings.iter().any(|(s, _)| s == sensor)
                }
            };
            if start_new {
                epochs.extend(current.take());
                current = Some(Epoch {
                    point: point.to_owned(),
                    time_s: Some(t),
                    bearings: Vec::new(),
                });
            }
            if let Some(e) = current.as_mut() {
                e.bearings.push((sensor.to_owned(), aoa));
            }
        }
        epochs.extend(current);
    } else {
        // The k-th epoch exists while `min_bearings` series have a k-th sample.
        let mut lengths: Vec<usize> = series.iter().map(|s| s.len()).collect();
        lengths.sort_unstable_by(|a, b| b.cmp(a));
        let n = lengths.get(min_bearings.max(1) - 1).copied().unwrap_or(0);
        for k in 0..n {
            let mut e = Epoch {
                point: point.to_owned(),
                time_s: None,
                bearings: Vec::new(),
            };
            for s in series {
                if let (Some(a), Some(el)) = (s.azimuth_rad().get(k), s.elevation_rad().get(k))
                    && !e.bearings.iter().any(|(id, _)| id == &s.sensor)
                {
                    e.bearings.push((s.sensor.clone(), Aoa::new(*a, *el)));
                }
            }
            epochs.push(e);
        }
    }
    epochs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(sensor: &str, times: &[f64]) -> SampleSeries {
        let mut s = SampleSeries::new(sensor, "P1");
        for (k, t) in times.iter().enumerate() {
            s.push(0.01 * k as f64, 0.0, Some(*t));
        }
        s
    }

    #[test]
    fn timed_samples_group_within_the_tolerance_one_per_sensor() {
        let a = series("A", &[0.0, 1.0, 2.0]);
        let b = series("B", &[0.05, 1.02, 5.0]);
        let e = form_epochs("P1", &[&a, &b], 0.1, 2);
        let sizes: Vec<usize> = e.iter().map(|e| e.bearings.len()).collect();
        assert_eq!(sizes, vec![2, 2, 1, 1]);
        assert_eq!(e[0].time_s, Some(0.0));
        assert_eq!(e[3].bearings[0].0, "B");
    }

    #[test]
    fn untimed_samples_pair_by_index() {
        let mut a = SampleSeries::new("A", "P1");
        let mut b = SampleSeries::new("B", "P1");
        for k in 0..3 {
            a.push(0.1 * k as f64, 0.0, None);
        }
        b.push(0.5, 0.1, None);
        assert_eq!(form_epochs("P1", &[&a, &b], 0.1, 1).len(), 3);
        let e = form_epochs("P1", &[&a, &b], 0.1, 2);
        assert_eq!(e.len(), 1, "only epoch 0 has two sensors");
        assert_eq!(e[0].bearings.len(), 2);
        assert_eq!(e[0].bearings[1].1, Aoa::new(0.5, 0.1));
    }
}
