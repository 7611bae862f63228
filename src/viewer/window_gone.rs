//! A window destroyed from outside (`xkill`, `xdotool windowclose`, a
//! crashing window manager) while a frame is being drawn.
//!
//! egui-winit asks the window for its size every frame, and winit's X11
//! backend unwraps the server's answer: once the window is gone, in the
//! frame under way when the DestroyNotify arrives (before the viewer sees
//! `WindowEvent::Destroyed`), that is a panic inside winit. The viewer asks
//! through [`guarded`], which turns exactly that panic into
//! [`Error::Unfinished`] with [`WINDOW_GONE`], printed by nobody: the
//! viewer then ends as it does on `Destroyed` (a scripted run fails, an
//! interactive one ends).

use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

use crate::error::{Error, Result};

/// The message of the error [`guarded`] returns.
pub const WINDOW_GONE: &str = "the window was destroyed";

thread_local! {
    /// Set while [`guarded`] runs: only its panics are kept quiet.
    static GUARDED: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f`, which asks winit about the window; a panic in it becomes
/// [`Error::Unfinished`]`(`[`WINDOW_GONE`]`)`.
pub fn guarded<T>(f: impl FnOnce() -> T) -> Result<T> {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            // Any other panic is printed as before.
            if !GUARDED.with(Cell::get) {
                previous(info);
            }
        }));
    });
    GUARDED.with(|g| g.set(true));
    let result = panic::catch_unwind(AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(false));
    result.map_err(|_| Error::Unfinished(WINDOW_GONE.into()))
}

/// Whether `e` is the error of [`guarded`].
pub fn is_window_gone(e: &Error) -> bool {
    matches!(e, Error::Unfinished(m) if m == WINDOW_GONE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_inside_becomes_the_error_and_other_values_pass() {
        assert_eq!(guarded(|| 7).unwrap(), 7);
        let e = guarded(|| -> u32 { panic!("BadDrawable") }).unwrap_err();
        assert!(is_window_gone(&e));
        assert!(!is_window_gone(&Error::Unfinished("other".into())));
    }
}
