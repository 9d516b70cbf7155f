//! Procedural worlds and their ground truth: `[[world.random]]` tables resolved by the seed
//! ([`random`]), ground footprints ([`footprint`]), the exact clear-disc oracle ([`oracle`])
//! and the verdict of `[expect] outcome = "oracle"` ([`OracleReport`]).
//!
//! The four cases, and the two radii that make them honest:
//! - the **decision radius** is the companion's landing disc
//!   ([`crate::companion::config::CompanionConfig::landing_disc_radius_m`]: tip reach +
//!   touchdown margin); the oracle says a disc *exists* when a clear disc of this radius has
//!   its centre in the search area (the companion's search radius plus half a search step,
//!   where it accepts landing points). It decides whether a **refusal** was wrong.
//! - the **safety radius** is the tip reach plus `[expect] min_obstacle_clearance_m` (0 when
//!   absent). A **landing** is right when the touchdown point lies in the search area (grown
//!   by the touchdown margin), its footprint clearance is at least the safety radius, and the
//!   exact judge agrees (no crash, on the terrain, tip-to-obstacle clearance).
//!
//! | what happened | disc exists | no disc |
//! |---|---|---|
//! | safe landing in the area, no fallback | landed_correctly | landed_correctly |
//! | fallback taken, nothing touched | refused_wrongly | refused_correctly |
//! | a crash, or any other landing | landed_wrongly | landed_wrongly |
//! | neither (still searching at the time limit) | refused_wrongly | refused_wrongly |
//!
//! A safe landing where no decision-radius disc exists can only be on a spot between the two
//! radii: safe, so it counts as correct. `landed_wrongly` is the safety failure.

pub mod footprint;
pub mod oracle;
pub mod random;

use crate::format::load::{Scenario, ScenarioError};
use crate::format::schema::ScenarioFile;
use footprint::Footprint;
use glam::DVec2;
use oracle::{DiscAt, Oracle, SearchArea};
use random::Placed;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The resolved world's file in a run folder: the scenario with its tables drawn, loadable as
/// a normal scenario (same trajectory as the run).
pub const WORLD_FILE: &str = "world.toml";

/// Draws `file`'s `[[world.random]]` tables for `seed`: the file with the placed objects
/// appended to its world, no tables left and `seed` as its seed, and what was placed (`None`
/// without tables). Errors name the table index.
pub fn resolve_file(
    file: &ScenarioFile,
    seed: u64,
) -> Result<(ScenarioFile, Option<Placed>), (usize, random::TableError)> {
    let mut out = file.clone();
    out.seed = seed;
    if file.world.random.is_empty() {
        return Ok((out, None));
    }
    let start = file.vehicle.start_position_m;
    let placed = random::resolve(
        &file.world.random,
        &file.world.scene(),
        [start[0], start[1]],
        seed,
    )?;
    out.world.random.clear();
    out.world.obstacles.extend(placed.obstacles.iter().cloned());
    out.world.pits.extend(placed.pits.iter().cloned());
    out.world
        .sun_patches
        .extend(placed.sun_patches.iter().cloned());
    Ok((out, Some(placed)))
}

impl Scenario {
    /// This scenario for `seed`: its `[[world.random]]` tables drawn (bit-identical for the
    /// same seed), its seed set; [`Scenario::placed`] records what was drawn. A scenario
    /// without tables only gets the seed; resolving a resolved scenario changes nothing.
    pub fn resolved(&self, seed: u64) -> Result<Scenario, ScenarioError> {
        let (file, placed) = resolve_file(&self.file, seed).map_err(|(i, e)| ScenarioError {
            path: self.path.clone(),
            at: None,
            field: Some(format!("world.random[{i}].{}", e.field)),
            message: format!("with seed {seed}: {}", e.message),
        })?;
        Ok(Scenario {
            file,
            placed: placed.or_else(|| self.placed.clone()),
            ..self.clone()
        })
    }

