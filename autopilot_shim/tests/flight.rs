//! Closed-loop flights of the autopilot against the rigid-body model in `support/`
//! (the plant's constants, sensor noise on). The same checks against the real plant live in
//! the root package's `tests/flight_control.rs`.

mod support;

use autopilot_shim::failsafe::Failsafe;
use autopilot_shim::{LandedState, Mode, PilotInput};
use support::{QuadConfig, Rig};

const WEIGHT_PER_ROTOR_N: f64 = 2.4 * 9.81 / 4.0;

/// Take off in GUIDED to `alt` and hover `secs` so that MOT_THST_HOVER is learned.
fn hovering(cfg: QuadConfig, alt: f64, secs: f64) -> Rig {
    let mut rig = Rig::new(cfg);
    rig.guided_takeoff(alt);
    // a pilot holding the sticks centred (ALT_HOLD/LOITER then hold altitude)
    rig.ap.set_pilot_input(PilotInput::CENTRED);
    rig.run_for(secs);
    rig
}

#[test]
fn hover_each_rotor_carries_a_quarter_of_the_weight() {
    let mut rig = hovering(QuadConfig::default(), 5.0, 20.0);
    let mut sum = [0.0; 4];
    let mut n = 0.0;
    rig.run(5.0, |r| {
        let t = r.quad.thrust();
        for i in 0..4 {
            sum[i] += t[i];
        }
        n += 1.0;
        true
    });
    for (i, s) in sum.iter().enumerate() {
        let mean = s / n;
        let err = (mean - WEIGHT_PER_ROTOR_N).abs() / WEIGHT_PER_ROTOR_N;
        assert!(
            err < 0.02,
            "motor {}: {mean:.3} N vs {WEIGHT_PER_ROTOR_N:.3} N",
            i + 1
        );
    }
    assert!((rig.quad.position().z - 5.0).abs() < 0.3);
    // learned hover thrust ≈ weight / (4 · full thrust at MOT_BAT_VOLT_MAX)
    let t_ref = 0.970 * 9.80665 * (12.6f64 / 11.1).powi(2);
    let expect = 2.4 * 9.80665 / 4.0 / t_ref;
    let hover = rig.ap.status().hover_throttle;
    assert!((hover - expect).abs() < 0.05, "hover {hover} vs {expect}");
}

/// 10–90 % rise time and overshoot (fraction of the step) of `y` stepping from `y0` to `y1`.
fn rise_and_overshoot(samples: &[(f64, f64)], y0: f64, y1: f64) -> (f64, f64) {
    let step = y1 - y0;
    let frac = |y: f64| (y - y0) / step;
    let t10 = samples.iter().find(|(_, y)| frac(*y) >= 0.1).map(|s| s.0);
    let t90 = samples.iter().find(|(_, y)| frac(*y) >= 0.9).map(|s| s.0);
    let peak = samples
        .iter()
        .map(|(_, y)| frac(*y))
        .fold(f64::MIN, f64::max);
    match (t10, t90) {
        (Some(a), Some(b)) => (b - a, (peak - 1.0).max(0.0)),
        _ => (f64::INFINITY, peak - 1.0),
    }
}

