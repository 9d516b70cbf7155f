//! Robustness of the receive path and the endpoint's handlers: random bytes, truncated
//! frames, bad CRCs, unknown command ids, non-finite parameters, other system ids; and the
//! RC override's effect and timeout on a flying vehicle.

#![allow(deprecated)] // REQUEST_DATA_STREAM & co.: deprecated in MAVLink, still sent by GCSs

mod support;

use ::mavlink::dialects::ardupilotmega::*;
use ::mavlink::{MavHeader, MavlinkVersion, Message};
use autopilot_shim::endpoint::{unsupported_command_ack, VehicleEndpoint};
use autopilot_shim::mavlink::streams::GeoOrigin;
use autopilot_shim::transport::{Incoming, StreamDecoder};
use autopilot_shim::Mode;
use proptest::prelude::*;
use support::{QuadConfig, Rig};

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 7,
};

/// The text of a STATUSTEXT.
fn text_of(m: &MavMessage) -> Option<String> {
    match m {
        MavMessage::STATUSTEXT(s) => Some(
            String::from_utf8_lossy(s.text.as_ref())
                .trim_end_matches('\0')
                .to_string(),
        ),
        _ => None,
    }
}

fn encode(version: MavlinkVersion, msg: &MavMessage) -> Vec<u8> {
    let mut v = Vec::new();
    ::mavlink::write_versioned_msg(&mut v, version, GCS, msg).expect("encodes");
    v
}

fn messages(incoming: &[Incoming]) -> Vec<MavMessage> {
    incoming
        .iter()
        .filter_map(|i| match i {
            Incoming::Message { message, .. } => Some(message.clone()),
            Incoming::Undecodable { .. } => None,
        })
        .collect()
}

fn arm_cmd(target_system: u8) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: 1.0,
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        target_system,
        target_component: 1,
        ..Default::default()
    })
}

#[test]
fn both_mavlink_versions_decode_and_split_frames_reassemble() {
    let msg = arm_cmd(1);
    for version in [MavlinkVersion::V1, MavlinkVersion::V2] {
        let bytes = encode(version, &msg);
        let mut d = StreamDecoder::new();
        for cut in 1..bytes.len() {
            let first = d.feed(&bytes[..cut]);
            assert!(
                first.is_empty(),
                "no message from a truncated frame ({cut} bytes)"
            );
            let rest = d.feed(&bytes[cut..]);
            assert_eq!(
                messages(&rest),
                vec![msg.clone()],
                "{version:?} split at {cut}"
            );
        }
    }
}

#[test]
fn a_bad_crc_drops_the_frame_and_the_next_one_still_decodes() {
    let msg = arm_cmd(1);
    let mut bad = encode(MavlinkVersion::V2, &msg);
    let n = bad.len();
    bad[n - 1] ^= 0x5a;
    let good = encode(MavlinkVersion::V2, &msg);
    let mut d = StreamDecoder::new();
    let mut all = d.feed(&bad);
    all.extend(d.feed(&good));
    assert_eq!(messages(&all), vec![msg]);
}

/// A COMMAND_LONG frame with a command id the dialect has no name for.
fn unknown_command_frame(command: u16) -> Vec<u8> {
    let placeholder = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: 1.0,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        target_system: 1,
        target_component: 1,
        confirmation: 1,
        ..Default::default()
    });
    let mut b = encode(MavlinkVersion::V2, &placeholder);
    let len = usize::from(b[1]);
    b[10 + 28..10 + 30].copy_from_slice(&command.to_le_bytes());
    let crc = ::mavlink::calculate_crc(&b[1..10 + len], MavMessage::extra_crc(76));
    b[10 + len..12 + len].copy_from_slice(&crc.to_le_bytes());
    b
}

