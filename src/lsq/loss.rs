//! Robust loss of one residual block's whitened norm `s = ‖r‖`.

/// The loss `ρ(s)` applied to each residual block's whitened norm.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Loss {
    /// Plain least squares, `ρ(s) = s²`.
    #[default]
    Squared,
    /// Huber: `s²` up to `k` (σ units), `2ks − k²` beyond (linear growth).
    Huber {
        /// Threshold in σ units (> 0).
        k: f64,
    },
}

impl Loss {
    /// `ρ(s)`.
    pub fn cost(self, s: f64) -> f64 {
        match self {
            Self::Huber { k } if s > k => 2.0 * k * s - k * k,
            _ => s * s,
        }
    }

    /// The IRLS weight `ρ'(s) / (2s)`: 1, or `k/s` beyond the Huber threshold.
    pub fn weight(self, s: f64) -> f64 {
        match self {
            Self::Huber { k } if s > k => k / s,
            _ => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huber_is_continuous_and_weight_matches_derivative() {
        let l = Loss::Huber { k: 2.0 };
        assert!((l.cost(2.0) - 4.0).abs() < 1e-15);
        assert!((l.cost(2.0 + 1e-9) - 4.0).abs() < 1e-8);
        for s in [0.5, 1.9, 2.5, 10.0] {
            let h = 1e-6;
            let d = (l.cost(s + h) - l.cost(s - h)) / (2.0 * h);
            assert!((d / (2.0 * s) - l.weight(s)).abs() < 1e-6, "{s}");
        }
        assert_eq!(Loss::Squared.weight(100.0), 1.0);
    }
}
