//! Turning a scenario's `[expect]` table and what happened into named, numeric checks.

use super::mission::HoverWindow;
use super::trajectory::TrajectorySample;
use crate::format::schema::{Expect, Outcome};
use crate::report::{CheckResult, TouchdownReport};

/// Everything the checks look at.
#[derive(Debug, Clone, Copy)]
pub struct Observed<'a> {
    /// How the run ended.
    pub outcome: Outcome,
    /// Simulated seconds flown.
    pub sim_time_s: f64,
    /// Whether a crash was detected.
    pub crashed: bool,
    /// The touchdown that ended the flight.
    pub touchdown: Option<&'a TouchdownReport>,
    /// Seconds from touchdown to disarm, if both happened.
    pub disarm_delay_s: Option<f64>,
    /// The sampled trajectory.
    pub samples: &'a [TrajectorySample],
    /// The hover steps' windows.
    pub hover_windows: &'a [HoverWindow],
    /// Every event's text.
    pub events: &'a [String],
    /// Whether the companion took its fallback (`None` without a companion).
    pub used_fallback: Option<bool>,
    /// The oracle's verdict, for `outcome = "oracle"`.
    pub oracle: Option<&'a crate::procedural::OracleReport>,
}

fn check(
    name: &str,
    passed: bool,
    value: Option<f64>,
    limit: Option<f64>,
    detail: String,
) -> CheckResult {
    CheckResult {
        name: name.to_string(),
        passed,
        value,
        limit,
        detail,
    }
}

/// RMS horizontal and vertical error between the true position and the autopilot's position
/// target, over the samples inside the hover windows (samples without a target are skipped).
pub fn hover_rms(samples: &[TrajectorySample], windows: &[HoverWindow]) -> Option<(f64, f64)> {
    let (mut nh, mut nv, mut h2, mut v2) = (0usize, 0usize, 0.0, 0.0);
    for w in windows {
        for s in samples
            .iter()
            .filter(|s| s.time_s >= w.start_s && s.time_s < w.end_s)
        {
            let d = [0, 1, 2].map(|i| s.position_m[i] - s.target_m[i]);
            if d[0].is_finite() && d[1].is_finite() {
                h2 += d[0] * d[0] + d[1] * d[1];
                nh += 1;
            }
            if d[2].is_finite() {
                v2 += d[2] * d[2];
                nv += 1;
            }
        }
    }
    (nh > 0 && nv > 0).then(|| ((h2 / nh as f64).sqrt(), (v2 / nv as f64).sqrt()))
}

