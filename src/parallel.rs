//! The one worker pool of the library and the collector: independent jobs on a scoped rayon pool of
//! `threads` workers, their results in job order, so that what a batch returns does not depend on
//! how many threads ran it (each job draws from its own seed, never from a shared stream).

use rayon::prelude::*;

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
    fn zero_threads_means_one_worker() {
        assert_eq!(in_pool(0, rayon::current_num_threads), 1);
        assert_eq!(in_pool(3, rayon::current_num_threads), 3);
    }
}
