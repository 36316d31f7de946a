//! Which parts of a sensor's rough pose the installer gave.

use std::fmt;

/// Which parts of a sensor's rough pose are known (CONVENTIONS "Unknown values": an empty
/// `x,y,z` or `yaw,pitch,roll` in sensors.csv means "not known", never zero). An unknown part
/// is found by the automatic initialisation; the rough pose then holds placeholder values
/// (zeros) that nothing uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RoughKnown {
    /// `x, y, z` were given.
    pub position: bool,
    /// `yaw, pitch, roll` were given.
    pub orientation: bool,
}

impl Default for RoughKnown {
    fn default() -> Self {
        Self::ALL
    }
}

impl RoughKnown {
    /// The whole rough pose is known (what every sensor had before unknown values existed).
    pub const ALL: Self = Self {
        position: true,
        orientation: true,
    };
    /// Nothing is known.
    pub const NONE: Self = Self {
        position: false,
        orientation: false,
    };

    /// True when the whole rough pose is known.
    pub const fn is_complete(self) -> bool {
        self.position && self.orientation
    }

    /// The unknown parts as words (`position`, `orientation`), space-separated; empty when
    /// everything is known. The project file's `unknown` field.
    pub fn unknown_words(self) -> String {
        let mut words = Vec::new();
        if !self.position {
            words.push("position");
        }
        if !self.orientation {
            words.push("orientation");
        }
        words.join(" ")
    }

    /// Parses [`RoughKnown::unknown_words`].
    pub fn from_unknown_words(text: &str) -> Result<Self, String> {
        let mut known = Self::ALL;
        for word in text.split_whitespace() {
            match word {
                "position" => known.position = false,
                "orientation" => known.orientation = false,
                other => {
                    return Err(format!(
                        "unknown part '{other}' (expected 'position' and/or 'orientation')"
                    ));
                }
            }
        }
        Ok(known)
    }
}

impl fmt::Display for RoughKnown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match (self.position, self.orientation) {
            (true, true) => "rough pose given",
            (false, true) => "no rough position",
            (true, false) => "no rough orientation",
            (false, false) => "no rough pose",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_round_trip() {
        for k in [
            RoughKnown::ALL,
            RoughKnown::NONE,
            RoughKnown {
                position: false,
                orientation: true,
            },
            RoughKnown {
                position: true,
                orientation: false,
            },
        ] {
            assert_eq!(RoughKnown::from_unknown_words(&k.unknown_words()), Ok(k));
        }
        assert!(RoughKnown::from_unknown_words("yaw").is_err());
    }
}