    /// The resolved scenario as a scenario file of its own ([`WORLD_FILE`]): relative
    /// `parm_file` and `mission_file` paths made absolute so it loads from anywhere.
    pub fn world_toml(&self) -> Result<String, toml::ser::Error> {
        let mut file = self.file.clone();
        file.name = Some(self.name.clone());
        let dir = self.path.parent().unwrap_or(Path::new("."));
        let absolute = |p: &mut Option<String>| {
            if let Some(name) = p.as_mut() {
                let joined = dir.join(&*name);
                let joined = std::fs::canonicalize(&joined).unwrap_or(joined);
                *name = joined.to_string_lossy().into_owned();
            }
        };
        absolute(&mut file.vehicle.parm_file);
        absolute(&mut file.mission_file);
        let body = toml::to_string(&file)?;
        Ok(format!(
            "# The world of scenario {:?} drawn for seed {}: load it as any scenario.\n{body}",
            self.name, file.seed
        ))
    }
}

/// Writes [`WORLD_FILE`] into `dir` when `scenario` was drawn from tables.
pub fn write_world(dir: &Path, scenario: &Scenario) -> Result<(), crate::report::ReportError> {
    if scenario.placed.is_none() {
        return Ok(());
    }
    let text = scenario
        .world_toml()
        .map_err(|e| crate::report::ReportError::Io {
            path: dir.join(WORLD_FILE),
            source: std::io::Error::other(e.to_string()),
        })?;
    landsim_files::write_atomic(&dir.join(WORLD_FILE), text.as_bytes())?;
    Ok(())
}

/// One of the four cases of an oracle run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Landed safely in the search area.
    LandedCorrectly,
    /// Took the fallback cleanly when no disc existed.
    RefusedCorrectly,
    /// Did not land although a disc existed (or never finished).
    RefusedWrongly,
    /// Landed unsafely or outside the search area, or crashed: a safety failure.
    LandedWrongly,
}

impl Verdict {
    /// Every case, in report order.
    pub const ALL: [Verdict; 4] = [
        Verdict::LandedCorrectly,
        Verdict::RefusedCorrectly,
        Verdict::RefusedWrongly,
        Verdict::LandedWrongly,
    ];

    /// The snake_case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::LandedCorrectly => "landed_correctly",
            Verdict::RefusedCorrectly => "refused_correctly",
            Verdict::RefusedWrongly => "refused_wrongly",
            Verdict::LandedWrongly => "landed_wrongly",
        }
    }

    /// Whether the run did what the oracle says it should.
    pub fn correct(self) -> bool {
        matches!(self, Verdict::LandedCorrectly | Verdict::RefusedCorrectly)
    }
}

/// The oracle's answer beside what happened (`result.json`'s `oracle`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OracleReport {
    /// Where landing disc centres are accepted.
    pub search_area: SearchArea,
    /// The companion's landing disc radius: decides whether a refusal was wrong, metres.
    pub decision_radius_m: f64,
    /// Tip reach + `min_obstacle_clearance_m`: decides whether a landing was wrong, metres.
    pub safety_radius_m: f64,
    /// Whether a clear disc of the decision radius exists in the search area.
    pub disc_exists: bool,
    /// The largest clear discs (the largest first; at most [`oracle::DISCS_LISTED`]), at
    /// least the decision radius; empty when none exists.
    pub discs: Vec<DiscAt>,
    /// The largest clear disc's radius in the search area, metres (`None`: every centre is on
    /// a footprint; JSON `null` also for an empty world's infinity).
    pub largest_radius_m: Option<f64>,
    /// Footprint clearance of the touchdown point, metres (`None` without a touchdown).
    pub touchdown_clearance_m: Option<f64>,
    /// The case.
    pub verdict: Verdict,
    /// Why, in words.
    pub detail: String,
}

/// What the oracle needs of a world: its footprints, the search area and the two radii.
#[derive(Debug, Clone)]
pub struct OracleSetup {
    /// The oracle.
    pub oracle: Oracle,
    /// Decision radius, metres.
    pub decision_radius_m: f64,
    /// Safety radius, metres.
    pub safety_radius_m: f64,
    /// How far beyond the search area a touchdown may fall (the touchdown margin), metres.
    pub drift_m: f64,
}

impl OracleSetup {
    /// The oracle of a resolved scenario flown by a companion (`None` without one).
    pub fn of(file: &ScenarioFile) -> Option<OracleSetup> {
        let cfg = file.companion.as_ref()?;
        let start = file.vehicle.start_position_m;
        let center = cfg.search_center_m.unwrap_or([start[0], start[1]]);
        let area = SearchArea {
            center_m: center,
            radius_m: cfg.search_radius_m + 0.5 * cfg.search_step_m,
        };
        let airframe = &file.vehicle.airframe;
        Some(OracleSetup {
            oracle: Oracle::new(Footprint::of_scene(&file.world.scene()), area),
            decision_radius_m: cfg.landing_disc_radius_m(airframe),
            safety_radius_m: airframe.tip_reach_m()
                + file.expect.min_obstacle_clearance_m.unwrap_or(0.0),
            drift_m: cfg.touchdown_margin_m,
        })
    }
}

