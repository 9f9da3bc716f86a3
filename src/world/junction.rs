//! Right of way at signal-free junctions, for the world's traffic: who waits before a junction, or
//! before a conflict zone inside one ([`crate::map::conflicts`]), for whom.
//!
//! One strict order decides every pair ([`goes_first`]): a vehicle in a junction before one that
//! approaches it, one that approaches before the rest; within each rank the earlier time (entry into
//! the junction, or arrival within [`APPROACH_M`] of its line) first, then the lower id. Because the
//! order is total and never inverted by a rule, the first vehicle of any group waits for none of
//! the others, and no ring of vehicles can each wait for the next. The rules:
//!
//! - **Entering.** Before the line, a vehicle waits for every vehicle whose path through the
//!   junction meets its own and that is in the junction and has not cleared the zone (it is in it,
//!   or reaches it within [`JUNCTION_GAP_S`]), or approaches with an earlier place in the order and
//!   reaches the line within [`JUNCTION_GAP_S`], so two cars arriving together do not both go.
//! - **Inside.** Before each conflict zone still ahead on its path, a vehicle in a junction waits
//!   for a vehicle that occupies the zone, and for one earlier in the order that reaches the zone
//!   within [`JUNCTION_GAP_S`].
//! - **Committed.** A vehicle that can no longer stop before the first conflict zone of its path
//!   at the hard braking limit goes on; the rules above make that rare (everyone else saw it
//!   coming).

use super::junction_path::{JunctionPath, JunctionView, PathRef};
use super::traffic::{Search, Vehicle, VehicleId, World};
use crate::map::{Conflict, JunctionIdx, Lane, LaneIdx};
use crate::world::idm::Leader;

/// Gap (s) a vehicle accepts before a junction or a conflict zone: it waits while a vehicle with
/// the right of way would reach the zone (or, approaching, the junction's line) within this time,
/// at that vehicle's speed (at least 1 m/s).
pub const JUNCTION_GAP_S: f32 = 4.0;

/// Distance (m) of a vehicle's front from a junction's line within which it has a place in the
/// junction's order: far enough that a car at town speed (8.3 m/s) is in the order
/// [`JUNCTION_GAP_S`] before it gets there.
pub const APPROACH_M: f32 = 40.0;

/// Margin (m) around a conflict zone: a front this close to the zone counts as in it, a rear this
/// close past its end has not cleared it. The zones are where the centrelines come within
/// [`crate::map::conflicts::CONFLICT_DISTANCE_M`]; a crossing car's front reaches the other lane's
/// body about this much earlier.
const ZONE_MARGIN_M: f32 = 2.0;

/// A front this close (m) to a conflict zone occupies it: less than [`ZONE_MARGIN_M`], so that a
/// car standing at its stop point before the zone does not.
const OCCUPY_MARGIN_M: f32 = 0.5;

