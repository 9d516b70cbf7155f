//! The simulator's per-pixel object ids → the labelled-frame format's floor mask.

use detector::dataset::{MASK_FLOOR, MASK_NOT_FLOOR, MASK_UNLABELLED};
use sim::scene::object_id;

/// The floor-mask byte of one object id: the ground (level or sloped) is floor, every
/// obstacle and every pit surface (a drop-off) is not floor, a ray that hit nothing is
/// unlabelled.
pub fn mask_byte(id: u16) -> u8 {
    match id {
        object_id::GROUND => MASK_FLOOR,
        object_id::NONE => MASK_UNLABELLED,
        _ => MASK_NOT_FLOOR,
    }
}

/// The floor mask of a label buffer (see [`mask_byte`]).
pub fn floor_mask(ids: &[u16]) -> Vec<u8> {
    ids.iter().map(|&id| mask_byte(id)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ground_obstacles_drop_offs_and_nothing() {
        let ids = [
            object_id::GROUND,
            object_id::obstacle(0),
            object_id::obstacle(7),
            object_id::DROP_OFF,
            object_id::NONE,
        ];
        assert_eq!(floor_mask(&ids), vec![255, 0, 0, 0, 128]);
    }
}
