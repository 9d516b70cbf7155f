//! The vehicle endpoint's telemetry: stream contents against hand-computed values, rates
//! set by REQUEST_DATA_STREAM / SET_MESSAGE_INTERVAL, REQUEST_MESSAGE, GET_MESSAGE_INTERVAL.

#![allow(deprecated)] // REQUEST_DATA_STREAM & co.: deprecated in MAVLink, still sent by GCSs

mod support;

use ::mavlink::dialects::ardupilotmega::*;
use ::mavlink::MavHeader;
use autopilot_shim::endpoint::VehicleEndpoint;
use autopilot_shim::mavlink::streams::{self, GeoOrigin, Stream, EARTH_RADIUS_M};
use glam::DVec3;
use support::{QuadConfig, Rig};

const GCS: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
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

fn origin() -> GeoOrigin {
    GeoOrigin {
        lat_deg: 47.0,
        lon_deg: 8.0,
        alt_m: 400.0,
    }
}

/// Runs the rig for `secs`, polling the endpoint every loop; returns every message sent.
fn run(rig: &mut Rig, ep: &mut VehicleEndpoint, secs: f64) -> Vec<MavMessage> {
    let mut out = Vec::new();
    let n = (secs * 400.0).round() as usize;
    for _ in 0..n {
        rig.tick();
        let t = rig.ap.time_us();
        out.extend(ep.tick(&mut rig.ap, t));
    }
    out
}

fn count(msgs: &[MavMessage], id: u32) -> usize {
    use ::mavlink::Message;
    msgs.iter().filter(|m| m.message_id() == id).count()
}

/// A rate check over a window: `n` sends in `secs` at `hz` — the first send happens on the
/// first tick, later ones on the interval grid, so a window holds `secs·hz` or one more.
fn assert_rate(n: usize, secs: f64, hz: f64, what: &str) {
    let expect = (secs * hz).round() as usize;
    assert!(
        n == expect || n == expect + 1,
        "{what}: {n} sends in {secs} s, expected {expect} at {hz} Hz"
    );
}

fn cmd(command: MavCmd, p1: f32, p2: f32) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p1,
        param2: p2,
        command,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })
}

fn ack_of(replies: &[MavMessage]) -> (MavCmd, MavResult) {
    match replies.first() {
        Some(MavMessage::COMMAND_ACK(a)) => (a.command, a.result),
        other => panic!("expected a COMMAND_ACK first, got {other:?}"),
    }
}

#[test]
fn default_rates_are_four_hertz_for_position_and_one_hertz_for_status() {
    let mut rig = Rig::new(QuadConfig::default());
    let mut ep = VehicleEndpoint::new(origin());
    let msgs = run(&mut rig, &mut ep, 10.0);
    assert_rate(count(&msgs, 30), 10.0, 4.0, "ATTITUDE");
    assert_rate(count(&msgs, 33), 10.0, 4.0, "GLOBAL_POSITION_INT");
    assert_rate(count(&msgs, 1), 10.0, 1.0, "SYS_STATUS");
    assert_rate(count(&msgs, 245), 10.0, 1.0, "EXTENDED_SYS_STATE");
    assert_rate(count(&msgs, 147), 10.0, 1.0, "BATTERY_STATUS");
    // the rig drains the autopilot queue itself each loop
    assert_rate(
        count(&rig.messages, 0),
        10.0,
        1.0,
        "HEARTBEAT (from the autopilot)",
    );
    // home is set once the position estimate is good, before arming (as ArduCopter)
    assert!(
        count(&msgs, 242) >= 3,
        "HOME_POSITION at 0.5 Hz before arming"
    );
}

