//! What the host machine can hold: the memory a job may still take, so that
//! work too large for it is refused before it starts, with the figures, not
//! killed by the kernel halfway; and how the process's allocator keeps the
//! memory it frees ([`keep_freed_memory`]).

/// Bytes of memory available to this process now: the kernel's
/// `MemAvailable`, lowered to what a cgroup (v2) memory limit still allows.
/// `None` where neither can be read (not Linux): callers then do not refuse.
pub fn available_memory() -> Option<u64> {
    let meminfo = read_small("/proc/meminfo").and_then(|t| mem_available(&t));
    let cgroup = cgroup_headroom();
    match (meminfo, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// Refuses `what` when it needs more than the host has available now.
/// `needed` is an estimate of its peak, in bytes.
pub fn check_memory(needed: u64, what: impl FnOnce() -> String) -> Result<(), String> {
    match available_memory() {
        Some(available) if needed > available => Err(format!(
            "{} needs about {} MiB of memory, and this machine has {} MiB available",
            what(),
            needed >> 20,
            available >> 20
        )),
        _ => Ok(()),
    }
}

fn read_small(path: &str) -> Option<String> {
    // procfs and cgroupfs files: small, regular, never blocking.
    std::fs::read_to_string(path).ok()
}

fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

fn cgroup_headroom() -> Option<u64> {
    let own = read_small("/proc/self/cgroup")?;
    // cgroup v2: one line "0::/path".
    let rel = own.lines().find_map(|l| l.strip_prefix("0::"))?;
    let dir = format!("/sys/fs/cgroup{}", rel.trim_end());
    let max = read_small(&format!("{dir}/memory.max"))?;
    let max: u64 = max.trim().parse().ok()?; // "max" (no limit) does not parse
    let current: u64 = read_small(&format!("{dir}/memory.current"))?
        .trim()
        .parse()
        .ok()?;
    Some(max.saturating_sub(current))
}

/// Asks glibc's allocator to keep freed memory for the next allocations,
/// instead of returning it to the kernel at every `free` and faulting it in
/// again, zeroed, at the next `malloc`: keep up to 512 MiB free at the top of a
/// heap (default 128 KiB) and serve blocks under 32 MiB from the heaps
/// (default: blocks from 128 KiB up each a fresh `mmap`). lavapipe's
/// rasterizer allocates its bins for every render pass and frees them after
/// it: with the defaults, corner_mirrors at 1280×720 and bounces 4 took
/// about 2 600 page faults a frame, and its frames took 17–58 % longer
/// (docs/performance.md, change 29). The peak is what it was; less of it
/// goes back to the system between frames. Call it first in `main`, in a
/// program that renders. It leaves the allocator alone where
/// `GLIBC_TUNABLES` sets its tunables already (the user's choice wins), and
/// outside glibc. Returns whether both settings were made.
pub fn keep_freed_memory() -> bool {
    if sets_malloc_tunables(std::env::var_os("GLIBC_TUNABLES").as_deref()) {
        return false;
    }
    set_malloc_thresholds()
}

/// Whether a `GLIBC_TUNABLES` value sets any of the allocator's tunables.
fn sets_malloc_tunables(value: Option<&std::ffi::OsStr>) -> bool {
    value.is_some_and(|v| {
        v.to_string_lossy()
            .split(':')
            .any(|t| t.starts_with("glibc.malloc."))
    })
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn set_malloc_thresholds() -> bool {
    // SAFETY: mallopt only sets allocator parameters. It returns 1 where it
    // made the setting, 0 where it refused the value (32 MiB is glibc's
    // largest mmap threshold on 64-bit targets, 512 KiB on 32-bit ones).
    unsafe {
        libc::mallopt(libc::M_TRIM_THRESHOLD, 512 << 20) == 1
            && libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20) == 1
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn set_malloc_thresholds() -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mem_available_is_read_in_bytes() {
        let text = "MemTotal:       24000000 kB\nMemFree:  100 kB\nMemAvailable:   1000 kB\n";
        assert_eq!(mem_available(text), Some(1_024_000));
        assert_eq!(mem_available("MemTotal: 5 kB\n"), None);
    }

    #[test]
    fn a_need_beyond_the_machine_is_refused_with_figures() {
        if available_memory().is_none() {
            return; // nothing to compare against on this host
        }
        let e = check_memory(u64::MAX / 2, || "comparing two images".into()).unwrap_err();
        assert!(e.starts_with("comparing two images needs about "), "{e}");
        assert!(e.contains("MiB available"), "{e}");
        assert!(check_memory(1, || unreachable!()).is_ok());
    }

    #[test]
    fn the_allocator_is_left_alone_where_glibc_tunables_set_it() {
        use std::ffi::OsStr;
        assert!(!sets_malloc_tunables(None));
        assert!(!sets_malloc_tunables(Some(OsStr::new(""))));
        assert!(!sets_malloc_tunables(Some(OsStr::new("glibc.rtld.nns=2"))));
        assert!(sets_malloc_tunables(Some(OsStr::new(
            "glibc.malloc.trim_threshold=1"
        ))));
        assert!(sets_malloc_tunables(Some(OsStr::new(
            "glibc.rtld.nns=2:glibc.malloc.arena_max=1"
        ))));
        // A name that only contains the prefix is not the allocator's.
        assert!(!sets_malloc_tunables(Some(OsStr::new(
            "glibc.cpu.x_glibc.malloc.y=1"
        ))));
    }
}
