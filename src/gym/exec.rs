//! Who runs the chunks of a [`VecWorld`](super::world::VecWorld) step:
//! [`Exec`], with the calling thread alone ([`Inline`]), the current rayon
//! pool ([`Rayon`]), or a [`SpinPool`] of threads that stay awake between
//! steps.
//!
//! Why a spin pool: a Python RL loop calls `step` every ~100 us with its
//! policy in between. Rayon's workers go to sleep within tens of
//! microseconds of idling, and waking them again costs about as much as a
//! step of 4096 robots on a VM (measured: 2 rayon threads gave no gain over
//! 1 inline thread from Python, against 2x from Rust). The spin pool's
//! workers poll for the next step for [`SPIN`] before they park; the
//! calling thread works too. The values of a step never depend on who ran
//! which chunk.

use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Runs `f(0)`, ..., `f(n - 1)`, each exactly once, and returns when all
/// have run.
pub trait Exec {
    fn run(&self, n: usize, f: &(dyn Fn(usize) + Sync));
}

/// On the calling thread, in order.
pub struct Inline;

impl Exec for Inline {
    fn run(&self, n: usize, f: &(dyn Fn(usize) + Sync)) {
        (0..n).for_each(f);
    }
}

/// In the current rayon pool (`ThreadPool::install` picks one).
pub struct Rayon;

impl Exec for Rayon {
    fn run(&self, n: usize, f: &(dyn Fn(usize) + Sync)) {
        use rayon::prelude::*;
        (0..n).into_par_iter().for_each(f);
    }
}

/// How long an idle worker polls for the next job before it parks.
pub const SPIN: Duration = Duration::from_millis(3);

/// The job of one generation: `f` with its lifetime erased. It is only
/// read between the job's publication and the check-in of every worker,
/// and `SpinPool::run` returns only after that.
#[derive(Clone, Copy)]
struct Job {
    f: *const (dyn Fn(usize) + Sync),
    n: usize,
}

// SAFETY: `f` is Sync and outlives every use (see `Job`).
unsafe impl Send for Job {}

struct Shared {
    /// Generation of the current job (0: none yet).
    gen: AtomicU64,
    job: Mutex<Option<Job>>,
    /// The next item to take.
    next: AtomicUsize,
    /// Workers not yet checked in for the current generation.
    pending: AtomicUsize,
    /// A panic of a worker's item, re-raised by `run`.
    panic: Mutex<Option<Box<dyn std::any::Any + Send>>>,
    stop: AtomicBool,
    /// Parked workers wait here for a new generation.
    wake: Condvar,
    lock: Mutex<()>,
}

/// `threads - 1` workers and the calling thread (see the module docs).
pub struct SpinPool {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
    /// The process that started the workers: a forked child has none of
    /// them and runs its steps inline.
    pid: u32,
}

impl SpinPool {
    /// A pool of `threads` (>= 1) threads in all, the caller included.
    pub fn new(threads: usize) -> std::io::Result<SpinPool> {
        let shared = Arc::new(Shared {
            gen: AtomicU64::new(0),
            job: Mutex::new(None),
            next: AtomicUsize::new(0),
            pending: AtomicUsize::new(0),
            panic: Mutex::new(None),
            stop: AtomicBool::new(false),
            wake: Condvar::new(),
            lock: Mutex::new(()),
        });
        let mut workers = Vec::new();
        for i in 1..threads.max(1) {
            let s = Arc::clone(&shared);
            workers.push(
                std::thread::Builder::new()
                    .name(format!("gpuevo-gym-{i}"))
                    .spawn(move || worker(&s))?,
            );
        }
        Ok(SpinPool {
            shared,
            workers,
            pid: std::process::id(),
        })
    }

    /// Threads in all, the caller included.
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }
}