#[test]
fn roll_step_in_stabilize_rises_like_the_input_shaping() {
    let mut rig = hovering(QuadConfig::default(), 8.0, 20.0);
    rig.ap.set_pilot_input(PilotInput::CENTRED);
    rig.ap.set_mode(Mode::Stabilize).unwrap();
    rig.run_for(1.0);
    let step = 10f64.to_radians();
    rig.ap.set_pilot_input(PilotInput {
        roll: 10.0 / 30.0, // ANGLE_MAX 30° at full stick
        ..PilotInput::CENTRED
    });
    let t0 = rig.t();
    let r0 = rig.quad.euler().x;
    let mut log = Vec::new();
    rig.run(1.5, |r| {
        log.push((r.t() - t0, r.quad.euler().x));
        true
    });
    let (rise, overshoot) = rise_and_overshoot(&log, r0, step);
    // Input shaping makes the attitude target a first-order lag with ATC_INPUT_TC = 0.15 s
    // (10–90 % in ln 9 · 0.15 = 0.33 s, after a 0.06 s ramp at ATC_ACCEL_R_MAX). The vehicle
    // follows through angle P (4.5/s) plus rate feed-forward; the rate integrator
    // (ATC_RAT_RLL_I = P: a zero at 1 rad/s) charges during the first ≈ 30 ms of motor lag and
    // makes the vehicle run slightly ahead of the target, so the rise is shorter than the
    // target's but cannot beat the acceleration limit: 0.15–0.45 s. The shaped target never
    // overshoots; the integrator lead plus the attitude estimate's lag while accelerating
    // sideways (≈ 1°: the fix-derived acceleration reference arrives late) give ≤ 15 %.
    assert!((0.15..0.45).contains(&rise), "rise {rise:.3} s");
    assert!(overshoot <= 0.15, "overshoot {:.1} %", overshoot * 100.0);
    let settled = log.last().unwrap().1;
    assert!(
        (settled - step).abs() < 1.5f64.to_radians(),
        "settles at {}",
        settled.to_degrees()
    );
    eprintln!(
        "roll step: rise {rise:.3} s, overshoot {:.1} %",
        overshoot * 100.0
    );
}

#[test]
fn altitude_step_in_alt_hold() {
    let mut rig = hovering(QuadConfig::default(), 5.0, 20.0);
    rig.ap.set_mode(Mode::AltHold).unwrap();
    rig.run_for(2.0);
    let z0 = rig.quad.position().z;
    // full throttle stick: climb at PILOT_SPEED_UP (2.5 m/s) for 1.6 s, then centre
    rig.ap.set_pilot_input(PilotInput {
        throttle: 1.0,
        ..PilotInput::CENTRED
    });
    let t0 = rig.t();
    let mut vlog = Vec::new();
    rig.run(1.6, |r| {
        vlog.push((r.t() - t0, r.quad.velocity().z));
        true
    });
    rig.ap.set_pilot_input(PilotInput::CENTRED);
    let target = rig.ap.status().target_altitude.unwrap();
    let mut zlog = Vec::new();
    rig.run(6.0, |r| {
        zlog.push((r.t() - t0, r.quad.position().z));
        true
    });
    let (v_rise, _) = rise_and_overshoot(&vlog, 0.0, 2.5);
    let (_, z_over) = rise_and_overshoot(&zlog, z0, target);
    let z_end = zlog.last().unwrap().1;
    let overshoot_m = z_over * (target - z0);
    // Climb-rate rise: PSC_VELZ_P = 5/s asks 12.5 m/s² for a 2.5 m/s error, more than the
    // ≈ 8 m/s² of thrust headroom (thrust/weight ≈ 1.85 at 12.4 V), so the vehicle reaches
    // 90 % of the rate in ≈ 2.25/8 s plus the 0.04 s motor lag and the PILOT_ACCEL_Z ramp;
    // 0.8 s bounds it. After centring, the target stops and the sqrt controller brings the
    // vehicle to it at WPNAV_ACCEL_Z-like deceleration: ≤ 0.3 m beyond, settling within
    // 0.15 m (baro noise 0.1 m).
    assert!(v_rise < 0.8, "climb-rate rise {v_rise:.2} s");
    assert!(overshoot_m <= 0.3, "overshoot {overshoot_m:.2} m");
    assert!(
        (z_end - target).abs() < 0.15,
        "ends {z_end:.2} vs {target:.2}"
    );
    assert!(target - z0 > 3.0, "climbed {:.2} m", target - z0);
    eprintln!(
        "alt step: {:.2} m, climb-rate rise {v_rise:.2} s, overshoot {overshoot_m:.2} m",
        target - z0
    );
}

