//! One world-drawn episode, tick by tick: the egos drive their routes, each merge that comes due
//! after the warm-up is taken from the last ticks' scenes and watched, and each watch that closes
//! is kept or not by its label's keeping probability, until the episode has kept what was asked.

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::ego::{RoutedEgo, Routes};
use super::{DrawConfig, DrawError, DrawnMerge};
use crate::map::{LaneIdx, Map};
use crate::planner::Step;
use crate::sim::watch::MergeWatches;
use crate::trial::affordance::{self, Affordance};
use crate::trial::{Frame, MergeRule, VehiclePose, FRAME_OFFSETS};
use crate::world::{VehicleId, World, WorldConfig};

/// Scenes kept: frame −10 to frame 0.
const HISTORY: usize = 11;
/// XORed into the episode seed for the stream of the keep draws, apart from the world's.
const KEEP_STREAM: u64 = 0x6b65_6570_6b65_6570;

/// What a watch keeps about its merge until its window closes.
struct Pending {
    road_index: usize,
    step: Step,
    time_s: f64,
    frames: Vec<Frame>,
    /// The keep draw, uniform in [0, 1), made when the merge began.
    draw: f64,
}

/// One ego's slot: the ego, and its affordances towards its next merge's target at each of the
/// last ticks (aligned with the episode's scenes).
struct Slot {
    ego: RoutedEgo,
    affordances: VecDeque<Option<(LaneIdx, Affordance)>>,
}

/// The first `want` merges episode `seed` keeps (slots `0..want`), drawn on `map` with `world`
/// stepping, labelled by `rule`: world after world (each from its own seed), until it has kept
/// them.
pub fn draw_episode(
    map: &Map,
    world: WorldConfig,
    rule: MergeRule,
    cfg: &DrawConfig,
    seed: u64,
    want: usize,
) -> Result<Vec<DrawnMerge>, DrawError> {
    cfg.validate().map_err(DrawError::Config)?;
    let routes = Routes::new(map)?;
    let mut episode = Episode {
        map,
        world_config: world,
        rule,
        cfg,
        seed,
        want,
        keep_rng: ChaCha8Rng::seed_from_u64(seed ^ KEEP_STREAM),
        kept: Vec::with_capacity(want),
        simulated_s: 0.0,
    };
    for k in 0.. {
        if episode.kept.len() == want {
            break;
        }
        episode.run_world(&routes, crate::trial::instance_seed(seed, k))?;
    }
    Ok(episode.kept)
}

/// What an episode carries from world to world.
struct Episode<'a, 'm> {
    map: &'m Map,
    world_config: WorldConfig,
    rule: MergeRule,
    cfg: &'a DrawConfig,
    seed: u64,
    want: usize,
    /// The keep draws, one per merge watched, in the order the merges began.
    keep_rng: ChaCha8Rng,
    kept: Vec<DrawnMerge>,
    /// Simulated seconds of the worlds before this one.
    simulated_s: f64,
}