impl World<'_> {
    /// Whether `o` is held back before a junction's line ([`World::entry_yield`]) while `v` goes
    /// first ([`goes_first`]). `v` then ignores `o`'s body even where it overlaps `v`'s lane: `o`
    /// stands back before the line, and waiting for it could close a ring of vehicles each waiting
    /// for the next.
    pub(super) fn waits_for(&self, o: &Vehicle, v: &Vehicle) -> bool {
        goes_first(v, o)
            && self.map.graph.lanes[o.lane].junction.is_none()
            && self.junction_yield(o).is_some()
    }

    /// Right of way at a signal-free junction for `v`: before it, the entry rule
    /// ([`World::entry_yield`]); inside, the zone rule ([`World::zone_yield`]).
    /// As a leader: a standing obstacle placed so that IDM stops `v`'s front before the line or
    /// zone.
    pub(super) fn junction_yield(&self, v: &Vehicle) -> Option<(VehicleId, Leader)> {
        match &self.yield_cache {
            Some(cache) => cache[v.id.index()],
            None => self.junction_yield_now(v),
        }
    }

    /// [`World::junction_yield`] computed from the world as it is (what the cache holds).
    pub(super) fn junction_yield_now(&self, v: &Vehicle) -> Option<(VehicleId, Leader)> {
        if self.map.graph.lanes[v.lane].junction.is_some() {
            self.zone_yield(v)
        } else {
            self.entry_yield(v)
        }
    }

    /// Before the line: `v` (outside a junction, its next lane in one) waits for every vehicle in
    /// the junction whose path meets its own and has not cleared the zone, and every vehicle that
    /// approaches with the right of way ([`goes_first`]) on a path that meets its own and reaches
    /// the line within [`JUNCTION_GAP_S`]. Stops `v`'s front 1 m before the line.
    pub(super) fn entry_yield(&self, v: &Vehicle) -> Option<(VehicleId, Leader)> {
        let lanes = &self.map.graph.lanes;
        let (junction, line) = self.junction_ahead(v)?;
        let conflicts = &self.map.conflicts;
        let mine = self.junction_path(v, junction);
        if mine.iter().all(|&(l, _)| conflicts[l.index()].is_empty()) {
            return None;
        }
        // Committed: it cannot stop before the first conflict zone of its path any more (a car
        // that crept past its stop point at walking pace can still stop short of the zones).
        let first_zone = mine
            .iter()
            .flat_map(|&(l, start)| conflicts[l.index()].iter().map(move |c| start + c.enter_s))
            .fold(f32::INFINITY, f32::min);
        if !self.can_stop_within(v, first_zone - v.model.length / 2.0) {
            return None;
        }
        let meets = |l: LaneIdx| mine.iter().any(|&(m, _)| m == l);
        let blocks = |o: &Vehicle| -> bool {
            if o.active && in_junction(lanes, o, junction) {
                // In the junction: has it not cleared a zone of `mine`, and is it in it or
                // reaching it within the gap time?
                return self.junction_path(o, junction).iter().any(|&(ol, start)| {
                    conflicts[ol.index()]
                        .iter()
                        .filter(|c| meets(c.other))
                        .any(|c| {
                            let (enter, exit) = zone_on(conflicts, ol, c);
                            let to_zone = start + enter - o.model.length / 2.0 - ZONE_MARGIN_M;
                            !cleared(o, start + exit)
                                && to_zone < JUNCTION_GAP_S * o.state.speed.max(1.0)
                        })
                });
            }
            // Approaching it too, ahead of `v` in the order, on a path that meets `mine`, and at
            // the line within the gap time?
            let Some((theirs, o_line)) = self.junction_ahead(o).filter(|_| o.active) else {
                return false;
            };
            if theirs != junction || !goes_first(o, v) {
                return false;
            }
            let to_line = o_line - o.model.length / 2.0;
            to_line < JUNCTION_GAP_S * o.state.speed.max(1.0)
                && self
                    .junction_path(o, junction)
                    .iter()
                    .any(|&(ol, _)| conflicts[ol.index()].iter().any(|c| meets(c.other)))
        };
        let first = self
            .near(v.id)
            .iter()
            .copied()
            .find(|&o| blocks(&self.vehicles[o]))?;
        Some((first, self.stop_before(v, line - 1.0)))
    }

    /// Inside a junction: before each conflict zone still ahead on its path that it can still stop
    /// for, `v` waits for a vehicle in the junction that crosses first ([`World::crosses_first`]:
    /// it occupies a zone of `v`'s path, or goes first in the order) and occupies the zone or
    /// reaches it within [`JUNCTION_GAP_S`]. Stops `v`'s front
    /// [`ZONE_MARGIN_M`] before the nearest such zone.
    pub(super) fn zone_yield(&self, v: &Vehicle) -> Option<(VehicleId, Leader)> {
        let lanes = &self.map.graph.lanes;
        let junction = lanes[v.lane].junction?;
        let conflicts = &self.map.conflicts;
        let mine = self.junction_path(v, junction);
        if mine.iter().all(|&(l, _)| conflicts[l.index()].is_empty()) {
            return None;
        }
        // Each with its path and whether it crosses before `v` ([`World::crosses_first`]): one
        // answer per pair, so that two vehicles whose paths cross twice cannot each hold a zone
        // the other waits before.
        let others: Vec<(&Vehicle, PathRef<'_>)> = self
            .near(v.id)
            .iter()
            .copied()
            .map(|o| &self.vehicles[o])
            .filter(|o| in_junction(lanes, o, junction) && self.crosses_first(o, v))
            .map(|o| (o, self.junction_path(o, junction)))
            .collect();
        let mut best: Option<(VehicleId, f32)> = None;
        for &(ml, start) in mine.iter() {
            for c in &conflicts[ml.index()] {
                // Where `v`'s front stops for this zone, from its centre: the margin before it.
                // With its front in the zone, or unable to stop before it, `v` goes on (the
                // margin keeps a car that crept up to its stop point from counting as committed).
                let stop_at = start + c.enter_s - ZONE_MARGIN_M;
                if best.is_some_and(|b| b.1 <= stop_at)
                    || !self.can_stop_within(v, stop_at + ZONE_MARGIN_M - v.model.length / 2.0)
                {
                    continue;
                }
                let blocker = others.iter().find_map(|(o, path)| {
                    let &(ol, o_start) = path.iter().find(|p| p.0 == c.other)?;
                    let theirs = conflicts[ol.index()].iter().find(|d| d.other == ml)?;
                    let (enter, exit) = zone_on(conflicts, ol, theirs);
                    if cleared(o, o_start + exit) {
                        return None;
                    }
                    let front_to_zone = o_start + enter - o.model.length / 2.0;
                    let occupies = front_to_zone <= OCCUPY_MARGIN_M;
                    let coming =
                        front_to_zone - ZONE_MARGIN_M < JUNCTION_GAP_S * o.state.speed.max(1.0);
                    (occupies || coming).then_some(o.id)
                });
                if let Some(o) = blocker {
                    best = Some((o, stop_at));
                }
            }
        }
        best.map(|(o, stop_at)| (o, self.stop_before(v, stop_at)))
    }

    /// The junction `v` is about to enter and the distance (m) from its centre to the line: the
    /// first junction lane on its route, when `v` is outside a junction and its front is within
    /// [`APPROACH_M`] of that line (through any short lanes before it: on Town05 some roads end in
    /// a lane a metre long before their junction).
    ///
    /// Looked up in the decide phase's [`World::junction_views`].
    pub(super) fn junction_ahead(&self, v: &Vehicle) -> Option<(JunctionIdx, f32)> {
        match self.cached_view(v) {
            Some(view) => view.as_ref().and_then(|w| Some((w.junction, w.line?))),
            None => self.junction_ahead_now(v),
        }
    }

    /// [`World::junction_ahead`] computed from the world as it is.
    fn junction_ahead_now(&self, v: &Vehicle) -> Option<(JunctionIdx, f32)> {
        let lanes = &self.map.graph.lanes;
        if lanes[v.lane].junction.is_some() {
            return None;
        }
        let mut line = lanes[v.lane].length - v.s;
        for &l in &v.route {
            if line - v.model.length / 2.0 > APPROACH_M {
                return None;
            }
            if let Some(j) = lanes[l].junction {
                return Some((j, line));
            }
            line += lanes[l].length;
        }
        None
    }

    /// Whether `a`'s front is in (within [`OCCUPY_MARGIN_M`] of) a conflict zone of its path
    /// through its junction that `b`'s path there shares, and its rear has not cleared it.
    fn occupies_shared_zone(&self, a: &Vehicle, b: &Vehicle) -> bool {
        let lanes = &self.map.graph.lanes;
        let Some(junction) = lanes[a.lane].junction else {
            return false;
        };
        let conflicts = &self.map.conflicts;
        let theirs = self.junction_path(b, junction);
        self.junction_path(a, junction).iter().any(|&(al, start)| {
            conflicts[al.index()]
                .iter()
                .filter(|c| theirs.iter().any(|&(bl, _)| bl == c.other))
                .any(|c| {
                    let (enter, exit) = zone_on(conflicts, al, c);
                    start + enter - a.model.length / 2.0 <= OCCUPY_MARGIN_M
                        && !cleared(a, start + exit)
                })
        })
    }

    /// Whether `o` goes before `v` where their paths through the junction they are both in cross:
    /// the one occupying the shared zone ([`World::occupies_shared_zone`]) when only one does,
    /// otherwise the junction order ([`goes_first`]). Antisymmetric, so the two never wait for
    /// each other; the leader search asks it about a crossing body, as the zone rule does.
    pub(super) fn crosses_first(&self, o: &Vehicle, v: &Vehicle) -> bool {
        match (
            self.occupies_shared_zone(o, v),
            self.occupies_shared_zone(v, o),
        ) {
            (true, false) => true,
            (false, true) => false,
            _ => goes_first(o, v),
        }
    }

    /// The lanes of `v`'s path (its lane, then its route) that lie in `junction`, each with the arc
    /// length from `v`'s centre to its start. Looked up in the decide phase's
    /// [`World::junction_views`] when `junction` is the one there.
    fn junction_path(&self, v: &Vehicle, junction: JunctionIdx) -> PathRef<'_> {
        match self.cached_view(v) {
            Some(Some(w)) if w.junction == junction => PathRef::Cached(&w.path),
            _ => PathRef::Fresh(self.junction_path_now(v, junction)),
        }
    }

    /// `v`'s junction as right of way sees it, from the world as it is: the junction it is in, or
    /// the one ahead ([`World::junction_ahead`]), with its path there.
    pub(super) fn junction_view_now(&self, v: &Vehicle) -> Option<JunctionView> {
        let (junction, line) = match self.map.graph.lanes[v.lane].junction {
            Some(j) => (j, None),
            None => self
                .junction_ahead_now(v)
                .map(|(j, line)| (j, Some(line)))?,
        };
        Some(JunctionView {
            junction,
            line,
            path: self.junction_path_now(v, junction),
        })
    }

    /// An active vehicle's entry in [`World::junction_views`], while the decide phase holds them.
    fn cached_view(&self, v: &Vehicle) -> Option<&Option<JunctionView>> {
        self.junction_views
            .as_ref()
            .filter(|_| v.active)
            .map(|views| &views[v.id.index()])
    }

    /// [`World::junction_path`] computed from the world as it is.
    fn junction_path_now(&self, v: &Vehicle, junction: JunctionIdx) -> JunctionPath {
        let lanes = &self.map.graph.lanes;
        let mut start = -v.s;
        let mut out = JunctionPath::new();
        for l in std::iter::once(v.lane).chain(v.route.iter().copied()) {
            if lanes[l].junction == Some(junction) {
                out.push((l, start));
            } else if !out.is_empty() {
                break;
            }
            start += lanes[l].length;
        }
        out
    }

    /// Whether `v` can stop its front within `distance` metres at the hard braking limit.
    fn can_stop_within(&self, v: &Vehicle, distance: f32) -> bool {
        distance >= v.state.speed * v.state.speed / (2.0 * self.config.idm.acc_max)
    }

    /// A standing obstacle as IDM's leader, placed so that `v` comes to rest with its front
    /// `front_stop` metres (along its path, from its centre) ahead of its centre now.
    fn stop_before(&self, v: &Vehicle, front_stop: f32) -> Leader {
        Leader {
            distance: front_stop + self.config.idm.distance_wanted + v.model.length / 2.0,
            speed: 0.0,
        }
    }

    /// Whether `v`'s body overlaps `o`'s lane or the next lane of its route ahead of `o`'s centre.
    pub(super) fn is_ahead_on_path(&self, v: &Vehicle, o: &Vehicle, search: Search) -> bool {
        let lanes = &self.map.graph.lanes;
        let path = [(o.lane, 0.0)]
            .into_iter()
            .chain(o.route.first().map(|&n| (n, lanes[o.lane].length)));
        for (lane, offset) in path {
            if let Some((st, _)) = self.station_on(v, lane, search) {
                return st.s + offset > o.s;
            }
        }
        false
    }

    /// Updates `id`'s place in the order of the junction ahead ([`Vehicle::approach_since`]):
    /// taken when its front comes within [`APPROACH_M`] of the line, kept while it stays that close
    /// (a lane change to a neighbour lane before the same junction keeps it), dropped otherwise.
    pub(super) fn update_approach(&mut self, id: VehicleId) {
        let v = &self.vehicles[id];
        let approaching = v.active && self.junction_ahead(v).is_some();
        let now = self.time;
        let v = &mut self.vehicles[id];
        v.approach_since = match (approaching, v.approach_since) {
            (true, Some(t)) => Some(t),
            (true, None) => Some(now),
            (false, _) => None,
        };
    }
}

