/// The noise level the defaults assume: 1° (1-σ, per axis) for an aggregated AOA — the
/// angle noise left after averaging a point's samples is far below that, but antenna
/// calibration and multipath leave systematic errors of about a degree on UWB and BLE AoA
/// sensors, and the initial pose need only lie in the basin of the full solver.
pub const DEFAULT_NOISE_RAD: f64 = 0.017_453_292_519_943_295;

/// The inlier threshold in units of the noise σ: `√χ²₂(0.99) = √9.21 = 3.035`. The angle
/// between the predicted and the measured bearing of a correct point has two independent
/// components of σ each, so its square over σ² is χ² with 2 degrees of freedom and 99 % of the
/// correct points fall within 3.035 σ.
pub const INLIER_SIGMAS: f64 = 3.034_854_258_770_293;

/// How [`super::initialise`] generates, scores and keeps hypotheses.
#[derive(Debug, Clone, PartialEq)]
pub struct InitSettings {
    /// 1-σ angle noise per axis (rad) of the measured bearings; sets the ambiguity floor.
    pub noise_rad: f64,
    /// A point is an inlier of a pose when the angle between its predicted and measured
    /// bearing is below this (rad). Default [`INLIER_SIGMAS`] · [`DEFAULT_NOISE_RAD`] ≈ 3.03°.
    pub inlier_threshold_rad: f64,
    /// The share of the usable points the best pose must explain (see
    /// [`InitSettings::needed_inliers`]). Default 0.5.
    pub min_inlier_share: f64,
    /// RANSAC's confidence that an all-inlier sample was drawn. Default 0.999.
    pub confidence: f64,
    /// Upper limit of RANSAC samples. Default 2000 (enough for 99.9 % at 15 % inliers with
    /// 3-point samples).
    pub max_samples: usize,
    /// Up to this many usable points every minimal sample is tried (C(12, 3) = 220 triples);
    /// above it RANSAC draws them. Default 12.
    pub exhaustive_max_points: usize,
    /// The seed of RANSAC's generator (the result is reproducible).
    pub seed: u64,
    /// Poses whose positions differ by more than this (m) are distinct candidates. Default 5 cm.
    pub distinct_position_m: f64,
    /// …or whose rotations differ by more than this (rad). Default 1°.
    pub distinct_angle_rad: f64,
    /// A rival is reported as an ambiguity when it explains as many points with a robust cost
    /// at most this factor times the best's (plus the floor `inliers · noise_rad²`). Default 1.5.
    pub ambiguity_cost_ratio: f64,
    /// How many distinct candidates are kept (and refined). Default 8.
    pub max_candidates: usize,
    /// Refine the kept candidates on their inliers (Gauss-Newton on the bearing errors).
    /// Default true.
    pub refine: bool,
}

impl Default for InitSettings {
    fn default() -> Self {
        Self::for_noise(DEFAULT_NOISE_RAD)
    }
}

impl InitSettings {
    /// The defaults for bearings of `noise_rad` (1-σ per axis): the inlier threshold is
    /// [`INLIER_SIGMAS`] · `noise_rad`.
    pub fn for_noise(noise_rad: f64) -> Self {
        Self {
            noise_rad,
            inlier_threshold_rad: INLIER_SIGMAS * noise_rad,
            min_inlier_share: 0.5,
            confidence: 0.999,
            max_samples: 2000,
            exhaustive_max_points: 12,
            seed: 0x5EED_B0E5_16E7,
            distinct_position_m: 0.05,
            distinct_angle_rad: 1f64.to_radians(),
            ambiguity_cost_ratio: 1.5,
            max_candidates: 8,
            refine: true,
        }
    }

    /// The inlier threshold actually used: the setting, or the default one when it is not a
    /// positive finite angle (capped at π).
    pub fn threshold_rad(&self) -> f64 {
        let t = self.inlier_threshold_rad;
        if t > 0.0 && t.is_finite() {
            t.min(std::f64::consts::PI)
        } else {
            INLIER_SIGMAS * DEFAULT_NOISE_RAD
        }
    }

    /// The inliers the best pose needs among `usable` points with minimal samples of
    /// `sample_size` (3, or 2 with a known position):
    /// `max(min(usable, sample_size + 1), ⌈min_inlier_share · usable⌉)`, at least
    /// `sample_size`.
    ///
    /// A minimal sample is always fitted exactly, so a consensus is evidence only when it holds
    /// at least one point beyond the sample; with more points it must also be a majority (at
    /// the default share), since a wrong pose can agree with a few outliers by chance but
    /// hardly with half the points. With exactly `sample_size` points nothing can be checked:
    /// the exact fit is accepted (and the ambiguity, if several, reported).
    pub fn needed_inliers(&self, usable: usize, sample_size: usize) -> usize {
        let share = if self.min_inlier_share.is_finite() {
            self.min_inlier_share.clamp(0.0, 1.0)
        } else {
            0.5
        };
        let by_share = (share * usable as f64).ceil() as usize;
        usable.min(sample_size + 1).max(by_share).max(sample_size)
    }
}
