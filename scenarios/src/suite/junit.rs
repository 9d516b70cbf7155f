//! JUnit XML of a suite, shaped for what CI systems show: one `<testcase>` per run with
//! `classname` = the scenario, `<properties>` holding every check's value and limit, a
//! `<failure>` whose message names the failing checks with value and limit, and `<error>`
//! for runs the harness could not carry out (a scenario that does not load, a run that
//! errored or panicked, outputs that could not be written).

use super::Entry;
use quick_junit::{NonSuccessKind, Property, Report, TestCase, TestCaseStatus, TestSuite};
use std::time::Duration;

/// The name of the single `<testsuite>`.
pub const SUITE_NAME: &str = "landsim scenarios";

fn number(v: Option<f64>) -> String {
    v.map_or_else(|| "null".to_string(), |x| format!("{x}"))
}

/// The `<testcase>` of one run.
pub fn test_case(e: &Entry) -> TestCase {
    let name = match e.seed {
        Some(seed) if e.file.is_empty() || e.file == e.scenario => format!("seed {seed}"),
        Some(seed) => format!("{} seed {seed}", e.file),
        None if e.file.is_empty() => "load".to_string(),
        None => format!("{} load", e.file),
    };
    let status = if e.passed {
        TestCaseStatus::success()
    } else if e.is_error() || e.output_error.is_some() {
        let mut s = TestCaseStatus::non_success(NonSuccessKind::Error);
        s.set_type("harness error");
        s.set_message(e.failure.clone().unwrap_or_else(|| e.outcome.clone()));
        s
    } else {
        let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
        s.set_type("check failed");
        s.set_message(e.failure.clone().unwrap_or_else(|| e.outcome.clone()));
        let all: Vec<String> = e
            .checks
            .iter()
            .map(|c| {
                let mark = if c.passed { "ok  " } else { "FAIL" };
                format!("[{mark}] {}", super::describe_check(c))
            })
            .collect();
        s.set_description(format!("outcome: {}\n{}", e.outcome, all.join("\n")));
        s
    };
    let mut case = TestCase::new(name, status);
    case.set_classname(e.scenario.clone());
    case.set_time(Duration::from_secs_f64(e.wall_time_s.max(0.0)));
    case.set_assertions(e.checks.len());
    let mut props = vec![
        Property::new("seed", e.seed.map_or("null".to_string(), |s| s.to_string())),
        Property::new("outcome", e.outcome.clone()),
        Property::new("artifacts", e.artifacts.display().to_string()),
    ];
    for c in &e.checks {
        props.push(Property::new(
            format!("check.{}.passed", c.name),
            c.passed.to_string(),
        ));
        props.push(Property::new(
            format!("check.{}.value", c.name),
            number(c.value),
        ));
        props.push(Property::new(
            format!("check.{}.limit", c.name),
            number(c.limit),
        ));
    }
    case.add_properties(props);
    case
}

/// The JUnit XML document of `entries`.
pub fn junit_xml(entries: &[Entry]) -> Result<String, quick_junit::SerializeError> {
    let mut suite = TestSuite::new(SUITE_NAME);
    suite.add_test_cases(entries.iter().map(test_case));
    let mut report = Report::new("landsim");
    report.add_test_suite(suite);
    report.to_string()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::report::CheckResult;
    use std::path::PathBuf;

    pub(crate) fn entry(passed: bool, outcome: &str) -> Entry {
        Entry {
            scenario: "desk_edge".into(),
            file: "desk_edge".into(),
            seed_index: 0,
            seed: Some(1),
            passed,
            outcome: outcome.into(),
            touchdown_m: None,
            clearance_m: None,
            vertical_speed_mps: None,
            time_to_land_s: None,
            decisions: None,
            sim_time_s: 10.0,
            wall_time_s: 1.0,
            failure: (!passed).then(|| "min_obstacle_clearance_m = 0.200 (limit 0.5): near".into()),
            checks: vec![CheckResult {
                name: "min_obstacle_clearance_m".into(),
                passed,
                value: Some(0.2),
                limit: Some(0.5),
                detail: "near".into(),
            }],
            verdict: None,
            artifacts: PathBuf::from("desk_edge-seed1"),
            output_error: None,
        }
    }

    #[test]
    fn a_failed_check_is_a_failure_with_value_limit_and_classname() {
        let xml = junit_xml(&[entry(false, "landed")]).unwrap();
        assert!(xml.contains("classname=\"desk_edge\""), "{xml}");
        assert!(xml.contains("<failure"), "{xml}");
        assert!(!xml.contains("<error"), "{xml}");
        assert!(xml.contains("(limit 0.5)"), "{xml}");
        assert!(
            xml.contains("name=\"check.min_obstacle_clearance_m.limit\" value=\"0.5\""),
            "{xml}"
        );
    }

    #[test]
    fn a_harness_error_is_an_error() {
        let mut e = entry(false, crate::suite::ERROR_OUTCOME);
        e.checks.clear();
        let xml = junit_xml(&[e, entry(true, "landed")]).unwrap();
        assert!(xml.contains("<error"), "{xml}");
        assert!(!xml.contains("<failure"), "{xml}");
        assert!(xml.contains("tests=\"2\""), "{xml}");
    }
}
