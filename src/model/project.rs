use std::collections::HashSet;

use super::SolverSettings;

use super::{CorrectionMap, ModelError, SampleSeries, Sensor, SurveyPoint, TdoaSeries};

/// A calibration site: everything Boresight needs to solve and report it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Project {
    /// A short name shown in titles and reports.
    pub name: String,
    /// The base stations, in file order.
    pub sensors: Vec<Sensor>,
    /// The surveyed points, in file order.
    pub points: Vec<SurveyPoint>,
    /// Raw samples grouped by (sensor, point), in file order.
    pub samples: Vec<SampleSeries>,
    /// Raw TDOA samples grouped by (sensor, reference, point), in file order.
    pub tdoa: Vec<TdoaSeries>,
    /// How to aggregate and solve.
    pub settings: SolverSettings,
    /// Named angle-correction maps (one per antenna model); sensors name the one they use.
    pub correction_maps: Vec<CorrectionMap>,
}

impl Project {
    /// The index of a sensor by id.
    pub fn sensor_index(&self, id: &str) -> Option<usize> {
        self.sensors.iter().position(|s| s.id == id)
    }

    /// The index of a point by id.
    pub fn point_index(&self, id: &str) -> Option<usize> {
        self.points.iter().position(|p| p.id == id)
    }

    /// Total number of raw samples.
    pub fn sample_count(&self) -> usize {
        self.samples.iter().map(SampleSeries::len).sum()
    }

    /// Total number of raw TDOA samples.
    pub fn tdoa_count(&self) -> usize {
        self.tdoa.iter().map(TdoaSeries::len).sum()
    }

    /// The correction map named `name`.
    pub fn correction_map(&self, name: &str) -> Option<&CorrectionMap> {
        self.correction_maps.iter().find(|m| m.name == name)
    }

    /// Checks ids, references, finiteness and ranges; the first problem is returned.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.settings.validate().map_err(ModelError::BadSetting)?;
        let mut map_names = HashSet::new();
        for m in &self.correction_maps {
            if m.name.trim().is_empty() {
                return Err(ModelError::EmptyId("correction map"));
            }
            if !map_names.insert(m.name.as_str()) {
                return Err(ModelError::DuplicateMap(m.name.clone()));
            }
            for (i, n) in m.nodes.iter().enumerate() {
                let values = n
                    .measured_rad
                    .iter()
                    .chain(&n.true_rad)
                    .chain(&n.spread_rad);
                if values.clone().any(|v| !v.is_finite()) {
                    return Err(ModelError::NonFinite {
                        what: format!("correction map '{}' node #{}", m.name, i + 1),
                    });
                }
                for a in [n.measured_rad, n.true_rad] {
                    if a[0].abs() > std::f64::consts::PI + 1e-12
                        || a[1].abs() > std::f64::consts::FRAC_PI_2 + 1e-12
                    {
                        return Err(ModelError::OutOfRange {
                            what: format!(
                                "correction map '{}' node #{} angle (deg)",
                                m.name,
                                i + 1
                            ),
                            value: a[0].to_degrees().abs().max(a[1].to_degrees().abs()),
                            range: "azimuth [-180, 180] / elevation [-90, 90]",
                        });
                    }
                }
            }
        }
        for s in &self.sensors {
            if let Some(name) = &s.correction
                && !map_names.contains(name.as_str())
            {
                return Err(ModelError::UnknownMap {
                    sensor: s.id.clone(),
                    map: name.clone(),
                });
            }
        }
        let mut sensor_ids = HashSet::new();
        for s in &self.sensors {
            if s.id.trim().is_empty() {
                return Err(ModelError::EmptyId("sensor"));
            }
            if !sensor_ids.insert(s.id.as_str()) {
                return Err(ModelError::DuplicateSensor(s.id.clone()));
            }
            s.check()?;
        }
        let mut point_ids = HashSet::new();
        for p in &self.points {
            if p.id.trim().is_empty() {
                return Err(ModelError::EmptyId("point"));
            }
            if !point_ids.insert(p.id.as_str()) {
                return Err(ModelError::DuplicatePoint(p.id.clone()));
            }
            p.check()?;
        }
        let plain = plainly_valid_all(&self.samples);
        for (series, plain) in self.samples.iter().zip(plain) {
            if !sensor_ids.contains(series.sensor.as_str()) {
                return Err(ModelError::UnknownSensor(series.sensor.clone()));
            }
            if !point_ids.contains(series.point.as_str()) {
                return Err(ModelError::UnknownPoint(series.point.clone()));
            }
            let bad = |detail: String| ModelError::BadSeries {
                sensor: series.sensor.clone(),
                point: series.point.clone(),
                detail,
            };
            if series.elevation_rad().len() != series.azimuth_rad().len() {
                return Err(bad("azimuth and elevation lists differ in length".into()));
            }
            if !series.time_s().is_empty() && series.time_s().len() != series.azimuth_rad().len() {
                return Err(bad(
                    "time list must be empty or as long as the samples".into()
                ));
            }
            if plain {
                continue;
            }
            let all = series
                .azimuth_rad()
                .iter()
                .chain(series.elevation_rad())
                .chain(series.time_s());
            if let Some(i) = all.clone().position(|v| !v.is_finite()) {
                return Err(bad(format!("value #{} is not finite", i + 1)));
            }
            for (i, (az, el)) in series
                .azimuth_rad()
                .iter()
                .zip(series.elevation_rad())
                .enumerate()
            {
                if az.abs() > AZIMUTH_LIMIT_RAD || el.abs() > ELEVATION_LIMIT_RAD {
                    return Err(bad(format!(
                        "sample #{} ({:.3}°, {:.3}°) is outside azimuth [-180, 180] / elevation [-90, 90]",
                        i + 1,
                        az.to_degrees(),
                        el.to_degrees()
                    )));
                }
            }
        }
        for series in &self.tdoa {
            for id in [&series.sensor, &series.reference] {
                if !sensor_ids.contains(id.as_str()) {
                    return Err(ModelError::UnknownSensor(id.clone()));
                }
            }
            if !point_ids.contains(series.point.as_str()) {
                return Err(ModelError::UnknownPoint(series.point.clone()));
            }
            let bad = |detail: String| ModelError::BadTdoa {
                sensor: series.sensor.clone(),
                reference: series.reference.clone(),
                point: series.point.clone(),
                detail,
            };
            if series.sensor == series.reference {
                return Err(bad("a sensor cannot be its own reference".into()));
            }
            if !series.time_s().is_empty() && series.time_s().len() != series.len() {
                return Err(bad(
                    "time list must be empty or as long as the samples".into()
                ));
            }
            if let Some(i) = series
                .tdoa_m()
                .iter()
                .chain(series.time_s())
                .position(|v| !v.is_finite())
            {
                return Err(bad(format!("value #{} is not finite", i + 1)));
            }
        }
        Ok(())
    }
}

