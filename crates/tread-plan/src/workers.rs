//! [`Workers`]: the threads a planner propagates on, one [`Propagator`] per thread.

use std::sync::{Mutex, PoisonError};

use rayon::prelude::*;
use tread_core::{Propagator, System};

/// A propagator behind a lock: each is only ever taken by its own thread, so never contended.
type Owned = Mutex<Box<dyn Propagator>>;

/// A planner's propagation threads: each thread owns one [`Propagator`] of the problem's system
/// (and so its scratch memory, or its `mjData`), and [`Workers::for_each`] hands independent jobs
/// (a Blossom's plans, its closed-loop rollouts) to them.
///
/// The jobs must not depend on one another or on which thread runs them: each writes only its
/// own item, so a seed gives the same tree whatever the number of threads. With one thread, or
/// for a system that is cheap to propagate ([`System::cheap_to_propagate`]: a step of an
/// analytic drive takes less than handing it to another thread), the jobs run in order on the
/// calling thread.
pub struct Workers {
    /// The calling thread's propagator (the jobs when they run in order).
    inline: Owned,
    /// The pool and one propagator per pool thread, by `rayon::current_thread_index`.
    pool: Option<(rayon::ThreadPool, Vec<Owned>)>,
    /// Whether [`Workers::for_each`] (a Blossom's handful of jobs) runs on the calling thread even
    /// with a pool: a system cheap to propagate, whose pool serves whole rounds
    /// ([`Workers::for_each_coarse`]).
    fine_inline: bool,
}

impl std::fmt::Debug for Workers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workers").field("threads", &self.threads()).finish()
    }
}

/// The number of threads `threads` asks for: 0 means every core of the machine.
pub fn resolve_threads(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    } else {
        threads
    }
}

impl Workers {
    /// Workers for `system` on `threads` threads (0: every core). Jobs run on the calling
    /// thread when `threads` resolves to 1, when the system is cheap to propagate, or when the
    /// threads cannot be started (then with a warning on stderr's log).
    pub fn new(system: &dyn System, threads: usize) -> Self {
        if system.cheap_to_propagate() {
            return Self::inline(system);
        }
        Self::pooled(system, threads)
    }

    /// Workers for rounds of expansions ([`crate::RoundItem`]) on `threads` threads (0: every
    /// core), whatever the system: [`Workers::for_each_coarse`] hands whole nodes' expansions to
    /// the threads, while [`Workers::for_each`] keeps a Blossom's jobs on the calling thread for a
    /// system cheap to propagate, as [`Workers::new`] does.
    pub fn for_rounds(system: &dyn System, threads: usize) -> Self {
        let mut w = Self::pooled(system, threads);
        w.fine_inline = system.cheap_to_propagate();
        w
    }

    fn pooled(system: &dyn System, threads: usize) -> Self {
        let threads = resolve_threads(threads);
        let inline = Mutex::new(system.propagator());
        if threads <= 1 {
            return Workers { inline, pool: None, fine_inline: false };
        }
        match rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("tread-propagate-{i}"))
            .build()
        {
            Ok(pool) => {
                let props = (0..threads).map(|_| Mutex::new(system.propagator())).collect();
                Workers { inline, pool: Some((pool, props)), fine_inline: false }
            }
            Err(e) => {
                tracing::warn!("cannot start {threads} propagation threads ({e}); propagating on one");
                Workers { inline, pool: None, fine_inline: false }
            }
        }
    }

    /// Workers that run every job in order on the calling thread.
    pub fn inline(system: &dyn System) -> Self {
        Workers { inline: Mutex::new(system.propagator()), pool: None, fine_inline: false }
    }

    /// The number of threads the jobs of [`Workers::for_each`] run on (1 when they run on the
    /// calling thread).
    pub fn threads(&self) -> usize {
        if self.fine_inline {
            1
        } else {
            self.coarse_threads()
        }
    }

    /// The number of threads the jobs of [`Workers::for_each_coarse`] run on.
    pub fn coarse_threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |(_, p)| p.len())
    }

    /// Runs `job` on every item, each with the propagator of the thread that runs it, and returns
    /// when all are done. Items are handed out one by one (a Blossom has a handful of them, of
    /// uneven length).
    pub fn for_each<T: Send>(&self, items: &mut [T], job: impl Fn(&mut dyn Propagator, &mut T) + Sync) {
        self.for_each_on(items, |_, p, item| job(p, item));
    }

    /// As [`Workers::for_each`], also telling `job` which thread runs it (from 0 to
    /// [`Workers::threads`] − 1), for state kept per thread (an inference session).
    pub fn for_each_on<T: Send>(&self, items: &mut [T], job: impl Fn(usize, &mut dyn Propagator, &mut T) + Sync) {
        if self.fine_inline {
            let mut p = self.inline.lock().unwrap_or_else(PoisonError::into_inner);
            for item in items {
                job(0, &mut **p, item);
            }
            return;
        }
        self.for_each_coarse(items, job);
    }

    /// As [`Workers::for_each_on`] for coarse jobs (a node's whole expansion in a round): on the
    /// threads whatever the system.
    pub fn for_each_coarse<T: Send>(&self, items: &mut [T], job: impl Fn(usize, &mut dyn Propagator, &mut T) + Sync) {
        match &self.pool {
            Some((pool, props)) if items.len() > 1 => pool.install(|| {
                items.par_iter_mut().with_max_len(1).for_each(|item| {
                    let i = rayon::current_thread_index().unwrap_or(0) % props.len();
                    let mut p = props[i].lock().unwrap_or_else(PoisonError::into_inner);
                    job(i, &mut **p, item);
                });
            }),
            _ => {
                let mut p = self.inline.lock().unwrap_or_else(PoisonError::into_inner);
                for item in items {
                    job(0, &mut **p, item);
                }
            }
        }
    }
}