#[test]
fn an_unknown_command_id_gets_unsupported_with_its_own_id() {
    let rig = Rig::new(QuadConfig::default());
    let mut d = StreamDecoder::new();
    let got = d.feed(&unknown_command_frame(55_555));
    let [Incoming::Undecodable {
        message_id,
        payload,
        ..
    }] = got.as_slice()
    else {
        panic!("expected one undecodable frame, got {got:?}");
    };
    assert_eq!(*message_id, 76);
    let ack = unsupported_command_ack(&rig.ap, *message_id, payload, 3).expect("answered");
    // decode the ACK frame back: it is CRC-valid, carries 55555 and UNSUPPORTED (3)
    let mut d2 = StreamDecoder::new();
    let back = d2.feed(&ack);
    let [Incoming::Undecodable {
        message_id: 77,
        payload,
        header,
        ..
    }] = back.as_slice()
    else {
        panic!("expected a COMMAND_ACK with an unnamed command, got {back:?}");
    };
    assert_eq!(u16::from_le_bytes([payload[0], payload[1]]), 55_555);
    assert_eq!(payload[2], MavResult::MAV_RESULT_UNSUPPORTED as u8);
    assert_eq!(
        (header.system_id, header.component_id, header.sequence),
        (1, 1, 3)
    );
    // a known-but-unimplemented command goes through the typed path: UNSUPPORTED too
    let mut rig = rig;
    let mut ep = VehicleEndpoint::new(GeoOrigin::default());
    let r = ep.handle(
        &mut rig.ap,
        &GCS,
        &MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_DO_PARACHUTE,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }),
    );
    assert!(
        matches!(r.as_slice(), [MavMessage::COMMAND_ACK(a)] if a.result == MavResult::MAV_RESULT_UNSUPPORTED && a.command == MavCmd::MAV_CMD_DO_PARACHUTE)
    );
}

#[test]
fn takeoff_while_disarmed_and_commands_for_others() {
    let mut rig = Rig::new(QuadConfig::default());
    rig.run_for(2.0);
    let mut ep = VehicleEndpoint::new(GeoOrigin::default());
    rig.ap.set_mode(Mode::Guided).expect("GUIDED");
    let r = ep.handle(
        &mut rig.ap,
        &GCS,
        &MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param7: 2.0,
            command: MavCmd::MAV_CMD_NAV_TAKEOFF,
            target_system: 1,
            target_component: 0,
            ..Default::default()
        }),
    );
    assert!(
        matches!(r.as_slice(), [MavMessage::COMMAND_ACK(a)] if a.result == MavResult::MAV_RESULT_FAILED)
    );
    assert!(
        ep.handle(&mut rig.ap, &GCS, &arm_cmd(42)).is_empty(),
        "another system's command"
    );
    assert!(!rig.ap.armed());
    let r = ep.handle(&mut rig.ap, &GCS, &arm_cmd(1));
    assert!(
        matches!(r.as_slice(), [MavMessage::COMMAND_ACK(a)] if a.result == MavResult::MAV_RESULT_ACCEPTED)
    );
}

fn rc(ch3: u16) -> MavMessage {
    MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA {
        chan1_raw: 1500,
        chan2_raw: 1500,
        chan3_raw: ch3,
        chan4_raw: 1500,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })
}

