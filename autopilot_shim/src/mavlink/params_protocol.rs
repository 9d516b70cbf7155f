//! The MAVLink parameter protocol over the [`crate::params`] table: every parameter is a
//! REAL32, indexed in table order.

use ::mavlink::dialects::ardupilotmega::{
    MavMessage, MavParamType, PARAM_REQUEST_READ_DATA, PARAM_SET_DATA, PARAM_VALUE_DATA,
};

use super::Severity;
use crate::params::Params;
use crate::Autopilot;

fn value_msg(p: &Params, index: usize) -> Option<MavMessage> {
    let (name, value, _) = p.at(index)?;
    Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: value as f32,
        param_count: p.count() as u16,
        param_index: index as u16,
        param_id: name.into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }))
}

fn id_to_str(id: &[u8; 16]) -> String {
    let end = id.iter().position(|b| *b == 0).unwrap_or(16);
    String::from_utf8_lossy(&id[..end]).into_owned()
}

/// PARAM_REQUEST_LIST: every PARAM_VALUE.
pub fn request_list(ap: &mut Autopilot) -> Vec<MavMessage> {
    let p = ap.params();
    (0..p.count()).filter_map(|i| value_msg(p, i)).collect()
}

/// PARAM_REQUEST_READ by index (≥ 0) or by name (index −1).
pub fn request_read(ap: &mut Autopilot, r: &PARAM_REQUEST_READ_DATA) -> Vec<MavMessage> {
    let index = if r.param_index >= 0 {
        Some(r.param_index as usize)
    } else {
        Params::index_of(&id_to_str(&r.param_id))
    };
    match index.and_then(|i| value_msg(ap.params(), i)) {
        Some(m) => vec![m],
        None => {
            let name = id_to_str(&r.param_id);
            ap.say(Severity::Warning, &format!("Param {name} not found"));
            Vec::new()
        }
    }
}

/// PARAM_SET: set (range-checked) and echo the value now in force; a refused value leaves
/// the old one, echoes it, and says why in a STATUSTEXT.
pub fn set(ap: &mut Autopilot, s: &PARAM_SET_DATA) -> Vec<MavMessage> {
    let name = id_to_str(&s.param_id);
    let Some(index) = Params::index_of(&name) else {
        ap.say(Severity::Warning, &format!("Param {name} not found"));
        return Vec::new();
    };
    if let Err(e) = ap.set_param(&name, s.param_value as f64) {
        ap.say(Severity::Warning, &format!("Param set refused: {e}"));
    }
    value_msg(ap.params(), index).into_iter().collect()
}
