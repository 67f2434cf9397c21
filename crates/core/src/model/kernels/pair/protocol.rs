//! The fork–join's protocol: its steps as [`Helper`]'s and [`Job`]'s methods, over the
//! primitives of the parent's `sync` (std's in [`super`]; loom's in `crates/core/tests/pair_loom.rs`,
//! which includes this file and explores every interleaving of the steps).

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::ptr::null_mut;
use std::sync::OnceLock;
use std::sync::atomic::Ordering::*;

use super::sync::{AtomicBool, AtomicPtr, Thread, UnsafeCell, fence, park, spin_loop, yield_now};

/// A posted task: `call(data)` runs it; `done` is set when the helper has finished it.
pub(super) struct Job {
    call: unsafe fn(*const ()),
    pub(super) data: *const (),
    done: AtomicBool,
    panic: UnsafeCell<Option<Box<dyn Any + Send>>>,
}

impl Job {
    /// A job that runs the task at `task`.
    pub(super) fn of<B: FnOnce() -> R, R>(task: &Task<B, R>) -> Self {
        Self {
            call: call::<B, R>,
            data: task as *const Task<B, R> as *const (),
            done: AtomicBool::new(false),
            panic: UnsafeCell::new(None),
        }
    }

    /// The helper: runs the job's task, keeps its panic for the caller, then says it is done
    /// (the job may be gone right after that store).
    ///
    /// # Safety
    /// This thread took the job from the slot ([`Helper::take`]): its task is live, and no
    /// other thread runs it or touches it until `done`.
    pub(super) unsafe fn run(&self) {
        // SAFETY: the task is live and this thread alone runs it (the function's contract).
        let r = catch_unwind(AssertUnwindSafe(|| unsafe { (self.call)(self.data) }));
        if let Err(e) = r {
            // SAFETY: only the thread running the job writes `panic`, before `done`.
            self.panic.with_mut(|p| unsafe { *p = Some(e) });
        }
        self.done.store(true, Release);
    }

    /// The caller, the helper having taken the job: waits until it is done; its panic, if any.
    pub(super) fn wait(&self) -> Option<Box<dyn Any + Send>> {
        let mut spins = 0u32;
        while !self.done.load(Acquire) {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(1024) {
                yield_now();
            } else {
                spin_loop();
            }
        }
        // SAFETY: `done` (Acquire) orders the helper's write of `panic` before this read, and
        // the helper touches the job no more.
        self.panic.with_mut(|p| unsafe { (*p).take() })
    }
}

/// `b` and its result, on the caller's stack.
pub(super) struct Task<B, R> {
    f: UnsafeCell<Option<B>>,
    out: UnsafeCell<Option<R>>,
}

impl<B, R> Task<B, R> {
    pub(super) fn new(b: B) -> Self {
        Self {
            f: UnsafeCell::new(Some(b)),
            out: UnsafeCell::new(None),
        }
    }

    /// Its result, once it has run (read through the cell, so that loom checks the read
    /// against the helper's write).
    pub(super) fn result(self) -> R {
        // SAFETY: the task has run (here, or on the helper, which is done with it).
        let out = self.out.with_mut(|o| unsafe { (*o).take() });
        out.expect("the task ran")
    }
}

/// Runs the [`Task`] at `data` once.
///
/// # Safety
/// `data` points to a live `Task<B, R>` whose closure has not been taken, and no other thread
/// touches it meanwhile.
pub(super) unsafe fn call<B: FnOnce() -> R, R>(data: *const ()) {
    // SAFETY: as the function's contract.
    let t = unsafe { &*(data as *const Task<B, R>) };
    // SAFETY: no other thread touches the task meanwhile (the contract).
    let f = t.f.with_mut(|f| unsafe { (*f).take() });
    let r = f.expect("a task runs once")();
    // SAFETY: as above.
    t.out.with_mut(|o| unsafe { *o = Some(r) });
}

/// The helper thread's side of the protocol and the caller's way to it.
pub(super) struct Helper {
    /// The posted job, null when none.
    slot: AtomicPtr<Job>,
    /// A caller has the helper (others run inline).
    busy: AtomicBool,
    /// The helper is parked, or about to park.
    parked: AtomicBool,
    pub(super) thread: OnceLock<Thread>,
}

impl Helper {
    pub(super) fn new() -> Self {
        Self {
            slot: AtomicPtr::new(null_mut()),
            busy: AtomicBool::new(false),
            parked: AtomicBool::new(false),
            thread: OnceLock::new(),
        }
    }

    /// The caller: claims the helper; false when another caller has it (or this is a nested
    /// call).
    pub(super) fn claim(&self) -> bool {
        self.busy
            .compare_exchange(false, true, Acquire, Relaxed)
            .is_ok()
    }

    /// The caller, done with the helper.
    pub(super) fn release(&self) {
        self.busy.store(false, Release);
    }

    /// The caller: posts `job`, and wakes the helper if it is parked or about to park.
    pub(super) fn post(&self, job: *mut Job) {
        self.slot.store(job, Release);
        fence(SeqCst);
        if self.parked.swap(false, Relaxed)
            && let Some(t) = self.thread.get()
        {
            t.unpark();
        }
    }

    /// The caller, its own half done: takes `job` back if the helper has not started it.
    pub(super) fn take_back(&self, job: *mut Job) -> bool {
        self.slot
            .compare_exchange(job, null_mut(), AcqRel, Acquire)
            .is_ok()
    }

    /// The helper: takes the posted job, if there is one.
    pub(super) fn take(&self) -> Option<*mut Job> {
        let p = self.slot.load(Acquire);
        let taken = !p.is_null()
            && self
                .slot
                .compare_exchange(p, null_mut(), AcqRel, Acquire)
                .is_ok();
        taken.then_some(p)
    }

    /// The helper, idle: parks unless a job has been posted. Each side stores (`parked`,
    /// `slot`), then a SeqCst fence, then reads the other's: whichever fence comes first in
    /// their one order, the other side's read sees its store. The helper finds the job, or the
    /// caller finds it parked and unparks it: no wake-up is lost.
    pub(super) fn park_unless_posted(&self) {
        self.parked.store(true, Relaxed);
        fence(SeqCst);
        if self.slot.load(Relaxed).is_null() {
            park();
        }
        self.parked.store(false, Relaxed);
    }
}
