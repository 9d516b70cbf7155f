//! Real-plant flight checks of the autopilot (`sim::plant::Plant` at 1200 Hz with
//! `sim::sensors::SensorSuite`, default sensor noise on, autopilot at 400 Hz): hover thrust,
//! STABILIZE roll step, ALT_HOLD altitude step, battery failsafe, pre-arm refusal, and a
//! `land_10m`-like flight. Bounds are justified next to each assertion.

#[path = "support/flight.rs"]
mod flight;

use autopilot_shim::control::attitude::euler;
use autopilot_shim::failsafe::Failsafe;
use autopilot_shim::params::Params;
use autopilot_shim::{LandedState, Mode, PilotInput};
use flight::Flight;
use sim::plant::PlantConfig;
use sim::sensors::SensorsConfig;

const WEIGHT_PER_ROTOR_N: f64 = 2.4 * 9.81 / 4.0;

/// 10–90 % rise time and overshoot (fraction of the step) of `samples` from `y0` to `y1`.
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

fn hovering(alt: f64, secs: f64) -> Flight {
    let mut f = Flight::new();
    f.guided_takeoff(alt);
    f.run_for(secs);
    f
}

#[test]
fn hover_each_rotor_carries_a_quarter_of_the_weight() {
    // 25 s of hover lets MOT_THST_HOVER converge (10 s learning time constant)
    let mut f = hovering(5.0, 25.0);
    let mut sum = [0.0; 4];
    let mut n = 0.0;
    f.run(5.0, |f| {
        let t = f.plant().truth().thrusts_n;
        for i in 0..4 {
            sum[i] += t[i];
        }
        n += 1.0;
        true
    });
    for (i, s) in sum.iter().enumerate() {
        let mean = s / n;
        let err = (mean - WEIGHT_PER_ROTOR_N).abs() / WEIGHT_PER_ROTOR_N;
        eprintln!(
            "motor {}: {mean:.3} N ({:+.2} %)",
            i + 1,
            100.0 * (mean / WEIGHT_PER_ROTOR_N - 1.0)
        );
        assert!(
            err < 0.02,
            "motor {}: {mean:.3} N vs {WEIGHT_PER_ROTOR_N:.3} N",
            i + 1
        );
    }
}

#[test]
fn roll_step_in_stabilize() {
    let mut f = hovering(8.0, 20.0);
    f.centre_sticks();
    f.ap().set_mode(Mode::Stabilize).unwrap();
    f.run_for(1.0);
    let step = 10f64.to_radians();
    f.ap().set_pilot_input(PilotInput {
        roll: 10.0 / 30.0, // full stick = ANGLE_MAX (30°)
        ..PilotInput::CENTRED
    });
    let t0 = f.t();
    let r0 = euler(f.plant().truth().attitude).x;
    let mut log = Vec::new();
    f.run(1.5, |f| {
        log.push((f.t() - t0, euler(f.plant().truth().attitude).x));
        true
    });
    let (rise, overshoot) = rise_and_overshoot(&log, r0, step);
    eprintln!(
        "roll step 10°: rise {rise:.3} s, overshoot {:.1} %",
        overshoot * 100.0
    );
    // ATC_INPUT_TC = 0.15 s shapes the target as a first-order lag (10–90 % in
    // ln 9 · 0.15 = 0.33 s after a 0.06 s ATC_ACCEL_R_MAX ramp). Angle P 4.5/s with rate
    // feed-forward tracks it; the rate integrator charged during the motor lag (τ 0.04 s)
    // lets the vehicle lead the target a little, so: 0.15–0.45 s, overshoot ≤ 15 % (the
    // shaped target itself never overshoots).
    assert!((0.15..0.45).contains(&rise), "rise {rise:.3} s");
    assert!(overshoot <= 0.15, "overshoot {:.1} %", overshoot * 100.0);
}

#[test]
fn altitude_step_in_alt_hold() {
    let mut f = hovering(5.0, 20.0);
    f.centre_sticks();
    f.ap().set_mode(Mode::AltHold).unwrap();
    f.run_for(2.0);
    let z0 = f.plant().truth().position_m.z;
    f.ap().set_pilot_input(PilotInput {
        throttle: 1.0,
        ..PilotInput::CENTRED
    });
    let t0 = f.t();
    let mut vlog = Vec::new();
    f.run(1.6, |f| {
        vlog.push((f.t() - t0, f.plant().truth().velocity_mps.z));
        true
    });
    f.centre_sticks();
    let target_est = f.ap().status().target_altitude.expect("ALT_HOLD target");
    // the target is in the estimate's frame; the step is measured on truth
    let offset = f.plant().truth().position_m.z - f.ap().status().position.z;
    let target = target_est + offset;
    let mut zlog = Vec::new();
    f.run(6.0, |f| {
        zlog.push((f.t() - t0, f.plant().truth().position_m.z));
        true
    });
    let (v_rise, _) = rise_and_overshoot(&vlog, 0.0, 2.5);
    let (_, over) = rise_and_overshoot(&zlog, z0, target);
    let overshoot_m = over * (target - z0);
    let z_end = zlog.last().unwrap().1;
    eprintln!(
        "alt step {:.2} m: climb-rate rise {v_rise:.2} s, overshoot {overshoot_m:.2} m, end error {:.2} m",
        target - z0,
        z_end - target
    );
    // Climb-rate rise: PSC_VELZ_P = 5/s asks 12.5 m/s² for the 2.5 m/s (PILOT_SPEED_UP)
    // error, more than the thrust headroom (thrust/weight ≈ 1.8 full battery), so the rise
    // is acceleration-limited: ≈ 2.25 m/s ÷ ≈ 6 m/s² + motor lag < 0.8 s. After centring, the
    // target stops and the sqrt controller (PSC_POSZ_P = 1) stops the vehicle on it:
    // ≤ 0.3 m beyond; within 0.3 m after 6 s (baro noise and estimator drift).
    assert!(target - z0 > 3.0);
    assert!(v_rise < 0.8, "climb-rate rise {v_rise:.2} s");
    assert!(overshoot_m <= 0.3, "overshoot {overshoot_m:.2} m");
    assert!((z_end - target).abs() < 0.3);
}

