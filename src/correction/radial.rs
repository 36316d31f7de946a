//! The in-situ correction model: a radial correction in the image plane, fitted at the site
//! from the ordinary calibration points jointly with the poses (the fit is
//! `crate::solve::in_situ`; this file is only the model and its application).
//!
//! # The model
//! For a *measured* image point `p_m = (u_m, v_m)` (CONVENTIONS: `u = tan az`,
//! `v = √(1+u²)·tan el`), the corrected point is
//!
//! ```text
//! p_c = p_m · (1 + k₁ r² + k₂ r⁴),      r² = u_m² + v_m²
//! ```
//!
//! so `∂p_c/∂k₁ = p_m r²` and `∂p_c/∂k₂ = p_m r⁴` — linear in the parameters, and independent
//! of the pose. It is the inverse of [`super::Distortion::Radial`] to first order: a sensor
//! that measures `p_t (1 + d₁ r²)` is corrected by `k₁ ≈ −d₁`.
//!
//! # Why this model, and which terms it leaves out
//! The thesis's correction map (Fig. 5.10/5.11) is radial: zero at the boresight, growing
//! towards the edge of the field of view, like a lens. A correction fitted from the calibration
//! points themselves must not contain anything the pose already explains, or the joint fit is
//! singular (or, worse, nearly so and the pose and the correction trade arbitrarily):
//!
//! * a constant offset `p_c = p_m + c` is a small rotation about the sensor's y/z axes — yaw
//!   and pitch (`∂û/∂δω` contains the constant columns `(0, 0, −1)` / `(0, 1, 0)` at the
//!   boresight);
//! * a linear antisymmetric term `(−ε v, ε u)` is a rotation about the boresight — roll;
//! * the isotropic linear scale `p_c = (1 + s) p_m` is not a rotation, but with the position
//!   free it trades with the distance of the points along the boresight (moving the sensor back
//!   shrinks the image like a lower `s`); it is also the `r⁰` term of a lens model, which a
//!   real antenna does not have. It is left out.
//!
//! What remains is the odd radial series `r² p_m`, `r⁴ p_m`: no rigid motion of the sensor
//! reproduces it (it bends straight lines of points), so it is identifiable from points that
//! spread over the field of view. Non-radial smooth terms (a decentring or a tilt term) were
//! considered and left out: their low orders are again near yaw/pitch/roll/scale and the higher
//! ones need far more points than an installation has.
//!
//! **Default: `k₁` only.** `r² p` and `r⁴ p` are nearly collinear over the field an
//! installation covers (for points spread over a disc r ≤ 1 the cosine between the two columns
//! is ≈ 0.97), so `k₂` needs many points spread to the edge of the view. On the thesis-like
//! scenario (15 points) the condition of the correction is ≈ 1.05 with `k₁` alone and ≈ 6 with
//! `k₁, k₂`, whose σ are 2–5 times larger; and when the outermost point is held out, the `r⁴`
//! term extrapolates badly (in `boresight simulate scenario --distortion radial:0.06,0.03` the
//! held-out error with `k₁, k₂` was 2.8° against 1.2° with `k₁`). A one-term correction is not
//! the exact inverse of a one-term distortion (`p_t = p_m (1 − d r² + 3 d² r⁴ − …)`), so on
//! the simulated `d = 0.06` it fits `k₁ ≈ −0.048`, not −0.06: the best `k₁` over the points,
//! which is what matters for the poses. `--correction-terms 2` asks for both.

use crate::geometry::{Aoa, GeometryError, ImagePoint};

/// At most this many radial terms (`k₁`, `k₂`).
pub const MAX_RADIAL_TERMS: usize = 2;

/// A radial image-plane correction `p_c = p_m (1 + k₁ r² + k₂ r⁴)` (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadialCorrection {
    /// `k₁`, `k₂` (a coefficient beyond `terms` is 0).
    pub k: [f64; MAX_RADIAL_TERMS],
    /// How many coefficients are in the model (1 or 2).
    pub terms: usize,
}

impl RadialCorrection {
    /// The identity correction with `terms` coefficients (clamped to 1..=2).
    pub fn zero(terms: usize) -> Self {
        Self {
            k: [0.0; MAX_RADIAL_TERMS],
            terms: terms.clamp(1, MAX_RADIAL_TERMS),
        }
    }

    /// The parameters in use.
    pub fn params(&self) -> &[f64] {
        &self.k[..self.terms]
    }

    /// The parameter names, `k1`, `k2`.
    pub fn names(&self) -> &'static [&'static str] {
        &["k1", "k2"][..self.terms]
    }

    /// `p_c` for the measured image point `p_m`.
    pub fn apply(&self, measured: &ImagePoint) -> ImagePoint {
        let r2 = measured.u * measured.u + measured.v * measured.v;
        let mut s = 1.0;
        let mut rp = 1.0;
        for &k in self.params() {
            rp *= r2;
            s += k * rp;
        }
        ImagePoint::new(measured.u * s, measured.v * s)
    }

    /// `∂p_c/∂k_j` at `p_m`: column `j` is `p_m r^(2(j+1))` (`[u, v]` per column).
    pub fn basis(&self, measured: &ImagePoint) -> [[f64; 2]; MAX_RADIAL_TERMS] {
        let r2 = measured.u * measured.u + measured.v * measured.v;
        let mut out = [[0.0; 2]; MAX_RADIAL_TERMS];
        let mut rp = 1.0;
        for col in out.iter_mut().take(self.terms) {
            rp *= r2;
            *col = [measured.u * rp, measured.v * rp];
        }
        out
    }

    /// The corrected AOA of a measured AOA (an AOA off the image plane is an error).
    pub fn correct_aoa(&self, measured: Aoa) -> Result<Aoa, GeometryError> {
        Ok(self.apply(&measured.to_image()?).to_aoa())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::correction::Distortion;

    #[test]
    fn undoes_a_radial_distortion_to_first_order() {
        let d = Distortion::Radial { k1: 0.05, k2: 0.0 };
        let c = RadialCorrection {
            k: [-0.05, 0.0],
            terms: 1,
        };
        let truth = Aoa::from_deg(35.0, -20.0);
        let measured = d.distort(truth);
        let corrected = c.correct_aoa(measured).unwrap();
        let before = (measured.azimuth_rad - truth.azimuth_rad).abs();
        let after = (corrected.azimuth_rad - truth.azimuth_rad).abs();
        // What is left is second order (3 d² r⁴ …).
        assert!(after < 0.2 * before, "{before} → {after}");
    }

    #[test]
    fn basis_is_the_derivative() {
        let c = RadialCorrection {
            k: [0.03, -0.01],
            terms: 2,
        };
        let m = ImagePoint::new(0.4, -0.3);
        let b = c.basis(&m);
        for (j, col) in b.iter().enumerate() {
            let h = 1e-6;
            let mut cp = c;
            cp.k[j] += h;
            let mut cm = c;
            cm.k[j] -= h;
            let (p, q) = (cp.apply(&m), cm.apply(&m));
            assert!(((p.u - q.u) / (2.0 * h) - col[0]).abs() < 1e-9);
            assert!(((p.v - q.v) / (2.0 * h) - col[1]).abs() < 1e-9);
        }
    }
}
