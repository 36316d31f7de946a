/// The raw AOA samples one sensor recorded of the tag at one point, in recording order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampleSeries {
    /// Sensor id.
    pub sensor: String,
    /// Point id.
    pub point: String,
    /// Azimuth of each sample.
    pub azimuth_rad: Vec<f64>,
    /// Elevation of each sample (same length as `azimuth_rad`).
    pub elevation_rad: Vec<f64>,
    /// Time of each sample (s), or empty when the log had none.
    pub time_s: Vec<f64>,
}

impl SampleSeries {
    /// An empty series for a sensor/point pair.
    pub fn new(sensor: impl Into<String>, point: impl Into<String>) -> Self {
        Self {
            sensor: sensor.into(),
            point: point.into(),
            ..Self::default()
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.azimuth_rad.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.azimuth_rad.is_empty()
    }

    /// Appends one sample; `time_s` is kept only if every sample has one.
    pub fn push(&mut self, azimuth_rad: f64, elevation_rad: f64, time_s: Option<f64>) {
        match time_s {
            Some(t) if self.time_s.len() == self.azimuth_rad.len() => self.time_s.push(t),
            _ => self.time_s.clear(),
        }
        self.azimuth_rad.push(azimuth_rad);
        self.elevation_rad.push(elevation_rad);
    }
}
