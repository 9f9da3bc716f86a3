//! Which service requests the trials serve: their figure's fixed one, or random ones drawn per
//! trial.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::setup::method_setup;
use crate::planner::authors::{get_taskplan, AuthorsGraph, AuthorsRequest, LegCache, Library};
use crate::planner::Method;
use crate::trial::instance_seed;

/// Which requests the trials serve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Requests {
    /// Their figure's fixed request (school 17, gas 107 / 60, grocery 72 / 138).
    #[default]
    Fixed,
    /// Six distinct lanes of the 76 candidates per trial (not their figure): school, gas 1, gas 2,
    /// -, grocery 1, grocery 2 as their `get_request.py` option 1 assigns them, drawn by ChaCha8 from
    /// (seed, trial); a draw without any plan is drawn again.
    Random,
}

/// The random request of trial `trial` (see [`Requests::Random`]), and the library for it.
pub fn random_request(
    g: &AuthorsGraph,
    seed: u64,
    trial: u64,
    cache: &mut LegCache,
) -> (AuthorsRequest, Library) {
    let mut rng = ChaCha8Rng::seed_from_u64(instance_seed(seed, trial));
    let (w, _) = method_setup(Method::Glad);
    loop {
        let idx = rand::seq::index::sample(&mut rng, g.candidates.len(), 6).into_vec();
        let c = |k: usize| g.candidates[idx[k]];
        let req = AuthorsRequest {
            school: c(0),
            gas: [c(1), c(2)],
            grocery: [c(4), c(5)],
            ..g.request
        };
        let lib = Library::build_cached(g, &req, cache);
        let zero = vec![0u32; g.lane_count() + 1];
        if get_taskplan(&lib, &req, req.start, &[], &zero, &w).is_some() {
            return (req, lib);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_requests_are_reproducible_by_seed() {
        let g = AuthorsGraph::builtin();
        let mut cache = LegCache::new();
        let (a, _) = random_request(&g, 42, 3, &mut cache);
        let (b, _) = random_request(&g, 42, 3, &mut cache);
        let (c, _) = random_request(&g, 42, 4, &mut cache);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let six = [a.school, a.gas[0], a.gas[1], a.grocery[0], a.grocery[1]];
        let distinct: std::collections::HashSet<_> = six.iter().collect();
        assert_eq!(distinct.len(), 5);
        assert!(six.iter().all(|l| g.candidates.contains(l)));
        assert_eq!((a.start, a.home, a.penalty), (37, 47, 300));
    }
}
