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

use std::any::Any;
use std::cell::UnsafeCell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::ptr::null_mut;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicPtr, Ordering::*};
use std::thread::Thread;
use std::time::{Duration, Instant};

/// How long the helper spins for the next job before it parks: longer than the gaps between
/// a rollout's layer steps (µs), far shorter than the gap between ticks (0.5 s).
const SPIN: Duration = Duration::from_micros(300);

/// A posted task: `call(data)` runs it; `done` is set when the helper has finished it.
struct Job {
    call: unsafe fn(*const ()),
    data: *const (),
    done: AtomicBool,
    panic: UnsafeCell<Option<Box<dyn Any + Send>>>,
}

/// `b` and its result, on the caller's stack.
struct Task<B, R> {
    f: UnsafeCell<Option<B>>,
    out: UnsafeCell<Option<R>>,
}

/// Runs the [`Task`] at `data` once.
///
/// # Safety
/// `data` points to a live `Task<B, R>` whose closure has not been taken, and no other thread
/// touches it meanwhile.
unsafe fn call<B: FnOnce() -> R, R>(data: *const ()) {
    // SAFETY: as the function's contract.
    unsafe {
        let t = &*(data as *const Task<B, R>);
        let f = (*t.f.get()).take().expect("a task runs once");
        *t.out.get() = Some(f());
    }
}

struct Helper {
    slot: AtomicPtr<Job>,
    busy: AtomicBool,
    parked: AtomicBool,
    thread: OnceLock<Thread>,
}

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
        let h: &'static Helper = Box::leak(Box::new(Helper {
            slot: AtomicPtr::new(null_mut()),
            busy: AtomicBool::new(false),
            parked: AtomicBool::new(false),
            thread: OnceLock::new(),
        }));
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
        let p = h.slot.load(Acquire);
        if !p.is_null()
            && h.slot
                .compare_exchange(p, null_mut(), AcqRel, Acquire)
                .is_ok()
        {
            // SAFETY: the job stays alive until `done` is set (its caller waits for it).
            let job = unsafe { &*p };
            // SAFETY: the caller posted a live task and no longer touches it (it lost the
            // race to take it back).
            let r = catch_unwind(AssertUnwindSafe(|| unsafe { (job.call)(job.data) }));
            if let Err(e) = r {
                // SAFETY: only this thread writes `panic`, before `done`.
                unsafe { *job.panic.get() = Some(e) };
            }
            job.done.store(true, Release); // the job may be gone after this store
            idle = Instant::now();
            spins = 0;
            continue;
        }
        spins = spins.wrapping_add(1);
        if spins.is_multiple_of(256) && idle.elapsed() > SPIN {
            h.parked.store(true, SeqCst);
            if h.slot.load(SeqCst).is_null() {
                std::thread::park();
            }
            h.parked.store(false, SeqCst);
            idle = Instant::now();
        }
        std::hint::spin_loop();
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
    if h.busy
        .compare_exchange(false, true, Acquire, Relaxed)
        .is_err()
    {
        return inline(a, b);
    }
    let task = Task {
        f: UnsafeCell::new(Some(b)),
        out: UnsafeCell::new(None),
    };
    let job = Job {
        call: call::<B, RB>,
        data: &task as *const Task<B, RB> as *const (),
        done: AtomicBool::new(false),
        panic: UnsafeCell::new(None),
    };
    let jp = &job as *const Job as *mut Job;
    h.slot.store(jp, SeqCst);
    if h.parked.swap(false, SeqCst)
        && let Some(t) = h.thread.get()
    {
        t.unpark();
    }
    let ra = catch_unwind(AssertUnwindSafe(a));
    let rb_panic = if h
        .slot
        .compare_exchange(jp, null_mut(), AcqRel, Acquire)
        .is_ok()
    {
        // Not started: run it here.
        // SAFETY: the task is live and, taken back, no other thread can reach it.
        catch_unwind(AssertUnwindSafe(|| unsafe { call::<B, RB>(job.data) })).err()
    } else {
        let mut spins = 0u32;
        while !job.done.load(Acquire) {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(1024) {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        // SAFETY: `done` (Acquire) orders the helper's write of `panic` before this read.
        unsafe { (*job.panic.get()).take() }
    };
    h.busy.store(false, Release);
    let ra = ra.unwrap_or_else(|e| resume_unwind(e));
    if let Some(e) = rb_panic {
        resume_unwind(e);
    }
    let rb = task.out.into_inner().expect("the task ran");
    (ra, rb)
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
