//! Raw samples of one (sensor, point) pair. The numbers live in [`SampleColumns`] behind an
//! `Arc`, so cloning a project (an undo record, a worker's snapshot, an evaluation) copies ids
//! and pointers, never the samples: they are stored once and copied only when one holder
//! changes them (`Arc::make_mut`).

use std::sync::Arc;

/// The sample columns of one series: equal-length azimuth and elevation, and times that are
/// either empty or as long as them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampleColumns {
    /// Azimuth of each sample.
    pub azimuth_rad: Vec<f64>,
    /// Elevation of each sample (same length as `azimuth_rad`).
    pub elevation_rad: Vec<f64>,
    /// Time of each sample (s), or empty when the log had none.
    pub time_s: Vec<f64>,
}

/// The raw AOA samples one sensor recorded of the tag at one point, in recording order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampleSeries {
    /// Sensor id.
    pub sensor: String,
    /// Point id.
    pub point: String,
    columns: Arc<SampleColumns>,
}

impl SampleSeries {
    /// An empty series for a sensor/point pair.
    pub fn new(sensor: impl Into<String>, point: impl Into<String>) -> Self {
        Self {
            sensor: sensor.into(),
            point: point.into(),
            columns: Arc::default(),
        }
    }

    /// A series holding `columns` (not checked here: [`crate::model::Project::validate`]
    /// checks lengths and values).
    pub fn with_columns(
        sensor: impl Into<String>,
        point: impl Into<String>,
        columns: SampleColumns,
    ) -> Self {
        Self {
            sensor: sensor.into(),
            point: point.into(),
            columns: Arc::new(columns),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.azimuth_rad.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.columns.azimuth_rad.is_empty()
    }

    /// Azimuth of each sample.
    pub fn azimuth_rad(&self) -> &[f64] {
        &self.columns.azimuth_rad
    }

    /// Elevation of each sample.
    pub fn elevation_rad(&self) -> &[f64] {
        &self.columns.elevation_rad
    }

    /// Time of each sample (s), or empty when the log had none.
    pub fn time_s(&self) -> &[f64] {
        &self.columns.time_s
    }

    /// The columns.
    pub fn columns(&self) -> &SampleColumns {
        &self.columns
    }

    /// The columns to change; copied first if another project shares them.
    pub fn columns_mut(&mut self) -> &mut SampleColumns {
        Arc::make_mut(&mut self.columns)
    }

    /// True if both series hold the very same stored columns (not a copy).
    pub fn shares_samples_with(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.columns, &other.columns)
    }

    /// Appends `more`'s samples; the times are kept only if both have a time for every
    /// sample.
    pub fn append(&mut self, more: &SampleColumns) {
        let c = self.columns_mut();
        let timed = c.time_s.len() == c.azimuth_rad.len()
            && more.time_s.len() == more.azimuth_rad.len()
            && !(c.azimuth_rad.is_empty() && more.azimuth_rad.is_empty());
        if timed {
            c.time_s.extend_from_slice(&more.time_s);
        } else {
            c.time_s.clear();
        }
        c.azimuth_rad.extend_from_slice(&more.azimuth_rad);
        c.elevation_rad.extend_from_slice(&more.elevation_rad);
    }

    /// Appends one sample; `time_s` is kept only if every sample has one.
    pub fn push(&mut self, azimuth_rad: f64, elevation_rad: f64, time_s: Option<f64>) {
        let c = self.columns_mut();
        match time_s {
            Some(t) if c.time_s.len() == c.azimuth_rad.len() => c.time_s.push(t),
            _ => c.time_s.clear(),
        }
        c.azimuth_rad.push(azimuth_rad);
        c.elevation_rad.push(elevation_rad);
    }
}
