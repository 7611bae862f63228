//! Printing to standard output and error without panicking.
//!
//! `println!` panics when its write fails: `mirage diff … | head` (a closed
//! pipe) or `> /dev/full` (a full disk) would end in a panic, exit 101, and
//! lose what the command had still to do, such as writing its reports. Here
//! a failed write to standard output is remembered instead, later prints
//! are skipped, and the command runs to its end; `main` then reports the
//! error (exit 1), except for a closed pipe, which only means the reader
//! has seen enough. A failed write to standard error has nowhere to be
//! reported and is ignored.

use std::fmt;
use std::io::{self, Write};
use std::sync::Mutex;

/// The first error writing standard output, if any: its kind and message.
static FAILED: Mutex<Option<(io::ErrorKind, String)>> = Mutex::new(None);

/// Writes `args` to standard output and flushes it, or remembers why it
/// could not (see [`stdout_error`]).
pub fn out(args: fmt::Arguments) {
    let mut failed = FAILED.lock().unwrap_or_else(|p| p.into_inner());
    if failed.is_some() {
        return;
    }
    let mut stdout = io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        *failed = Some((e.kind(), e.to_string()));
    }
}

/// Writes `args` to standard error; an error doing so is ignored.
pub fn err(args: fmt::Arguments) {
    let _ = io::stderr().lock().write_fmt(args);
}

/// Why writing standard output failed, if it did: the error's kind and
/// message.
pub fn stdout_error() -> Option<(io::ErrorKind, String)> {
    FAILED.lock().unwrap_or_else(|p| p.into_inner()).clone()
}

/// `println!` that never panics ([`out`]).
#[macro_export]
macro_rules! say {
    () => { $crate::console::out(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::console::out(format_args!("{}\n", format_args!($($arg)*))) };
}

/// `print!` that never panics ([`out`]).
#[macro_export]
macro_rules! put {
    ($($arg:tt)*) => { $crate::console::out(format_args!($($arg)*)) };
}

/// `eprintln!` that never panics ([`err`]).
#[macro_export]
macro_rules! tell {
    ($($arg:tt)*) => { $crate::console::err(format_args!("{}\n", format_args!($($arg)*))) };
}