#[test]
fn request_data_stream_sets_and_stops_a_group() {
    let mut rig = Rig::new(QuadConfig::default());
    let mut ep = VehicleEndpoint::new(origin());
    #[allow(deprecated)]
    let req = |rate: u16, start: u8| {
        MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA {
            req_message_rate: rate,
            target_system: 1,
            target_component: 1,
            req_stream_id: MavDataStream::MAV_DATA_STREAM_POSITION,
            start_stop: start,
        })
    };
    assert!(
        ep.handle(&mut rig.ap, &GCS, &req(10, 1)).is_empty(),
        "no reply, as ArduPilot"
    );
    let msgs = run(&mut rig, &mut ep, 2.0);
    assert_rate(count(&msgs, 33), 2.0, 10.0, "GLOBAL_POSITION_INT at 10 Hz");
    assert_rate(count(&msgs, 32), 2.0, 10.0, "LOCAL_POSITION_NED at 10 Hz");
    assert_rate(count(&msgs, 30), 2.0, 4.0, "ATTITUDE untouched at 4 Hz");
    ep.handle(&mut rig.ap, &GCS, &req(10, 0));
    let msgs = run(&mut rig, &mut ep, 2.0);
    assert_eq!(count(&msgs, 33), 0);
    // for another system: ignored
    let mut other = req(50, 1);
    if let MavMessage::REQUEST_DATA_STREAM(r) = &mut other {
        r.target_system = 9;
    }
    ep.handle(&mut rig.ap, &GCS, &other);
    assert_eq!(ep.streams().interval_us(Stream::GlobalPositionInt), None);
}

#[test]
fn set_message_interval_accepts_denies_and_fails_as_specified() {
    let mut rig = Rig::new(QuadConfig::default());
    let mut ep = VehicleEndpoint::new(origin());
    let set = MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL;
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(set, 30.0, 50_000.0));
    assert_eq!(ack_of(&r), (set, MavResult::MAV_RESULT_ACCEPTED));
    let msgs = run(&mut rig, &mut ep, 1.0);
    assert_rate(count(&msgs, 30), 1.0, 20.0, "ATTITUDE at 20 Hz");
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(set, 30.0, -1.0));
    assert_eq!(ack_of(&r).1, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(count(&run(&mut rig, &mut ep, 1.0), 30), 0, "stopped");
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(set, 30.0, 0.0));
    assert_eq!(ack_of(&r).1, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(
        ep.streams().interval_us(Stream::Attitude),
        Some(250_000),
        "default"
    );
    for (p1, p2) in [
        (f32::NAN, 1e5),
        (30.0, f32::INFINITY),
        (30.0, -5.0),
        (30.5, 1e5),
        (-1.0, 1e5),
    ] {
        let r = ep.handle(&mut rig.ap, &GCS, &cmd(set, p1, p2));
        assert_eq!(ack_of(&r).1, MavResult::MAV_RESULT_DENIED, "({p1}, {p2})");
    }
    assert!(
        rig.ap
            .take_outgoing()
            .iter()
            .any(|m| { text_of(m).is_some_and(|t| t.contains("SET_MESSAGE_INTERVAL")) }),
        "a DENIED comes with a STATUSTEXT reason"
    );
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(set, 9999.0, 1e5));
    assert_eq!(
        ack_of(&r).1,
        MavResult::MAV_RESULT_FAILED,
        "not a streamed message"
    );
    // GET_MESSAGE_INTERVAL reports it back
    ep.handle(&mut rig.ap, &GCS, &cmd(set, 33.0, 125_000.0));
    let r = ep.handle(
        &mut rig.ap,
        &GCS,
        &cmd(MavCmd::MAV_CMD_GET_MESSAGE_INTERVAL, 33.0, 0.0),
    );
    assert_eq!(ack_of(&r).1, MavResult::MAV_RESULT_ACCEPTED);
    assert!(
        matches!(&r[1], MavMessage::MESSAGE_INTERVAL(m) if m.message_id == 33 && m.interval_us == 125_000)
    );
}

