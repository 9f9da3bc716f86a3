//! Right of way at signal-free junctions, for the world's traffic: who waits before a junction for
//! whom (gap acceptance on the conflict zones of [`crate::map::conflicts`]), and who goes first
//! when two vehicles inside a junction are in each other's way.

use super::traffic::{Search, Vehicle, VehicleId, World};
use crate::map::{Lane, LaneIdx};
use crate::world::idm::Leader;

/// Gap (s) a vehicle about to enter a junction accepts: it waits while a vehicle already in the
/// junction would reach a conflict zone of its path within this time (at that vehicle's speed, at
/// least 1 m/s) or is in one.
pub const JUNCTION_GAP_S: f32 = 4.0;

impl World<'_> {
    /// Whether `o` is held back at a junction ([`World::junction_yield`]) while `v` goes first
    /// ([`goes_first`]). `v` then ignores `o`'s body even where it overlaps `v`'s lane: `o` stands
    /// back before a conflict zone, and waiting for it could close a ring of vehicles each waiting
    /// for the next.
    pub(super) fn waits_for(&self, o: &Vehicle, v: &Vehicle) -> bool {
        goes_first(v, o) && self.junction_yield(o).is_some()
    }

    /// Right of way at a signal-free junction: before entering, `v` lets pass every vehicle
    /// already in the junction whose path through it meets `v`'s ([`crate::map::conflicts`]) and
    /// has not cleared the conflict zone. As a leader: a standing obstacle placed so that IDM stops
    /// `v`'s front 1 m before the junction. A vehicle that can no longer stop before the line (at
    /// the hard braking limit) goes on, and one inside the junction never yields here: inside, the
    /// order of following decides, and two orders (entry, following) could wait on each other.
    pub(super) fn junction_yield(&self, v: &Vehicle) -> Option<(VehicleId, Leader)> {
        let lanes = &self.map.graph.lanes;
        let junction = match v.route.first() {
            Some(&n) if lanes[v.lane].junction.is_none() => lanes[n].junction.as_deref()?,
            _ => return None,
        };
        let conflicts = &self.map.conflicts;
        let mine = || path_in(lanes, junction, v.route[0], &v.route[1..]);
        if mine().all(|l| conflicts[l].is_empty()) {
            return None;
        }
        let line = lanes[v.lane].length - v.s;
        let front_to_line = line - v.model.length / 2.0;
        let idm = &self.config.idm;
        if front_to_line < v.state.speed * v.state.speed / (2.0 * idm.acc_max) {
            return None; // committed
        }
        // Only vehicles on their path: one that has left its lane (|t| beyond the lane's width)
        // is not where its lane says.
        for o in self.vehicles.iter().filter(|o| {
            o.active
                && o.id != v.id
                && lanes[o.lane].junction.as_deref() == Some(junction)
                && o.t.abs() < lanes[o.lane].width
        }) {
            // Along o's path through the junction: does it reach a zone of `mine` within the
            // gap time, or is it in one and not past it?
            let mut start = -o.s; // arc length of the current lane's start, from o's centre
            let mut blocks = false;
            for ol in path_in(lanes, junction, o.lane, &o.route) {
                for c in conflicts[ol]
                    .iter()
                    .filter(|c| mine().any(|l| l == c.other))
                {
                    let to_zone = start + c.enter_s - o.model.length / 2.0;
                    let cleared = conflicts[c.other]
                        .iter()
                        .find(|d| d.other == ol)
                        .is_some_and(|d| start + d.other_exit_s + o.model.length / 2.0 < 0.0);
                    if !cleared && to_zone < JUNCTION_GAP_S * o.state.speed.max(1.0) {
                        blocks = true;
                    }
                }
                start += lanes[ol].length;
            }
            if blocks {
                return Some((
                    o.id,
                    Leader {
                        distance: line + idm.distance_wanted + v.model.length / 2.0 - 1.0,
                        speed: 0.0,
                    },
                ));
            }
        }
        None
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
}

/// A path through junction `junction`: the lanes from `first` on (then `rest`) while they are in it.
fn path_in<'a>(
    lanes: &'a [Lane],
    junction: &'a str,
    first: LaneIdx,
    rest: &'a [LaneIdx],
) -> impl Iterator<Item = LaneIdx> + 'a {
    std::iter::once(first)
        .chain(rest.iter().copied())
        .take_while(move |&l| lanes[l].junction.as_deref() == Some(junction))
}

/// Whether crossing vehicle `o` goes before `v`: it is in a junction and [`goes_first`] (`v` is
/// not in one, or entered its junction later; the lower id on a tie).
pub(super) fn has_right_of_way(o: &Vehicle, v: &Vehicle) -> bool {
    o.in_junction_since.is_some() && goes_first(o, v)
}

/// A strict order between two vehicles that each have the other ahead: the one in a junction, or
/// the one that entered its junction first, or (both outside junctions, or on a tie) the lower id.
pub(super) fn goes_first(a: &Vehicle, b: &Vehicle) -> bool {
    match (a.in_junction_since, b.in_junction_since) {
        (Some(_), None) => true,
        (None, Some(_)) => false,
        (Some(x), Some(y)) if x != y => x < y,
        _ => a.id < b.id,
    }
}