impl Episode<'_, '_> {
    /// One world of the episode, seeded `world_seed`: egos and traffic spawned, driven for the
    /// world's life, every merge that comes due after the warm-up watched; then stepped on until
    /// the last watch closes. Keeps merges until the episode has what it wants.
    fn run_world(&mut self, routes: &Routes<'_>, world_seed: u64) -> Result<(), DrawError> {
        let cfg = self.cfg;
        let mut rng = ChaCha8Rng::seed_from_u64(world_seed);
        let mut world = World::new(self.map, self.world_config);
        let mut slots = Vec::with_capacity(cfg.egos);
        for _ in 0..cfg.egos {
            if let Some(ego) = RoutedEgo::spawn(&mut world, routes, cfg.ego_speed_mps, &mut rng)? {
                slots.push(Slot {
                    ego,
                    affordances: VecDeque::with_capacity(HISTORY),
                });
            }
        }
        let traffic = cfg.vehicles + 1 - cfg.egos;
        world.spawn_random_traffic(traffic, cfg.traffic_speeds_mps, 10.0, &mut rng);

        let mut history: VecDeque<Vec<VehiclePose>> = VecDeque::with_capacity(HISTORY);
        let mut watches: MergeWatches<Pending> = MergeWatches::new(self.rule);
        record(&world, &mut history, &mut slots);
        let life = f64::from(cfg.world_life_s);
        while self.kept.len() < self.want && (world.time() < life || !watches.is_empty()) {
            if self.simulated_s + world.time() > cfg.max_episode_s {
                return Err(DrawError::Starved {
                    seed: self.seed,
                    kept: self.kept.len(),
                    want: self.want,
                    seconds: self.simulated_s + world.time(),
                });
            }
            let watching = world.time() >= f64::from(cfg.warmup_s)
                && world.time() < life
                && history.len() == HISTORY;
            for slot in &mut slots {
                if !world.vehicle(slot.ego.id).active {
                    // It left the map at a dead end: another ego takes its place.
                    if let Some(ego) =
                        RoutedEgo::spawn(&mut world, routes, cfg.ego_speed_mps, &mut rng)?
                    {
                        *slot = Slot {
                            ego,
                            affordances: VecDeque::with_capacity(HISTORY),
                        };
                    }
                    continue;
                }
                if let Some((_, step)) = slot.ego.drive.merge_due(&world) {
                    if let (true, Some(road_index)) = (watching, routes.road_of(step.from)) {
                        let frames = im_frames(&world, &history, slot, step);
                        let pending = Pending {
                            road_index,
                            step,
                            time_s: world.time(),
                            frames,
                            draw: self.keep_rng.random(),
                        };
                        watches.begin(pending, slot.ego.id, &world);
                    }
                    slot.ego.drive.begin_merge(&mut world);
                } else {
                    slot.ego
                        .relay_if_due(&mut world, routes, cfg.ego_speed_mps, &mut rng)?;
                }
            }
            let (_, closed) = watches.step_tick(&mut world);
            record(&world, &mut history, &mut slots);
            for c in closed {
                self.keep(c);
            }
        }
        self.simulated_s += world.time();
        Ok(())
    }

    /// Keeps the merge of a closed watch when its draw falls under its label's keeping
    /// probability and the episode still wants merges.
    fn keep(&mut self, c: crate::sim::watch::Closed<Pending>) {
        let unsafe_merge = c.outcome.unsafe_behavior;
        if c.payload.draw >= self.cfg.keep_probability(unsafe_merge) || self.kept.len() == self.want
        {
            return;
        }
        let p = c.payload;
        self.kept.push(DrawnMerge {
            episode_seed: self.seed,
            slot: self.kept.len(),
            road_index: p.road_index,
            step: p.step,
            side: p
                .step
                .behavior
                .merge_side()
                .expect("only merges are watched"),
            time_s: p.time_s,
            outcome: c.outcome,
            collision: c.labels.collision,
            frames: p.frames,
            weight: self.cfg.weight(unsafe_merge),
        });
    }
}

/// Appends the scene now (every active vehicle, by id) to `history`, and each ego's affordances
/// towards its next merge's target lane to its slot, keeping the last [`HISTORY`] of each.
fn record(world: &World<'_>, history: &mut VecDeque<Vec<VehiclePose>>, slots: &mut [Slot]) {
    if history.len() == HISTORY {
        history.pop_front();
    }
    history.push_back(
        world
            .vehicles()
            .iter()
            .filter(|v| v.active)
            .map(VehiclePose::of)
            .collect(),
    );
    for slot in slots {
        if slot.affordances.len() == HISTORY {
            slot.affordances.pop_front();
        }
        let id = slot.ego.id;
        let towards = slot
            .ego
            .drive
            .next_merge()
            .filter(|_| world.vehicle(id).active)
            .map(|(_, step)| (step.to, affordance::measure(world, id, step.to)));
        // Keep the slot aligned with the scenes while it fills up.
        while slot.affordances.len() + 1 < history.len() {
            slot.affordances.push_front(None);
        }
        slot.affordances.push_back(towards);
    }
}

/// The IM's frames of the merge `step` of `slot`'s ego, due now: the scenes at the frame offsets
/// (the newest is now), the ego first in its own look, each with the ego's affordances towards
/// the target lane then (where the ego was not yet heading for this merge at a frame — its route
/// was laid within the last second — the first later frame's).
fn im_frames(
    world: &World<'_>,
    history: &VecDeque<Vec<VehiclePose>>,
    slot: &Slot,
    step: Step,
) -> Vec<Frame> {
    let ego = slot.ego.id;
    let newest = history.len() as i32 - 1;
    let now = affordance::measure(world, ego, step.to);
    let towards_target = |k: usize| -> Option<Affordance> {
        slot.affordances
            .get(k)
            .copied()
            .flatten()
            .filter(|(lane, _)| *lane == step.to)
            .map(|(_, a)| a)
    };
    FRAME_OFFSETS
        .iter()
        .map(|&o| {
            let k = (newest + o).max(0) as usize;
            let affordance = (k..history.len()).find_map(towards_target).unwrap_or(now);
            Frame {
                offset: o,
                vehicles: ego_first(&history[k], ego),
                affordance,
            }
        })
        .collect()
}

