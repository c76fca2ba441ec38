//! Independent tasks of batch work (navigation trials, ISODATA candidates, the sweep's runs),
//! mapped in task order.
//!
//! With the `parallel` feature (which the CLI turns on) [`try_map`] and [`map`] spread the tasks
//! over the threads of the current rayon pool ([`with_threads`] sets up one); without it (the
//! page's wasm build) they run one after another on the caller's thread. Either way the results
//! come back in task order, and a task takes everything it depends on, its seed included, from
//! its own inputs, never from a generator shared with other tasks. So the output is the same
//! whether one thread or many did the work, and whether the feature is on or off.
//!
//! This is the one place core touches threads.

/// The most threads [`Threads`] accepts.
pub const MAX_THREADS: u32 = 256;

/// Errors of setting up the threads.
#[derive(Debug, thiserror::Error)]
pub enum ParError {
    #[error("expected 0 (every core) to {max} threads, found {found}")]
    TooMany { found: u32, max: u32 },
    #[cfg(feature = "parallel")]
    #[error("cannot start {threads} worker threads: {source}")]
    Pool {
        threads: usize,
        source: rayon::ThreadPoolBuildError,
    },
}

/// How many threads batch work runs on: `0` means every core. Default: every core.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Threads {
    requested: u32,
}

impl Threads {
    /// `n` threads (0 = every core), at most [`MAX_THREADS`].
    pub fn new(n: u32) -> Result<Threads, ParError> {
        if n > MAX_THREADS {
            return Err(ParError::TooMany {
                found: n,
                max: MAX_THREADS,
            });
        }
        Ok(Threads { requested: n })
    }

    /// The number asked for (0 = every core).
    pub fn requested(self) -> u32 {
        self.requested
    }

    /// The number of threads the work runs on: the request, or with 0 the number of cores (1 if
    /// the system does not tell, and always 1 without the `parallel` feature).
    pub fn count(self) -> usize {
        if !cfg!(feature = "parallel") {
            return 1;
        }
        match self.requested {
            0 => std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get),
            n => n as usize,
        }
    }
}

/// Runs `f` with [`map`] and [`try_map`] spreading their tasks over `threads` threads (a pool of
/// its own, gone when `f` returns). Without the `parallel` feature this just calls `f`.
pub fn with_threads<R: Send>(
    threads: Threads,
    f: impl FnOnce() -> R + Send,
) -> Result<R, ParError> {
    #[cfg(feature = "parallel")]
    {
        let n = threads.count();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|source| ParError::Pool { threads: n, source })?;
        Ok(pool.install(f))
    }
    #[cfg(not(feature = "parallel"))]
    {
        let _ = threads;
        Ok(f())
    }
}

/// `f` of every item, in the items' order.
pub fn map<T, R, F>(items: Vec<T>, f: F) -> Vec<R>
where
    T: Send,
    R: Send,
    F: Fn(T) -> R + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        // `with_max_len(1)`: every task may go to another thread (tasks here are few and large).
        items.into_par_iter().with_max_len(1).map(f).collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        items.into_iter().map(f).collect()
    }
}

/// `f` of every item with a scratch state made by `init`, in the items' order. A thread makes a
/// state when it starts on a run of items and hands it from one item to the next, so `f` must
/// leave no trace of one item in what it computes for the next (a navigation trial resets its
/// controller at the start, for instance).
pub fn map_init<T, S, R, I, F>(items: Vec<T>, init: I, f: F) -> Vec<R>
where
    T: Send,
    R: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, T) -> R + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        items.into_par_iter().map_init(init, f).collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        let mut state = init();
        items.into_iter().map(|t| f(&mut state, t)).collect()
    }
}

/// `f` of every item, in the items' order, or the error of the first item (in order) that
/// fails. With the `parallel` feature every item is tried, whichever fails; without it the
/// items after a failure are not.
pub fn try_map<T, R, E, F>(items: Vec<T>, f: F) -> Result<Vec<R>, E>
where
    T: Send,
    R: Send,
    E: Send,
    F: Fn(T) -> Result<R, E> + Sync + Send,
{
    #[cfg(feature = "parallel")]
    {
        map(items, f).into_iter().collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        items.into_iter().map(f).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_task_order_on_any_number_of_threads() {
        let items: Vec<u64> = (0..200).collect();
        // Uneven work, so with several threads tasks finish out of order.
        let work =
            |i: u64| (0..(i % 7) * 20_000).fold(i, |a, x| a.wrapping_mul(31).wrapping_add(x));
        let expected: Vec<u64> = items.iter().map(|&i| work(i)).collect();
        for n in [1, 2, 3, 8] {
            let threads = Threads::new(n).expect("threads");
            let got = with_threads(threads, || map(items.clone(), work)).expect("pool");
            assert_eq!(got, expected, "{n} threads");
        }
    }

    #[test]
    fn map_init_gives_the_same_as_a_fresh_state_per_item() {
        let items: Vec<u64> = (0..300).collect();
        // The state is a buffer every item clears before use.
        let f = |buf: &mut Vec<u64>, i: u64| {
            buf.clear();
            buf.extend((0..i % 11).map(|x| x * i));
            buf.iter().sum::<u64>()
        };
        let expected: Vec<u64> = items.iter().map(|&i| f(&mut Vec::new(), i)).collect();
        for n in [1, 2, 5] {
            let threads = Threads::new(n).expect("threads");
            let got = with_threads(threads, || map_init(items.clone(), Vec::new, f));
            assert_eq!(got.expect("pool"), expected, "{n} threads");
        }
    }

    #[test]
    fn try_map_returns_the_first_failure_in_task_order() {
        let items: Vec<u32> = (0..100).collect();
        let f = |i: u32| if i % 30 == 29 { Err(i) } else { Ok(i * 2) };
        for n in [1, 4] {
            let threads = Threads::new(n).expect("threads");
            let got = with_threads(threads, || try_map(items.clone(), f)).expect("pool");
            assert_eq!(got, Err(29), "{n} threads");
            let ok = with_threads(threads, || {
                try_map((0..10).collect(), |i: u32| Ok::<_, ()>(i))
            });
            assert_eq!(ok.expect("pool"), Ok((0..10).collect()));
        }
    }

    #[test]
    fn thread_counts_are_checked_and_zero_means_every_core() {
        assert_eq!(Threads::default().requested(), 0);
        assert!(Threads::default().count() >= 1);
        assert_eq!(
            Threads::new(MAX_THREADS).expect("the limit").requested(),
            256
        );
        let e = Threads::new(257).expect_err("over the limit");
        assert_eq!(
            e.to_string(),
            "expected 0 (every core) to 256 threads, found 257"
        );
        let expect = if cfg!(feature = "parallel") { 3 } else { 1 };
        assert_eq!(Threads::new(3).expect("3").count(), expect);
    }

    #[cfg(feature = "parallel")]
    #[test]
    fn the_pool_has_the_requested_threads() {
        let n = with_threads(Threads::new(3).expect("3"), rayon::current_num_threads);
        assert_eq!(n.expect("pool"), 3);
    }
}
