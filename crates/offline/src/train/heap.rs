//! The allocator's settings for training: the autograd graph allocates every step's tensors
//! anew, a few MiB each (B 8 × T 720 × 250: 5.8 MiB; the four gates 23 MiB). glibc's malloc
//! serves blocks above its mmap threshold (128 KiB at first, raised as such blocks are freed)
//! with fresh mappings and gives freed heap tops back to the kernel, so each step faults those
//! pages in again. Served from the heap (the threshold at glibc's maximum, 32 MiB) and kept
//! there, they are reused at once: the training step of `shipcast bench model` took 13–22 % less
//! (medians of three, two sessions: 0.950 → 0.825 s and 1.126 → 0.874 s; the ensemble step the
//! same; AVX-512 host, 2026-12-18). The daemon's tick allocates nothing per step and is left
//! alone (2–5 % slower with these settings, within the machine's drift). The cost is that a
//! training process keeps its peak heap.

/// Applies the settings (glibc on Linux; elsewhere nothing). Call before a training starts.
pub fn keep_large_buffers_on_the_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes the allocator's thresholds, under its own lock.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
        libc::mallopt(libc::M_TOP_PAD, 64 << 20);
    }
}
