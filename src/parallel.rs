//! Splitting a run, in one place: the worker pool of the library and the collector (independent
//! jobs on a scoped rayon pool of `threads` workers, their results in job order, so that what a
//! batch returns does not depend on how many threads ran it: each job draws from its own seed,
//! never from a shared stream), and the [`Shard`]s a run is cut into across processes or machines
//! (a collection, a full simulation: one shard a SLURM array task or Kubernetes Job index).

use std::ops::Range;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Shard `index` of `count` (0-based), `I/N` on the command line: a contiguous block of a run's
/// items, the blocks of all shards covering the run once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, `0 ≤ index < count`.
    pub index: usize,
    /// How many shards the run is cut into.
    pub count: usize,
}

impl Shard {
    /// The whole run as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard {s}: expected I/N, e.g. 0/4"))?;
        let (index, count) = (
            i.trim()
                .parse::<usize>()
                .map_err(|_| format!("--shard {s}: I is not a number"))?,
            n.trim()
                .parse::<usize>()
                .map_err(|_| format!("--shard {s}: N is not a number"))?,
        );
        if count == 0 || index >= count {
            return Err(format!("--shard {s}: needs 0 ≤ I < N"));
        }
        Ok(Self { index, count })
    }

    /// This shard's block of `0..total`.
    pub fn block(self, total: usize) -> Range<usize> {
        self.index * total / self.count..(self.index + 1) * total / self.count
    }
}

/// The worker count of a run not told how many threads to use: the CPUs this process may run on
/// ([`std::thread::available_parallelism`], which counts the CPU affinity mask and a cgroup's
/// quota, not the machine's cores), or 1 where that cannot be known. What a batch returns does not
/// depend on it (see [`map_indexed`]), only how fast it runs.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Runs `f` on a pool of `threads` workers (at least one), so that the rayon work inside it —
/// [`map_indexed`], a `par_bridge` — uses exactly those; if no pool can be built (no threads to be
/// had), `f` runs on rayon's global pool, with the same results.
pub fn in_pool<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
    {
        Ok(pool) => pool.install(f),
        Err(_) => f(),
    }
}

/// `job(i)` for every `i` in `0..count` on `threads` workers, the results in index order; the
/// error of a failed job otherwise (the workers take no new job once one has failed).
pub fn map_indexed<T, E, F>(count: usize, threads: usize, job: F) -> Result<Vec<T>, E>
where
    T: Send,
    E: Send,
    F: Fn(usize) -> Result<T, E> + Sync + Send,
{
    in_pool(threads, || (0..count).into_par_iter().map(job).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_a_run_once_in_order() {
        for total in [0, 1, 5, 17, 100] {
            for count in 1..=7 {
                let blocks: Vec<_> = (0..count)
                    .map(|index| Shard { index, count }.block(total))
                    .collect();
                assert_eq!(blocks[0].start, 0);
                assert_eq!(blocks[count - 1].end, total);
                assert!(blocks.windows(2).all(|w| w[0].end == w[1].start));
            }
        }
        assert_eq!(Shard::parse("2/8"), Ok(Shard { index: 2, count: 8 }));
        assert!(Shard::parse("8/8").unwrap_err().contains("0 ≤ I < N"));
        assert!(Shard::parse("x/8")
            .unwrap_err()
            .contains("I is not a number"));
        assert!(Shard::parse("3").unwrap_err().contains("expected I/N"));
    }

    #[test]
    fn results_come_back_in_index_order_whatever_the_thread_count() {
        let job = |i: usize| Ok::<_, ()>(i.wrapping_mul(0x9E37_79B9) % 1000);
        let one = map_indexed(500, 1, job).unwrap();
        for threads in [2, 3, 8] {
            assert_eq!(map_indexed(500, threads, job).unwrap(), one);
        }
        assert_eq!(one.len(), 500);
        assert_eq!(map_indexed(0, 4, job).unwrap(), Vec::<usize>::new());
    }

    #[test]
    fn a_failed_job_is_the_batchs_error() {
        let r = map_indexed(100, 2, |i| if i == 37 { Err(i) } else { Ok(i) });
        assert_eq!(r, Err(37));
    }

    #[test]
    fn the_default_is_at_least_one_thread() {
        assert!(default_threads() >= 1);
    }

    #[test]
    fn zero_threads_means_one_worker() {
        assert_eq!(in_pool(0, rayon::current_num_threads), 1);
        assert_eq!(in_pool(3, rayon::current_num_threads), 3);
    }
}
