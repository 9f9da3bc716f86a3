//! Watching the merges an ego takes in the world as the dataset's trials watch theirs: from the
//! merge's beginning, every substep of the rule's window, the ego's first contact and the smallest
//! body gap to another vehicle ([`MergeMonitor`]). When the window closes the merge gets its
//! outcome under the rule ([`MergeRule::labels`]). The full simulation watches the merges of its
//! trips with it, and the world-drawn collection ([`super::drawn`]) the merges of its egos.

use serde::Serialize;

use crate::trial::monitor::MergeMonitor;
use crate::trial::{Labels, MergeRule};
use crate::world::{Contact, VehicleId, World};

/// What followed a merge an ego took, watched for the rule's window from its beginning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MergeOutcome {
    /// Seconds from the merge's beginning to the ego's first contact, if it touched another
    /// vehicle in the window.
    pub contact_after_s: Option<f32>,
    /// Smallest body-to-body gap (m) to another vehicle seen in the window.
    pub min_gap_m: f32,
    /// Seconds from the merge's beginning to when that smallest gap was seen (0 when no vehicle
    /// came within range): whether what made a merge unsafe came while the ego changed lanes or
    /// seconds later, further along its route.
    pub closest_after_s: f32,
    /// Seconds watched: the whole window, or less when the trip ended first.
    pub watched_s: f32,
    /// Its label under the rule (the paper's by default: a contact, or another body within
    /// 1.0 m) — what the estimators are trained to predict and what the utility charges.
    pub unsafe_behavior: bool,
}

/// One merge being watched, with what its watcher keeps about it.
#[derive(Debug, Clone)]
struct Watch<T> {
    payload: T,
    began_s: f64,
    monitor: MergeMonitor,
}

/// A watch whose window has closed.
#[derive(Debug, Clone)]
pub struct Closed<T> {
    /// What the watcher kept about the merge.
    pub payload: T,
    /// What followed it.
    pub outcome: MergeOutcome,
    /// Its labels under both rules.
    pub labels: Labels,
    /// What the monitor saw.
    pub monitor: MergeMonitor,
}

/// The merges being watched, the oldest first, each with a payload of the watcher's.
#[derive(Debug, Clone)]
pub struct MergeWatches<T> {
    rule: MergeRule,
    open: Vec<Watch<T>>,
}

impl<T> MergeWatches<T> {
    /// No merge watched yet; each will be labelled by `rule`.
    pub fn new(rule: MergeRule) -> Self {
        Self {
            rule,
            open: Vec::new(),
        }
    }

    /// The rule the watches label with.
    pub fn rule(&self) -> &MergeRule {
        &self.rule
    }

    /// How many are open.
    pub fn len(&self) -> usize {
        self.open.len()
    }

    /// Whether none is open.
    pub fn is_empty(&self) -> bool {
        self.open.is_empty()
    }

    /// Starts watching a merge of `ego`, begun now.
    pub fn begin(&mut self, payload: T, ego: VehicleId, world: &World<'_>) {
        self.open.push(Watch {
            payload,
            began_s: world.time(),
            monitor: MergeMonitor::new(ego),
        });
    }

    /// Steps `world` one tick ([`World::step_tick_observed`]), each open watch observing every
    /// substep; returns the tick's contacts and the watches whose window has passed, in the order
    /// they were begun.
    pub fn step_tick(&mut self, world: &mut World<'_>) -> (Vec<Contact>, Vec<Closed<T>>) {
        if self.open.is_empty() {
            return (world.step_tick(), Vec::new());
        }
        let contacts = world.step_tick_observed(|world, started| {
            for w in &mut self.open {
                let t = (world.time() - w.began_s) as f32;
                w.monitor.observe(world, started, t);
            }
        });
        let now = world.time();
        let window = f64::from(self.rule.window_s);
        // A small tolerance: the window ends on the tick it completes, not one tick late by
        // rounding.
        let (done, open): (Vec<_>, Vec<_>) = self
            .open
            .drain(..)
            .partition(|w| now - w.began_s >= window - 1e-6);
        self.open = open;
        let closed = done.into_iter().map(|w| self.close(w, now)).collect();
        (contacts, closed)
    }

    /// Closes every watch still open (the trip is over), with what each saw so far.
    pub fn close_all(&mut self, now: f64) -> Vec<Closed<T>> {
        let open = std::mem::take(&mut self.open);
        open.into_iter().map(|w| self.close(w, now)).collect()
    }

    fn close(&self, w: Watch<T>, now: f64) -> Closed<T> {
        let labels = self.rule.labels(&w.monitor);
        Closed {
            outcome: MergeOutcome {
                contact_after_s: w.monitor.collision_time,
                min_gap_m: w.monitor.min_gap,
                closest_after_s: w.monitor.min_gap_time,
                watched_s: (now - w.began_s) as f32,
                unsafe_behavior: labels.label,
            },
            labels,
            monitor: w.monitor,
            payload: w.payload,
        }
    }
}
