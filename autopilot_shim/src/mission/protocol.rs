//! The MAVLink mission protocol as ArduPilot's `MissionItemProtocol` answers it, for one
//! vehicle: upload (MISSION_COUNT → MISSION_REQUEST_INT … → MISSION_ACK), download
//! (MISSION_REQUEST_LIST → MISSION_COUNT, MISSION_REQUEST_INT → MISSION_ITEM_INT),
//! MISSION_CLEAR_ALL and MISSION_SET_CURRENT. Item 0 is home. The float forms
//! (MISSION_REQUEST, MISSION_ITEM) are answered too. Fence and rally lists
//! (`mission_type` 1 and 2) are answered as empty: this vehicle stores neither.
//!
//! One upload at a time, as ArduPilot: a new MISSION_COUNT restarts it; the next item is
//! asked for again after [`RESEND_US`] of silence, and the upload is dropped after
//! [`UPLOAD_TIMEOUT_US`]. An item that cannot be flown ends the upload with the
//! MAV_MISSION_RESULT saying why, and the stored mission is left as it was.

// MAV_FRAME_GLOBAL_INT / _RELATIVE_ALT_INT and MISSION_ITEM are deprecated in MAVLink but
// still what ArduPilot, MAVProxy, QGroundControl and WPL files use.
#![allow(deprecated)]

use ::mavlink::dialects::ardupilotmega::{
    MavCmd, MavFrame, MavMessage, MavMissionResult, MavMissionType, MISSION_ACK_DATA,
    MISSION_COUNT_DATA, MISSION_CURRENT_DATA, MISSION_ITEM_DATA, MISSION_ITEM_INT_DATA,
    MISSION_REQUEST_INT_DATA,
};
use ::mavlink::MavHeader;

use super::{MissionItem, MAX_ITEMS};
use crate::mavlink::streams::GeoOrigin;
use crate::mavlink::{addressed_to_us, Severity};
use crate::Autopilot;

/// Silence after which the next item is asked for again, µs (ArduPilot: 1 s).
pub const RESEND_US: u64 = 1_000_000;
/// Silence after which an upload is abandoned, µs (ArduPilot: 8 s).
pub const UPLOAD_TIMEOUT_US: u64 = 8_000_000;

#[derive(Debug, Clone)]
struct Upload {
    count: u16,
    next: u16,
    items: Vec<MissionItem>,
    partner: (u8, u8),
    last_us: u64,
    int: bool,
}

/// The protocol state of one vehicle: the upload in progress, if any.
#[derive(Debug, Clone, Default)]
pub struct MissionProtocol {
    upload: Option<Upload>,
}

fn ack(partner: (u8, u8), t: MavMissionType, result: MavMissionResult) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: partner.0,
        target_component: partner.1,
        mavtype: result,
        mission_type: t,
        ..Default::default()
    })
}

fn request(partner: (u8, u8), seq: u16, int: bool) -> MavMessage {
    if int {
        MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: partner.0,
            target_component: partner.1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        })
    } else {
        #[allow(deprecated)]
        MavMessage::MISSION_REQUEST(::mavlink::dialects::ardupilotmega::MISSION_REQUEST_DATA {
            seq,
            target_system: partner.0,
            target_component: partner.1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        })
    }
}

/// MISSION_CURRENT for `ap`'s mission (seq, total items including home, as ArduPilot).
pub fn mission_current(ap: &Autopilot) -> MavMessage {
    let m = ap.mission();
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq: m.current(),
        total: u16::try_from(m.len() + 1).unwrap_or(u16::MAX),
        ..Default::default()
    })
}

