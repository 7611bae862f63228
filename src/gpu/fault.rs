//! Fault injection, for the reliability tests only: `MIRAGE_TEST_FAULT` makes
//! one chosen GPU call fail as a real driver would on a bad day, so that each
//! failure path can be tried in turn.
//!
//! - `oom:N` — the Nth fallible create or allocation (every Vulkan object
//!   creation, command-buffer and descriptor-set allocation, and GPU memory
//!   allocation, counted from 1 in program order) fails with
//!   `ERROR_OUT_OF_DEVICE_MEMORY` (or the allocator's out-of-memory error).
//! - `lost:N` — the Nth completed submission reports `ERROR_DEVICE_LOST`, and
//!   every later one too, as a lost device does. The work itself is waited for
//!   first: lavapipe cannot lose its device, and freeing resources the CPU
//!   driver still executes would be a real use after free.
//! - `count` — nothing fails; at exit mirage prints on stderr how many fault
//!   points of each kind the run passed (`mirage: fault points: ...`), so a
//!   test knows every N to try.
//!
//! Unset (the normal case) costs one relaxed atomic load per call.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::OnceLock;

use ash::vk;

/// What `MIRAGE_TEST_FAULT` asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Plan {
    None,
    Count,
    OutOfMemory(u64),
    DeviceLost(u64),
}

static CREATES: AtomicU64 = AtomicU64::new(0);
static SUBMITS: AtomicU64 = AtomicU64::new(0);
static LOST: AtomicBool = AtomicBool::new(false);

fn plan() -> Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    *PLAN.get_or_init(|| match std::env::var("MIRAGE_TEST_FAULT") {
        Ok(text) => parse(&text).unwrap_or_else(|| {
            // A typo must not silently test nothing.
            crate::tell!(
                "mirage: MIRAGE_TEST_FAULT={text:?} is not oom:N, lost:N or count; ignored"
            );
            Plan::None
        }),
        Err(_) => Plan::None,
    })
}

fn parse(text: &str) -> Option<Plan> {
    if text == "count" {
        return Some(Plan::Count);
    }
    let (kind, n) = text.split_once(':')?;
    let n: u64 = n.parse().ok().filter(|&n| n > 0)?;
    match kind {
        "oom" => Some(Plan::OutOfMemory(n)),
        "lost" => Some(Plan::DeviceLost(n)),
        _ => None,
    }
}

/// Called before every fallible Vulkan create or allocation: the error to
/// return instead of calling the driver, if this is the chosen call.
pub(crate) fn create() -> Result<(), vk::Result> {
    let plan = plan();
    if plan == Plan::None {
        return Ok(());
    }
    let count = CREATES.fetch_add(1, Ordering::Relaxed) + 1;
    if plan == Plan::OutOfMemory(count) {
        log::debug!("MIRAGE_TEST_FAULT: failing create {count}");
        return Err(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY);
    }
    Ok(())
}

/// [`create`] for GPU memory allocations, in the allocator's error type.
pub(crate) fn allocate() -> Result<(), gpu_allocator::AllocationError> {
    create().map_err(|_| gpu_allocator::AllocationError::OutOfMemory)
}

/// Called after a submission's work has completed: `ERROR_DEVICE_LOST` if
/// the device is (simulated) lost from this submission on.
pub(crate) fn completed() -> Result<(), vk::Result> {
    let count = SUBMITS.fetch_add(1, Ordering::Relaxed) + 1;
    if let Plan::DeviceLost(n) = plan() {
        if count >= n {
            LOST.store(true, Ordering::Relaxed);
        }
    }
    if LOST.load(Ordering::Relaxed) {
        return Err(vk::Result::ERROR_DEVICE_LOST);
    }
    Ok(())
}

/// Under `MIRAGE_TEST_FAULT=count`, the line that reports the fault points
/// passed so far; `None` otherwise.
pub fn report() -> Option<String> {
    (plan() == Plan::Count).then(|| {
        format!(
            "mirage: fault points: {} creates, {} submissions",
            CREATES.load(Ordering::Relaxed),
            SUBMITS.load(Ordering::Relaxed)
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plans_parse() {
        assert_eq!(parse("count"), Some(Plan::Count));
        assert_eq!(parse("oom:3"), Some(Plan::OutOfMemory(3)));
        assert_eq!(parse("lost:1"), Some(Plan::DeviceLost(1)));
        assert_eq!(parse("oom:0"), None);
        assert_eq!(parse("oom:x"), None);
        assert_eq!(parse("leak:2"), None);
        assert_eq!(parse("oom"), None);
    }
}