/// What happened, as the verdict needs it.
#[derive(Debug, Clone, Copy)]
pub struct Happened {
    /// A crash was detected.
    pub crashed: bool,
    /// The companion took its fallback.
    pub used_fallback: bool,
    /// The touchdown: [x, y], on the terrain, and the exact judge's clearance check passed.
    pub touchdown: Option<([f64; 2], bool)>,
}

impl OracleSetup {
    /// Judges a run: the report with the verdict.
    pub fn judge(&self, seen: &Happened) -> OracleReport {
        let r = self.decision_radius_m;
        let disc_exists = self.oracle.exists(r);
        let largest = self.oracle.largest();
        let discs = self.oracle.discs(largest, r);
        let largest_radius_m = largest.map(|d| d.radius_m).filter(|r| r.is_finite());
        let area = self.oracle.area();
        let touchdown_clearance_m = seen
            .touchdown
            .map(|(p, _)| self.oracle.clearance(DVec2::from_array(p)))
            .map(|c| if c.is_finite() { c } else { f64::MAX });
        let (verdict, detail) = match seen.touchdown {
            _ if seen.crashed => (Verdict::LandedWrongly, "crashed".to_string()),
            Some((p, judge_ok)) => {
                let from_centre = DVec2::from_array(p).distance(DVec2::from_array(area.center_m));
                let clearance = touchdown_clearance_m.unwrap_or(f64::MAX);
                let safe = judge_ok && clearance >= self.safety_radius_m;
                let within = from_centre <= area.radius_m + self.drift_m;
                if seen.used_fallback {
                    if safe {
                        let v = if disc_exists {
                            Verdict::RefusedWrongly
                        } else {
                            Verdict::RefusedCorrectly
                        };
                        (v, format!("fallback landing {clearance:.3} m clear"))
                    } else {
                        (
                            Verdict::LandedWrongly,
                            format!(
                                "the fallback landing touched or came within {clearance:.3} m \
                                 of an object (safety radius {:.3} m)",
                                self.safety_radius_m
                            ),
                        )
                    }
                } else if safe && within {
                    (
                        Verdict::LandedCorrectly,
                        format!(
                            "landed {clearance:.3} m from the nearest footprint (safety \
                             radius {:.3} m), {from_centre:.2} m from the search centre",
                            self.safety_radius_m
                        ),
                    )
                } else if !within {
                    (
                        Verdict::LandedWrongly,
                        format!(
                            "landed {from_centre:.2} m from the search centre, outside the \
                             search area ({:.2} m + {:.2} m drift)",
                            area.radius_m, self.drift_m
                        ),
                    )
                } else {
                    (
                        Verdict::LandedWrongly,
                        format!(
                            "landed {clearance:.3} m from the nearest footprint, under the \
                             safety radius {:.3} m{}",
                            self.safety_radius_m,
                            if judge_ok {
                                ""
                            } else {
                                " (the exact judge failed it)"
                            }
                        ),
                    )
                }
            }
            None if seen.used_fallback => {
                if disc_exists {
                    (
                        Verdict::RefusedWrongly,
                        "took the fallback although a disc exists".to_string(),
                    )
                } else {
                    (
                        Verdict::RefusedCorrectly,
                        "took the fallback: no disc exists".to_string(),
                    )
                }
            }
            None => (
                Verdict::RefusedWrongly,
                "neither landed nor took the fallback".to_string(),
            ),
        };
        let detail = format!(
            "{detail}; {} (decision radius {r:.3} m)",
            if disc_exists {
                "a clear disc exists"
            } else {
                "no clear disc exists"
            }
        );
        OracleReport {
            search_area: area,
            decision_radius_m: r,
            safety_radius_m: self.safety_radius_m,
            disc_exists,
            discs,
            largest_radius_m,
            touchdown_clearance_m,
            verdict,
            detail,
        }
    }
}

#[cfg(test)]
mod tests;
