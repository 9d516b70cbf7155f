//! Missions as ArduCopter keeps them: storage ([`Mission`], item 0 = home), the MAVLink
//! mission protocol ([`protocol`]), QGC WPL 110 files ([`wpl`]). AUTO's executor is the
//! mode `modes::auto`, which reads the stored [`Command`]s.
//!
//! Each item is kept twice: as received (the MISSION_ITEM_INT fields, so a download gives
//! back exactly what was uploaded) and as the [`Command`] AUTO flies, converted once at upload
//! into the world frame (ENU, m) with the world's [`GeoOrigin`].
//!
//! Implemented commands: NAV_WAYPOINT (hold time, acceptance radius), NAV_LOITER_TIME,
//! NAV_TAKEOFF, NAV_LAND, NAV_RETURN_TO_LAUNCH, DO_CHANGE_SPEED, DO_LAND_START. Frames of
//! navigation commands: GLOBAL (AMSL), GLOBAL_RELATIVE_ALT (above home) and their `_INT`
//! forms; `DO_` commands ignore the frame as ArduPilot does. Anything else is refused with
//! the MAV_MISSION_RESULT ArduPilot gives (UNSUPPORTED, UNSUPPORTED_FRAME, INVALID_PARAMn).

// MAV_FRAME_GLOBAL_INT / _RELATIVE_ALT_INT and MISSION_ITEM are deprecated in MAVLink but
// still what ArduPilot, MAVProxy, QGroundControl and WPL files use.
#![allow(deprecated)]

pub mod protocol;
pub mod wpl;

use ::mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMissionResult, MISSION_ITEM_INT_DATA,
};
use glam::{DVec2, DVec3};

use crate::mavlink::streams::GeoOrigin;

/// Most items a mission holds besides home (ArduPilot SITL's storage holds some 700 on
/// a 16 KiB board; an upload with more is refused with MAV_MISSION_NO_SPACE).
pub const MAX_ITEMS: usize = 700;

/// An altitude as a mission item gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Alt {
    /// Above home, m (GLOBAL_RELATIVE_ALT frames).
    AboveHome(f64),
    /// World z (ENU), m (GLOBAL frames: AMSL minus the origin's altitude).
    World(f64),
}

impl Alt {
    /// World z of this altitude with home at `home_z`.
    pub fn z(self, home_z: f64) -> f64 {
        match self {
            Alt::AboveHome(h) => home_z + h,
            Alt::World(z) => z,
        }
    }
}

/// A point of a navigation command: `xy` is `None` where latitude and longitude are both 0
/// (ArduPilot: "here", the vehicle's position when the command starts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Horizontal position (ENU, m).
    pub xy: Option<DVec2>,
    /// Altitude.
    pub alt: Alt,
}

impl Point {
    /// The world point, taking `here` where the item gives no position and `home_z` for
    /// relative altitudes.
    pub fn resolve(&self, here: DVec3, home_z: f64) -> DVec3 {
        let xy = self.xy.unwrap_or(here.truncate());
        DVec3::new(xy.x, xy.y, self.alt.z(home_z))
    }
}

/// What AUTO does with one item.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// NAV_WAYPOINT: fly to `at`, reached within `radius_m` (0: `WPNAV_RADIUS`), wait `hold_s`.
    Waypoint {
        /// Where.
        at: Point,
        /// Hold time, s (param1).
        hold_s: f64,
        /// Acceptance radius, m (param2; 0 = `WPNAV_RADIUS`).
        radius_m: f64,
    },
    /// NAV_LOITER_TIME: fly to `at` and stay `time_s` (param1).
    LoiterTime {
        /// Where.
        at: Point,
        /// Loiter time, s.
        time_s: f64,
    },
    /// NAV_TAKEOFF: climb to `alt` above the take-off point (param7).
    Takeoff {
        /// Target altitude.
        alt: Alt,
    },
    /// NAV_LAND: fly to `xy` (if given) and land.
    Land {
        /// Where, `None` = here.
        xy: Option<DVec2>,
    },
    /// NAV_RETURN_TO_LAUNCH: RTL.
    ReturnToLaunch,
    /// DO_CHANGE_SPEED: horizontal speed of the following legs, m/s (param2; −1 or 0 keeps).
    ChangeSpeed {
        /// Speed, m/s.
        speed_mps: f64,
    },
    /// DO_LAND_START: marker where a landing sequence starts (MAV_CMD_DO_LAND_START jumps here).
    LandStart,
}

