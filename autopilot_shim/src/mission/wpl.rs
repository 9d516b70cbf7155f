//! QGC WPL 110 mission files, as QGroundControl, MAVProxy (`wp save`/`wp load`) and Mission
//! Planner write them: the header `QGC WPL 110`, then one item per line with 12 fields
//! separated by tabs (or spaces): `INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT LON ALT
//! AUTOCONTINUE`. Line 1 (index 0) is home. Blank lines are skipped.
//!
//! Parsing checks the form only (numbers, known frame and command numbers, consecutive
//! indices); whether the vehicle can fly an item is [`super::MissionItem::from_raw`]'s
//! question.

// MAV_FRAME_GLOBAL_INT / _RELATIVE_ALT_INT and MISSION_ITEM are deprecated in MAVLink but
// still what ArduPilot, MAVProxy, QGroundControl and WPL files use.
#![allow(deprecated)]

use ::mavlink::dialects::ardupilotmega::{MavCmd, MavFrame, MISSION_ITEM_INT_DATA};
use num_traits::FromPrimitive;

/// The header line.
pub const HEADER: &str = "QGC WPL 110";

/// A malformed line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct WplError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong, and what was expected.
    pub message: String,
}

/// Parses a WPL 110 text into items with their sequence numbers (index 0 = home included),
/// latitude and longitude in degE7 and global frames as their `_INT` forms.
pub fn parse(text: &str) -> Result<Vec<MISSION_ITEM_INT_DATA>, WplError> {
    let mut lines = text.lines().enumerate();
    let err = |line: usize, message: String| WplError {
        line: line + 1,
        message,
    };
    match lines.next() {
        Some((_, h)) if h.trim() == HEADER => {}
        Some((i, h)) => {
            return Err(err(
                i,
                format!("expected the header {HEADER:?}, found {:?}", h.trim()),
            ))
        }
        None => {
            return Err(err(
                0,
                format!("empty file, expected the header {HEADER:?}"),
            ))
        }
    }
    let mut items = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != 12 {
            return Err(err(
                i,
                format!(
                    "expected 12 fields (INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT LON ALT AUTOCONTINUE), found {}",
                    f.len()
                ),
            ));
        }
        let int = |k: usize, name: &str| -> Result<u32, WplError> {
            f[k].parse::<u32>().map_err(|_| {
                err(
                    i,
                    format!("{name}: expected a whole number ≥ 0, found {:?}", f[k]),
                )
            })
        };
        let real = |k: usize, name: &str| -> Result<f64, WplError> {
            match f[k].parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(err(
                    i,
                    format!("{name}: expected a finite number, found {:?}", f[k]),
                )),
            }
        };
        let seq = int(0, "INDEX")?;
        if seq as usize != items.len() {
            return Err(err(
                i,
                format!(
                    "INDEX: expected {} (items are numbered from 0 in order), found {seq}",
                    items.len()
                ),
            ));
        }
        let seq = u16::try_from(seq).map_err(|_| err(i, "INDEX: too many items".into()))?;
        let frame_n = int(2, "FRAME")?;
        let frame = MavFrame::from_u32(frame_n)
            .ok_or_else(|| err(i, format!("FRAME: {frame_n} is not a MAV_FRAME")))?;
        let cmd_n = int(3, "COMMAND")?;
        let command = MavCmd::from_u32(cmd_n)
            .ok_or_else(|| err(i, format!("COMMAND: {cmd_n} is not a MAV_CMD")))?;
        let lat = real(8, "LAT")?;
        let lon = real(9, "LON")?;
        if lat.abs() > 90.0 {
            return Err(err(i, format!("LAT: expected −90…90 degrees, found {lat}")));
        }
        if lon.abs() > 180.0 {
            return Err(err(
                i,
                format!("LON: expected −180…180 degrees, found {lon}"),
            ));
        }
        let (frame, x, y) = match frame {
            MavFrame::MAV_FRAME_GLOBAL | MavFrame::MAV_FRAME_GLOBAL_INT => (
                MavFrame::MAV_FRAME_GLOBAL_INT,
                (lat * 1e7).round() as i32,
                (lon * 1e7).round() as i32,
            ),
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT
            | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => (
                MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                (lat * 1e7).round() as i32,
                (lon * 1e7).round() as i32,
            ),
            other => (other, lat.round() as i32, lon.round() as i32),
        };
        let p = |k: usize, name: &str| real(k, name).map(|v| v as f32);
        items.push(MISSION_ITEM_INT_DATA {
            param1: p(4, "P1")?,
            param2: p(5, "P2")?,
            param3: p(6, "P3")?,
            param4: p(7, "P4")?,
            x,
            y,
            z: p(10, "ALT")?,
            seq,
            command,
            frame,
            current: u8::from(int(1, "CURRENT")? != 0),
            autocontinue: u8::from(int(11, "AUTOCONTINUE")? != 0),
            ..Default::default()
        });
    }
    Ok(items)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const MISSION: &str = "QGC WPL 110\n\
        0\t1\t0\t16\t0\t0\t0\t0\t-35.363261\t149.165230\t584.0\t1\n\
        1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t5\t1\n\
        2\t0\t3\t16\t2\t1\t0\t0\t-35.3632\t149.1653\t5\t1\n\
        3\t0\t3\t21\t0\t0\t0\t0\t0\t0\t0\t1\n";

    #[test]
    fn reads_a_mavproxy_file() {
        let items = parse(MISSION).unwrap();
        assert_eq!(items.len(), 4);
        assert_eq!(items[1].command, MavCmd::MAV_CMD_NAV_TAKEOFF);
        assert_eq!(items[1].frame, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT);
        assert_eq!(items[2].x, -353_632_000);
        assert_eq!(items[2].y, 1_491_653_000);
        assert_eq!(items[2].param1, 2.0);
        assert_eq!(items[3].command, MavCmd::MAV_CMD_NAV_LAND);
    }

    #[test]
    fn errors_name_the_line_and_field() {
        let e = parse("QGC WPL 100\n").unwrap_err();
        assert_eq!(e.line, 1);
        let e = parse("QGC WPL 110\n0 1 0 16 0 0 0 0 0 0 nan 1\n").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("ALT"), "{e}");
        let e =
            parse("QGC WPL 110\n0 1 0 16 0 0 0 0 0 0 0 1\n2 0 3 16 0 0 0 0 0 0 0 1\n").unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.message.contains("INDEX"), "{e}");
        let e = parse("QGC WPL 110\n0 1 0 65000 0 0 0 0 0 0 0 1\n").unwrap_err();
        assert!(e.message.contains("COMMAND"), "{e}");
        let e = parse("QGC WPL 110\n0 1 0 16 0 0 0 0 95 0 0 1\n").unwrap_err();
        assert!(e.message.contains("LAT"), "{e}");
    }

    proptest! {
        #[test]
        fn never_panics(text in ".{0,400}") {
            let _ = parse(&format!("{HEADER}\n{text}"));
            let _ = parse(&text);
        }
    }
}