#[test]
fn land_from_10m_touches_down_slowly_and_disarms() {
    let mut rig = hovering(QuadConfig::default(), 10.0, 5.0);
    rig.ap.set_mode(Mode::Land).unwrap();
    let mut disarmed_at = None;
    rig.run(60.0, |r| {
        if !r.ap.armed() {
            disarmed_at = Some(r.t());
        }
        r.ap.armed()
    });
    let (vz, t_touch) = rig.quad.touchdown.expect("touched down");
    let t_disarm = disarmed_at.expect("disarmed");
    assert!(vz <= 0.6, "touchdown at {vz:.2} m/s");
    assert!(
        t_disarm - t_touch <= 3.0,
        "disarmed {:.2} s after touchdown",
        t_disarm - t_touch
    );
    assert_eq!(rig.ap.status().landed_state, LandedState::OnGround);
    assert!(rig.texts().iter().any(|t| t.contains("Disarming")));
    eprintln!(
        "land: touchdown {vz:.2} m/s, disarm +{:.2} s",
        t_disarm - t_touch
    );
}

#[test]
fn battery_drain_triggers_land() {
    // a small pack (600 mAh) sags below BATT_LOW_VOLT (10.5 V) after ≈ 15 s of hover
    let cfg = QuadConfig {
        capacity_mah: 600.0,
        ..QuadConfig::default()
    };
    let mut rig = Rig::new(cfg);
    rig.ap.set_param("BATT_LOW_MAH", 0.0).unwrap();
    rig.guided_takeoff(5.0);
    let mut land_at = None;
    rig.run(60.0, |r| {
        if r.ap.mode() == Mode::Land {
            land_at = Some(r.t());
        }
        land_at.is_none()
    });
    assert!(land_at.is_some(), "LAND after the battery drained");
    let s = rig.ap.status();
    assert!(s.failsafes.contains(&Failsafe::BatteryLow));
    assert!(rig.texts().iter().any(|t| t.contains("Battery failsafe")));
    rig.run(30.0, |r| r.ap.armed());
    assert!(!rig.ap.armed(), "landed and disarmed");
    assert!(rig.quad.on_ground());
}

#[test]
fn losing_the_position_fix_lands_in_place() {
    let mut rig = hovering(QuadConfig::default(), 6.0, 3.0);
    let here = rig.quad.position();
    rig.quad.cfg.fix_enabled = false;
    rig.run(3.0, |r| r.ap.mode() != Mode::Land);
    assert_eq!(rig.ap.mode(), Mode::Land);
    assert!(rig.ap.status().failsafes.contains(&Failsafe::PositionLost));
    rig.run(40.0, |r| r.ap.armed());
    assert!(!rig.ap.armed());
    let drift = (rig.quad.position() - here).truncate().length();
    // Landing level without position control drifts by the attitude-estimate error alone:
    // 0.5° integrates to ½·g·sin(0.5°)·t² ≈ 5 m over the ≈ 11 s descent from 6 m.
    assert!(drift < 5.0, "drifted {drift:.2} m");
    eprintln!("fix lost: drift {drift:.2} m");
}

#[test]
fn guided_position_and_velocity_targets() {
    use autopilot_shim::modes::{GuidedTarget, YawDemand};
    use glam::DVec3;
    let mut rig = hovering(QuadConfig::default(), 5.0, 2.0);
    let goal = DVec3::new(4.0, -3.0, 7.0);
    rig.ap
        .set_guided_target(GuidedTarget::Position(goal), None)
        .unwrap();
    rig.run_for(15.0);
    let err = (rig.quad.position() - goal).length();
    assert!(err < 0.5, "position error {err:.2} m");
    rig.ap
        .set_guided_target(
            GuidedTarget::Velocity {
                velocity: DVec3::new(1.0, 0.0, 0.0),
                received_us: rig.ap.time_us(),
            },
            Some(YawDemand::Heading(0.0)),
        )
        .unwrap();
    rig.run_for(2.0);
    assert!(
        (rig.quad.velocity().x - 1.0).abs() < 0.2,
        "vx {}",
        rig.quad.velocity().x
    );
    // the velocity target expires after GUID_TIMEOUT (3 s): the vehicle stops
    rig.run_for(6.0);
    assert!(rig.quad.velocity().truncate().length() < 0.2);
}