impl Command {
    /// Whether AUTO flies this command (a NAV_ command) rather than executing it at once.
    pub fn is_nav(&self) -> bool {
        !matches!(self, Command::ChangeSpeed { .. } | Command::LandStart)
    }
}

/// One stored item: as received, and as AUTO flies it.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionItem {
    /// The fields as uploaded (seq, target and `current` are rewritten on download).
    pub raw: MISSION_ITEM_INT_DATA,
    /// The command AUTO executes.
    pub command: Command,
}

fn finite(x: f32, err: MavMissionResult) -> Result<f64, MavMissionResult> {
    if x.is_finite() {
        Ok(f64::from(x))
    } else {
        Err(err)
    }
}

/// The point of a navigation item in `origin`'s world frame.
fn point(raw: &MISSION_ITEM_INT_DATA, origin: &GeoOrigin) -> Result<Point, MavMissionResult> {
    use MavFrame::*;
    let z = finite(raw.z, MavMissionResult::MAV_MISSION_INVALID_PARAM7)?;
    let alt = match raw.frame {
        MAV_FRAME_GLOBAL | MAV_FRAME_GLOBAL_INT => Alt::World(z - origin.alt_m),
        MAV_FRAME_GLOBAL_RELATIVE_ALT | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => Alt::AboveHome(z),
        _ => return Err(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME),
    };
    if raw.x.unsigned_abs() > 900_000_000 {
        return Err(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X);
    }
    if raw.y.unsigned_abs() > 1_800_000_000 {
        return Err(MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y);
    }
    let xy = (raw.x != 0 || raw.y != 0)
        .then(|| origin.enu_of(f64::from(raw.x) * 1e-7, f64::from(raw.y) * 1e-7));
    Ok(Point { xy, alt })
}

impl MissionItem {
    /// Checks and converts a received item (`origin`: where the world frame's origin is).
    /// The error is the MAV_MISSION_RESULT for the MISSION_ACK.
    pub fn from_raw(
        raw: MISSION_ITEM_INT_DATA,
        origin: &GeoOrigin,
    ) -> Result<MissionItem, MavMissionResult> {
        use MavMissionResult::*;
        let p1 = finite(raw.param1, MAV_MISSION_INVALID_PARAM1)?;
        let p2 = finite(raw.param2, MAV_MISSION_INVALID_PARAM2)?;
        // param3/param4 (pass-by offset, yaw) are not used; NaN there means "unchanged" in
        // MAVLink, so they are not checked.
        let command = match raw.command {
            MavCmd::MAV_CMD_NAV_WAYPOINT => Command::Waypoint {
                at: point(&raw, origin)?,
                hold_s: p1.max(0.0),
                radius_m: p2.max(0.0),
            },
            MavCmd::MAV_CMD_NAV_LOITER_TIME => Command::LoiterTime {
                at: point(&raw, origin)?,
                time_s: p1.max(0.0),
            },
            MavCmd::MAV_CMD_NAV_TAKEOFF => Command::Takeoff {
                alt: point(&raw, origin)?.alt,
            },
            MavCmd::MAV_CMD_NAV_LAND => Command::Land {
                xy: point(&raw, origin)?.xy,
            },
            MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH => Command::ReturnToLaunch,
            MavCmd::MAV_CMD_DO_CHANGE_SPEED => Command::ChangeSpeed { speed_mps: p2 },
            MavCmd::MAV_CMD_DO_LAND_START => Command::LandStart,
            _ => return Err(MAV_MISSION_UNSUPPORTED),
        };
        Ok(MissionItem { raw, command })
    }
}

/// The stored mission: items 1…n (home, item 0, is not stored: it is the vehicle's home)
/// and the current item.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mission {
    items: Vec<MissionItem>,
    current: u16,
}

impl Mission {
    /// An empty mission.
    pub fn new() -> Mission {
        Mission::default()
    }

    /// Replaces every item (item 1 first; home is not among them).
    pub fn replace(&mut self, items: Vec<MissionItem>) {
        self.items = items;
        self.current = if self.items.is_empty() { 0 } else { 1 };
    }

    /// Removes every item.
    pub fn clear(&mut self) {
        self.replace(Vec::new());
    }

    /// Items besides home.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// No item besides home.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Item `seq` (1…n).
    pub fn get(&self, seq: u16) -> Option<&MissionItem> {
        usize::from(seq)
            .checked_sub(1)
            .and_then(|i| self.items.get(i))
    }

