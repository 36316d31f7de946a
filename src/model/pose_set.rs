//! A named set of sensor poses (a calibration method's, the rough poses, a saved file's), one
//! per project sensor, as the accuracy evaluation compares them.

use crate::geometry::Pose;

/// One set of sensor poses to evaluate (per project sensor; `None` = not usable).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSet {
    /// `flexible`, `single-point`, `multi-point-median`, `manual` or a file stem.
    pub name: String,
    /// Per sensor, in project order.
    pub poses: Vec<Option<Pose>>,
}
