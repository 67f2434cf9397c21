//! The fork–join of `model::kernels::pair` under loom: its protocol (the very file,
//! `src/model/kernels/pair/protocol.rs`) on loom's primitives, every interleaving of a caller's
//! and the helper's steps explored: the posted half runs exactly once, on one side, and its
//! result reaches the caller; a helper about to park is always woken for a posted half.

use loom::sync::Arc;

/// loom's primitives under the names the protocol uses.
mod sync {
    pub(crate) use loom::{
        cell::UnsafeCell,
        hint::spin_loop,
        sync::atomic::{AtomicBool, AtomicPtr, fence},
        thread::{Thread, park, yield_now},
    };
}

#[path = "../src/model/kernels/pair/protocol.rs"]
#[allow(dead_code)] // claim and release are the caller's outside the model
mod protocol;

use protocol::{Helper, Job, Task, call};

/// One `join`'s caller steps with `b` = 7: post it, (run `a`), take it back or wait for it;
/// `b`'s result and whether it ran here. `wait_only`: never take back (the helper must then run
/// it, so a lost wake-up would leave both waiting: loom reports that as a deadlock).
fn caller(h: &Helper, wait_only: bool) -> (u64, bool) {
    join_steps(h, wait_only, || 7u64)
}

fn join_steps<B: FnOnce() -> u64>(h: &Helper, wait_only: bool, b: B) -> (u64, bool) {
    let task = Task::new(b);
    let job = Job::of(&task);
    let jp = &job as *const Job as *mut Job;
    h.post(jp);
    let here = !wait_only && h.take_back(jp);
    if here {
        // SAFETY: taken back, no other thread can reach the task.
        unsafe { call::<B, u64>(job.data) };
    } else {
        assert!(job.wait().is_none(), "b did not panic");
    }
    (task.result(), here)
}

#[test]
fn the_posted_half_runs_exactly_once_on_one_side_and_its_result_reaches_the_caller() {
    loom::model(|| {
        let h = Arc::new(Helper::new());
        let hh = h.clone();
        let helper = loom::thread::spawn(move || {
            // One look at the slot: the helper runs the job if it gets there first.
            if let Some(p) = hh.take() {
                // SAFETY: taken from the slot; the caller waits for `done`.
                unsafe { (*p).run() };
                return true;
            }
            false
        });
        let (b, here) = caller(&h, false);
        let ran_there = helper.join().unwrap();
        assert_eq!(b, 7);
        assert!(
            here != ran_there,
            "run once, here ({here}) or there ({ran_there})"
        );
    });
}

#[test]
fn a_parking_helper_is_always_woken_for_a_posted_half() {
    loom::model(|| {
        let h = Arc::new(Helper::new());
        let hh = h.clone();
        let helper = loom::thread::spawn(move || {
            let _ = hh.thread.set(loom::thread::current());
            loop {
                if let Some(p) = hh.take() {
                    // SAFETY: taken from the slot; the caller waits for `done`.
                    unsafe { (*p).run() };
                    return;
                }
                hh.park_unless_posted();
            }
        });
        let (b, here) = caller(&h, true);
        assert_eq!((b, here), (7, false));
        helper.join().unwrap();
    });
}