/// `scene` with `ego` first, in the ego's look, then everyone else in order.
fn ego_first(scene: &[VehiclePose], ego: VehicleId) -> Vec<VehiclePose> {
    let mut out = Vec::with_capacity(scene.len());
    if let Some(me) = scene.iter().find(|p| p.id == ego) {
        out.push(VehiclePose {
            model: crate::sim::EGO_MODEL,
            colour: crate::sim::EGO_COLOUR,
            ..*me
        });
    }
    out.extend(scene.iter().filter(|p| p.id != ego).copied());
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trial::MergeRule;

    /// A small episode on the built-in town: four egos, most safe merges dropped.
    fn small() -> DrawConfig {
        DrawConfig {
            egos: 4,
            warmup_s: 5.0,
            per_episode: 5,
            keep_safe: 0.5,
            ..DrawConfig::default()
        }
    }

    /// An episode is a pure function of its seed (asking for fewer merges gives a prefix of
    /// them); each kept merge is labelled by the rule from what was watched, weighs 1 / P(kept |
    /// its label), was taken after the warm-up on a lane of its merge road, and its IM's frames
    /// hold the ego first in the ego's look, at the dataset's offsets.
    #[test]
    fn an_episode_keeps_labelled_weighted_merges_by_seed() {
        let map = Map::builtin();
        let cfg = small();
        let rule = MergeRule::PAPER;
        let a = draw_episode(&map, WorldConfig::default(), rule, &cfg, 11, 5).unwrap();
        let b = draw_episode(&map, WorldConfig::default(), rule, &cfg, 11, 3).unwrap();
        assert_eq!(a.len(), 5);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!((x.time_s, x.step, x.outcome), (y.time_s, y.step, y.outcome));
            assert_eq!(x.frames, y.frames);
        }
        let c = draw_episode(&map, WorldConfig::default(), rule, &cfg, 12, 5).unwrap();
        assert_ne!(
            a.iter().map(|m| m.time_s).collect::<Vec<_>>(),
            c.iter().map(|m| m.time_s).collect::<Vec<_>>()
        );
        for (k, m) in a.iter().enumerate() {
            assert_eq!(m.slot, k);
            let o = m.outcome;
            assert_eq!(
                m.label(),
                o.contact_after_s.is_some() || o.min_gap_m < rule.near_miss_m
            );
            assert_eq!(m.collision, o.contact_after_s.is_some());
            assert!((o.watched_s - rule.window_s).abs() < 0.06, "{o:?}");
            assert_eq!(m.weight, if m.label() { 1.0 } else { 2.0 });
            assert!(m.time_s >= f64::from(cfg.warmup_s));
            let road = &map.merge_roads[m.road_index];
            assert!(road.lanes.contains(&m.step.from) && road.lanes.contains(&m.step.to));
            assert_eq!(Some(m.side), m.step.behavior.merge_side());
            assert_eq!(
                m.frames.iter().map(|f| f.offset).collect::<Vec<_>>(),
                FRAME_OFFSETS
            );
            let ego = m.frames[3].vehicles[0];
            assert_eq!(
                (ego.model, ego.colour),
                (crate::sim::EGO_MODEL, crate::sim::EGO_COLOUR)
            );
            assert!(m.frames.iter().all(|f| f.vehicles[0].id == ego.id));
            assert_eq!(
                m.frames[3].vehicles.len(),
                cfg.vehicles + 1,
                "the world holds a trip's bodies"
            );
        }
    }

    /// An episode that cannot keep enough merges in its time fails with the numbers; bad settings
    /// and a map without merge roads are refused.
    #[test]
    fn impossible_episodes_are_refused() {
        let map = Map::builtin();
        let rule = MergeRule::PAPER;
        let short = DrawConfig {
            world_life_s: 10.0,
            max_episode_s: 30.0,
            ..small()
        };
        let e = draw_episode(&map, WorldConfig::default(), rule, &short, 1, 500).unwrap_err();
        assert!(matches!(e, DrawError::Starved { want: 500, .. }), "{e}");
        let none = DrawConfig {
            keep_safe: 0.0,
            ..small()
        };
        let e = draw_episode(&map, WorldConfig::default(), rule, &none, 1, 5).unwrap_err();
        assert!(e.to_string().contains("draw.keep_safe"), "{e}");
    }
}
