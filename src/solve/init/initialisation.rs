use super::Candidate;

/// The result of [`super::initialise`].
#[derive(Debug, Clone, PartialEq)]
pub struct Initialisation {
    /// The best candidate (lowest robust cost) — also `candidates[0]`.
    pub best: Candidate,
    /// The distinct candidates with enough inliers, best first.
    pub candidates: Vec<Candidate>,
    /// Set when another distinct candidate explains the points about as well as the best.
    pub ambiguity: Option<Ambiguity>,
    /// Minimal samples (triples, or pairs with a known position) tried.
    pub samples: usize,
    /// Pose hypotheses scored (a triple gives up to four).
    pub hypotheses: usize,
    /// True if every minimal sample was tried, false if RANSAC drew them.
    pub exhaustive: bool,
    /// The inliers a pose needed ([`super::InitSettings::needed_inliers`]).
    pub needed_inliers: usize,
    /// The inlier threshold used (rad).
    pub threshold_rad: f64,
}

/// Distinct poses that explain the points about equally well: the data cannot tell them apart
/// (three points have up to four exact P3P solutions; four points in a near-degenerate layout
/// can have two). The caller should ask for more points or a rough pose to choose.
#[derive(Debug, Clone, PartialEq)]
pub struct Ambiguity {
    /// The best candidate.
    pub best: Candidate,
    /// The others with as many inliers and a cost within the ambiguity ratio, best first.
    pub rivals: Vec<Candidate>,
}
