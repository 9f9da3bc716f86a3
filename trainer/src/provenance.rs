//! The leak-free protocol: an encoder never sees an instance it is scored on. Pretraining records
//! which instances it saw (`encoder.toml` beside `encoder.bpk`: the dataset, its map, the trial
//! seeds and roads of the instances used); `features` carries that record and the scored instances'
//! seeds into the features file; `curves` and `export` check the two against each other and refuse
//! an encoder whose pretraining shares instances with the scored dataset, or drove on roads that
//! the cross-road split holds out for testing.
//!
//! A trial is a pure function of (map, config, seed), so a trial seed on the same map names an
//! instance; road names are compared only on the same map.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::data::ImData;
use crate::objective::Objective;
use crate::splits::{Split, SplitKind};

/// What an encoder was pretrained on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EncoderProvenance {
    /// The pretraining dataset.
    pub dataset: String,
    /// SHA-256 of its map's OpenDRIVE text.
    pub map_sha256: String,
    /// The dataset whose cross-road test roads were held out (`pretrain --held-out`), if any.
    pub held_out: Option<String>,
    /// Instances used.
    pub instances: usize,
    /// Their merge roads, by name, sorted.
    pub roads: Vec<String>,
    /// Their trial seeds, sorted (written as 16-digit hex: TOML integers stop at 2⁶³).
    #[serde(with = "hex_seeds")]
    pub seeds: Vec<u64>,
    /// What pretraining optimised (`pretrain --label-weight …`; the authors' objective in
    /// records made before it was recorded). Flattened: its fields sit beside the others.
    #[serde(flatten)]
    pub objective: Objective,
    /// The encoder this one was fine-tuned from (`pretrain --init-encoder`), if any: what that
    /// encoder saw, the leak check counts as seen by this one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fine_tuned_from: Option<FineTunedFrom>,
}

/// The starting point of a fine-tuned encoder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FineTunedFrom {
    /// The encoder file it started from.
    pub encoder: String,
    /// That file's SHA-256.
    pub sha256: String,
    /// That encoder's own provenance; `None` when it has none (imported from PyTorch, or
    /// pretrained before records were kept), so nothing can be said of what it saw.
    pub provenance: Option<Box<EncoderProvenance>>,
}

/// Trial seeds as hex strings in TOML.
mod hex_seeds {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(seeds: &[u64], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(seeds.iter().map(|v| format!("{v:016x}")))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u64>, D::Error> {
        Vec::<String>::deserialize(d)?
            .iter()
            .map(|h| u64::from_str_radix(h, 16).map_err(serde::de::Error::custom))
            .collect()
    }
}

/// Where an encoder's provenance lives: `encoder.toml` beside `encoder.bpk`.
pub fn provenance_path(encoder: &Path) -> PathBuf {
    encoder.with_extension("toml")
}

impl EncoderProvenance {
    /// The record of pretraining on rows `rows` of `data`.
    pub fn of_rows(data: &ImData, rows: &[usize], held_out: Option<&Path>) -> Result<Self> {
        let seeds = data.file.seeds()?;
        let names = &data.file.meta().roads;
        let mut used: Vec<u64> = rows.iter().map(|&i| seeds[i]).collect();
        used.sort_unstable();
        let roads: BTreeSet<String> = rows
            .iter()
            .map(|&i| road_name(names, data.roads[i]))
            .collect();
        Ok(Self {
            dataset: data.file.path().display().to_string(),
            map_sha256: data.file.meta().map_sha256.clone(),
            held_out: held_out.map(|p| p.display().to_string()),
            instances: rows.len(),
            roads: roads.into_iter().collect(),
            seeds: used,
            objective: Objective::default(),
            fine_tuned_from: None,
        })
    }

    /// This record and those of the encoders it was fine-tuned from, nearest first.
    pub fn lineage(&self) -> impl Iterator<Item = &EncoderProvenance> {
        std::iter::successors(Some(self), |p| {
            p.fine_tuned_from
                .as_ref()
                .and_then(|f| f.provenance.as_deref())
        })
    }

    /// Writes `encoder.toml` for the encoder at `encoder`.
    pub fn save_for(&self, encoder: &Path) -> Result<()> {
        let path = provenance_path(encoder);
        std::fs::write(&path, toml::to_string(self)?)
            .with_context(|| format!("{}: cannot write", path.display()))
    }

