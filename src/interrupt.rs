//! Ctrl-C and `kill`: SIGINT, SIGTERM and SIGHUP end the process at once,
//! after removing the temporary files of writes in progress, so an
//! interrupted command leaves neither a partial image nor a `.NAME.PID.N.tmp`
//! file behind (the files it finished are whole: they were renamed into
//! place only once written and synced).
//!
//! The signals are blocked in every thread (threads inherit the mask of the
//! thread that creates them, so [`install`] runs first in `main`) and one
//! thread waits for them with `sigwait`: the cleanup runs as ordinary code,
//! not in a signal handler, so it may take locks and allocate.

use std::path::PathBuf;
use std::sync::Mutex;

static IN_PROGRESS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// What to save when the process is stopped (see [`on_stop`]).
type Hook = Box<dyn FnOnce() + Send>;
static ON_STOP: Mutex<Option<Hook>> = Mutex::new(None);

/// Sets what to do, before the temporary files are removed, when a signal
/// stops the process (None: nothing). `capture` saves the index of the
/// images finished so far, so that a rerun renders only the rest. The hook
/// runs on the signal thread while the others go on: what it reads must
/// be behind a lock.
pub fn on_stop(hook: Option<Hook>) {
    if let Ok(mut slot) = ON_STOP.lock() {
        *slot = hook;
    }
}

/// Registers `tmp` as a temporary file to remove if the process is stopped.
pub fn track(tmp: &std::path::Path) {
    if let Ok(mut list) = IN_PROGRESS.lock() {
        list.push(tmp.to_path_buf());
    }
}

/// Forgets `tmp` (renamed into place or removed).
pub fn untrack(tmp: &std::path::Path) {
    if let Ok(mut list) = IN_PROGRESS.lock() {
        list.retain(|p| p != tmp);
    }
}

fn signal_set() -> libc::sigset_t {
    // SAFETY: sigemptyset initialises the set; sigaddset adds valid signals.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            libc::sigaddset(&mut set, sig);
        }
        set
    }
}

/// Blocks SIGINT, SIGTERM and SIGHUP in this thread (and every thread it
/// creates later) and starts the thread that handles them. Call once, first
/// thing in `main`, before any other thread exists.
pub fn install() {
    let set = signal_set();
    // SAFETY: a valid, initialised set; no old mask is asked for.
    let blocked = unsafe { libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) };
    if blocked != 0 {
        log::debug!(
            "could not block termination signals; interrupted writes may leave temporary files"
        );
        return;
    }
    let spawned = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            let mut sig: libc::c_int = 0;
            // SAFETY: the set is initialised and blocked in every thread.
            if unsafe { libc::sigwait(&set, &mut sig) } != 0 {
                return;
            }
            // Taken out first, so that clearing it cannot wait on the hook.
            let hook = ON_STOP.lock().ok().and_then(|mut h| h.take());
            if let Some(hook) = hook {
                hook();
            }
            if let Ok(list) = IN_PROGRESS.lock() {
                for tmp in list.iter() {
                    let _ = std::fs::remove_file(tmp);
                }
            }
            // The shell's convention: 128 + the signal. `_exit` skips the
            // GPU teardown a stopped frame may still be using.
            // SAFETY: ends the process; nothing runs after it.
            unsafe { libc::_exit(128 + sig) };
        });
    if spawned.is_err() {
        // Without the thread nothing would ever end the process: unblock.
        // SAFETY: as above.
        unsafe { libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut()) };
    }
}