impl Exec for SpinPool {
    fn run(&self, n: usize, f: &(dyn Fn(usize) + Sync)) {
        let s = &*self.shared;
        if self.workers.is_empty() || n <= 1 || std::process::id() != self.pid {
            return Inline.run(n, f);
        }
        // SAFETY (of the erased lifetime): every worker checks in before
        // this returns, and none reads the job after its check-in
        let f: *const (dyn Fn(usize) + Sync) = f;
        let f: *const (dyn Fn(usize) + Sync) = unsafe { std::mem::transmute(f) };
        *s.job.lock().unwrap() = Some(Job { f, n });
        s.next.store(0, Ordering::SeqCst);
        s.pending.store(self.workers.len(), Ordering::SeqCst);
        {
            let _g = s.lock.lock().unwrap();
            s.gen.fetch_add(1, Ordering::SeqCst);
            s.wake.notify_all();
        }
        let res = catch_unwind(AssertUnwindSafe(|| take_items(s, f, n)));
        while s.pending.load(Ordering::SeqCst) != 0 {
            std::hint::spin_loop();
        }
        *s.job.lock().unwrap() = None;
        if let Err(p) = res {
            resume_unwind(p);
        }
        if let Some(p) = s.panic.lock().unwrap().take() {
            resume_unwind(p);
        }
    }
}

impl Drop for SpinPool {
    fn drop(&mut self) {
        {
            let _g = self.shared.lock.lock().unwrap();
            self.shared.stop.store(true, Ordering::SeqCst);
            self.shared.wake.notify_all();
        }
        let forked = std::process::id() != self.pid;
        for w in self.workers.drain(..) {
            if forked {
                // (the threads exist only in the parent)
                std::mem::forget(w);
            } else {
                let _ = w.join();
            }
        }
    }
}

fn take_items(s: &Shared, f: *const (dyn Fn(usize) + Sync), n: usize) {
    loop {
        let i = s.next.fetch_add(1, Ordering::SeqCst);
        if i >= n {
            return;
        }
        // SAFETY: see `Job`
        unsafe { (*f)(i) };
    }
}

fn worker(s: &Shared) {
    let mut seen = 0u64;
    loop {
        // poll for a new generation, then park
        let t0 = Instant::now();
        let mut polls = 0u32;
        let gen = loop {
            let g = s.gen.load(Ordering::SeqCst);
            if g != seen || s.stop.load(Ordering::SeqCst) {
                break g;
            }
            polls += 1;
            if polls.is_multiple_of(64) {
                if t0.elapsed() >= SPIN {
                    let mut guard = s.lock.lock().unwrap();
                    while s.gen.load(Ordering::SeqCst) == seen && !s.stop.load(Ordering::SeqCst) {
                        guard = s.wake.wait(guard).unwrap();
                    }
                    break s.gen.load(Ordering::SeqCst);
                }
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        };
        if s.stop.load(Ordering::SeqCst) {
            return;
        }
        seen = gen;
        let job = *s.job.lock().unwrap();
        if let Some(Job { f, n }) = job {
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| take_items(s, f, n))) {
                *s.panic.lock().unwrap() = Some(p);
            }
        }
        s.pending.fetch_sub(1, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_runs_once_in_every_pool() {
        let pool = SpinPool::new(3).unwrap();
        assert_eq!(pool.threads(), 3);
        for round in 0..200 {
            let n = round % 37;
            let hits: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
            let f = |i: usize| {
                hits[i].fetch_add(1, Ordering::SeqCst);
            };
            pool.run(n, &f);
            assert!(
                hits.iter().all(|h| h.load(Ordering::SeqCst) == 1),
                "round {round}"
            );
            if round == 100 {
                // workers park after SPIN idle, and wake for the next job
                std::thread::sleep(SPIN * 3);
            }
        }
        let n = 9;
        for e in [&Inline as &dyn Exec, &Rayon] {
            let hits: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
            e.run(n, &|i| {
                hits[i].fetch_add(1, Ordering::SeqCst);
            });
            assert!(hits.iter().all(|h| h.load(Ordering::SeqCst) == 1));
        }
    }

    #[test]
    fn a_panic_in_an_item_reaches_the_caller_and_the_pool_goes_on() {
        let pool = SpinPool::new(2).unwrap();
        let r = catch_unwind(AssertUnwindSafe(|| {
            pool.run(50, &|i| {
                if i == 31 {
                    panic!("item 31");
                }
            })
        }));
        assert!(r.is_err());
        let count = AtomicUsize::new(0);
        pool.run(20, &|_| {
            count.fetch_add(1, Ordering::SeqCst);
        });
        assert_eq!(count.load(Ordering::SeqCst), 20);
    }
}