/// Whether `o` is in `junction`, on its path there: one that has left its lane (|t| beyond the
/// lane's width) is not where its lane says.
fn in_junction(lanes: &[Lane], o: &Vehicle, junction: JunctionIdx) -> bool {
    o.active && lanes[o.lane].junction == Some(junction) && o.t.abs() < lanes[o.lane].width
}

/// The conflict zone of lane `lane` with `c.other`, as arc lengths (m) on `lane`: `(enter, exit)`.
fn zone_on(conflicts: &[Vec<Conflict>], lane: LaneIdx, c: &Conflict) -> (f32, f32) {
    let exit = conflicts[c.other.index()]
        .iter()
        .find(|d| d.other == lane)
        .map_or(c.enter_s, |d| d.other_exit_s);
    (c.enter_s, exit)
}

/// Whether `o`'s rear is more than [`ZONE_MARGIN_M`] past the point `exit_from_centre` metres
/// ahead of its centre along its path.
fn cleared(o: &Vehicle, exit_from_centre: f32) -> bool {
    exit_from_centre + o.model.length / 2.0 + ZONE_MARGIN_M < 0.0
}

/// Whether crossing vehicle `o` goes before `v`: it is in a junction and [`goes_first`].
pub(super) fn has_right_of_way(o: &Vehicle, v: &Vehicle) -> bool {
    o.in_junction_since.is_some() && goes_first(o, v)
}

/// The junction order: whether `a` goes before `b`. By rank (in a junction, approaching one, the
/// rest), then by the time of entry or approach, then by the lower id: a strict total order.
pub(super) fn goes_first(a: &Vehicle, b: &Vehicle) -> bool {
    order_key(a) < order_key(b)
}

/// `(rank, time (s), id)`, compared lexicographically by [`goes_first`].
fn order_key(v: &Vehicle) -> (u8, f64, VehicleId) {
    match (v.in_junction_since, v.approach_since) {
        (Some(t), _) => (0, t, v.id),
        (None, Some(t)) => (1, t, v.id),
        (None, None) => (2, 0.0, v.id),
    }
}