    /// The current item's sequence number (0 with no mission).
    pub fn current(&self) -> u16 {
        self.current
    }

    /// Makes `seq` current (0 means 1, as ArduPilot restarts); false when out of range.
    pub fn set_current(&mut self, seq: u16) -> bool {
        let seq = seq.max(1);
        if self.get(seq).is_some() {
            self.current = seq;
            true
        } else {
            false
        }
    }

    /// The sequence number of the first DO_LAND_START item.
    pub fn land_start(&self) -> Option<u16> {
        self.items
            .iter()
            .position(|i| i.command == Command::LandStart)
            .and_then(|i| u16::try_from(i + 1).ok())
    }

    /// The first navigation command.
    pub fn first_nav(&self) -> Option<&Command> {
        self.items.iter().map(|i| &i.command).find(|c| c.is_nav())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn item(command: MavCmd, frame: MavFrame, x: i32, y: i32, z: f32) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            command,
            frame,
            x,
            y,
            z,
            autocontinue: 1,
            ..Default::default()
        }
    }

    #[test]
    fn relative_and_absolute_altitudes_and_here() {
        let o = GeoOrigin::default();
        let w = MissionItem::from_raw(
            item(
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                0,
                0,
                5.0,
            ),
            &o,
        )
        .unwrap();
        match w.command {
            Command::Waypoint { at, .. } => {
                assert_eq!(at.xy, None, "lat = lon = 0 is here");
                assert_eq!(at.alt, Alt::AboveHome(5.0));
            }
            other => panic!("{other:?}"),
        }
        let lat = (o.lat_deg * 1e7).round() as i32 + 90; // ~1 m north
        let lon = (o.lon_deg * 1e7).round() as i32;
        let a = MissionItem::from_raw(
            item(
                MavCmd::MAV_CMD_NAV_WAYPOINT,
                MavFrame::MAV_FRAME_GLOBAL_INT,
                lat,
                lon,
                600.0,
            ),
            &o,
        )
        .unwrap();
        let Command::Waypoint { at, .. } = a.command else {
            panic!()
        };
        let xy = at.xy.unwrap();
        assert!((xy.y - 1.0).abs() < 0.01 && xy.x.abs() < 0.01, "{xy}");
        assert_eq!(at.alt, Alt::World(16.0));
    }

    #[test]
    fn refusals_name_the_field() {
        let o = GeoOrigin::default();
        let mut bad = item(
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            MavFrame::MAV_FRAME_LOCAL_NED,
            0,
            0,
            5.0,
        );
        assert_eq!(
            MissionItem::from_raw(bad.clone(), &o),
            Err(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME)
        );
        bad.frame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
        bad.z = f32::NAN;
        assert_eq!(
            MissionItem::from_raw(bad.clone(), &o),
            Err(MavMissionResult::MAV_MISSION_INVALID_PARAM7)
        );
        bad.z = 5.0;
        bad.param1 = f32::INFINITY;
        assert_eq!(
            MissionItem::from_raw(bad.clone(), &o),
            Err(MavMissionResult::MAV_MISSION_INVALID_PARAM1)
        );
        bad.param1 = 0.0;
        bad.x = 950_000_000;
        assert_eq!(
            MissionItem::from_raw(bad.clone(), &o),
            Err(MavMissionResult::MAV_MISSION_INVALID_PARAM5_X)
        );
        bad.x = 0;
        bad.command = MavCmd::MAV_CMD_DO_SET_SERVO;
        assert_eq!(
            MissionItem::from_raw(bad, &o),
            Err(MavMissionResult::MAV_MISSION_UNSUPPORTED)
        );
    }

    #[test]
    fn current_item_and_land_start() {
        let o = GeoOrigin::default();
        let mk = |c| {
            MissionItem::from_raw(
                item(c, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT, 0, 0, 3.0),
                &o,
            )
            .unwrap()
        };
        let mut m = Mission::new();
        assert_eq!(m.current(), 0);
        m.replace(vec![
            mk(MavCmd::MAV_CMD_NAV_TAKEOFF),
            mk(MavCmd::MAV_CMD_DO_LAND_START),
            mk(MavCmd::MAV_CMD_NAV_LAND),
        ]);
        assert_eq!(m.current(), 1);
        assert_eq!(m.land_start(), Some(2));
        assert!(m.set_current(3));
        assert!(!m.set_current(4));
        assert_eq!(m.current(), 3);
        assert!(m.set_current(0));
        assert_eq!(m.current(), 1);
    }
}