#[test]
fn request_message_answers_once_with_ack_first() {
    let mut rig = Rig::new(QuadConfig::default());
    let mut ep = VehicleEndpoint::new(origin());
    run(&mut rig, &mut ep, 1.0);
    let req = MavCmd::MAV_CMD_REQUEST_MESSAGE;
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(req, 148.0, 0.0));
    assert_eq!(ack_of(&r), (req, MavResult::MAV_RESULT_ACCEPTED));
    match &r[1] {
        MavMessage::AUTOPILOT_VERSION(v) => {
            assert_eq!(v.flight_sw_version >> 24, 4);
            assert!(v
                .capabilities
                .contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2));
        }
        other => panic!("expected AUTOPILOT_VERSION, got {other:?}"),
    }
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(req, 245.0, 0.0));
    assert!(
        matches!(&r[1], MavMessage::EXTENDED_SYS_STATE(e) if e.landed_state == MavLandedState::MAV_LANDED_STATE_ON_GROUND)
    );
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(req, 0.0, 0.0));
    assert!(matches!(&r[1], MavMessage::HEARTBEAT(h) if h.custom_mode == 0));
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(req, 242.0, 0.0));
    assert_eq!(
        ack_of(&r).1,
        MavResult::MAV_RESULT_ACCEPTED,
        "home is set before arming, once the position is good"
    );
    assert!(matches!(&r[1], MavMessage::HOME_POSITION(_)));
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(req, 132.0, 0.0));
    assert!(
        matches!(&r[1], MavMessage::DISTANCE_SENSOR(d) if d.current_distance == d.min_distance),
        "DISTANCE_SENSOR on the ground: below the rangefinder's minimum"
    );
    let r = ep.handle(&mut rig.ap, &GCS, &cmd(req, f32::NAN, 0.0));
    assert_eq!(ack_of(&r).1, MavResult::MAV_RESULT_DENIED);
    let r = ep.handle(
        &mut rig.ap,
        &GCS,
        &cmd(MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1.0, 0.0),
    );
    assert!(matches!(&r[1], MavMessage::AUTOPILOT_VERSION(_)));
}

#[test]
fn position_messages_match_the_flat_earth_projection() {
    let rig = Rig::new(QuadConfig::default());
    let mut s = rig.ap.status();
    s.position = DVec3::new(30.0, -40.0, 5.0); // 30 m east, 40 m south, 5 m up
    s.velocity = DVec3::new(1.0, 2.0, -0.5);
    s.home = Some(DVec3::new(0.0, 0.0, 1.0));
    s.euler = DVec3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2); // facing north
    let o = origin();
    let MavMessage::GLOBAL_POSITION_INT(g) = streams::global_position_int(&s, &o) else {
        panic!("not GLOBAL_POSITION_INT");
    };
    let dlat = (-40.0 / EARTH_RADIUS_M).to_degrees();
    let dlon = (30.0 / (EARTH_RADIUS_M * 47f64.to_radians().cos())).to_degrees();
    assert_eq!(g.lat, ((47.0 + dlat) * 1e7).round() as i32);
    assert_eq!(g.lon, ((8.0 + dlon) * 1e7).round() as i32);
    assert_eq!(g.alt, 405_000, "mm AMSL");
    assert_eq!(g.relative_alt, 4_000, "mm above home");
    assert_eq!((g.vx, g.vy, g.vz), (200, 100, 50), "cm/s north, east, down");
    assert_eq!(g.hdg, 0, "north");
    let MavMessage::LOCAL_POSITION_NED(l) = streams::local_position_ned(&s) else {
        panic!()
    };
    assert_eq!((l.x, l.y, l.z), (-40.0, 30.0, -5.0));
    let h = streams::home_position(&s, &o).expect("home set");
    assert!(
        matches!(h, MavMessage::HOME_POSITION(h) if h.latitude == 470_000_000 && h.altitude == 401_000 && h.z == -1.0)
    );
}

