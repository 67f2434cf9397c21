//! Fork–join over the machine's two cores for the kernels' per-step splits: [`join`] runs `a`
//! on the calling thread and `b` on one helper thread that stays awake (spinning) while steps
//! follow each other, and parks when they stop.
//!
//! Why not `rayon::join`: a layer step of the forecast rollout is 30–150 µs, 360 of them per
//! tick. Called from outside rayon's pool, each `rayon::join` injected the work into the pool
//! and blocked the caller on a condition variable; called from a worker, the half it offered was
//! often still unstolen when the caller finished its own (the other worker had gone to sleep
//! and its wake-up takes tens of µs under KVM), so the caller ran it too. Measured on this
//! 2-core machine (`shipcast bench tick`, "rollout alone"): the rollout split
//! by units over two cores was no faster than on one (N 16: 57.5 ms against 53.9 ms).
//!
//! The protocol: a caller claims the helper (`busy`; if another caller has it, or this is a
//! nested call, `b` runs inline), posts `b` in `slot`, runs `a`, then either takes `b` back if
//! the helper has not started it (so a parked helper costs at most running serially) or waits
//! for the helper to finish it. The helper spins on `slot` for [`SPIN`] after its last job,
//! then parks; posting unparks it. Panics in `b` are carried back to the caller. With one
//! rayon thread (`RAYON_NUM_THREADS=1`) or one CPU there is no helper and `join` is serial.
//! Which task computes what is the caller's choice, so results never depend on who ran `b`.
//!
//! The protocol's steps are [`protocol`]'s, over the primitives of `sync`: std's here, loom's in
//! `crates/core/tests/pair_loom.rs`, which explores every interleaving of a caller's and the
//! helper's steps (each half run exactly once, its result seen, no wake-up lost).

use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod protocol;

use protocol::{Helper, Job, Task, call};
use sync::spin_loop;

/// The primitives the protocol is made of (loom's in its model test).
mod sync {
    pub(super) use std::{
        hint::spin_loop,
        sync::atomic::{AtomicBool, AtomicPtr, fence},
        thread::{Thread, park, yield_now},
    };

    /// std's `UnsafeCell` with loom's interface.
    pub(super) struct UnsafeCell<T>(std::cell::UnsafeCell<T>);

    impl<T> UnsafeCell<T> {
        pub(super) fn new(v: T) -> Self {
            Self(std::cell::UnsafeCell::new(v))
        }

        pub(super) fn with_mut<R>(&self, f: impl FnOnce(*mut T) -> R) -> R {
            f(self.0.get())
        }
    }
}

/// How long the helper spins for the next job before it parks: longer than the gaps between
/// a rollout's layer steps (µs), far shorter than the gap between ticks (0.5 s).
const SPIN: Duration = Duration::from_micros(300);

fn helper() -> Option<&'static Helper> {
    static HELPER: OnceLock<Option<&'static Helper>> = OnceLock::new();
    if rayon::current_num_threads() < 2 {
        return None;
    }
    *HELPER.get_or_init(|| {
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        if cpus < 2 {
            return None;
        }
        let h: &'static Helper = Box::leak(Box::new(Helper::new()));
        let spawned = std::thread::Builder::new()
            .name("shipcast-pair".into())
            .spawn(move || serve(h));
        match spawned {
            Ok(j) => {
                let _ = h.thread.set(j.thread().clone());
                Some(h)
            }
            Err(_) => None,
        }
    })
}

/// The helper thread: take posted jobs, spin while they keep coming, park when they stop.
fn serve(h: &'static Helper) {
    let mut idle = Instant::now();
    let mut spins = 0u32;
    loop {
        if let Some(p) = h.take() {
            // SAFETY: the job stays alive until `done` is set (its caller waits for it), and
            // this thread took it (the caller lost the race to take it back).
            unsafe { (*p).run() };
            idle = Instant::now();
            spins = 0;
            continue;
        }
        spins = spins.wrapping_add(1);
        if spins.is_multiple_of(256) && idle.elapsed() > SPIN {
            h.park_unless_posted();
            idle = Instant::now();
        }
        spin_loop();
    }
}