    /// Reads the provenance of the encoder at `encoder`; `None` when it has none (imported from
    /// PyTorch, or pretrained before records were kept).
    pub fn load_for(encoder: &Path) -> Result<Option<Self>> {
        let path = provenance_path(encoder);
        if !path.exists() {
            return Ok(None);
        }
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        Ok(Some(toml::from_str(&text).with_context(|| {
            format!("{}: not an encoder provenance record", path.display())
        })?))
    }
}

/// A road's name, or `#id` when the dataset does not name it.
fn road_name(names: &[String], id: u16) -> String {
    names
        .get(id as usize)
        .cloned()
        .unwrap_or_else(|| format!("#{id}"))
}

/// The instances of a scored dataset, as the leak check sees them.
pub struct ScoredSet<'a> {
    /// SHA-256 of its map.
    pub map_sha256: &'a str,
    /// Trial seed per row.
    pub seeds: &'a [u64],
    /// Road id per row.
    pub roads: &'a [u16],
    /// Road names by id.
    pub road_names: &'a [String],
}

/// What a pretraining set shares with a scored dataset.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Leak {
    /// Scored instances the encoder was pretrained on.
    pub shared_instances: usize,
    /// Cross-road test roads the encoder was pretrained on.
    pub shared_test_roads: Vec<String>,
}

impl Leak {
    /// Whether anything is shared.
    pub fn any(&self) -> bool {
        self.shared_instances > 0 || !self.shared_test_roads.is_empty()
    }

    /// One line for a message.
    pub fn describe(&self) -> String {
        format!(
            "{} scored instances were in its pretraining set, and {} of the cross-road split's test roads ({})",
            self.shared_instances,
            self.shared_test_roads.len(),
            self.shared_test_roads.join(", ")
        )
    }
}

/// The roads the cross-road split of a dataset holds out for testing, by name (split seed `seed`,
/// training share `train_share`, as `curves` and `export` split).
pub fn cross_road_test_roads(
    roads: &[u16],
    names: &[String],
    train_share: f64,
    seed: u64,
) -> BTreeSet<String> {
    let split = Split::new(SplitKind::CrossRoad, roads, train_share, seed);
    split
        .test
        .iter()
        .map(|&i| road_name(names, roads[i]))
        .collect()
}

/// What `prov` — with the encoders it was fine-tuned from — shares with `scored` (nothing across
/// different maps).
pub fn leak(prov: &EncoderProvenance, scored: &ScoredSet<'_>, train_share: f64, seed: u64) -> Leak {
    let same_map: Vec<&EncoderProvenance> = prov
        .lineage()
        .filter(|p| p.map_sha256 == scored.map_sha256)
        .collect();
    if same_map.is_empty() {
        return Leak::default();
    }
    let shared_instances = scored
        .seeds
        .iter()
        .filter(|s| same_map.iter().any(|p| p.seeds.binary_search(s).is_ok()))
        .count();
    let test_roads = cross_road_test_roads(scored.roads, scored.road_names, train_share, seed);
    let shared_test_roads: BTreeSet<String> = same_map
        .iter()
        .flat_map(|p| p.roads.iter())
        .filter(|r| test_roads.contains(*r))
        .cloned()
        .collect();
    Leak {
        shared_instances,
        shared_test_roads: shared_test_roads.into_iter().collect(),
    }
}

