//! The state machine driven by made-up telemetry and assessments (no flight, no frames).

use super::*;
use crate::companion::perception::TargetCheck;
use detector::map::Disc;

fn cfg() -> CompanionConfig {
    CompanionConfig {
        search_center_m: Some([0.0, 0.0]),
        ..CompanionConfig::default()
    }
}

/// Armed, GUIDED, hovering still at `xy` at the search altitude.
fn hovering(xy: DVec2) -> VehicleTelemetry {
    VehicleTelemetry {
        heartbeat_seen: true,
        armed: true,
        mode: Mode::Guided.custom_mode(),
        position_seen: true,
        position_m: DVec3::new(xy.x, xy.y, 2.0),
        attitude_seen: true,
        ..VehicleTelemetry::default()
    }
}

fn mission_in(state: State) -> Mission {
    let mut m = Mission::new(cfg(), 1, DVec2::ZERO);
    m.home = Some(DVec3::ZERO);
    m.search_started_s = Some(0.0);
    m.state = state;
    m
}

fn seen(frame: u64, candidate: Option<[f64; 2]>, target: Option<TargetCheck>) -> Assessment {
    Assessment {
        frame_index: frame,
        trustworthy: true,
        candidate: candidate.map(|c| Disc {
            center_m: c,
            clearance_m: 0.8,
        }),
        target,
        height_above_ground_m: 2.0,
    }
}

const CLEAR: TargetCheck = TargetCheck {
    map_clear: true,
    map_obstacle_cells: 0,
    frame_clear: true,
};

fn assessing() -> State {
    State::Assess {
        index: 0,
        since_s: 0.0,
        streak: Streak::default(),
    }
}

fn sets_mode(m: &mut Mission, mode: Mode) -> bool {
    m.take_outbox().iter().any(|msg| {
        matches!(msg, MavMessage::COMMAND_LONG(c)
            if c.command == MavCmd::MAV_CMD_DO_SET_MODE && c.param2 as u32 == mode.custom_mode())
    })
}

#[test]
fn connect_asks_for_streams_then_guided() {
    let mut m = Mission::new(cfg(), 1, DVec2::ZERO);
    let mut t = VehicleTelemetry {
        heartbeat_seen: true,
        ..VehicleTelemetry::default()
    };
    m.update(&t, 0.0);
    assert_eq!(m.state(), State::Connect);
    assert_eq!(m.take_outbox().len(), STREAMS.len());
    t.position_seen = true;
    t.attitude_seen = true;
    m.update(&t, 0.1);
    assert_eq!(m.state(), State::SetGuided);
}

#[test]
fn a_disc_named_over_n_frames_is_accepted_and_a_jumping_one_is_not() {
    let mut m = mission_in(assessing());
    let n = m.cfg.consistent_frames as u64;
    // Alternating between two spots far apart never builds a streak.
    for i in 0..3 * n {
        let c = if i % 2 == 0 { [0.5, 0.0] } else { [-0.5, 0.0] };
        m.on_assessment(&seen(i, Some(c), None), 1.0);
    }
    assert!(matches!(m.state(), State::Assess { .. }));
    // An untrustworthy frame breaks the streak too.
    for i in 0..n - 1 {
        m.on_assessment(&seen(100 + i, Some([-0.3, 0.1]), None), 1.0);
    }
    let mut doubtful = seen(200, Some([-0.3, 0.1]), None);
    doubtful.trustworthy = false;
    m.on_assessment(&doubtful, 1.0);
    assert!(matches!(m.state(), State::Assess { .. }));
    for i in 0..n {
        m.on_assessment(&seen(300 + i, Some([-0.3, 0.1]), None), 1.0);
    }
    match m.state() {
        State::Reposition { target, last } => {
            assert_eq!(target, DVec2::new(-0.3, 0.1));
            assert!(!last);
        }
        s => panic!("expected reposition, got {s:?}"),
    }
    assert_eq!(m.decisions().last().unwrap().label, Some("accept"));
    assert_eq!(m.decisions().last().unwrap().frame_index, Some(300 + n - 1));
}

#[test]
fn confirm_descends_after_n_clear_frames_and_recentres_when_the_spot_no_longer_fits() {
    let target = DVec2::new(1.0, 0.0);
    let mut m = mission_in(State::Confirm {
        target,
        good: 0,
        bad: 0,
        last: false,
    });
    // A roomier disc elsewhere does not move a target whose disc is known ground on the map.
    m.on_assessment(&seen(1, Some([2.0, 0.0]), Some(CLEAR)), 1.0);
    assert!(
        matches!(m.state(), State::Confirm { target: t, good: 1, .. } if t == target),
        "{:?}",
        m.state()
    );
    // Once the target's disc no longer fits on the map, the map's candidate is flown to.
    let no_longer_fits = TargetCheck {
        map_clear: false,
        ..CLEAR
    };
    m.on_assessment(&seen(2, Some([2.0, 0.0]), Some(no_longer_fits)), 1.0);
    assert!(
        matches!(m.state(), State::Reposition { target: t, .. } if t == DVec2::new(2.0, 0.0)),
        "{:?}",
        m.state()
    );
    let mut m = mission_in(State::Confirm {
        target,
        good: 0,
        bad: 0,
        last: false,
    });
    for i in 0..u64::from(m.cfg.consistent_frames) {
        assert!(matches!(m.state(), State::Confirm { .. }));
        m.on_assessment(&seen(i, Some([1.0, 0.0]), Some(CLEAR)), 1.0);
    }
    assert_eq!(m.state(), State::Descend { target, bad: 0 });
    assert_eq!(m.committed().map(|p| p.x), Some(1.0));
}