/// Runs `a` here and `b` on the helper (or here, after `a`, when the helper is taken or has not
/// started it); returns both results. Panics of either are resumed after both have finished.
pub fn join<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA + Send,
    B: FnOnce() -> RB + Send,
    RA: Send,
    RB: Send,
{
    let Some(h) = helper() else {
        return inline(a, b);
    };
    if !h.claim() {
        return inline(a, b);
    }
    let task = Task::new(b);
    let job = Job::of(&task);
    let jp = &job as *const Job as *mut Job;
    h.post(jp);
    let ra = catch_unwind(AssertUnwindSafe(a));
    let rb_panic = if h.take_back(jp) {
        // Not started: run it here.
        // SAFETY: the task is live and, taken back, no other thread can reach it.
        catch_unwind(AssertUnwindSafe(|| unsafe { call::<B, RB>(job.data) })).err()
    } else {
        job.wait()
    };
    h.release();
    let ra = ra.unwrap_or_else(|e| resume_unwind(e));
    if let Some(e) = rb_panic {
        resume_unwind(e);
    }
    (ra, task.result())
}

/// [`join`] without the helper: `a`, then `b` even when `a` panicked; the first panic resumed.
fn inline<A, B, RA, RB>(a: A, b: B) -> (RA, RB)
where
    A: FnOnce() -> RA,
    B: FnOnce() -> RB,
{
    let ra = catch_unwind(AssertUnwindSafe(a));
    let rb = catch_unwind(AssertUnwindSafe(b));
    match (ra, rb) {
        (Ok(ra), Ok(rb)) => (ra, rb),
        (Err(e), _) | (_, Err(e)) => resume_unwind(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering::*};

    #[test]
    fn both_halves_run_once_and_return_their_results() {
        for i in 0..2000u64 {
            let mut left = vec![0u64; 64];
            let mut right = vec![0u64; 64];
            let (x, y) = join(
                || {
                    left.iter_mut().for_each(|v| *v += i);
                    i * 2
                },
                || {
                    right.iter_mut().for_each(|v| *v += i + 1);
                    i * 3
                },
            );
            assert_eq!((x, y), (i * 2, i * 3));
            assert!(left.iter().all(|&v| v == i) && right.iter().all(|&v| v == i + 1));
            if i % 500 == 0 {
                // Let the helper park now and then, so the wake-up path runs too.
                std::thread::sleep(Duration::from_millis(2));
            }
        }
    }

    #[test]
    fn nested_and_concurrent_calls_run_inline_and_finish() {
        let total = std::sync::atomic::AtomicU64::new(0);
        std::thread::scope(|s| {
            for _ in 0..3 {
                s.spawn(|| {
                    for _ in 0..300 {
                        join(
                            || {
                                join(
                                    || total.fetch_add(1, Relaxed),
                                    || total.fetch_add(1, Relaxed),
                                )
                            },
                            || total.fetch_add(1, Relaxed),
                        );
                    }
                });
            }
        });
        assert_eq!(total.load(Relaxed), 3 * 300 * 3);
    }

    #[test]
    fn a_panic_in_either_half_reaches_the_caller_after_both_finished() {
        for which in [0, 1] {
            let other_ran = AtomicBool::new(false);
            let r = catch_unwind(AssertUnwindSafe(|| {
                join(
                    || {
                        if which == 0 {
                            panic!("a fails");
                        }
                        other_ran.store(true, SeqCst);
                    },
                    || {
                        if which == 1 {
                            panic!("b fails");
                        }
                        other_ran.store(true, SeqCst);
                    },
                )
            }));
            assert!(r.is_err(), "half {which} panicked");
            assert!(
                other_ran.load(SeqCst),
                "the other half of {which} still ran"
            );
        }
        // The helper is free again afterwards.
        assert_eq!(join(|| 1, || 2), (1, 2));
    }
}
