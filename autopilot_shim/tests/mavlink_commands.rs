//! The MAVLink command interface: COMMAND_ACK results, addressing, parameters, HEARTBEAT,
//! and property tests that no message content can panic the autopilot.

// SET_MODE and the BODY_*_NED frames are deprecated in MAVLink but still what ArduCopter
// clients send; the tests exercise them.
#![allow(deprecated)]

mod support;

use ::mavlink::dialects::ardupilotmega::*;
use autopilot_shim::hal::SensorInput;
use autopilot_shim::params::Params;
use autopilot_shim::{Autopilot, Mode};
use proptest::prelude::*;
use support::{QuadConfig, Rig};

fn ack_result(replies: &[MavMessage]) -> MavResult {
    match replies {
        [MavMessage::COMMAND_ACK(a)] => a.result,
        other => panic!("expected one COMMAND_ACK, got {other:?}"),
    }
}

fn settled_rig() -> Rig {
    let mut rig = Rig::new(QuadConfig::default());
    rig.run_for(2.0);
    rig
}

fn set_mode_cmd(rig: &mut Rig, mode: f32) -> MavResult {
    ack_result(&rig.command(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, mode, 0.0, 0.0, 0.0, 0.0, 0.0],
    ))
}

#[test]
fn arm_refusal_is_failed_with_a_statustext_reason() {
    let mut rig = settled_rig();
    // STABILIZE with the throttle stick at mid: ArduCopter refuses
    rig.ap.set_pilot_input(autopilot_shim::PilotInput::CENTRED);
    let r = ack_result(&rig.command(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ));
    assert_eq!(r, MavResult::MAV_RESULT_FAILED);
    assert!(rig.texts().iter().any(|t| t == "Arm: Throttle too high"));
    assert!(!rig.ap.armed());
    // forced (param2 = 21196) arms anyway
    let r = ack_result(&rig.command(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ));
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    assert!(rig.ap.armed());
}

#[test]
fn guided_takeoff_land_through_commands() {
    let mut rig = settled_rig();
    // takeoff before GUIDED/arming fails
    let r = ack_result(&rig.command(
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 5.0],
    ));
    assert_eq!(r, MavResult::MAV_RESULT_FAILED);
    assert_eq!(set_mode_cmd(&mut rig, 4.0), MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(rig.ap.mode(), Mode::Guided);
    let r = ack_result(&rig.command(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ));
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    let r = ack_result(&rig.command(
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 4.0],
    ));
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    rig.run_for(8.0);
    assert!(
        (rig.quad.position().z - 4.0).abs() < 0.3,
        "{}",
        rig.quad.position()
    );
    // disarm in flight refused unless forced
    let r = ack_result(&rig.command(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ));
    assert_eq!(r, MavResult::MAV_RESULT_FAILED);
    // BODY_OFFSET_NED: 3 m forward (heading east at start) and 1 m up
    let target = SET_POSITION_TARGET_LOCAL_NED_DATA {
        x: 3.0,
        y: 0.0,
        z: -1.0,
        type_mask: PositionTargetTypemask::from_bits_truncate(0b0000_1111_1111_1000),
        target_system: 1,
        target_component: 1,
        coordinate_frame: MavFrame::MAV_FRAME_BODY_OFFSET_NED,
        ..Default::default()
    };
    let start = rig.quad.position();
    assert!(rig
        .send(&MavMessage::SET_POSITION_TARGET_LOCAL_NED(target))
        .is_empty());
    rig.run_for(10.0);
    let moved = rig.quad.position() - start;
    assert!(
        (moved.x - 3.0).abs() < 0.4 && moved.y.abs() < 0.4 && (moved.z - 1.0).abs() < 0.3,
        "{moved}"
    );
    // LOCAL_NED: north 2, east 1, 3 m up → ENU (1, 2, 3)
    let target = SET_POSITION_TARGET_LOCAL_NED_DATA {
        x: 2.0,
        y: 1.0,
        z: -3.0,
        type_mask: PositionTargetTypemask::from_bits_truncate(0b0000_1111_1111_1000),
        target_system: 1,
        target_component: 0,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        ..Default::default()
    };
    rig.send(&MavMessage::SET_POSITION_TARGET_LOCAL_NED(target));
    rig.run_for(10.0);
    let p = rig.quad.position();
    assert!(
        (p.x - 1.0).abs() < 0.4 && (p.y - 2.0).abs() < 0.4 && (p.z - 3.0).abs() < 0.4,
        "{p}"
    );
    let r = ack_result(&rig.command(MavCmd::MAV_CMD_NAV_LAND, [0.0; 7]));
    assert_eq!(r, MavResult::MAV_RESULT_ACCEPTED);
    rig.run(30.0, |r| r.ap.armed());
    assert!(!rig.ap.armed());
}