#[test]
fn rc_throttle_override_climbs_in_alt_hold_and_lapses_after_three_seconds() {
    let mut rig = Rig::new(QuadConfig::default());
    rig.guided_takeoff(3.0);
    let mut ep = VehicleEndpoint::new(GeoOrigin::default());
    rig.ap.set_mode(Mode::AltHold).expect("ALT_HOLD");
    ep.handle(&mut rig.ap, &GCS, &rc(2000)); // full throttle: climb at PILOT_SPEED_UP
    let mut texts = Vec::new();
    let mut vz_at = |rig: &mut Rig, ep: &mut VehicleEndpoint, secs: f64| {
        for _ in 0..(secs * 400.0) as usize {
            rig.tick();
            let t = rig.ap.time_us();
            texts.extend(ep.tick(&mut rig.ap, t).iter().filter_map(text_of));
        }
        rig.quad.velocity().z
    };
    let climbing = vz_at(&mut rig, &mut ep, 2.0);
    // PILOT_SPEED_UP 250 cm/s; after 2 s at PILOT_ACCEL_Z 2.5 m/s² the climb is near it
    assert!(climbing > 1.5, "climb {climbing} m/s with full throttle");
    assert!(ep.rc_override().active());
    // no more overrides: released at 3 s, back to the SITL receiver's throttle low, so
    // ALT_HOLD descends (as SITL without `rc 3 1500`)
    let after = vz_at(&mut rig, &mut ep, 2.0);
    assert!(!ep.rc_override().active(), "override lapsed");
    assert!(
        after < -0.5,
        "descending with the throttle low, v_z {after} m/s"
    );
    assert!(texts.iter().any(|t| t.contains("RC override timed out")));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_bytes_never_panic_and_decoding_continues(noise in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut rig = Rig::new(QuadConfig::default());
        let mut ep = VehicleEndpoint::new(GeoOrigin::default());
        let mut d = StreamDecoder::new();
        for i in d.feed(&noise) {
            if let Incoming::Message { header, message, .. } = i {
                let _ = ep.handle(&mut rig.ap, &header, &message);
            }
        }
        // after the noise, clean frames still get through (a false start in the noise can
        // claim up to 280 bytes, so send more than that)
        let good = encode(MavlinkVersion::V2, &arm_cmd(1));
        let bytes: Vec<u8> = std::iter::repeat_n(good, 8).flatten().collect();
        let got = messages(&d.feed(&bytes));
        prop_assert!(!got.is_empty());
    }

    #[test]
    fn any_parameters_get_exactly_one_ack_with_the_same_command(
        which in 0usize..9,
        params in proptest::array::uniform7(prop_oneof![
            any::<f32>(),
            Just(f32::NAN),
            Just(f32::INFINITY),
            Just(f32::NEG_INFINITY),
            -1.0e6f32..1.0e6,
        ]),
    ) {
        let commands = [
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL,
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            MavCmd::MAV_CMD_NAV_LAND,
            MavCmd::MAV_CMD_DO_SET_MODE,
            MavCmd::MAV_CMD_DO_SET_SERVO,
        ];
        let mut rig = Rig::new(QuadConfig::default());
        rig.run_for(0.5);
        let mut ep = VehicleEndpoint::new(GeoOrigin::default());
        let c = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: params[0], param2: params[1], param3: params[2], param4: params[3],
            param5: params[4], param6: params[5], param7: params[6],
            command: commands[which],
            target_system: 1,
            target_component: 1,
            confirmation: 0,
        });
        let replies = ep.handle(&mut rig.ap, &GCS, &c);
        let acks: Vec<_> = replies.iter().filter_map(|m| match m {
            MavMessage::COMMAND_ACK(a) => Some(a.command),
            _ => None,
        }).collect();
        prop_assert_eq!(acks, vec![commands[which]]);
        prop_assert!(matches!(replies[0], MavMessage::COMMAND_ACK(_)), "the ACK comes first");
        // and the endpoint keeps serving
        for _ in 0..200 {
            rig.tick();
            let t = rig.ap.time_us();
            let _ = ep.tick(&mut rig.ap, t);
        }
        let r = ep.handle(&mut rig.ap, &GCS, &MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: 30.0,
            command: MavCmd::MAV_CMD_REQUEST_MESSAGE,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }));
        prop_assert!(matches!(r.get(1), Some(MavMessage::ATTITUDE(_))));
    }

    #[test]
    fn rc_override_with_any_values_keeps_the_sticks_in_range(ch in proptest::array::uniform4(any::<u16>())) {
        let mut rig = Rig::new(QuadConfig::default());
        let mut ep = VehicleEndpoint::new(GeoOrigin::default());
        let m = MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA {
            chan1_raw: ch[0], chan2_raw: ch[1], chan3_raw: ch[2], chan4_raw: ch[3],
            target_system: 1, target_component: 1, ..Default::default()
        });
        prop_assert!(ep.handle(&mut rig.ap, &GCS, &m).is_empty());
        let p = ep.rc_override().pilot_input();
        prop_assert!((-1.0..=1.0).contains(&p.roll) && (-1.0..=1.0).contains(&p.pitch));
        prop_assert!((-1.0..=1.0).contains(&p.yaw) && (0.0..=1.0).contains(&p.throttle));
    }
}