#[test]
fn rtl_returns_home_and_lands() {
    use autopilot_shim::modes::GuidedTarget;
    use glam::DVec3;
    let mut rig = hovering(QuadConfig::default(), 5.0, 2.0);
    rig.ap.set_param("RTL_LOIT_TIME", 1000.0).unwrap();
    rig.ap
        .set_guided_target(GuidedTarget::Position(DVec3::new(15.0, 10.0, 6.0)), None)
        .unwrap();
    rig.run_for(15.0);
    rig.ap.set_mode(Mode::Rtl).unwrap();
    let mut max_z: f64 = 0.0;
    rig.run(90.0, |r| {
        max_z = max_z.max(r.quad.position().z);
        r.ap.armed()
    });
    assert!(!rig.ap.armed(), "landed and disarmed");
    let p = rig.quad.position();
    assert!(p.truncate().length() < 1.0, "landed at {p}");
    assert!(max_z > 14.0, "climbed to RTL_ALT first: {max_z:.1}");
}

#[test]
fn silent_companion_triggers_the_configured_gcs_failsafe() {
    use mavlink::dialects::ardupilotmega::{
        MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA,
    };
    let mut rig = Rig::new(QuadConfig::default());
    rig.ap.set_param("FS_GCS_ENABLE", 5.0).unwrap(); // LAND
    rig.guided_takeoff(4.0);
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    });
    // heartbeats every second for 5 s: no failsafe
    for _ in 0..5 {
        rig.send(&hb);
        rig.run_for(1.0);
    }
    assert_eq!(rig.ap.mode(), Mode::Guided);
    // then silence: LAND once FS_GCS_TIMEOUT (5 s) has passed
    let t0 = rig.t();
    rig.run(10.0, |r| r.ap.mode() == Mode::Guided);
    let waited = rig.t() - t0;
    assert_eq!(rig.ap.mode(), Mode::Land);
    assert!((4.0..6.0).contains(&waited), "{waited:.2} s");
    assert!(rig.ap.status().failsafes.contains(&Failsafe::GcsLost));
}

#[test]
fn heading_alignment_lets_a_vehicle_facing_north_fly_to_a_point() {
    use autopilot_shim::modes::GuidedTarget;
    use glam::DVec3;
    let cfg = QuadConfig {
        start_yaw: std::f64::consts::FRAC_PI_2,
        ..QuadConfig::default()
    };
    let mut rig = Rig::new(cfg);
    rig.ap.set_heading(std::f64::consts::FRAC_PI_2);
    rig.guided_takeoff(4.0);
    let goal = DVec3::new(5.0, 5.0, 4.0);
    rig.ap
        .set_guided_target(GuidedTarget::Position(goal), None)
        .unwrap();
    rig.run_for(15.0);
    assert!(
        (rig.quad.position() - goal).length() < 0.5,
        "{}",
        rig.quad.position()
    );
    assert!((rig.quad.euler().z - std::f64::consts::FRAC_PI_2).abs() < 0.1);
}