#[test]
fn mode_changes_and_their_refusals() {
    let mut rig = settled_rig();
    assert_eq!(set_mode_cmd(&mut rig, 2.0), MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(rig.ap.mode(), Mode::AltHold);
    assert_eq!(
        set_mode_cmd(&mut rig, 3.0),
        MavResult::MAV_RESULT_FAILED,
        "AUTO without a mission"
    );
    assert_eq!(
        set_mode_cmd(&mut rig, 1.0),
        MavResult::MAV_RESULT_DENIED,
        "1 is not a copter mode"
    );
    assert_eq!(
        set_mode_cmd(&mut rig, f32::NAN),
        MavResult::MAV_RESULT_DENIED
    );
    // SET_MODE message → COMMAND_ACK for DO_SET_MODE
    #[allow(deprecated)]
    let m = MavMessage::SET_MODE(SET_MODE_DATA {
        custom_mode: 5,
        target_system: 1,
        base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    });
    match rig.send(&m).as_slice() {
        [MavMessage::COMMAND_ACK(a)] => {
            assert_eq!(a.command, MavCmd::MAV_CMD_DO_SET_MODE);
            assert_eq!(a.result, MavResult::MAV_RESULT_ACCEPTED);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(rig.ap.mode(), Mode::Loiter);
    // without a position estimate, position modes are temporarily rejected
    let mut blind = Rig::new(QuadConfig {
        fix_enabled: false,
        ..QuadConfig::default()
    });
    blind.run_for(2.0);
    assert_eq!(
        set_mode_cmd(&mut blind, 4.0),
        MavResult::MAV_RESULT_TEMPORARILY_REJECTED
    );
    assert!(blind
        .texts()
        .iter()
        .any(|t| t.contains("requires position")));
}

#[test]
fn unsupported_commands_and_other_systems() {
    let mut rig = settled_rig();
    let r = ack_result(&rig.command(MavCmd::MAV_CMD_DO_SET_SERVO, [1.0; 7]));
    assert_eq!(r, MavResult::MAV_RESULT_UNSUPPORTED);
    let other = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        param1: 1.0,
        param2: 21196.0,
        target_system: 2,
        target_component: 1,
        ..Default::default()
    });
    assert!(rig.send(&other).is_empty(), "addressed to system 2");
    assert!(!rig.ap.armed());
    let wrong_comp = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        param1: 1.0,
        param2: 21196.0,
        target_system: 1,
        target_component: 154,
        ..Default::default()
    });
    assert!(rig.send(&wrong_comp).is_empty(), "addressed to a camera");
}

#[test]
fn parameter_protocol() {
    let mut rig = settled_rig();
    let n = Params::defaults().count();
    let list = rig.send(&MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    }));
    assert_eq!(list.len(), n);
    for (i, m) in list.iter().enumerate() {
        match m {
            MavMessage::PARAM_VALUE(v) => {
                assert_eq!(v.param_index as usize, i);
                assert_eq!(v.param_count as usize, n);
            }
            other => panic!("{other:?}"),
        }
    }
    let read = |rig: &mut Rig, name: &str| -> Option<f32> {
        let r = rig.send(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
        }));
        match r.as_slice() {
            [MavMessage::PARAM_VALUE(v)] => Some(v.param_value),
            _ => None,
        }
    };
    assert_eq!(read(&mut rig, "LAND_SPEED"), Some(50.0));
    assert_eq!(read(&mut rig, "NO_SUCH_PARAM"), None);
    let set = |rig: &mut Rig, name: &str, v: f32| -> Vec<MavMessage> {
        rig.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }))
    };
    let r = set(&mut rig, "LAND_SPEED", 40.0);
    assert!(matches!(r.as_slice(), [MavMessage::PARAM_VALUE(v)] if v.param_value == 40.0));
    assert_eq!(rig.ap.params().get("LAND_SPEED"), Some(40.0));
    // NaN and out-of-range: refused, old value echoed, reason in STATUSTEXT
    let r = set(&mut rig, "LAND_SPEED", f32::NAN);
    assert!(matches!(r.as_slice(), [MavMessage::PARAM_VALUE(v)] if v.param_value == 40.0));
    let r = set(&mut rig, "LAND_SPEED", 1.0e6);
    assert!(matches!(r.as_slice(), [MavMessage::PARAM_VALUE(v)] if v.param_value == 40.0));
    assert!(rig.texts().iter().any(|t| t.contains("refused")));
}