#[test]
fn a_spot_that_stays_unclear_sends_the_search_on_or_after_the_budget_falls_back() {
    let target = DVec2::new(1.0, 0.0);
    let blocked = TargetCheck {
        map_clear: false,
        map_obstacle_cells: 3,
        frame_clear: false,
    };
    for last in [false, true] {
        let mut m = mission_in(State::Confirm {
            target,
            good: 0,
            bad: 0,
            last,
        });
        for i in 0..u64::from(3 * m.cfg.abort_frames) {
            m.on_assessment(&seen(i, Some([1.0, 0.0]), Some(blocked)), 1.0);
        }
        if last {
            assert_eq!(m.state(), State::ReturnHome);
            assert!(m
                .decisions()
                .last()
                .unwrap()
                .reason
                .contains("no safe landing zone"));
        } else {
            assert_eq!(m.state(), State::Transit { index: 1 });
        }
    }
}

#[test]
fn an_obstacle_under_the_descent_climbs_back_and_the_blind_height_lands() {
    let target = DVec2::new(1.0, 0.0);
    let mut m = mission_in(State::Descend { target, bad: 0 });
    let obstacle = TargetCheck {
        map_obstacle_cells: 2,
        ..CLEAR
    };
    // One bad frame is not enough; a clear one resets the count.
    m.on_assessment(&seen(1, Some([1.0, 0.0]), Some(obstacle)), 1.0);
    m.on_assessment(&seen(2, Some([1.0, 0.0]), Some(CLEAR)), 1.0);
    assert_eq!(m.state(), State::Descend { target, bad: 0 });
    for i in 0..u64::from(m.cfg.abort_frames) {
        m.on_assessment(&seen(10 + i, Some([1.0, 0.0]), Some(obstacle)), 1.0);
    }
    assert_eq!(
        m.state(),
        State::Reposition {
            target,
            last: false
        }
    );
    assert!(m
        .decisions()
        .last()
        .unwrap()
        .reason
        .contains("climbing back"));
    let mut m = mission_in(State::Descend { target, bad: 0 });
    let mut low = seen(3, Some([1.0, 0.0]), Some(CLEAR));
    low.height_above_ground_m = m.cfg.blind_height_m - 0.01;
    m.on_assessment(&low, 1.0);
    assert_eq!(m.state(), State::Land);
    assert!(sets_mode(&mut m, Mode::Land));
}

#[test]
fn the_end_of_the_search_lands_on_the_map_disc_or_falls_back_when_there_is_none() {
    let t = hovering(DVec2::ZERO);
    let late = cfg().budget_s + 1.0;
    let mut m = mission_in(assessing());
    m.on_assessment(&seen(1, Some([0.7, -0.2]), None), 1.0);
    m.update(&t, late);
    assert_eq!(
        m.state(),
        State::Reposition {
            target: DVec2::new(0.7, -0.2),
            last: true
        }
    );
    let mut m = mission_in(assessing());
    m.on_assessment(&seen(1, None, None), 1.0);
    m.update(&t, late);
    assert_eq!(m.state(), State::ReturnHome);
    // Over home the fallback lands.
    m.update(&t, late + 1.0);
    assert_eq!(m.state(), State::Fallback(Fallback::LandHome));
    assert!(sets_mode(&mut m, Mode::Land));
}

#[test]
fn leaving_guided_makes_the_companion_stand_aside() {
    let mut m = mission_in(assessing());
    let mut t = hovering(DVec2::ZERO);
    t.mode = Mode::Rtl.custom_mode();
    m.update(&t, 1.0);
    assert_eq!(m.state(), State::Land);
    t.armed = false;
    t.on_ground = true;
    m.update(&t, 2.0);
    assert_eq!(m.state(), State::Done);
}

#[test]
fn search_points_start_at_the_centre_and_stay_inside() {
    let c = DVec2::new(1.0, -2.0);
    let pts = search_points(c, 2.0, 1.0);
    assert_eq!(pts[0], c);
    assert_eq!(
        pts.len(),
        13,
        "the 13 grid points within radius 2 of step 1"
    );
    assert!(pts.iter().all(|p| p.distance(c) <= 2.0 + 1e-9));
    assert!(pts
        .windows(2)
        .all(|w| w[0].distance(c) <= w[1].distance(c) + 1e-12));
    assert_eq!(search_points(DVec2::ZERO, 0.5, 1.0).len(), 1);
}
