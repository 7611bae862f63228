//! Fault injection (`MIRAGE_TEST_FAULT`, src/gpu/fault.rs): every Vulkan
//! create and GPU allocation a render makes fails in turn with out-of-memory,
//! and every submission in turn reports a lost device. Each run must end with
//! exit 1 and one clear error line, print no validation message (the layer's
//! leak report at `vkDestroyDevice` included) and no leaked allocation, and
//! leave the file already at the output path exactly as it was.

mod common;

use std::path::Path;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU64, Ordering};

use common::pngs;

const SCENES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
const OLD: &[u8] = b"the old file";

fn mirage(dir: &Path, fault: &str, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(args)
        .current_dir(dir)
        .env("MIRAGE_VALIDATION", "1")
        .env("MIRAGE_TEST_FAULT", fault)
        // No pipeline cache on disk: each run starts from the same state.
        .env("MIRAGE_CACHE_DIR", "")
        .output()
        .expect("mirage runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// `(creates, submissions)` a clean run of `args` passes, from
/// `MIRAGE_TEST_FAULT=count`; None (skipped) without Vulkan outside CI.
fn fault_points(dir: &Path, args: &[&str]) -> Option<(u64, u64)> {
    let out = mirage(dir, "count", args);
    let err = stderr(&out);
    if !out.status.success() && err.contains("Vulkan") && std::env::var_os("CI").is_none() {
        eprintln!("SKIPPED (no Vulkan here): {err}");
        return None;
    }
    assert!(out.status.success(), "{args:?} failed: {err}");
    let line = err
        .lines()
        .find_map(|l| l.strip_prefix("mirage: fault points: "))
        .unwrap_or_else(|| panic!("no fault report in: {err}"));
    let numbers: Vec<u64> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|w| w.parse().ok())
        .collect();
    assert_eq!(numbers.len(), 2, "{line}");
    Some((numbers[0], numbers[1]))
}

/// Runs `render SCENE` with `fault` in a fresh directory whose `out.png`
/// holds an old file, and checks the failure was clean. Returns stderr.
fn failing_render(scene: &str, fault: &str) -> Option<String> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("out.png"), OLD).unwrap();
    let path = format!("{SCENES}/{scene}.toml");
    let out = mirage(
        dir.path(),
        fault,
        &["render", &path, "--size", "64x36", "-o", "out.png"],
    );
    let err = stderr(&out);
    let context = format!("{scene} with MIRAGE_TEST_FAULT={fault}");
    let left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "out.png")
        .collect();
    assert!(left.is_empty(), "{context}: left {left:?} behind");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("mirage: fault points"))
        .collect();
    if out.status.success() {
        // The one fault mirage survives on purpose: no pipeline cache means
        // slower pipeline builds, not a failed render. The image is complete.
        assert!(
            lines.len() == 1 && lines[0].contains("could not create a pipeline cache"),
            "{context}: succeeded with: {err}"
        );
        let image =
            image::open(dir.path().join("out.png")).unwrap_or_else(|e| panic!("{context}: {e}"));
        assert_eq!((image.width(), image.height()), (64, 36), "{context}");
        return None;
    }
    assert_eq!(out.status.code(), Some(1), "{context}: {err}");
    assert_eq!(
        lines.len(),
        1,
        "{context}: expected one error line, no validation or leak message: {err}"
    );
    assert!(lines[0].starts_with("error: "), "{context}: {err}");
    assert_eq!(
        std::fs::read(dir.path().join("out.png")).unwrap(),
        OLD,
        "{context}: the old output was touched"
    );
    Some(lines[0].to_string())
}

/// Runs `f` for every `n` in `1..=count` on all cores.
fn for_each_parallel(count: u64, f: impl Fn(u64) + Sync) {
    let next = AtomicU64::new(1);
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get().min(4));
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let n = next.fetch_add(1, Ordering::Relaxed);
                if n > count {
                    break;
                }
                f(n);
            });
        }
    });
}

