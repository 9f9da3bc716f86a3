//! Lane queries: the leader IDM follows along a vehicle's lanes (with junction right of way), and
//! the nearest vehicles ahead and behind in a given lane.

use std::borrow::Cow;
use std::f32::consts::FRAC_1_SQRT_2;

use smallvec::{smallvec, SmallVec};

use super::idm::Leader;
use super::junction::{goes_first, has_right_of_way};
use super::traffic::{overlaps_lane, FarLane, Overlap, Search, Vehicle, VehicleId, World};
use crate::map::geometry::{dist, wrap_angle};
use crate::map::lane_index::MAX_HALF_DIAGONAL_M;
use crate::map::{Lane, LaneIdx, Station, LEVEL_SEPARATION_M};

/// Slack (m) kept below a [`FarLane`]'s margin against rounding in the bound.
const FAR_LANE_SLACK_M: f32 = 0.01;

impl World<'_> {
    /// The lanes `v`'s body overlaps where it is now, ascending: those of the map's lane index
    /// near its centre (every lane for a body too large for the index, or off its box) whose
    /// centreline it projects on within the ends and whose width its body reaches into.
    pub(super) fn overlaps_of(&self, v: &Vehicle) -> Vec<Overlap> {
        if !v.active {
            return Vec::new();
        }
        let lanes = &self.map.graph.lanes;
        let p = v.state.position();
        let overlap = |lane: LaneIdx| self.overlap_on(v, lane);
        let near = self
            .map
            .lane_index
            .lanes_near(p)
            .filter(|_| 0.5 * v.model.length.hypot(v.model.width) <= MAX_HALF_DIAGONAL_M);
        let mut out: Vec<Overlap> = match near {
            Some((cell, everywhere)) => cell
                .iter()
                .chain(everywhere)
                .filter_map(|&l| overlap(l))
                .collect(),
            None => (0..lanes.len())
                .map(LaneIdx::new)
                .filter_map(overlap)
                .collect(),
        };
        out.sort_unstable_by_key(|o| o.lane);
        out
    }

    /// [`World::overlaps_of`] after a move, into `out`, skipping the lanes `old` shows still out
    /// of reach and writing into `skips` (cleared first) those out of reach for the next move: a
    /// lane whose lateral lower bound exceeded the reach by a margin stays out of reach until the
    /// vehicle has moved that far, because the bound changes by at most the distance moved. Same
    /// overlaps as [`World::overlaps_of`].
    pub(super) fn overlaps_skipping(
        &self,
        v: &Vehicle,
        old: &[FarLane],
        skips: &mut Vec<FarLane>,
        out: &mut Vec<Overlap>,
    ) {
        skips.clear();
        out.clear();
        let lanes = &self.map.graph.lanes;
        let p = v.state.position();
        let half_diagonal = 0.5 * v.model.length.hypot(v.model.width);
        let near = self
            .map
            .lane_index
            .lanes_near(p)
            .filter(|_| half_diagonal <= MAX_HALF_DIAGONAL_M);
        let Some((cell, everywhere)) = near.filter(|_| v.active) else {
            out.extend(self.overlaps_of(v));
            return;
        };
        let height = self.height_of(v);
        // The move's own-lane projection, when it was made from here (the same answer as
        // projecting again).
        let own = self.own_foot(v.id).filter(|f| f.at == p);
        let mut cursor = 0;
        for &lane in cell.iter().chain(everywhere) {
            let l = &lanes[lane];
            let reach = l.width / 2.0 + half_diagonal;
            // Candidates come in the same order while the cell stays: look at the next one first.
            let known = match old.get(cursor) {
                Some(f) if f.lane == lane => Some(cursor),
                _ => old.iter().position(|f| f.lane == lane),
            };
            if let Some(k) = known {
                cursor = k + 1;
                let f = old[k];
                if dist(p, f.at) < f.bound - reach - FAR_LANE_SLACK_M {
                    skips.push(f);
                    continue;
                }
            }
            // The own foot answers when its bound is known to be within reach.
            let found = own
                .filter(|f| f.lane == lane)
                .and_then(|f| f.foot.within(reach));
            let projected = match found {
                Some(found) => Ok(found),
                None => l.centre.project_or_bound(p, reach),
            };
            match projected {
                Err(bound) => skips.push(FarLane { lane, at: p, bound }),
                Ok((station, heading)) => match overlap_at(v, height, l, station, heading) {
                    Some(overlap) => out.push(overlap),
                    // Beyond an end (the lane before or after the vehicle's): no overlap until
                    // the vehicle has moved as far as the margin, kept as a bound past the reach.
                    None if station.beyond > 0.0 => skips.push(FarLane {
                        lane,
                        at: p,
                        bound: reach + l.centre.beyond_margin(p, &station),
                    }),
                    None => {}
                },
            }
        }
        out.sort_unstable_by_key(|o| o.lane);
    }

    /// `v`'s station on `lane` if its body overlaps the lane there (projected within the ends).
    fn overlap_on(&self, v: &Vehicle, lane: LaneIdx) -> Option<Overlap> {
        let l = &self.map.graph.lanes[lane];
        // Out of reach without projecting: no point of the body can be on the lane.
        let half_diagonal = 0.5 * v.model.length.hypot(v.model.width);
        let station = l
            .centre
            .project_within(v.state.position(), l.width / 2.0 + half_diagonal)?;
        let heading = l.centre.heading_at(station.s);
        overlap_at(v, self.height_of(v), l, station, heading)
    }

    /// `o`'s station on `lane` and the lane's heading there, if its body overlaps the lane:
    /// looked up in what was refiled after its last move, or (walking) projected afresh.
    pub(super) fn station_on(
        &self,
        o: &Vehicle,
        lane: LaneIdx,
        search: Search,
    ) -> Option<(Station, f32)> {
        let found = match search {
            Search::Indexed => self.overlaps[o.id.index()]
                .iter()
                .find(|x| x.lane == lane)
                .copied(),
            Search::Walk => self.overlap_on(o, lane),
        };
        found.map(|x| (x.station, x.heading))
    }

    /// The active vehicles other than `id` within its perception range, ascending by id.
    fn candidates(&self, id: VehicleId, search: Search) -> Cow<'_, [VehicleId]> {
        match search {
            Search::Indexed => Cow::Borrowed(self.near(id)),
            Search::Walk => {
                let p = self.vehicles[id].state.position();
                self.vehicles
                    .iter()
                    .filter(|o| o.active && o.id != id)
                    .filter(|o| dist(o.state.position(), p) <= self.config.perception_range_m)
                    .map(|o| o.id)
                    .collect::<Vec<_>>()
                    .into()
            }
        }
    }

    /// The nearest vehicle ahead of `id` whose body overlaps one of the lanes it drives (its lane,
    /// the next planned lanes, and while changing lanes the lane it leaves), as IDM sees it.
    pub fn leader_of(&self, id: VehicleId) -> Option<Leader> {
        self.leader_with_id(id).map(|(_, leader)| leader)
    }

    /// [`World::leader_of`] together with the leading vehicle's id: who `id` waits for.
    pub fn leader_with_id(&self, id: VehicleId) -> Option<(VehicleId, Leader)> {
        self.leader_searched(id, Search::Indexed)
    }

    /// [`World::leader_with_id`], finding the candidates by `search`.
    pub(super) fn leader_searched(
        &self,
        id: VehicleId,
        search: Search,
    ) -> Option<(VehicleId, Leader)> {
        let v = &self.vehicles[id];
        let lanes = &self.map.graph.lanes;
        // (lane, arc length at which the lane starts relative to the vehicle's own s)
        let mut corridor: SmallVec<[(LaneIdx, f32); 4]> = smallvec![(v.lane, 0.0)];
        let mut start = lanes[v.lane].length;
        for &l in v.route.iter().take(2) {
            corridor.push((l, start));
            start += lanes[l].length;
        }
        if let Some(lc) = v.lane_change {
            let st = lanes[lc.from].centre.project(v.state.position());
            corridor.push((lc.from, v.s - st.s));
        }
        let mut best: Option<(VehicleId, Leader)> = None;
        for o in self
            .candidates(id, search)
            .iter()
            .map(|&o| &self.vehicles[o])
        {
            for &(lane, offset) in &corridor {
                let Some((st, heading)) = self.station_on(o, lane, search) else {
                    continue;
                };
                // A vehicle crossing the corridor (its heading 45° or more off the lane's) is
                // yielded to only when it is in a junction and entered its junction first: without
                // signals, crossing vehicles that each wait for the other lock the junction.
                let crossing = wrap_angle(o.state.yaw - heading).cos() < FRAC_1_SQRT_2;
                let same_junction = lanes[v.lane].junction.is_some()
                    && lanes[v.lane].junction == lanes[o.lane].junction;
                let yields = if same_junction {
                    self.crosses_first(o, v)
                } else {
                    has_right_of_way(o, v)
                };
                if crossing && !yields {
                    continue;
                }
                let d = st.s + offset - v.s;
                if d <= 0.0 {
                    continue;
                }
                // Two vehicles on converging lanes may each have the other ahead on its path; if
                // both waited, neither would move. The one that goes first ignores the other.
                if o.lane != lane
                    && ((self.is_ahead_on_path(v, o, search) && goes_first(v, o))
                        || self.waits_for(o, v))
                {
                    continue;
                }
                let speed = o.state.speed * wrap_angle(o.state.yaw - heading).cos();
                if best.is_none_or(|b| d < b.1.distance) {
                    best = Some((o.id, Leader { distance: d, speed }));
                }
                break;
            }
        }
        match (best, self.junction_yield(v)) {
            (Some(b), Some(y)) if y.1.distance < b.1.distance => Some(y),
            (None, y) => y,
            (b, _) => b,
        }
    }

    /// The nearest vehicles ahead and behind `id` whose bodies overlap `lane`: `(ahead, behind)`,
    /// each `(vehicle, centre distance along the lane (m), speed along the lane (m/s))`.
    pub fn neighbours_in_lane(&self, id: VehicleId, lane: LaneIdx) -> (Neighbour, Neighbour) {
        self.neighbours_searched(id, lane, Search::Indexed)
    }

    /// [`World::neighbours_in_lane`], finding the candidates by `search`.
    pub(super) fn neighbours_searched(
        &self,
        id: VehicleId,
        lane: LaneIdx,
        search: Search,
    ) -> (Neighbour, Neighbour) {
        let v = &self.vehicles[id];
        let l = &self.map.graph.lanes[lane];
        let s_me = l.centre.project(v.state.position()).s;
        let (mut ahead, mut behind): (Neighbour, Neighbour) = (None, None);
        for o in self
            .candidates(id, search)
            .iter()
            .map(|&o| &self.vehicles[o])
        {
            let Some((st, heading)) = self.station_on(o, lane, search) else {
                continue;
            };
            let d = st.s - s_me;
            let speed = o.state.speed * wrap_angle(o.state.yaw - heading).cos();
            if d >= 0.0 {
                if ahead.is_none_or(|a| d < a.1) {
                    ahead = Some((o.id, d, speed));
                }
            } else if behind.is_none_or(|b| -d < b.1) {
                behind = Some((o.id, -d, speed));
            }
        }
        (ahead, behind)
    }
}