/// The largest |azimuth| a sample may have: π, with room for rounding.
const AZIMUTH_LIMIT_RAD: f64 = std::f64::consts::PI + 1e-12;
/// The largest |elevation| a sample may have: π/2, with room for rounding.
const ELEVATION_LIMIT_RAD: f64 = std::f64::consts::FRAC_PI_2 + 1e-12;

/// [`plainly_valid`] of each series (false too when its angle columns differ in length); for
/// a large project on two threads, each with half the samples, as this is most of the time a
/// save takes to check it. A false only sends the series to the detailed checks.
fn plainly_valid_all(samples: &[SampleSeries]) -> Vec<bool> {
    /// Below this many samples one thread is quicker.
    const IN_PARALLEL_FROM: usize = 1 << 20;
    let count: usize = samples.iter().map(SampleSeries::len).sum();
    let check = |all: &[SampleSeries]| -> Vec<bool> {
        all.iter()
            .map(|s| s.elevation_rad().len() == s.azimuth_rad().len() && plainly_valid(s))
            .collect()
    };
    if count < IN_PARALLEL_FROM || samples.len() < 2 {
        return check(samples);
    }
    // Where half the samples are.
    let mut seen = 0;
    let half = samples
        .iter()
        .position(|s| {
            seen += s.len();
            seen >= count / 2
        })
        .map_or(samples.len() / 2, |k| k + 1);
    let (first, second) = samples.split_at(half);
    std::thread::scope(|scope| {
        let helper = std::thread::Builder::new().spawn_scoped(scope, || check(second));
        let mut plain = check(first);
        match helper.map(|h| h.join()) {
            Ok(Ok(rest)) => plain.extend(rest),
            // No helper (the system refused a thread), or one that could not finish.
            _ => plain.extend(check(second)),
        }
        plain
    })
}

/// True when every sample of `series` is finite and within the angle ranges that
/// [`Project::validate`] checks (lengths are checked before): one pass without early exits,
/// which the compiler vectorises (a comparison with NaN is false, and ±∞ is out of range).
/// When false, the detailed checks find the first bad value.
fn plainly_valid(series: &SampleSeries) -> bool {
    let angles = series
        .azimuth_rad()
        .iter()
        .zip(series.elevation_rad())
        .fold(true, |ok, (az, el)| {
            ok & (az.abs() <= AZIMUTH_LIMIT_RAD) & (el.abs() <= ELEVATION_LIMIT_RAD)
        });
    let times = series
        .time_s()
        .iter()
        .fold(true, |ok, t| ok & t.is_finite());
    angles && times
}