/// A float MISSION_ITEM as the MISSION_ITEM_INT it stands for (degrees → degE7 for
/// global frames); `None` for a non-finite latitude or longitude.
#[allow(deprecated)]
fn item_from_float(i: &MISSION_ITEM_DATA) -> Result<MISSION_ITEM_INT_DATA, MavMissionResult> {
    let global = matches!(
        i.frame,
        MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
    );
    let conv = |v: f32, err| {
        if !v.is_finite() {
            Err(err)
        } else if global {
            let e7 = (f64::from(v) * 1e7).round();
            if e7.abs() > f64::from(i32::MAX) {
                Err(err)
            } else {
                Ok(e7 as i32)
            }
        } else {
            Ok(v.round() as i32)
        }
    };
    Ok(MISSION_ITEM_INT_DATA {
        param1: i.param1,
        param2: i.param2,
        param3: i.param3,
        param4: i.param4,
        x: conv(i.x, MavMissionResult::MAV_MISSION_INVALID_PARAM5_X)?,
        y: conv(i.y, MavMissionResult::MAV_MISSION_INVALID_PARAM6_Y)?,
        z: i.z,
        seq: i.seq,
        command: i.command,
        target_system: i.target_system,
        target_component: i.target_component,
        frame: match i.frame {
            MavFrame::MAV_FRAME_GLOBAL => MavFrame::MAV_FRAME_GLOBAL_INT,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT => MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            f => f,
        },
        current: i.current,
        autocontinue: i.autocontinue,
        mission_type: i.mission_type,
    })
}

#[allow(deprecated)]
fn item_to_float(i: &MISSION_ITEM_INT_DATA) -> MavMessage {
    let global = matches!(
        i.frame,
        MavFrame::MAV_FRAME_GLOBAL_INT | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    );
    let conv = |v: i32| {
        if global {
            (f64::from(v) * 1e-7) as f32
        } else {
            v as f32
        }
    };
    MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
        param1: i.param1,
        param2: i.param2,
        param3: i.param3,
        param4: i.param4,
        x: conv(i.x),
        y: conv(i.y),
        z: i.z,
        seq: i.seq,
        command: i.command,
        target_system: i.target_system,
        target_component: i.target_component,
        frame: match i.frame {
            MavFrame::MAV_FRAME_GLOBAL_INT => MavFrame::MAV_FRAME_GLOBAL,
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            f => f,
        },
        current: i.current,
        autocontinue: i.autocontinue,
        mission_type: i.mission_type,
    })
}

/// Item `seq` as the vehicle reports it: 0 is home (GLOBAL, altitude AMSL; zeros before
/// home is set), the others as uploaded.
pub fn item_for_download(
    ap: &Autopilot,
    seq: u16,
    partner: (u8, u8),
    origin: &GeoOrigin,
) -> Option<MISSION_ITEM_INT_DATA> {
    let mission = ap.mission();
    let mut item = if seq == 0 {
        let (x, y, z) = match ap.home() {
            Some(h) => {
                let (lat, lon, alt_mm) = origin.to_mavlink(h);
                (lat, lon, alt_mm as f32 / 1000.0)
            }
            None => (0, 0, 0.0),
        };
        MISSION_ITEM_INT_DATA {
            x,
            y,
            z,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            frame: MavFrame::MAV_FRAME_GLOBAL_INT,
            autocontinue: 1,
            ..Default::default()
        }
    } else {
        mission.get(seq)?.raw.clone()
    };
    item.seq = seq;
    item.target_system = partner.0;
    item.target_component = partner.1;
    item.current = u8::from(seq == mission.current());
    item.mission_type = MavMissionType::MAV_MISSION_TYPE_MISSION;
    Some(item)
}

impl MissionProtocol {
    /// A protocol with no transfer in progress.
    pub fn new() -> MissionProtocol {
        MissionProtocol::default()
    }

    /// Whether an upload is in progress.
    pub fn uploading(&self) -> bool {
        self.upload.is_some()
    }

