//! SIGHUP for the daemon and the demo: a closed terminal stops them cleanly, as SIGTERM does
//! (iceoryx2 catches SIGINT and SIGTERM only).

/// Set by the SIGHUP handler (the daemon's terminal closed): report "SIGHUP", not "SIGTERM".
static HANGUP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

extern "C" fn on_sighup(_: libc::c_int) {
    HANGUP.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Whether SIGHUP arrived since [`catch_sighup`].
pub fn hangup_requested() -> bool {
    HANGUP.load(std::sync::atomic::Ordering::SeqCst)
}

/// SIGHUP (a closed terminal, tmux kill-session) would kill the process with the recording
/// unfinished (iceoryx2 catches SIGINT and SIGTERM only): catch it instead; the loop sees
/// [`hangup_requested`] at its next wake (at most dt/5 later) and stops as for SIGTERM. The
/// demo does the same and stops its children with SIGTERM.
pub fn catch_sighup() {
    // SAFETY: installs a handler that only touches an atomic and calls kill(2).
    unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = on_sighup as extern "C" fn(libc::c_int) as libc::sighandler_t;
        action.sa_flags = libc::SA_RESTART;
        libc::sigemptyset(&mut action.sa_mask);
        libc::sigaction(libc::SIGHUP, &action, std::ptr::null_mut());
    }
}