#[test]
fn heartbeat_once_a_second_with_arducopter_bits() {
    let mut ap = Autopilot::new(Params::defaults()).unwrap();
    let mut beats = Vec::new();
    for k in 0..1200u64 {
        ap.update(&SensorInput::at_rest(k * 2500, 12.4));
        for m in ap.take_outgoing() {
            if let MavMessage::HEARTBEAT(h) = m {
                beats.push((k, h));
            }
        }
    }
    assert_eq!(beats.len(), 3, "t = 0, 1, 2 s");
    assert_eq!(beats[1].0 - beats[0].0, 400);
    let h = &beats[0].1;
    assert_eq!(h.mavtype, MavType::MAV_TYPE_QUADROTOR);
    assert_eq!(h.autopilot, MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA);
    assert_eq!(h.base_mode.bits(), 1 | 16 | 64);
    assert_eq!(h.custom_mode, 0);
    assert_eq!(h.system_status, MavState::MAV_STATE_STANDBY);
}

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        any::<f32>(),
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        -100.0f32..100.0,
        Just(21196.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn no_command_long_panics(cmd in prop_oneof![Just(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM),
            Just(MavCmd::MAV_CMD_NAV_TAKEOFF), Just(MavCmd::MAV_CMD_NAV_LAND),
            Just(MavCmd::MAV_CMD_DO_SET_MODE), Just(MavCmd::MAV_CMD_DO_SET_SERVO)],
            p in proptest::collection::vec(any_f32(), 7), sys in 0u8..3, comp in 0u8..3) {
        let mut ap = Autopilot::new(Params::defaults()).unwrap();
        for k in 0..10u64 {
            ap.update(&SensorInput::at_rest(k * 2500, 12.4));
        }
        let msg = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: p[0], param2: p[1], param3: p[2], param4: p[3], param5: p[4],
            param6: p[5], param7: p[6], command: cmd, target_system: sys,
            target_component: comp, confirmation: 0,
        });
        let header = ::mavlink::MavHeader { system_id: 255, component_id: 190, sequence: 0 };
        let replies = ap.handle_message(&header, &msg);
        prop_assert!(replies.len() <= 1);
        let out = ap.update(&SensorInput::at_rest(20 * 2500, 12.4));
        prop_assert!(out.iter().all(|m| (0.0..=1.0).contains(m)));
    }

    #[test]
    fn no_position_target_panics(v in proptest::collection::vec(any_f32(), 8), mask in any::<u16>(),
            frame in 0u8..12) {
        let mut rig = Rig::new(QuadConfig { noise: false, ..QuadConfig::default() });
        rig.guided_takeoff(2.0);
        let t = SET_POSITION_TARGET_LOCAL_NED_DATA {
            x: v[0], y: v[1], z: v[2], vx: v[3], vy: v[4], vz: v[5], yaw: v[6], yaw_rate: v[7],
            type_mask: PositionTargetTypemask::from_bits_truncate(mask),
            target_system: 1, target_component: 1,
            coordinate_frame: match frame { 1 => MavFrame::MAV_FRAME_LOCAL_NED,
                7 => MavFrame::MAV_FRAME_LOCAL_OFFSET_NED, 9 => MavFrame::MAV_FRAME_BODY_OFFSET_NED,
                _ => MavFrame::MAV_FRAME_GLOBAL },
            ..Default::default()
        };
        rig.send(&MavMessage::SET_POSITION_TARGET_LOCAL_NED(t));
        rig.run_for(0.5);
        prop_assert!(rig.quad.position().is_finite());
    }

    #[test]
    fn no_sensor_input_panics(vals in proptest::collection::vec(prop_oneof![any::<f64>(),
            Just(f64::NAN), -20.0f64..20.0], 12), t in any::<u64>()) {
        let mut ap = Autopilot::new(Params::defaults()).unwrap();
        let _ = ap.arm(true);
        let input = SensorInput {
            time_us: t,
            gyro_rps: [vals[0], vals[1], vals[2]],
            accel_mps2: [vals[3], vals[4], vals[5]],
            baro_altitude_m: Some(vals[6]),
            position_fix: Some(autopilot_shim::hal::PositionFix {
                position_m: [vals[7], vals[8], vals[9]],
                velocity_mps: [vals[10], vals[11], vals[0]],
                measured_at_us: t / 2,
            }),
            rangefinder_m: Some(vals[1]),
            battery_voltage_v: vals[2],
            battery_current_a: vals[3],
            battery_consumed_mah: vals[4],
        };
        for k in 0..5u64 {
            let mut i = input;
            i.time_us = t.saturating_add(k * 2500);
            let out = ap.update(&i);
            prop_assert!(out.iter().all(|m| (0.0..=1.0).contains(m)), "{out:?}");
        }
    }
}
