use thiserror::Error;

/// Why no initial pose could be found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum InitError {
    /// Fewer usable pairs than a minimal sample: 3 without a known position (P3P), 2 with one
    /// (the rotation from two directions). Pairs with a non-finite value or a zero bearing, and
    /// with a known position a point at the sensor itself, are not usable.
    #[error("too few points to initialise the pose: {have} usable, {needed} needed")]
    TooFewPoints {
        /// The minimal sample size.
        needed: usize,
        /// Usable pairs given.
        have: usize,
    },
    /// The geometry cannot fix the pose: all points on one line (the sensor could turn about
    /// it unseen) or, with a known position, all on one line through the sensor.
    #[error(
        "the points are collinear (with a known position: on one line through the sensor); add a point off the line"
    )]
    Collinear,
    /// No hypothesis explains enough points within the inlier threshold.
    #[error("no pose explains enough points: the best explains {best_inliers}, {needed} needed")]
    NoConsensus {
        /// Inliers of the best hypothesis.
        best_inliers: usize,
        /// The minimum (see [`super::InitSettings::needed_inliers`]).
        needed: usize,
    },
}
