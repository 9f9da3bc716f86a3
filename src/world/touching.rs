//! Which bodies touch: the pairs of active vehicles whose bodies touch now, found between ticks from
//! the world's neighbour lists (two touching bodies are far closer than the perception range), and
//! a log of the pairs that started touching since the last look, so that a contact lasting many
//! ticks counts once. The traffic tests, the `traffic_flow` example and the world bench count
//! background-traffic contacts with it.

use std::collections::BTreeSet;

use super::traffic::{Contact, World};
use crate::map::geometry::dist;
use crate::map::lane_index::MAX_HALF_DIAGONAL_M;

impl World<'_> {
    /// The pairs of active vehicles whose bodies touch now (rapier's distance query, on the same
    /// level: [`World::body_gap`] ≤ 0), the lower id first, ascending.
    pub fn touching_pairs(&self) -> Vec<Contact> {
        let mut out = Vec::new();
        for a in self.vehicles.iter().filter(|v| v.active) {
            for &b in self.near(a.id).iter().filter(|&&b| b > a.id) {
                let close = dist(a.state.position(), self.vehicles[b].state.position())
                    <= 2.0 * MAX_HALF_DIAGONAL_M;
                if close && self.body_gap(a.id, b) <= 0.0 {
                    out.push((a.id, b));
                }
            }
        }
        out
    }
}

/// The pairs touching at the last look, to tell new contacts from lasting ones.
#[derive(Debug, Clone, Default)]
pub struct ContactLog {
    touching: BTreeSet<Contact>,
}

impl ContactLog {
    /// An empty log (nothing touching yet).
    pub fn new() -> Self {
        Self::default()
    }

    /// Looks at the world now: the pairs that touch now and did not at the last look, ascending.
    pub fn started(&mut self, world: &World) -> Vec<Contact> {
        let now: BTreeSet<Contact> = world.touching_pairs().into_iter().collect();
        let started = now.difference(&self.touching).copied().collect();
        self.touching = now;
        started
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Map;
    use crate::world::{SpawnSpec, VehicleId, WorldConfig};
    use rand::SeedableRng;

    /// Against a check of every pair: dense random traffic (1 m spacing, so bodies overlap) and two
    /// cars spawned on top of each other; a lasting contact is logged once.
    #[test]
    fn touching_pairs_are_every_pair_in_contact_and_logged_once() {
        let map = Map::builtin();
        let mut world = World::new(&map, WorldConfig::default());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        world.spawn_random_traffic(150, (0.0, 0.1), 1.0, &mut rng);
        let lane = world.vehicle(VehicleId::new(0)).lane;
        let a = world.spawn(SpawnSpec::idm_car(lane, 20.0, 0.0, 0.0, false, 1));
        let b = world.spawn(SpawnSpec::idm_car(lane, 21.0, 0.0, 0.0, false, 2));
        let mut log = ContactLog::new();
        for tick in 0..3 {
            let vs = world.vehicles();
            let mut every = Vec::new();
            for x in vs.iter().filter(|v| v.active) {
                for y in vs[x.id.index() + 1..].iter().filter(|v| v.active) {
                    if world.body_gap(x.id, y.id) <= 0.0 {
                        every.push((x.id, y.id));
                    }
                }
            }
            assert_eq!(world.touching_pairs(), every);
            assert!(every.contains(&(a, b)));
            let started = log.started(&world);
            assert_eq!(started.contains(&(a, b)), tick == 0);
            world.step_tick();
        }
    }
}
