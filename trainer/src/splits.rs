//! Train/test splits (seed 42, 70/30 by default): same-road (random over instances) and
//! cross-road (roads partitioned so that about 70 % of the instances fall on training roads), and
//! the learning-curve subsets 1/6 … 6/6 of D_train.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// The share of a dataset in D_train (the authors' 70/30), for every split the trainer makes.
pub const TRAIN_SHARE: f64 = 0.7;

/// Which split.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum SplitKind {
    /// Same roads in train and test (the paper's default).
    SameRoad,
    /// Different roads in train and test (the paper's "#").
    CrossRoad,
}

impl SplitKind {
    /// `same-road` / `cross-road`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::SameRoad => "same-road",
            Self::CrossRoad => "cross-road",
        }
    }
}

/// A split: D_train in a seeded random order (so that its prefixes are the learning-curve subsets)
/// and D_test.
#[derive(Debug, Clone, PartialEq)]
pub struct Split {
    /// Which split.
    pub kind: SplitKind,
    /// Training rows, shuffled.
    pub train: Vec<usize>,
    /// Test rows, ascending.
    pub test: Vec<usize>,
    /// Roads in training (cross-road) — empty for same-road.
    pub train_roads: Vec<u16>,
}

impl Split {
    /// Makes a split of rows with road ids `roads`.
    pub fn new(kind: SplitKind, roads: &[u16], train_share: f64, seed: u64) -> Self {
        let n = roads.len();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut train, mut test, mut train_roads) = match kind {
            SplitKind::SameRoad => {
                let mut all: Vec<usize> = (0..n).collect();
                all.shuffle(&mut rng);
                let cut = ((n as f64) * train_share).round() as usize;
                (all[..cut].to_vec(), all[cut..].to_vec(), Vec::new())
            }
            SplitKind::CrossRoad => {
                let mut ids: Vec<u16> = roads.to_vec();
                ids.sort_unstable();
                ids.dedup();
                ids.shuffle(&mut rng);
                let target = (n as f64) * train_share;
                let mut chosen = Vec::new();
                let mut count = 0usize;
                for &r in &ids {
                    let c = roads.iter().filter(|&&x| x == r).count();
                    // Add a road while that brings the training share closer to the target.
                    if (count as f64 + c as f64 - target).abs() < (count as f64 - target).abs() {
                        chosen.push(r);
                        count += c;
                    }
                }
                if chosen.len() == ids.len() && ids.len() > 1 {
                    chosen.pop();
                }
                let train: Vec<usize> = (0..n).filter(|&i| chosen.contains(&roads[i])).collect();
                let test: Vec<usize> = (0..n).filter(|&i| !chosen.contains(&roads[i])).collect();
                (train, test, chosen)
            }
        };
        train.shuffle(&mut rng);
        test.sort_unstable();
        train_roads.sort_unstable();
        Self {
            kind,
            train,
            test,
            train_roads,
        }
    }

    /// The first `k`/6 of D_train.
    pub fn fraction(&self, k: usize) -> &[usize] {
        let m = (self.train.len() * k).div_ceil(6).min(self.train.len());
        &self.train[..m]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_road_keeps_roads_apart_and_same_road_is_70_30() {
        let roads: Vec<u16> = (0..600).map(|i| (i % 12) as u16).collect();
        let s = Split::new(SplitKind::CrossRoad, &roads, 0.7, 42);
        for &i in &s.test {
            assert!(!s.train_roads.contains(&roads[i]));
        }
        let share = s.train.len() as f64 / roads.len() as f64;
        assert!((share - 0.7).abs() < 0.06, "{share}");
        let same = Split::new(SplitKind::SameRoad, &roads, 0.7, 42);
        assert_eq!(same.train.len(), 420);
        assert_eq!(same.fraction(1).len(), 70);
        assert_eq!(same.fraction(6).len(), 420);
        assert_eq!(same, Split::new(SplitKind::SameRoad, &roads, 0.7, 42));
    }
}