    /// Handles `msg` if it is a mission-protocol message: `Some(replies)`, else `None`.
    #[allow(deprecated)] // MISSION_REQUEST / MISSION_ITEM: still sent by older GCSs
    pub fn handle(
        &mut self,
        ap: &mut Autopilot,
        header: &MavHeader,
        msg: &MavMessage,
        origin: &GeoOrigin,
    ) -> Option<Vec<MavMessage>> {
        let partner = (header.system_id as u8, header.component_id);
        let now = ap.time_us();
        let out = match msg {
            MavMessage::MISSION_REQUEST_LIST(r) => {
                if !addressed_to_us(ap, r.target_system, r.target_component) {
                    return Some(Vec::new());
                }
                let count = if r.mission_type == MavMissionType::MAV_MISSION_TYPE_MISSION {
                    u16::try_from(ap.mission().len() + 1).unwrap_or(u16::MAX)
                } else {
                    0
                };
                vec![MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                    count,
                    target_system: partner.0,
                    target_component: partner.1,
                    mission_type: r.mission_type,
                    ..Default::default()
                })]
            }
            MavMessage::MISSION_REQUEST_INT(r) => {
                if !addressed_to_us(ap, r.target_system, r.target_component) {
                    return Some(Vec::new());
                }
                self.download(ap, r.seq, r.mission_type, partner, origin, true)
            }
            MavMessage::MISSION_REQUEST(r) => {
                if !addressed_to_us(ap, r.target_system, r.target_component) {
                    return Some(Vec::new());
                }
                self.download(ap, r.seq, r.mission_type, partner, origin, false)
            }
            MavMessage::MISSION_COUNT(c) => {
                if !addressed_to_us(ap, c.target_system, c.target_component) {
                    return Some(Vec::new());
                }
                self.start_upload(ap, c, partner, now)
            }
            MavMessage::MISSION_ITEM_INT(i) => {
                if !addressed_to_us(ap, i.target_system, i.target_component) {
                    return Some(Vec::new());
                }
                self.receive(ap, Ok(i.clone()), true, partner, origin, now)
            }
            MavMessage::MISSION_ITEM(i) => {
                if !addressed_to_us(ap, i.target_system, i.target_component) {
                    return Some(Vec::new());
                }
                self.receive(
                    ap,
                    item_from_float(i).map_err(|e| (i.seq, e)),
                    false,
                    partner,
                    origin,
                    now,
                )
            }
            MavMessage::MISSION_CLEAR_ALL(c) => {
                if !addressed_to_us(ap, c.target_system, c.target_component) {
                    return Some(Vec::new());
                }
                let result = if c.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
                    MavMissionResult::MAV_MISSION_ACCEPTED
                } else if ap.clear_mission().is_ok() {
                    self.upload = None;
                    MavMissionResult::MAV_MISSION_ACCEPTED
                } else {
                    MavMissionResult::MAV_MISSION_DENIED
                };
                vec![ack(partner, c.mission_type, result)]
            }
            MavMessage::MISSION_SET_CURRENT(s) => {
                if !addressed_to_us(ap, s.target_system, s.target_component) {
                    return Some(Vec::new());
                }
                if !ap.set_mission_current(s.seq) {
                    ap.say(Severity::Warning, &format!("Mission: no item {}", s.seq));
                }
                vec![mission_current(ap)]
            }
            // the GCS's ACK at the end of a download needs no answer
            MavMessage::MISSION_ACK(_) => Vec::new(),
            _ => return None,
        };
        Some(out)
    }

    fn download(
        &self,
        ap: &Autopilot,
        seq: u16,
        t: MavMissionType,
        partner: (u8, u8),
        origin: &GeoOrigin,
        int: bool,
    ) -> Vec<MavMessage> {
        let item = (t == MavMissionType::MAV_MISSION_TYPE_MISSION)
            .then(|| item_for_download(ap, seq, partner, origin))
            .flatten();
        match item {
            Some(i) if int => vec![MavMessage::MISSION_ITEM_INT(i)],
            Some(i) => vec![item_to_float(&i)],
            None => vec![ack(
                partner,
                t,
                MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
            )],
        }
    }

    fn start_upload(
        &mut self,
        ap: &mut Autopilot,
        c: &MISSION_COUNT_DATA,
        partner: (u8, u8),
        now: u64,
    ) -> Vec<MavMessage> {
        if c.mission_type != MavMissionType::MAV_MISSION_TYPE_MISSION {
            let r = if c.count == 0 {
                MavMissionResult::MAV_MISSION_ACCEPTED
            } else {
                MavMissionResult::MAV_MISSION_UNSUPPORTED
            };
            return vec![ack(partner, c.mission_type, r)];
        }
        if usize::from(c.count) > MAX_ITEMS + 1 {
            ap.say(
                Severity::Warning,
                &format!("Mission: {} items, at most {}", c.count, MAX_ITEMS + 1),
            );
            return vec![ack(
                partner,
                c.mission_type,
                MavMissionResult::MAV_MISSION_NO_SPACE,
            )];
        }
        if c.count <= 1 {
            // nothing besides (perhaps) home: an empty mission
            self.upload = None;
            return vec![ack(
                partner,
                c.mission_type,
                match ap.replace_mission(Vec::new()) {
                    Ok(()) => MavMissionResult::MAV_MISSION_ACCEPTED,
                    Err(_) => MavMissionResult::MAV_MISSION_DENIED,
                },
            )];
        }
        self.upload = Some(Upload {
            count: c.count,
            next: 0,
            items: Vec::with_capacity(usize::from(c.count)),
            partner,
            last_us: now,
            int: true,
        });
        vec![request(partner, 0, true)]
    }

    fn receive(
        &mut self,
        ap: &mut Autopilot,
        item: Result<MISSION_ITEM_INT_DATA, (u16, MavMissionResult)>,
        int: bool,
        partner: (u8, u8),
        origin: &GeoOrigin,
        now: u64,
    ) -> Vec<MavMessage> {
        let t = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let Some(up) = self.upload.as_mut().filter(|u| u.partner == partner) else {
            // no upload from this sender: nothing to add the item to
            return Vec::new();
        };
        up.int = int;
        up.last_us = now;
        let next = up.next;
        let raw = match item {
            Ok(raw) => raw,
            Err((seq, e)) if seq == next => {
                self.upload = None;
                return vec![ack(partner, t, e)];
            }
            Err(_) => return vec![request(partner, next, int)],
        };
        if raw.seq != next {
            // a repeat or an item ahead: ask again for the one expected
            return vec![request(partner, next, int)];
        }
        if raw.mission_type != t {
            self.upload = None;
            return vec![ack(
                partner,
                t,
                MavMissionResult::MAV_MISSION_INVALID_SEQUENCE,
            )];
        }
        // item 0 is home: it takes its slot but is not stored (home is the vehicle's)
        if raw.seq > 0 {
            match MissionItem::from_raw(raw, origin) {
                Ok(i) => up.items.push(i),
                Err(e) => {
                    self.upload = None;
                    ap.say(
                        Severity::Warning,
                        &format!("Mission: item {next} refused ({e:?})"),
                    );
                    return vec![ack(partner, t, e)];
                }
            }
        }
        up.next += 1;
        if up.next < up.count {
            return vec![request(partner, up.next, int)];
        }
        let items = std::mem::take(&mut up.items);
        self.upload = None;
        let n = items.len();
        let r = match ap.replace_mission(items) {
            Ok(()) => {
                ap.say(Severity::Info, &format!("Flight plan received ({n} items)"));
                MavMissionResult::MAV_MISSION_ACCEPTED
            }
            Err(why) => {
                ap.say(Severity::Warning, &why);
                MavMissionResult::MAV_MISSION_DENIED
            }
        };
        vec![ack(partner, t, r)]
    }

    /// Resends the pending request after [`RESEND_US`] of silence and abandons the upload
    /// after [`UPLOAD_TIMEOUT_US`]; call once per control tick.
    pub fn tick(&mut self, now_us: u64) -> Vec<MavMessage> {
        let Some(up) = self.upload.as_mut() else {
            return Vec::new();
        };
        let quiet = now_us.saturating_sub(up.last_us);
        if quiet >= UPLOAD_TIMEOUT_US {
            let partner = up.partner;
            self.upload = None;
            return vec![ack(
                partner,
                MavMissionType::MAV_MISSION_TYPE_MISSION,
                MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
            )];
        }
        if quiet >= RESEND_US {
            up.last_us = now_us;
            return vec![request(up.partner, up.next, up.int)];
        }
        Vec::new()
    }
}
