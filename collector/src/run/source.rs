//! Where a run's instances come from, as the simulation stage makes them: one forced-merge trial
//! per instance (the paper preset, [`glad::trial`]), or the world's merges, [`DrawConfig::per_episode`]
//! to an episode ([`glad::sim::drawn`]). Either way an instance is a pure function of the run's
//! settings and its index.

use glad::dataset::InstanceSource;
use glad::map::Map;
use glad::sim::drawn::{draw_episode, episode_seed, DrawConfig, DrawnMerge};
use glad::trial::{self, batch::instance_spec, Frame, MergeSide, TrialOutcome};

use crate::config::CollectConfig;

/// One simulated instance, ready to render.
#[derive(Debug, Clone)]
pub(super) struct Instance {
    /// The seed that regenerates it: the trial's, or its episode's.
    pub seed: u64,
    /// True = unsafe.
    pub label: bool,
    /// The merge's side.
    pub behavior: MergeSide,
    /// Its merge road.
    pub road: usize,
    /// Smallest body gap (m) in the window.
    pub min_gap: f32,
    /// Whether the ego touched another vehicle in the window.
    pub collision: bool,
    /// The kept frames, the ego first.
    pub frames: Vec<Frame>,
    /// Its sampling weight (1 for a trial).
    pub weight: f32,
}

impl Instance {
    /// The ego's affordances at the kept frames, frame after frame.
    pub fn affordance(&self) -> Vec<f32> {
        self.frames.iter().flat_map(|f| f.affordance.0).collect()
    }
}

impl From<TrialOutcome> for Instance {
    fn from(o: TrialOutcome) -> Self {
        Self {
            seed: o.seed,
            label: o.label,
            behavior: o.behavior,
            road: o.road_index,
            min_gap: o.min_gap,
            collision: o.collision,
            frames: o.frames,
            weight: 1.0,
        }
    }
}

impl From<DrawnMerge> for Instance {
    fn from(m: DrawnMerge) -> Self {
        Self {
            seed: m.episode_seed,
            label: m.label(),
            behavior: m.side,
            road: m.road_index,
            min_gap: m.outcome.min_gap_m,
            collision: m.collision,
            frames: m.frames,
            weight: m.weight,
        }
    }
}

/// A unit of simulation work: the instances one simulation makes.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Unit {
    /// One trial, instance `index`.
    Trial(u64),
    /// One episode and the instances wanted of it (ascending indices, all in the episode).
    Episode {
        /// The episode.
        episode: u64,
        /// The instances wanted.
        indices: Vec<u64>,
    },
}

/// The units that make the instances `indices` (ascending) of a run with `cfg`.
pub(super) fn units(cfg: &CollectConfig, indices: &[u64]) -> Vec<Unit> {
    match cfg.collect.source {
        InstanceSource::Trials => indices.iter().map(|&i| Unit::Trial(i)).collect(),
        InstanceSource::World => {
            let per = cfg.draw_config().per_episode as u64;
            let mut out: Vec<Unit> = Vec::new();
            for &i in indices {
                match out.last_mut() {
                    Some(Unit::Episode { episode, indices }) if *episode == i / per => {
                        indices.push(i)
                    }
                    _ => out.push(Unit::Episode {
                        episode: i / per,
                        indices: vec![i],
                    }),
                }
            }
            out
        }
    }
}

/// Simulates `unit` on `map`: its instances with their indices, in index order.
pub(super) fn simulate(
    map: &Map,
    cfg: &CollectConfig,
    unit: &Unit,
) -> anyhow::Result<Vec<(u64, Instance)>> {
    match unit {
        Unit::Trial(i) => {
            let spec = instance_spec(cfg.collect.seed, *i, map.merge_roads.len());
            let mut o = trial::run_trial(map, &cfg.trial_config(), spec)?;
            o.tracks.clear();
            Ok(vec![(*i, o.into())])
        }
        Unit::Episode { episode, indices } => {
            let draw: DrawConfig = cfg.draw_config();
            let per = draw.per_episode as u64;
            let first = episode * per;
            let want =
                (indices.last().expect("an episode unit wants an instance") - first + 1) as usize;
            let seed = episode_seed(cfg.collect.seed, *episode);
            let merges = draw_episode(map, cfg.world, cfg.trial.merge_rule(), &draw, seed, want)?;
            Ok(merges
                .into_iter()
                .map(|m| (first + m.slot as u64, m))
                .filter(|(i, _)| indices.contains(i))
                .map(|(i, m)| (i, m.into()))
                .collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Preset;

    /// Trial runs take one unit an instance; world runs group the wanted instances by episode,
    /// a part or shard boundary inside an episode splitting its instances over two units.
    #[test]
    fn units_group_instances_by_episode() {
        let trials = CollectConfig::preset(Preset::Quick);
        assert_eq!(
            units(&trials, &[3, 4]),
            vec![Unit::Trial(3), Unit::Trial(4)]
        );
        let world = CollectConfig::preset(Preset::WorldQuick);
        let per = world.draw_config().per_episode as u64;
        let wanted: Vec<u64> = (per - 2..2 * per + 1).collect();
        let got = units(&world, &wanted);
        assert_eq!(
            got,
            vec![
                Unit::Episode {
                    episode: 0,
                    indices: vec![per - 2, per - 1]
                },
                Unit::Episode {
                    episode: 1,
                    indices: (per..2 * per).collect()
                },
                Unit::Episode {
                    episode: 2,
                    indices: vec![2 * per]
                },
            ]
        );
    }
}
