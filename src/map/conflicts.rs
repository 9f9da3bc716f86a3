//! Conflict zones of a junction: where the paths of two junction lanes come close enough for two
//! cars to touch — a crossing, or two lanes converging on one exit. The world's traffic uses them
//! for right of way at signal-free junctions (a vehicle yields, before the zone, to one that entered
//! the junction first and has not cleared the zone).
//!
//! Lanes that leave the same entrance together (diverging) do not conflict — one follows the other
//! until they part — nor do consecutive lanes of one path.

use serde::Serialize;

use super::graph::{Lane, LaneIdx};

/// Centre distance (m) below which two cars on two lanes' centrelines would touch: a car is about
/// 1.9 m wide, and a turning car's corner sweeps a little more.
pub const CONFLICT_DISTANCE_M: f32 = 2.6;

/// Sampling step (m) along a junction lane when looking for conflicts.
const STEP_M: f32 = 0.5;

/// Where a junction lane's path meets another's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Conflict {
    /// The other junction lane.
    pub other: LaneIdx,
    /// Arc length (m) on this lane where the zone begins.
    pub enter_s: f32,
    /// Arc length (m) on the other lane where the zone ends (a vehicle there has cleared it once its
    /// rear is past this point).
    pub other_exit_s: f32,
}

/// For every lane, its conflicts with the other lanes of the same junction (empty outside
/// junctions); symmetric: `b` is in `a`'s list exactly when `a` is in `b`'s. Quadratic in the lanes
/// of a junction; a few milliseconds for a town.
pub fn junction_conflicts(lanes: &[Lane]) -> Vec<Vec<Conflict>> {
    let mut out = vec![Vec::new(); lanes.len()];
    for a in lanes.iter().filter(|l| l.junction.is_some()) {
        for b in lanes
            .iter()
            .filter(|b| b.id > a.id && b.junction == a.junction)
        {
            if a.successors.contains(&b.id) || b.successors.contains(&a.id) {
                continue;
            }
            if let Some(z) = zone(a, b) {
                out[a.id.index()].push(Conflict {
                    other: b.id,
                    enter_s: z.a.0,
                    other_exit_s: z.b.1,
                });
                out[b.id.index()].push(Conflict {
                    other: a.id,
                    enter_s: z.b.0,
                    other_exit_s: z.a.1,
                });
            }
        }
    }
    out
}

/// The stretch where two centrelines are within [`CONFLICT_DISTANCE_M`]: `(first, last)` arc
/// length (m) on each.
struct Zone {
    a: (f32, f32),
    b: (f32, f32),
}

/// The first zone where `b`'s centreline comes within [`CONFLICT_DISTANCE_M`] of `a`'s (sampled
/// along `a`); `None` when they never come that close or only where both begin (a shared entrance).
fn zone(a: &Lane, b: &Lane) -> Option<Zone> {
    let close = |s: f32| -> Option<f32> {
        let st = b.centre.project(a.centre.point_at(s));
        (st.beyond == 0.0 && st.t.abs() < CONFLICT_DISTANCE_M).then_some(st.s)
    };
    let steps = (a.length / STEP_M).ceil() as usize;
    let mut z: Option<Zone> = None;
    for s in (0..=steps).map(|k| (k as f32 * STEP_M).min(a.length)) {
        match (close(s), z.as_mut()) {
            (Some(sb), None) => {
                z = Some(Zone {
                    a: (s, s),
                    b: (sb, sb),
                })
            }
            (Some(sb), Some(z)) => {
                z.a.1 = s;
                z.b = (z.b.0.min(sb), z.b.1.max(sb));
            }
            (None, Some(_)) => break,
            (None, None) => {}
        }
    }
    let z = z?;
    // Together from the start: a shared entrance, where following decides.
    if z.a.0 < 1.0 && z.b.0 < 1.0 {
        return None;
    }
    Some(z)
}

#[cfg(test)]
mod tests {
    use crate::map::Map;

    #[test]
    fn the_towns_crossings_and_merges_conflict_and_shared_entrances_do_not() {
        let map = Map::builtin();
        let lanes = &map.graph.lanes;
        let table = &map.conflicts;
        assert_eq!(table.len(), lanes.len());
        let mut crossings = 0;
        let mut merges = 0;
        for a in lanes.iter().filter(|l| l.junction.is_some()) {
            for c in &table[a.id.index()] {
                let b = &lanes[c.other];
                assert_eq!(a.junction, b.junction);
                // Lanes from one entrance never conflict with each other.
                assert!(
                    a.predecessors.iter().all(|p| !b.predecessors.contains(p)),
                    "{} and {} share an entrance",
                    a.name(),
                    b.name()
                );
                assert!(c.enter_s >= 0.0 && c.enter_s <= a.length);
                assert!(c.other_exit_s >= 0.0 && c.other_exit_s <= b.length + 1e-3);
                if a.successors.iter().any(|s| b.successors.contains(s)) {
                    merges += 1;
                } else {
                    crossings += 1;
                }
            }
            for c in &table[a.id.index()] {
                assert!(table[c.other.index()].iter().any(|d| d.other == a.id));
            }
        }
        assert!(crossings > 100, "{crossings} crossings");
        assert!(merges > 10, "{merges} merges");
        // Outside junctions there are none.
        assert!(lanes
            .iter()
            .filter(|l| l.junction.is_none())
            .all(|l| table[l.id.index()].is_empty()));
    }
}