/// The overlap of `v` (its road surface at `height` m) with lane `l` given its projection
/// `station` there and the lane's heading at it, if its body reaches into the lane (within the
/// ends, on the lane's level).
fn overlap_at(
    v: &Vehicle,
    height: f32,
    l: &Lane,
    station: Station,
    heading: f32,
) -> Option<Overlap> {
    (station.beyond <= 0.0
        && overlaps_lane(v, l.width, station.t, heading)
        && (l.elevation.at(station.s) - height).abs() <= LEVEL_SEPARATION_M)
        .then_some(Overlap {
            lane: l.id,
            station,
            heading,
        })
}

/// A neighbour in a lane, if any: `(vehicle, centre distance along the lane (m), speed along the
/// lane (m/s))`.
pub type Neighbour = Option<(VehicleId, f32, f32)>;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Map;
    use crate::world::WorldConfig;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Every active vehicle's leader, and its neighbours in its own and both adjacent lanes, by
    /// `search`.
    type Answers = Vec<(Option<(VehicleId, Leader)>, Vec<(Neighbour, Neighbour)>)>;

    fn answers(world: &World, search: Search) -> Answers {
        let lanes = &world.map.graph.lanes;
        world
            .vehicles
            .iter()
            .filter(|v| v.active)
            .map(|v| {
                let l = &lanes[v.lane];
                let neighbours = [Some(v.lane), l.left, l.right]
                    .into_iter()
                    .flatten()
                    .map(|lane| world.neighbours_searched(v.id, lane, search))
                    .collect();
                (world.leader_searched(v.id, search), neighbours)
            })
            .collect()
    }

    /// Random scenes (random spawns on glad-town and on Town05, at 40 to 240 vehicles, then
    /// traffic left to drive, change lanes and cross junctions): the grid search finds the same
    /// leaders and neighbours, bit for bit, as a walk of every vehicle.
    #[test]
    fn the_grid_finds_what_a_walk_of_every_vehicle_finds() {
        let town05 = Map::load(concat!(env!("CARGO_MANIFEST_DIR"), "/maps/Town05.xodr"))
            .expect("maps/Town05.xodr");
        let glad_town = Map::builtin();
        let mut compared = 0;
        for (map, count, seed) in [
            (&glad_town, 40, 1),
            (&glad_town, 120, 2),
            (&town05, 120, 3),
            (&town05, 240, 4),
        ] {
            let mut world = World::new(map, WorldConfig::default());
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            world.spawn_random_traffic(count, (4.0, 9.0), 8.0, &mut rng);
            for ticks in [0, 15, 60] {
                for _ in 0..ticks {
                    world.step_tick();
                }
                let (indexed, walked) = (
                    answers(&world, Search::Indexed),
                    answers(&world, Search::Walk),
                );
                assert_eq!(
                    indexed, walked,
                    "{} with {count} vehicles, seed {seed}",
                    map.name
                );
                compared += indexed.iter().filter(|a| a.0.is_some()).count();
            }
        }
        assert!(compared > 300, "too few leaders to compare: {compared}");
    }
}