fn every_create_fails_in_turn(scene: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = format!("{SCENES}/{scene}.toml");
    let Some((creates, _)) = fault_points(
        dir.path(),
        &["render", &path, "--size", "64x36", "-o", "out.png"],
    ) else {
        return;
    };
    assert!(creates > 50, "{scene}: only {creates} creates counted");
    let survived = AtomicU64::new(0);
    for_each_parallel(creates, |n| {
        match failing_render(scene, &format!("oom:{n}")) {
            Some(line) => assert!(
                line.contains("out of memory") || line.contains("Out of memory"),
                "{scene} oom:{n}: {line}"
            ),
            None => {
                survived.fetch_add(1, Ordering::Relaxed);
            }
        }
    });
    // Only the pipeline cache is optional.
    assert!(
        survived.into_inner() <= 1,
        "{scene}: more than one fault survived"
    );
    // One past the last create: nothing fails, the render succeeds.
    let dir = tempfile::tempdir().unwrap();
    let out = mirage(
        dir.path(),
        &format!("oom:{}", creates + 1),
        &["render", &path, "--size", "64x36", "-o", "out.png"],
    );
    assert!(out.status.success(), "{scene}: {}", stderr(&out));
}

#[test]
fn out_of_memory_at_every_create_of_a_mirror_render() {
    // Planar mirrors and interreflection: stencil levels, mirror textures.
    every_create_fails_in_turn("facing_mirrors");
}

#[test]
fn out_of_memory_at_every_create_of_a_curved_render() {
    // Explosion maps: the map passes and the curved views.
    every_create_fails_in_turn("chrome_sphere");
}

#[test]
fn out_of_memory_at_every_create_of_a_refraction_render() {
    // Cube-map refraction: cube images, per-face views.
    every_create_fails_in_turn("glass_ball_1m");
}

#[test]
fn a_lost_device_at_every_submission_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let path = format!("{SCENES}/facing_mirrors.toml");
    let Some((_, submissions)) = fault_points(
        dir.path(),
        &["render", &path, "--size", "64x36", "-o", "out.png"],
    ) else {
        return;
    };
    assert!(submissions >= 1);
    for n in 1..=submissions {
        let line = failing_render("facing_mirrors", &format!("lost:{n}"))
            .unwrap_or_else(|| panic!("lost:{n}: the render succeeded"));
        assert!(line.contains("device was lost"), "lost:{n}: {line}");
    }
}

/// A capture set whose device is lost halfway: the captures finished before
/// stay on disk, byte for byte as a clean run writes them; the run fails.
#[test]
fn a_lost_device_during_a_capture_keeps_the_earlier_captures() {
    let dir = tempfile::tempdir().unwrap();
    let set = dir.path().join("set.toml");
    std::fs::write(
        &set,
        format!(
            r#"
[defaults]
sizes = ["64x36"]

[[scene]]
file = "{SCENES}/floor_mirror.toml"
bounces = [0, 1, 2, 3]
"#
        ),
    )
    .unwrap();
    let set = set.to_str().unwrap();
    let Some((_, submissions)) =
        fault_points(dir.path(), &["capture", set, "-o", "clean", "--jobs", "1"])
    else {
        return;
    };
    let clean = pngs(&dir.path().join("clean"));
    assert_eq!(clean.len(), 4, "{clean:?}");
    // Lose the device one submission before the end: the last captures fail.
    let lost_at = submissions - 1;
    let out = mirage(
        dir.path(),
        &format!("lost:{lost_at}"),
        &["capture", set, "-o", "lost", "--jobs", "1"],
    );
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("device was lost"), "{err}");
    assert!(!err.contains("validation"), "{err}");
    let kept = pngs(&dir.path().join("lost"));
    assert!(!kept.is_empty(), "no capture kept: {err}");
    assert!(kept.len() < clean.len(), "every capture written: {err}");
    for (name, bytes) in &kept {
        let same = clean.iter().find(|(n, _)| n == name);
        assert_eq!(same.map(|(_, b)| b), Some(bytes), "{name} differs");
    }
}
