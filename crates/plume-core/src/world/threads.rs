//! The world's threads: its chain groups shared out over a pool of worker threads.
//!
//! Each group is a batch of whole articulations (a large batch is split into groups of
//! about [`CHUNK_LINKS`] link-members when its chains are built, whatever the thread
//! count), and nothing in one group's step reads another's, so groups step in any
//! order, on any thread, with the same arithmetic: the results are bit for bit those of
//! one thread. Errors are picked in group order afterwards (an integrator's before a
//! check's, as one thread integrates every group before checking any), so the one
//! reported is the one a single thread reports.
//!
//! The pool is rayon's, a kept set of workers: a step hands its groups to threads that
//! are already running, where a scoped thread per step would pay a spawn (tens of µs)
//! every step. The calling thread is one of the world's threads: it takes the first
//! share of the groups itself while the pool's `threads − 1` workers take the rest.
//! Worlds with the same thread count share one pool.
//!
//! [`CHUNK_LINKS`]: crate::chain::CHUNK_LINKS

use crate::chain::{ChainGroup, CHUNK_LINKS};
use crate::integrate::Scratch;
use rayon::{ThreadPool, ThreadPoolBuilder};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Link-members (links × members, summed over groups) below which a step runs on the
/// calling thread: two groups' worth, ~70 µs of one core's semi-implicit Euler step,
/// against the few µs of waking the workers. A single articulation, however long, is
/// one group and never pays for threads.
pub(super) const MIN_PARALLEL_LINKS: usize = 2 * CHUNK_LINKS;

/// How many threads a world starts with: `PLUME_THREADS` when it is a whole number ≥ 1,
/// else the machine's available parallelism (1 if unknown).
pub(super) fn default_count() -> usize {
    std::env::var("PLUME_THREADS")
        .ok()
        .and_then(|s| s.trim().parse::<usize>().ok())
        .filter(|&n| n >= 1)
        .unwrap_or_else(available)
}

/// The machine's available parallelism (1 if unknown).
pub(super) fn available() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The process's pool of `n` workers, built on first use; `None` if the threads cannot
/// be started (the world then steps on the calling thread).
fn pool(n: usize) -> Option<Arc<ThreadPool>> {
    static POOLS: Mutex<Vec<(usize, Arc<ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, p)) = pools.iter().find(|(k, _)| *k == n) {
        return Some(p.clone());
    }
    let built = ThreadPoolBuilder::new()
        .num_threads(n)
        .thread_name(|i| format!("plume-{i}"))
        .build()
        .ok()?;
    let p = Arc::new(built);
    pools.push((n, p.clone()));
    Some(p)
}

/// A world's thread count and, once a step has needed it, its pool.
#[derive(Debug)]
pub(super) struct Threads {
    count: usize,
    pool: Option<Arc<ThreadPool>>,
    /// Steps (and `forward` calls) that ran on the pool.
    pub parallel_runs: u64,
}

impl Threads {
    pub fn new(count: usize) -> Self {
        Self {
            count: count.max(1),
            pool: None,
            parallel_runs: 0,
        }
    }

    pub fn count(&self) -> usize {
        self.count
    }

    pub fn set_count(&mut self, count: usize) {
        let count = count.max(1);
        if count != self.count {
            self.count = count;
            self.pool = None;
        }
    }