/// The rows of the pretraining dataset `data` that keep the protocol against `held_out`: on the
/// training roads of `held_out`'s cross-road split (by name) and not among its instances.
pub fn rows_outside(
    data: &ImData,
    held_out: &ImData,
    train_share: f64,
    seed: u64,
) -> Result<Vec<usize>> {
    anyhow::ensure!(
        data.file.meta().map_sha256 == held_out.file.meta().map_sha256,
        "{} and {} are on different maps: hold out a dataset of the pretraining map",
        data.file.path().display(),
        held_out.file.path().display()
    );
    let test_roads = cross_road_test_roads(
        &held_out.roads,
        &held_out.file.meta().roads,
        train_share,
        seed,
    );
    let mut held_seeds = held_out.file.seeds()?;
    held_seeds.sort_unstable();
    let seeds = data.file.seeds()?;
    let names = &data.file.meta().roads;
    Ok((0..data.len())
        .filter(|&i| {
            !test_roads.contains(&road_name(names, data.roads[i]))
                && held_seeds.binary_search(&seeds[i]).is_err()
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("r{i}")).collect()
    }

    #[test]
    fn shared_seeds_and_test_roads_are_found() {
        let roads: Vec<u16> = (0..120).map(|i| (i % 12) as u16).collect();
        let seeds: Vec<u64> = (1000..1120).collect();
        let n = names(12);
        let scored = ScoredSet {
            map_sha256: "m",
            seeds: &seeds,
            roads: &roads,
            road_names: &n,
        };
        let test_roads = cross_road_test_roads(&roads, &n, 0.7, 42);
        assert!(!test_roads.is_empty() && test_roads.len() < 12);
        let train_roads: Vec<String> = n
            .iter()
            .filter(|r| !test_roads.contains(*r))
            .cloned()
            .collect();
        // Disjoint seeds, training roads only: clean.
        let clean = EncoderProvenance {
            dataset: "p.h5".into(),
            map_sha256: "m".into(),
            held_out: None,
            instances: 3,
            roads: train_roads.clone(),
            seeds: vec![1, 2, 3],
            objective: Objective::default(),
            fine_tuned_from: None,
        };
        assert!(!leak(&clean, &scored, 0.7, 42).any());
        // The scored set itself: every instance and every test road shared.
        let mut all_seeds = seeds.clone();
        all_seeds.sort_unstable();
        let same = EncoderProvenance {
            roads: n.clone(),
            seeds: all_seeds,
            ..clean.clone()
        };
        let l = leak(&same, &scored, 0.7, 42);
        assert_eq!(l.shared_instances, 120);
        assert_eq!(l.shared_test_roads.len(), test_roads.len());
        // Another map: nothing is shared, whatever the names.
        let other = EncoderProvenance {
            map_sha256: "other".into(),
            ..same
        };
        assert!(!leak(&other, &scored, 0.7, 42).any());
    }

    #[test]
    fn the_record_round_trips_seeds_above_two_to_the_63() {
        let p = EncoderProvenance {
            dataset: "p.h5".into(),
            map_sha256: "m".into(),
            held_out: Some("d.h5".into()),
            instances: 2,
            roads: vec!["1:L".into()],
            seeds: vec![7, u64::MAX],
            objective: Objective {
                label_weight: 0.5,
                segmentation_weight: 0.0,
                affordance_weight: 10.0,
                affordance_direction: true,
            },
            fine_tuned_from: None,
        };
        let text = toml::to_string(&p).unwrap();
        assert_eq!(toml::from_str::<EncoderProvenance>(&text).unwrap(), p);
        // A record from before the objective's weights existed reads as the authors' objective.
        let mut old = text.clone();
        for line in [
            "label_weight = 0.5\n",
            "segmentation_weight = 0.0\n",
            "affordance_weight = 10.0\n",
            "affordance_direction = true\n",
        ] {
            assert!(old.contains(line), "{line} in {text}");
            old = old.replace(line, "");
        }
        let read = toml::from_str::<EncoderProvenance>(&old).unwrap();
        assert_eq!(read.objective, Objective::default());
    }

    #[test]
    fn what_the_parent_of_a_fine_tuned_encoder_saw_counts_as_seen() {
        let roads: Vec<u16> = (0..120).map(|i| (i % 12) as u16).collect();
        let seeds: Vec<u64> = (1000..1120).collect();
        let n = names(12);
        let scored = ScoredSet {
            map_sha256: "m",
            seeds: &seeds,
            roads: &roads,
            road_names: &n,
        };
        let test_roads = cross_road_test_roads(&roads, &n, 0.7, 42);
        let train_roads: Vec<String> = n
            .iter()
            .filter(|r| !test_roads.contains(*r))
            .cloned()
            .collect();
        let parent = EncoderProvenance {
            dataset: "paper.h5".into(),
            map_sha256: "m".into(),
            held_out: None,
            instances: 3,
            roads: vec![test_roads.iter().next().unwrap().clone()],
            seeds: vec![1005, 1006, 5000],
            objective: Objective::default(),
            fine_tuned_from: None,
        };
        let child = EncoderProvenance {
            dataset: "world.h5".into(),
            roads: train_roads,
            seeds: vec![1, 2],
            fine_tuned_from: Some(FineTunedFrom {
                encoder: "parent.bpk".into(),
                sha256: "00".into(),
                provenance: Some(Box::new(parent.clone())),
            }),
            ..parent.clone()
        };
        assert_eq!(child.lineage().count(), 2);
        let l = leak(&child, &scored, 0.7, 42);
        assert_eq!(l.shared_instances, 2);
        assert_eq!(l.shared_test_roads, parent.roads);
        // The record, parent included, round-trips through TOML.
        let text = toml::to_string(&child).unwrap();
        assert_eq!(toml::from_str::<EncoderProvenance>(&text).unwrap(), child);
        // A parent on another map shares nothing.
        let elsewhere = EncoderProvenance {
            fine_tuned_from: Some(FineTunedFrom {
                provenance: Some(Box::new(EncoderProvenance {
                    map_sha256: "other".into(),
                    ..parent
                })),
                ..child.fine_tuned_from.clone().unwrap()
            }),
            ..child
        };
        assert!(!leak(&elsewhere, &scored, 0.7, 42).any());
    }
}
