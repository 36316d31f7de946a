//! A named angle-correction map of one antenna (a sensor model), as the project holds it: the
//! nodes of an internal-calibration wall mesh (thesis ch. 5.2.4), each a surveyed true
//! direction and what the sensor measured there. The triangulation and the interpolation live
//! in [`crate::correction`]; this is the data that is saved and edited.

/// One node of a wall mesh: the direction the total station surveyed and the direction the
/// sensor measured (the robust centre of its samples), in the sensor frame (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshNode {
    /// Measured `(azimuth, elevation)` (rad): where the correction is looked up.
    pub measured_rad: [f64; 2],
    /// Surveyed true `(azimuth, elevation)` (rad).
    pub true_rad: [f64; 2],
    /// Samples the measured direction was aggregated from.
    pub samples: usize,
    /// The samples' robust spread `(azimuth, elevation)` (rad; 0 for a single sample).
    pub spread_rad: [f64; 2],
}

impl MeshNode {
    /// The correction `true − measured` (rad).
    pub fn correction_rad(&self) -> [f64; 2] {
        [
            self.true_rad[0] - self.measured_rad[0],
            self.true_rad[1] - self.measured_rad[1],
        ]
    }
}

/// A named correction map: an antenna's mesh nodes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CorrectionMap {
    /// The name sensors refer to it by (usually the antenna model).
    pub name: String,
    /// The mesh nodes.
    pub nodes: Vec<MeshNode>,
    /// Where it came from (the mesh file), for reports.
    pub source: Option<String>,
}