    /// Run `f` on every group with its scratch (all of them, whatever fails: a failed
    /// step puts every group back), on the pool when there are threads, more than one
    /// group, and at least [`MIN_PARALLEL_LINKS`] link-members, on the calling thread
    /// otherwise. Of the errors, the one returned has the lowest `rank`, then the lowest
    /// group: the one a single thread stepping the groups in order would report first.
    pub fn run<E: Send>(
        &mut self,
        groups: &mut [ChainGroup],
        scratch: &mut [Scratch],
        f: impl Fn(&mut ChainGroup, &mut Scratch) -> Result<(), E> + Sync,
        rank: impl Fn(&E) -> u8,
    ) -> Result<(), E> {
        debug_assert_eq!(groups.len(), scratch.len());
        if let ([g], [s]) = (&mut *groups, &mut *scratch) {
            return f(g, s); // one articulation (or one shape): nothing to share or rank
        }
        let first = |best: Option<E>, e: E| match best {
            Some(b) if rank(&b) <= rank(&e) => Some(b),
            _ => Some(e),
        };
        let work: usize = groups.iter().map(|g| g.layout.n * g.layout.lanes).sum();
        // Called from a rayon worker (the caller's own pool), the caller is already
        // sharing out work: a step there stays on its thread rather than add threads
        // and let the waiting worker run unrelated jobs inside the step.
        let nested = rayon::current_thread_index().is_some();
        if self.count > 1 && work >= MIN_PARALLEL_LINKS && !nested {
            if self.pool.is_none() {
                self.pool = pool(self.count - 1);
            }
            if let Some(pool) = &self.pool {
                self.parallel_runs += 1;
                let shares = shares(groups, self.count, work);
                let results = on_pool(pool, groups, scratch, &shares, &f);
                return results
                    .into_iter()
                    .flatten()
                    .fold(None, first)
                    .map_or(Ok(()), Err);
            }
        }
        // Inline: no allocation, so a small world pays nothing for this.
        let mut best = None;
        for (g, s) in groups.iter_mut().zip(scratch.iter_mut()) {
            if let Err(e) = f(g, s) {
                best = first(best, e);
            }
        }
        best.map_or(Ok(()), Err)
    }
}

/// Run `f` on every group, the calling thread taking the first of `shares` (counts of
/// groups, in order) and one pool task each of the rest; `f`'s errors by group.
fn on_pool<E: Send>(
    pool: &ThreadPool,
    groups: &mut [ChainGroup],
    scratch: &mut [Scratch],
    shares: &[usize],
    f: &(impl Fn(&mut ChainGroup, &mut Scratch) -> Result<(), E> + Sync),
) -> Vec<Option<E>> {
    let mut results: Vec<Option<E>> = groups.iter().map(|_| None).collect();
    let (mut g, mut s, mut r) = (groups, scratch, results.as_mut_slice());
    let mut runs = Vec::with_capacity(shares.len());
    for &len in shares {
        let (gh, gt) = std::mem::take(&mut g).split_at_mut(len);
        let (sh, st) = std::mem::take(&mut s).split_at_mut(len);
        let (rh, rt) = std::mem::take(&mut r).split_at_mut(len);
        runs.push((gh, sh, rh));
        (g, s, r) = (gt, st, rt);
    }
    let run = |(g, s, r): (&mut [ChainGroup], &mut [Scratch], &mut [Option<E>])| {
        for ((g, s), r) in g.iter_mut().zip(s).zip(r) {
            *r = f(g, s).err();
        }
    };
    let done = AtomicUsize::new(0);
    pool.in_place_scope(|scope| {
        let mut runs = runs.into_iter();
        let mine = runs.next().expect("one share per thread");
        let spawned = runs.len();
        for theirs in runs {
            if theirs.0.is_empty() {
                done.fetch_add(1, Ordering::Relaxed); // nothing to hand out
                continue;
            }
            let done = &done;
            scope.spawn(move |_| {
                run(theirs);
                done.fetch_add(1, Ordering::Release);
            });
        }
        let start = Instant::now();
        run(mine);
        // Wait for the workers by spinning, for as long again as its own share took: the
        // scope's own wait sleeps, and its wake-up is dear (2048 double pendulums, 82 µs
        // a step on one thread: 1.59× faster on two with the scope's wait, 1.86× with
        // this). A worker not done by then is likely descheduled: sleep as the scope does.
        let mine = start.elapsed();
        while done.load(Ordering::Acquire) < spawned && start.elapsed() < 2 * mine {
            for _ in 0..64 {
                std::hint::spin_loop();
            }
        }
    });
    results
}

/// How many groups each of `threads` threads takes, in order: contiguous runs of about
/// `work / threads` link-members each (a run may be empty).
fn shares(groups: &[ChainGroup], threads: usize, work: usize) -> Vec<usize> {
    let mut shares = vec![0; threads];
    let mut done = 0;
    for g in groups {
        // The thread whose slice of the work this group's middle falls in.
        let w = g.layout.n * g.layout.lanes;
        let t = ((done + w / 2) * threads / work).min(threads - 1);
        shares[t] += 1;
        done += w;
    }
    shares
}
