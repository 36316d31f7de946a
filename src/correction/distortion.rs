//! Known angle distortions, for simulation and tests: what a sensor with a systematic,
//! lens-like error (thesis Fig. 5.10/5.11) measures for a true direction.
//!
//! * [`Distortion::Radial`] works in the image plane (CONVENTIONS, `u = tan az`,
//!   `v = √(1+u²)·tan el`): the measured image point is the true one scaled by
//!   `1 + k₁ r² + k₂ r⁴`, `r² = u² + v²` — zero at the boresight and growing towards the edge
//!   of the field of view, as the thesis's map shows.
//! * [`Distortion::Wave`] is a smooth non-radial error in angle space:
//!   `Δaz = A · sin(3 az) · cos el`, `Δel = A · sin(2 el) · cos(2 az)` — what a
//!   radial model cannot describe, so a mesh map is needed to remove it.
//!
//! Both are forward models (true → measured). A correction maps measured → true.

use crate::geometry::{Aoa, ImagePoint};

/// A systematic angle distortion of a sensor (true → measured).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Distortion {
    /// No distortion.
    #[default]
    None,
    /// Radial in the image plane: `p_measured = p_true · (1 + k1 r² + k2 r⁴)`.
    Radial {
        /// r² coefficient.
        k1: f64,
        /// r⁴ coefficient.
        k2: f64,
    },
    /// Smooth non-radial error of amplitude `amplitude_rad` (see the module docs).
    Wave {
        /// Amplitude (rad).
        amplitude_rad: f64,
    },
}

impl Distortion {
    /// What the sensor measures for the true direction `truth`. Directions off the image
    /// plane (|az| ≥ 90°) are returned unchanged by the radial model.
    pub fn distort(&self, truth: Aoa) -> Aoa {
        match *self {
            Self::None => truth,
            Self::Radial { k1, k2 } => match truth.to_image() {
                Ok(p) => {
                    let r2 = p.u * p.u + p.v * p.v;
                    let s = 1.0 + k1 * r2 + k2 * r2 * r2;
                    ImagePoint {
                        u: p.u * s,
                        v: p.v * s,
                    }
                    .to_aoa()
                }
                Err(_) => truth,
            },
            Self::Wave { amplitude_rad: a } => {
                let (az, el) = (truth.azimuth_rad, truth.elevation_rad);
                Aoa::new(
                    az + a * (3.0 * az).sin() * el.cos(),
                    el + a * (2.0 * el).sin() * (2.0 * az).cos(),
                )
            }
        }
    }

    /// Parses `none`, `radial:K1[,K2]` or `wave:AMPLITUDE_DEG` (the `simulate` option).
    pub fn parse(text: &str) -> Result<Self, String> {
        let text = text.trim();
        if text.is_empty() || text == "none" {
            return Ok(Self::None);
        }
        let (kind, args) = text.split_once(':').ok_or_else(|| {
            format!("distortion '{text}': expected none, radial:K1[,K2] or wave:DEG")
        })?;
        let numbers: Result<Vec<f64>, String> = args
            .split(',')
            .map(|a| {
                a.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| format!("distortion '{text}': '{a}' is not a finite number"))
            })
            .collect();
        let numbers = numbers?;
        match (kind.trim(), numbers.as_slice()) {
            ("radial", [k1]) => Ok(Self::Radial { k1: *k1, k2: 0.0 }),
            ("radial", [k1, k2]) => Ok(Self::Radial { k1: *k1, k2: *k2 }),
            ("wave", [a]) => Ok(Self::Wave {
                amplitude_rad: a.to_radians(),
            }),
            _ => Err(format!(
                "distortion '{text}': expected none, radial:K1[,K2] or wave:DEG"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn radial_is_zero_at_boresight_and_grows_outwards() {
        let d = Distortion::Radial { k1: 0.05, k2: 0.0 };
        let centre = d.distort(Aoa::new(0.0, 0.0));
        assert_eq!(centre, Aoa::new(0.0, 0.0));
        let err = |deg: f64| {
            let t = Aoa::from_deg(deg, 0.0);
            (d.distort(t).azimuth_rad - t.azimuth_rad).to_degrees()
        };
        assert!(err(10.0) > 0.0 && err(10.0) < err(30.0) && err(30.0) < err(60.0));
        // Radial: a direction straight up stays in its own azimuth.
        let up = d.distort(Aoa::from_deg(0.0, 30.0));
        assert!(up.azimuth_rad.abs() < 1e-15 && up.elevation_rad > 30f64.to_radians());
    }

    #[test]
    fn parse_accepts_the_documented_forms() {
        assert_eq!(Distortion::parse("none").unwrap(), Distortion::None);
        assert_eq!(
            Distortion::parse("radial:0.1").unwrap(),
            Distortion::Radial { k1: 0.1, k2: 0.0 }
        );
        assert_eq!(
            Distortion::parse("radial:0.1,-0.02").unwrap(),
            Distortion::Radial { k1: 0.1, k2: -0.02 }
        );
        assert!(matches!(
            Distortion::parse("wave:2").unwrap(),
            Distortion::Wave { .. }
        ));
        assert!(Distortion::parse("radial:x").is_err());
        assert!(Distortion::parse("lens:1").is_err());
        assert!(Distortion::parse("radial:NaN").is_err());
    }
}