#[test]
fn loiter_flies_with_the_sticks_and_holds_where_it_stops() {
    let mut rig = hovering(QuadConfig::default(), 5.0, 5.0);
    rig.ap.set_mode(Mode::Loiter).unwrap();
    rig.run_for(2.0);
    let start = rig.quad.position();
    // stick forward (heading east): fly east
    rig.ap.set_pilot_input(PilotInput {
        pitch: -0.2, // 0.2 · LOIT_SPEED (12.5 m/s) = 2.5 m/s
        ..PilotInput::CENTRED
    });
    rig.run_for(3.0);
    let v = rig.quad.velocity();
    assert!((v.x - 2.5).abs() < 0.4 && v.y.abs() < 0.3, "{v}");
    rig.ap.set_pilot_input(PilotInput::CENTRED);
    rig.run_for(5.0);
    let stop = rig.quad.position();
    rig.run_for(5.0);
    let end = rig.quad.position();
    assert!(
        stop.x - start.x > 5.0,
        "moved east {:.1} m",
        stop.x - start.x
    );
    // released: braking point held (within the fix noise and estimator error)
    assert!((end - stop).truncate().length() < 0.3, "{}", (end - stop));
    assert!((end.z - start.z).abs() < 0.3);
}

/// Mean |truth roll| over the last `secs` of an ALT_HOLD hover with centred sticks, after
/// `settle` seconds, with a constant roll torque (an off-centre payload) and angle I `i`.
fn steady_roll_under_torque(angle_i: f64) -> f64 {
    let cfg = QuadConfig {
        // 0.5 N·m: a 0.5 kg payload 10 cm off the roll axis
        disturbance_torque: glam::DVec3::new(0.5, 0.0, 0.0),
        noise: false,
        ..QuadConfig::default()
    };
    let mut p = autopilot_shim::params::Params::defaults();
    // a rate integrator that can hold only part of the torque (ArduCopter 2.9's small
    // RATE_RLL_IMAX): the rest is left to the angle loop
    p.set("ATC_RAT_RLL_IMAX", 0.02).unwrap();
    p.set("ATC_ANG_RLL_I", angle_i).unwrap();
    p.set("ATC_ANG_RLL_IMAX", 45.0).unwrap();
    let mut rig = Rig::with_params(cfg, p);
    rig.guided_takeoff(5.0);
    rig.ap.set_pilot_input(PilotInput::CENTRED);
    rig.ap.set_mode(Mode::AltHold).unwrap();
    rig.run_for(15.0);
    let (mut sum, mut n) = (0.0, 0.0);
    rig.run(3.0, |r| {
        sum += r.quad.euler().x.abs();
        n += 1.0;
        true
    });
    sum / n
}

#[test]
fn the_angle_integrator_removes_the_steady_error_a_p_only_loop_leaves() {
    let p_only = steady_roll_under_torque(0.0);
    let pi = steady_roll_under_torque(2.0);
    eprintln!(
        "steady roll under 0.5 N·m: P-only {:.2}°, PI {:.2}°",
        p_only.to_degrees(),
        pi.to_degrees()
    );
    assert!(
        p_only > 1f64.to_radians(),
        "P-only leaves an error: {:.2}°",
        p_only.to_degrees()
    );
    assert!(pi < 0.3 * p_only, "PI: {:.2}°", pi.to_degrees());
    assert!(pi < 0.5f64.to_radians(), "PI: {:.2}°", pi.to_degrees());
}

#[test]
fn an_arducopter_2_9_parm_file_loads_onto_todays_names() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("apm29.parm");
    std::fs::write(
        &path,
        "STB_RLL_P 4.5\nSTB_RLL_I 0.5\nSTB_RLL_IMAX 800\nRATE_RLL_P 0.15\nRATE_RLL_IMAX 4500\n",
    )
    .unwrap();
    let mut p = autopilot_shim::params::Params::defaults();
    assert_eq!(p.load_parm_file(&path).unwrap(), 5);
    assert_eq!(p.get("ATC_ANG_RLL_P"), Some(4.5));
    assert_eq!(p.get("ATC_ANG_RLL_I"), Some(0.5));
    assert_eq!(p.get("ATC_ANG_RLL_IMAX"), Some(8.0));
    assert_eq!(p.get("ATC_RAT_RLL_P"), Some(0.15));
    assert_eq!(p.get("ATC_RAT_RLL_IMAX"), Some(1.0));
}
