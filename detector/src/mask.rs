//! The per-pixel classification, stored as the same byte values the mask PNG uses.

/// Mask byte of a ground pixel.
pub const GROUND: u8 = 0;
/// Mask byte of a pixel with no usable reading (0, or beyond the range cap).
pub const UNKNOWN: u8 = 128;
/// Mask byte of an obstacle (or drop-off) pixel.
pub const OBSTACLE: u8 = 255;

/// One pixel's class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Class {
    /// On the ground curve within the threshold.
    Ground,
    /// Off the ground curve by at least the threshold.
    Obstacle,
    /// No reading.
    Unknown,
}

impl Class {
    /// The class of a mask byte; anything but 0 and 255 reads as unknown.
    pub fn from_byte(b: u8) -> Self {
        match b {
            GROUND => Class::Ground,
            OBSTACLE => Class::Obstacle,
            _ => Class::Unknown,
        }
    }

    /// The mask byte of this class.
    pub fn to_byte(self) -> u8 {
        match self {
            Class::Ground => GROUND,
            Class::Obstacle => OBSTACLE,
            Class::Unknown => UNKNOWN,
        }
    }
}
