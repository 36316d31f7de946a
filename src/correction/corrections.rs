use std::collections::HashMap;
use std::sync::Arc;

use super::{MapError, MeshMap};
use crate::model::Project;

/// The built correction maps of a project and which sensor uses which: what aggregation,
/// positioning and the app apply to raw samples.
#[derive(Debug, Clone, Default)]
pub struct Corrections {
    /// Per sensor (project order): its map, when it names one and corrections are on.
    per_sensor: Vec<Option<Arc<MeshMap>>>,
}

/// A map of the project that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("correction map '{map}': {error}")]
pub struct BadMap {
    /// The map's name.
    pub map: String,
    /// Why.
    pub error: MapError,
}

/// Samples of one series after correction.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CorrectedColumns {
    /// Corrected azimuths (rad).
    pub azimuth_rad: Vec<f64>,
    /// Corrected elevations (rad).
    pub elevation_rad: Vec<f64>,
    /// Samples outside the map's mesh (their correction is held at the hull's edge).
    pub extrapolated: usize,
}

impl Corrections {
    /// Builds every map a sensor uses (only when `settings.apply_corrections`). A map that
    /// cannot be built is an error: nothing is corrected with half a map.
    pub fn for_project(project: &Project) -> Result<Self, BadMap> {
        if !project.settings.apply_corrections
            || project.sensors.iter().all(|s| s.correction.is_none())
        {
            return Ok(Self::default());
        }
        let mut built: HashMap<&str, Arc<MeshMap>> = HashMap::new();
        let mut per_sensor = Vec::with_capacity(project.sensors.len());
        for s in &project.sensors {
            let Some(name) = s.correction.as_deref() else {
                per_sensor.push(None);
                continue;
            };
            if !built.contains_key(name) {
                let map = project.correction_map(name).ok_or_else(|| BadMap {
                    map: name.to_owned(),
                    error: MapError::Missing,
                })?;
                let mesh = MeshMap::build(map).map_err(|error| BadMap {
                    map: name.to_owned(),
                    error,
                })?;
                built.insert(name, Arc::new(mesh));
            }
            per_sensor.push(built.get(name).cloned());
        }
        Ok(Self { per_sensor })
    }

    /// Checks that every map of the project (used or not) can be built.
    pub fn check_maps(project: &Project) -> Result<(), BadMap> {
        for m in &project.correction_maps {
            MeshMap::build(m).map_err(|error| BadMap {
                map: m.name.clone(),
                error,
            })?;
        }
        Ok(())
    }

    /// The map sensor `sensor_index` uses, if any.
    pub fn map(&self, sensor_index: usize) -> Option<&Arc<MeshMap>> {
        self.per_sensor.get(sensor_index).and_then(Option::as_ref)
    }

    /// Whether any sensor is corrected.
    pub fn is_empty(&self) -> bool {
        self.per_sensor.iter().all(Option::is_none)
    }

    /// The corrected samples of sensor `sensor_index`, or `None` when it is not corrected.
    pub fn correct(
        &self,
        sensor_index: usize,
        azimuth_rad: &[f64],
        elevation_rad: &[f64],
    ) -> Option<CorrectedColumns> {
        let map = self.map(sensor_index)?;
        let mut out = CorrectedColumns {
            azimuth_rad: Vec::with_capacity(azimuth_rad.len()),
            elevation_rad: Vec::with_capacity(elevation_rad.len()),
            extrapolated: 0,
        };
        for (&a, &e) in azimuth_rad.iter().zip(elevation_rad) {
            let c = map.correct(a, e);
            out.azimuth_rad.push(c.azimuth_rad);
            out.elevation_rad.push(c.elevation_rad);
            out.extrapolated += usize::from(c.extrapolated);
        }
        Some(out)
    }
}