#[test]
fn attitude_is_reported_in_ned_frd() {
    let rig = Rig::new(QuadConfig::default());
    let mut s = rig.ap.status();
    // FLU roll 0.1 (right side down), FLU pitch 0.2 (nose down), ENU yaw 90° − 0.3 rad
    s.euler = DVec3::new(0.1, 0.2, std::f64::consts::FRAC_PI_2 - 0.3);
    s.gyro = DVec3::new(0.01, 0.02, 0.03);
    let MavMessage::ATTITUDE(a) = streams::attitude(&s) else {
        panic!()
    };
    assert!((a.roll - 0.1).abs() < 1e-6);
    assert!(
        (a.pitch + 0.2).abs() < 1e-6,
        "nose down is negative pitch in FRD"
    );
    assert!((a.yaw - 0.3).abs() < 1e-6, "clockwise from north");
    assert!((a.rollspeed - 0.01).abs() < 1e-7);
    assert!((a.pitchspeed + 0.02).abs() < 1e-7);
    assert!((a.yawspeed + 0.03).abs() < 1e-7);
}

#[test]
fn sys_status_reports_battery_and_the_prearm_bit() {
    let rig = Rig::new(QuadConfig::default());
    let mut s = rig.ap.status();
    s.battery_voltage_v = 12.345;
    s.battery_current_a = 15.5;
    s.battery_remaining_pct = Some(73.4);
    s.prearm_failure = None;
    let MavMessage::SYS_STATUS(ok) = streams::sys_status(&s) else {
        panic!()
    };
    assert_eq!(ok.voltage_battery, 12_345);
    assert_eq!(ok.current_battery, 1_550);
    assert_eq!(ok.battery_remaining, 73);
    let prearm = MavSysStatusSensor::MAV_SYS_STATUS_PREARM_CHECK;
    assert_eq!(prearm.bits(), 1 << 28);
    assert!(ok.onboard_control_sensors_present.contains(prearm));
    assert!(ok.onboard_control_sensors_health.contains(prearm));
    s.prearm_failure = Some("PreArm: waiting for position".into());
    s.position_ok = false;
    let MavMessage::SYS_STATUS(bad) = streams::sys_status(&s) else {
        panic!()
    };
    assert!(!bad.onboard_control_sensors_health.contains(prearm));
    assert!(!bad
        .onboard_control_sensors_health
        .contains(MavSysStatusSensor::MAV_SYS_STATUS_SENSOR_GPS));
    let MavMessage::BATTERY_STATUS(b) = streams::battery_status(&s) else {
        panic!()
    };
    assert_eq!(b.voltages[0], 12_345);
    assert_eq!(b.voltages[1], u16::MAX);
}

#[test]
fn a_guided_flight_reports_altitude_home_and_landed_state() {
    let mut rig = Rig::new(QuadConfig::default());
    let mut ep = VehicleEndpoint::new(origin());
    let msgs = run(&mut rig, &mut ep, 3.0);
    assert!(msgs.iter().any(|m| matches!(m, MavMessage::EXTENDED_SYS_STATE(e) if e.landed_state == MavLandedState::MAV_LANDED_STATE_ON_GROUND)));
    rig.ap
        .set_mode(autopilot_shim::Mode::Guided)
        .expect("GUIDED");
    rig.ap.arm(false).expect("arms");
    rig.ap.takeoff(2.0).expect("takeoff");
    let msgs = run(&mut rig, &mut ep, 10.0);
    let last_rel = msgs
        .iter()
        .rev()
        .find_map(|m| match m {
            MavMessage::GLOBAL_POSITION_INT(g) => Some(g.relative_alt),
            _ => None,
        })
        .expect("GLOBAL_POSITION_INT streamed");
    // the model's estimate holds 2 m within a few centimetres once settled
    assert!((last_rel - 2000).abs() < 150, "relative_alt {last_rel} mm");
    assert!(
        msgs.iter()
            .any(|m| matches!(m, MavMessage::HOME_POSITION(_))),
        "home streamed once set"
    );
    assert!(
        msgs.iter().rev().find_map(|m| match m {
            MavMessage::EXTENDED_SYS_STATE(e) => Some(e.landed_state),
            _ => None,
        }) == Some(MavLandedState::MAV_LANDED_STATE_IN_AIR)
    );
}
