//! What `glad map`, `glad trial` and `glad trials` print: a map's summary, one trial's line, and a
//! batch's shares with one line per merge road.

use std::fmt::Write;

use crate::map::{Map, MapSummary};
use crate::trial::batch::BatchSummary;
use crate::trial::TrialOutcome;

/// `glad map`: name, counts, the merge roads and the POIs.
pub fn map_summary(map: &Map, summary: &MapSummary) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "map         {} (sha256 {})",
        summary.name,
        &summary.sha256[..16]
    );
    let _ = writeln!(out, "roads       {}", summary.roads);
    let _ = writeln!(out, "lanes       {}", summary.lanes);
    let _ = writeln!(out, "junctions   {}", summary.junctions);
    let _ = writeln!(out, "merge roads {}", summary.merge_roads);
    for r in &map.merge_roads {
        let _ = writeln!(
            out,
            "  M{:<3} {:<10} {} lanes, {:.0} m",
            r.index,
            r.name,
            r.lanes.len(),
            r.length
        );
    }
    let _ = writeln!(
        out,
        "pois        {}",
        if summary.pois.is_empty() {
            "none".into()
        } else {
            summary.pois.join(", ")
        }
    );
    out
}

/// `glad trial`: one line with the outcome and the label.
pub fn trial_line(t: &TrialOutcome) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "seed {} road {} {} ({} → {}), {} vehicles: {}, min gap {:.2} m at t+{:.1} s, label {}",
        t.seed,
        t.road,
        t.behavior.name(),
        t.ego_lane,
        t.target_lane,
        t.vehicles,
        if t.collision {
            "collision"
        } else {
            "no collision"
        },
        t.min_gap,
        t.min_gap_time_s,
        if t.label { "UNSAFE" } else { "safe" }
    );
    out
}

/// `glad trials`: the shares over the run, then one line per merge road.
pub fn trials_table(map: &Map, summary: &BatchSummary) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{} trials on {} ({} merge roads): unsafe share {:.3} (paper rule), {:.3} (centre 5 m), collisions {:.3}, {:.1} trials/s",
        summary.count,
        map.name,
        map.merge_roads.len(),
        summary.unsafe_share,
        summary.unsafe_share_center5m,
        summary.collision_share,
        summary.trials_per_s
    );
    for r in &summary.per_road {
        let _ = writeln!(
            out,
            "  {:<10} {:>4} trials, unsafe {:.2}",
            r.road, r.count, r.unsafe_share
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_summary_lists_every_merge_road_and_the_pois() {
        let map = Map::builtin();
        let summary = map.summary();
        let text = map_summary(&map, &summary);
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].starts_with(&format!("map         {} (sha256 ", summary.name)));
        assert_eq!(lines.len(), 6 + map.merge_roads.len(), "{text}");
        assert!(lines[5 + map.merge_roads.len()].starts_with("pois        "));
    }
}