#[test]
fn battery_drain_triggers_land() {
    // a 600 mAh pack at hover current sags below BATT_LOW_VOLT (10.5 V) within a minute
    let mut plant = PlantConfig::default();
    plant.battery.capacity_mah = 600.0;
    let mut params = Params::defaults();
    params.set("BATT_LOW_MAH", 0.0).unwrap();
    let mut f = Flight::with(plant, SensorsConfig::default(), params);
    f.guided_takeoff(5.0);
    let mut land_at = None;
    f.run(120.0, |f| {
        if f.ap().mode() == Mode::Land {
            land_at = Some(f.t());
        }
        land_at.is_none()
    });
    assert!(land_at.is_some(), "LAND after the battery drained");
    assert!(f.ap().status().failsafes.contains(&Failsafe::BatteryLow));
    assert!(f.texts().iter().any(|t| t.contains("Battery failsafe")));
    f.run(40.0, |f| f.ap().armed());
    assert!(!f.ap().armed(), "landed and disarmed");
}

#[test]
fn prearm_refuses_with_a_reason() {
    let mut f = Flight::new();
    f.set_position_lost(true);
    f.run_for(2.0);
    // GUIDED needs a position estimate: the mode change itself is refused
    assert!(f.ap().set_mode(Mode::Guided).is_err());
    f.tick(); // collects the STATUSTEXTs
    assert!(f.texts().iter().any(|t| t.contains("requires position")));
    // STABILIZE with the throttle stick at mid: "Arm: Throttle too high", an arming check
    // that is not part of the pre-arm bit (ArduCopter's arm_checks)
    f.ap().set_pilot_input(PilotInput::CENTRED);
    assert_eq!(f.ap().status().prearm_failure, None);
    let err = f.ap().arm(false).unwrap_err();
    assert_eq!(err, "Arm: Throttle too high");
    assert!(!f.ap().armed());
    f.tick();
    assert!(f.texts().iter().any(|t| t == "Arm: Throttle too high"));
    // throttle down (the SITL receiver's default): armable; but not with the pack below
    // BATT_ARM_VOLT
    f.ap().set_pilot_input(PilotInput::CENTRED);
    assert_eq!(f.ap().status().prearm_failure, None);
    f.ap().set_param("BATT_ARM_VOLT", 13.0).unwrap();
    let err = f.ap().arm(false).unwrap_err();
    assert!(err.contains("below minimum arming voltage"), "{err}");
    f.ap().set_param("BATT_ARM_VOLT", 10.5).unwrap();
    // with fixes again GUIDED arms
    f.set_position_lost(false);
    f.run_for(2.0);
    f.ap().set_mode(Mode::Guided).unwrap();
    f.ap().arm(false).unwrap();
    assert!(f.ap().armed());
}

#[test]
fn land_10m_touches_down_slowly_and_disarms() {
    let mut f = hovering(10.0, 5.0);
    let n_before = f.plant().touchdowns().len();
    f.ap().set_mode(Mode::Land).unwrap();
    let mut disarmed_at = None;
    f.run(60.0, |f| {
        if !f.ap().armed() {
            disarmed_at = Some(f.t());
        }
        f.ap().armed()
    });
    let td = f.plant().touchdowns()[n_before..]
        .first()
        .cloned()
        .expect("touched down");
    let t_disarm = disarmed_at.expect("disarmed");
    eprintln!(
        "land_10m: touchdown {:.2} m/s, disarmed {:.2} s later",
        td.vertical_speed_mps,
        t_disarm - td.time_s
    );
    // LAND_SPEED 0.5 m/s final descent; ≤ 0.6 m/s leaves 0.1 m/s for tracking error
    assert!(
        td.vertical_speed_mps <= 0.6,
        "touchdown {:.2} m/s",
        td.vertical_speed_mps
    );
    // land detector: 1 s of lower-limit, still, slow; plus the touchdown throttle cut
    assert!(t_disarm - td.time_s <= 3.0);
    assert_eq!(f.ap().status().landed_state, LandedState::OnGround);
}
