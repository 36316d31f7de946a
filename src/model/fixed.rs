//! Which pose parameters are held at their given values while solving.

use std::fmt;

use crate::geometry::PoseParam;

/// A set of [`PoseParam`]s held fixed (CONVENTIONS: the `fixed` column, e.g. `x y z`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct FixedParams(u8);

impl FixedParams {
    /// Nothing fixed: all six parameters are solved.
    pub const NONE: Self = Self(0);
    /// The position `x y z` fixed (surveyed sensors; orientation only).
    pub const POSITION: Self = Self(0b000111);
    /// The TDOA cable offset held at its given value (the word `cable_offset`).
    const CABLE_OFFSET_BIT: u8 = 1 << 6;
    /// Only the cable offset fixed.
    pub const CABLE_OFFSET: Self = Self(Self::CABLE_OFFSET_BIT);

    /// True if the cable offset is held at its given value (CONVENTIONS: `fixed` lists
    /// `cable_offset`).
    pub const fn cable_offset_fixed(self) -> bool {
        self.0 & Self::CABLE_OFFSET_BIT != 0
    }

    /// This set with the cable offset held (or not).
    pub const fn with_cable_offset(self, fixed: bool) -> Self {
        if fixed {
            Self(self.0 | Self::CABLE_OFFSET_BIT)
        } else {
            Self(self.0 & !Self::CABLE_OFFSET_BIT)
        }
    }

    /// True if `param` is held fixed.
    pub const fn contains(self, param: PoseParam) -> bool {
        self.0 & (1 << param as u8) != 0
    }

    /// This set with `param` added.
    pub const fn with(self, param: PoseParam) -> Self {
        Self(self.0 | (1 << param as u8))
    }

    /// This set with `param` removed.
    pub const fn without(self, param: PoseParam) -> Self {
        Self(self.0 & !(1 << param as u8))
    }

    /// The union of two sets.
    pub const fn union(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }

    /// The parameters that are solved, in report order.
    pub fn free(self) -> impl Iterator<Item = PoseParam> {
        PoseParam::ALL
            .into_iter()
            .filter(move |p| !self.contains(*p))
    }

    /// The fixed parameters, in report order.
    pub fn iter(self) -> impl Iterator<Item = PoseParam> {
        PoseParam::ALL
            .into_iter()
            .filter(move |p| self.contains(*p))
    }

    /// Number of solved parameters.
    pub fn free_count(self) -> usize {
        6 - (self.0 & 0b11_1111).count_ones() as usize
    }

    /// True if any of x, y, z is solved.
    pub fn position_free(self) -> bool {
        !(self.contains(PoseParam::X) && self.contains(PoseParam::Y) && self.contains(PoseParam::Z))
    }

    /// True if no angle is fixed (the solver then uses incremental rotations).
    pub fn all_angles_free(self) -> bool {
        !(self.contains(PoseParam::Yaw)
            || self.contains(PoseParam::Pitch)
            || self.contains(PoseParam::Roll))
    }

    /// Parses a space- (or comma-) separated list such as `x y z`, `roll` or `cable_offset`.
    /// Empty = none.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut set = Self::NONE;
        for word in text
            .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
            .filter(|w| !w.is_empty())
        {
            if word.eq_ignore_ascii_case("cable_offset") {
                set = set.with_cable_offset(true);
                continue;
            }
            match PoseParam::from_name(word) {
                Some(p) => set = set.with(p),
                None => {
                    return Err(format!(
                        "'{word}' is not a pose parameter (expected any of x y z yaw pitch roll cable_offset)"
                    ));
                }
            }
        }
        Ok(set)
    }
}

impl fmt::Display for FixedParams {
    /// The CSV form: names separated by single spaces, in report order.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut names: Vec<&str> = self.iter().map(PoseParam::name).collect();
        if self.cable_offset_fixed() {
            names.push("cable_offset");
        }
        f.write_str(&names.join(" "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_display_round_trip() {
        let f = FixedParams::parse(" x  y z ").unwrap();
        assert_eq!(f, FixedParams::POSITION);
        assert_eq!(f.to_string(), "x y z");
        assert_eq!(f.free_count(), 3);
        assert!(!f.position_free());
        assert!(f.all_angles_free());
        let r = FixedParams::parse("ROLL").unwrap();
        assert!(r.contains(PoseParam::Roll) && !r.all_angles_free() && r.position_free());
        assert!(FixedParams::parse("").unwrap() == FixedParams::NONE);
        assert_eq!(
            FixedParams::POSITION.without(PoseParam::Z).to_string(),
            "x y"
        );
        assert!(FixedParams::POSITION.without(PoseParam::Z).position_free());
        assert!(FixedParams::parse("x w").unwrap_err().contains("'w'"));
        let c = FixedParams::parse("z cable_offset").unwrap();
        assert!(c.cable_offset_fixed() && c.contains(PoseParam::Z));
        assert_eq!(c.free_count(), 5);
        assert_eq!(c.to_string(), "z cable_offset");
        assert!(!FixedParams::POSITION.cable_offset_fixed());
    }
}
