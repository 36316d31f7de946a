//! Raw TDOA samples of one (sensor, reference, point) triple (CONVENTIONS `tdoa.csv`):
//!
//! ```text
//! tdoa_m = (|p_sensor − q| + c_sensor) − (|p_reference − q| + c_reference)
//! ```
//!
//! metres of range (seconds × c, converted once at import), with `q` the tag position and `c`
//! the sensors' cable offsets. Like [`super::SampleSeries`], the numbers live behind an `Arc`
//! so undo records and worker snapshots share them.

use std::sync::Arc;

/// The columns of one TDOA series: the differences and times that are empty or as long.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TdoaColumns {
    /// Each sample's range difference (m).
    pub tdoa_m: Vec<f64>,
    /// Each sample's time (s), or empty when the log had none.
    pub time_s: Vec<f64>,
}

/// The TDOA samples of `sensor` against `reference` with the tag at `point`, in log order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TdoaSeries {
    /// The sensor whose arrival time comes first in the difference.
    pub sensor: String,
    /// The reference sensor (subtracted).
    pub reference: String,
    /// Point id.
    pub point: String,
    columns: Arc<TdoaColumns>,
}

impl TdoaSeries {
    /// A series holding `columns` (checked by [`super::Project::validate`]).
    pub fn with_columns(
        sensor: impl Into<String>,
        reference: impl Into<String>,
        point: impl Into<String>,
        columns: TdoaColumns,
    ) -> Self {
        Self {
            sensor: sensor.into(),
            reference: reference.into(),
            point: point.into(),
            columns: Arc::new(columns),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.columns.tdoa_m.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.columns.tdoa_m.is_empty()
    }

    /// The range differences (m).
    pub fn tdoa_m(&self) -> &[f64] {
        &self.columns.tdoa_m
    }

    /// The times (s), or empty.
    pub fn time_s(&self) -> &[f64] {
        &self.columns.time_s
    }

    /// The columns.
    pub fn columns(&self) -> &TdoaColumns {
        &self.columns
    }

    /// The columns to change; copied first if another project shares them.
    pub fn columns_mut(&mut self) -> &mut TdoaColumns {
        Arc::make_mut(&mut self.columns)
    }

    /// Appends one sample; times are kept only if every sample has one.
    pub fn push(&mut self, tdoa_m: f64, time_s: Option<f64>) {
        let c = self.columns_mut();
        match time_s {
            Some(t) if c.time_s.len() == c.tdoa_m.len() => c.time_s.push(t),
            _ => c.time_s.clear(),
        }
        c.tdoa_m.push(tdoa_m);
    }

    /// True if both series hold the very same stored columns.
    pub fn shares_samples_with(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.columns, &other.columns)
    }
}
