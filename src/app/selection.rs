//! What the user selected; shared by every view. Held by id, so it survives reordering.

/// The selected sensor or point.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Selection {
    /// Nothing.
    #[default]
    None,
    /// A sensor, by id.
    Sensor(String),
    /// A surveyed point, by id.
    Point(String),
}

impl Selection {
    /// The selected sensor's id.
    pub fn sensor(&self) -> Option<&str> {
        match self {
            Self::Sensor(id) => Some(id),
            _ => None,
        }
    }

    /// The selected point's id.
    pub fn point(&self) -> Option<&str> {
        match self {
            Self::Point(id) => Some(id),
            _ => None,
        }
    }
}