/// Evaluates every check `expect` asks for, in a fixed order.
pub fn evaluate(expect: &Expect, seen: &Observed<'_>) -> Vec<CheckResult> {
    let mut out = Vec::new();
    if expect.outcome == Some(Outcome::Oracle) {
        out.push(match seen.oracle {
            Some(o) => check(
                "oracle",
                o.verdict.correct(),
                None,
                None,
                format!("{}: {}", o.verdict.as_str(), o.detail),
            ),
            None => check(
                "oracle",
                false,
                None,
                None,
                "no oracle answer: only a companion flying the built-in autopilot is judged"
                    .to_string(),
            ),
        });
    } else if let Some(want) = expect.outcome {
        out.push(check(
            "outcome",
            seen.outcome == want,
            None,
            None,
            format!("expected {}, got {}", want.as_str(), seen.outcome.as_str()),
        ));
    }
    out.push(check(
        "time_limit_s",
        seen.outcome != Outcome::Timeout && seen.sim_time_s <= expect.time_limit_s,
        Some(seen.sim_time_s),
        Some(expect.time_limit_s),
        format!(
            "flew {:.1} s of at most {:.1} s",
            seen.sim_time_s, expect.time_limit_s
        ),
    ));
    if expect.no_crash {
        out.push(check(
            "no_crash",
            !seen.crashed,
            None,
            None,
            if seen.crashed { "crashed" } else { "no crash" }.to_string(),
        ));
    }
    let needs_touchdown =
        |name: &str| check(name, false, None, None, "no touchdown happened".to_string());
    if let Some(limit) = expect.max_touchdown_vertical_speed_mps {
        out.push(match seen.touchdown {
            Some(t) => check(
                "max_touchdown_vertical_speed_mps",
                t.vertical_speed_mps <= limit,
                Some(t.vertical_speed_mps),
                Some(limit),
                format!("touched down at {:.2} m/s", t.vertical_speed_mps),
            ),
            None => needs_touchdown("max_touchdown_vertical_speed_mps"),
        });
    }
    if let Some(zone) = &expect.touchdown_within {
        out.push(match seen.touchdown {
            Some(t) => {
                let d = ((t.position_m[0] - zone.center_m[0]).powi(2)
                    + (t.position_m[1] - zone.center_m[1]).powi(2))
                .sqrt();
                check(
                    "touchdown_within",
                    d <= zone.radius_m,
                    Some(d),
                    Some(zone.radius_m),
                    format!("touchdown {d:.2} m from {:?}", zone.center_m),
                )
            }
            None => needs_touchdown("touchdown_within"),
        });
    }
    if let Some(limit) = expect.disarmed_within_s {
        out.push(match (seen.touchdown, seen.disarm_delay_s) {
            (Some(_), Some(d)) => check(
                "disarmed_within_s",
                d <= limit,
                Some(d),
                Some(limit),
                format!("disarmed {d:.2} s after touchdown"),
            ),
            (Some(_), None) => check(
                "disarmed_within_s",
                false,
                None,
                Some(limit),
                "never disarmed after touchdown".to_string(),
            ),
            (None, _) => needs_touchdown("disarmed_within_s"),
        });
    }
    let rms = hover_rms(seen.samples, seen.hover_windows);
    for (name, limit, pick) in [
        (
            "hover_horizontal_rms_max_m",
            expect.hover_horizontal_rms_max_m,
            0usize,
        ),
        (
            "hover_altitude_rms_max_m",
            expect.hover_altitude_rms_max_m,
            1,
        ),
    ] {
        if let Some(limit) = limit {
            out.push(match rms {
                Some(r) => {
                    let value = if pick == 0 { r.0 } else { r.1 };
                    check(
                        name,
                        value <= limit,
                        Some(value),
                        Some(limit),
                        format!("RMS error {value:.3} m over the hover steps"),
                    )
                }
                None => check(
                    name,
                    false,
                    None,
                    Some(limit),
                    "no hover step flown".to_string(),
                ),
            });
        }
    }
    if let Some(limit) = expect.min_obstacle_clearance_m {
        out.push(match seen.touchdown {
            Some(t) => {
                let value = t.clearance_m.unwrap_or(f64::INFINITY);
                let between = match (&t.clearance_part, &t.clearance_to) {
                    (Some(part), Some(to)) => format!(" ({part} to {to})"),
                    _ => String::new(),
                };
                check(
                    "min_obstacle_clearance_m",
                    value >= limit && t.on_terrain,
                    t.clearance_m,
                    Some(limit),
                    match t.clearance_m {
                        Some(c) => format!("vehicle {c:.3} m from the nearest obstacle{between}"),
                        None => "no obstacle or pit in the scene".to_string(),
                    },
                )
            }
            None => needs_touchdown("min_obstacle_clearance_m"),
        });
    }
    // (check, texts, whether each text must be seen)
    for (name, texts, wanted) in [
        ("events_include", &expect.events_include, true),
        ("forbid_events", &expect.forbid_events, false),
    ] {
        for text in texts {
            let found = seen.events.iter().find(|e| e.contains(text.as_str()));
            out.push(check(
                name,
                found.is_some() == wanted,
                None,
                None,
                match found {
                    Some(e) => format!("{text:?} seen: {e}"),
                    None => format!("no event mentions {text:?}"),
                },
            ));
        }
    }
    if let Some(want) = expect.fallback {
        let used = seen.used_fallback;
        out.push(check(
            "fallback",
            used == Some(want),
            None,
            None,
            match used {
                Some(true) => "the companion took its fallback".to_string(),
                Some(false) => "the companion did not take its fallback".to_string(),
                None => "no companion flew".to_string(),
            } + if want {
                " (expected it to)"
            } else {
                " (expected it not to)"
            },
        ));
    }
    if expect.touchdown_not_on_obstacle {
        if let Some(t) = seen.touchdown {
            out.push(check(
                "touchdown_not_on_obstacle",
                t.on_terrain,
                None,
                None,
                if t.on_terrain {
                    format!("touched {}, the scene's terrain", t.surface)
                } else {
                    format!("touched {}, not the scene's terrain", t.surface)
                },
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t: f64, x: f64, z: f64) -> TrajectorySample {
        TrajectorySample {
            time_s: t,
            position_m: [x, 0.0, z],
            velocity_mps: [0.0; 3],
            attitude_deg: [0.0; 3],
            mode: 5,
            armed: true,
            battery_v: 12.0,
            target_m: [0.0, 0.0, 2.0],
        }
    }

    #[test]
    fn hover_rms_uses_only_samples_in_windows() {
        let samples = vec![
            at(0.0, 9.0, 9.0),
            at(1.0, 0.3, 2.0),
            at(2.0, -0.3, 2.0),
            at(3.0, 9.0, 0.0),
        ];
        let w = [HoverWindow {
            start_s: 1.0,
            end_s: 3.0,
        }];
        let (h, v) = hover_rms(&samples, &w).unwrap();
        assert!((h - 0.3).abs() < 1e-12);
        assert!(v.abs() < 1e-12);
    }

    #[test]
    fn missing_touchdown_fails_touchdown_checks() {
        let expect = Expect {
            max_touchdown_vertical_speed_mps: Some(0.6),
            ..Expect::default()
        };
        let seen = Observed {
            outcome: Outcome::Completed,
            sim_time_s: 10.0,
            crashed: false,
            touchdown: None,
            disarm_delay_s: None,
            samples: &[],
            hover_windows: &[],
            events: &[],
            used_fallback: None,
            oracle: None,
        };
        let checks = evaluate(&expect, &seen);
        let c = checks
            .iter()
            .find(|c| c.name == "max_touchdown_vertical_speed_mps")
            .unwrap();
        assert!(!c.passed);
    }

    fn observed<'a>(events: &'a [String], used_fallback: Option<bool>) -> Observed<'a> {
        Observed {
            outcome: Outcome::Landed,
            sim_time_s: 10.0,
            crashed: false,
            touchdown: None,
            disarm_delay_s: None,
            samples: &[],
            hover_windows: &[],
            events,
            used_fallback,
            oracle: None,
        }
    }

    fn named<'a>(checks: &'a [CheckResult], name: &str) -> Vec<&'a CheckResult> {
        checks.iter().filter(|c| c.name == name).collect()
    }

    #[test]
    fn forbidden_event_texts_fail_when_seen() {
        let expect = Expect {
            forbid_events: vec!["climbing back".into(), "Battery failsafe".into()],
            ..Expect::default()
        };
        let events =
            vec!["companion → reposition: obstacle under the descent: climbing back".into()];
        let checks = evaluate(&expect, &observed(&events, None));
        let f = named(&checks, "forbid_events");
        assert_eq!(f.len(), 2);
        assert!(
            !f[0].passed && f[0].detail.contains("climbing back"),
            "{:?}",
            f[0]
        );
        assert!(f[1].passed, "{:?}", f[1]);
    }

    #[test]
    fn the_fallback_check_compares_with_what_the_companion_did() {
        for (want, used, pass) in [
            (false, Some(false), true),
            (false, Some(true), false),
            (true, Some(true), true),
            (true, Some(false), false),
            (false, None, false),
        ] {
            let expect = Expect {
                fallback: Some(want),
                ..Expect::default()
            };
            let checks = evaluate(&expect, &observed(&[], used));
            let f = named(&checks, "fallback");
            assert_eq!(f.len(), 1);
            assert_eq!(f[0].passed, pass, "{want} {used:?}: {:?}", f[0]);
        }
        // Absent key, no check.
        let checks = evaluate(&Expect::default(), &observed(&[], Some(true)));
        assert!(named(&checks, "fallback").is_empty());
    }

    #[test]
    fn a_touchdown_off_the_terrain_fails_both_touchdown_checks() {
        let t = TouchdownReport {
            time_s: 5.0,
            position_m: [0.0, 0.0, -0.2],
            vertical_speed_mps: 0.4,
            horizontal_speed_mps: 0.0,
            tilt_deg: 0.0,
            on_obstacle: false,
            on_terrain: false,
            surface: "drop-off".into(),
            clearance_m: Some(0.0),
            clearance_part: Some("body".into()),
            clearance_to: Some("pit 0".into()),
        };
        let expect = Expect {
            min_obstacle_clearance_m: Some(0.05),
            ..Expect::default()
        };
        let mut seen = observed(&[], Some(false));
        seen.touchdown = Some(&t);
        let checks = evaluate(&expect, &seen);
        assert!(!named(&checks, "touchdown_not_on_obstacle")[0].passed);
        let c = named(&checks, "min_obstacle_clearance_m")[0];
        assert!(!c.passed && c.detail.contains("body to pit 0"), "{c:?}");
    }
}
