//! Ctrl-C or `kill` while an image is being written: the process ends at
//! once with 128 + the signal, the temporary file is removed and whatever was
//! at the output path stays as it was. `MIRAGE_TEST_WRITE_DELAY_MS` holds the
//! write at its temporary file long enough to be interrupted there.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// Waits until `child` has a write in progress in `dir` (a temporary file
/// there); false (skipped) when it ended for want of Vulkan outside CI.
fn wait_for_a_temporary(child: &mut std::process::Child, dir: &Path, what: &str) -> bool {
    wait_until(child, what, || dir.is_dir() && !temporaries(dir).is_empty())
}

/// Waits until `ready` while `child` runs (at most 60 s); false (skipped)
/// when it ended for want of Vulkan outside CI, a failure when it ended
/// otherwise.
fn wait_until(child: &mut std::process::Child, what: &str, ready: impl Fn() -> bool) -> bool {
    let start = Instant::now();
    while !ready() {
        if let Some(status) = child.try_wait().unwrap() {
            let mut stderr = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut stderr)
                .unwrap();
            if stderr.contains("Vulkan") && std::env::var_os("CI").is_none() {
                eprintln!("SKIPPED {what} (no Vulkan here): {stderr}");
                return false;
            }
            panic!("{what} ended ({status}) before it was ready: {stderr}");
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{what}: not ready within 60 s"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    true
}

/// A capture set of floor_mirror at `size` and each of `bounces`, in `dir`.
fn floor_mirror_set(dir: &Path, size: &str, bounces: &str) {
    let scenes = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes");
    std::fs::write(
        dir.join("set.toml"),
        format!(
            "[defaults]\nsizes = [\"{size}\"]\n\n[[scene]]\nfile = \"{scenes}/floor_mirror.toml\"\nbounces = [{bounces}]\n"
        ),
    )
    .unwrap();
}

/// Sends `signal` to `child` once it is writing into `dir`, and checks that
/// it ended with 128 + the signal and left no temporary file there. False
/// when skipped (see [`wait_for_a_temporary`]).
fn signal_mid_write(mut child: std::process::Child, dir: &Path, signal: i32, what: &str) -> bool {
    if !wait_for_a_temporary(&mut child, dir, what) {
        return false;
    }
    // SAFETY: signalling our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
    let status = child.wait().unwrap();
    assert_eq!(
        status.code(),
        Some(128 + signal),
        "{what}: exit status after signal {signal}"
    );
    assert!(
        temporaries(dir).is_empty(),
        "{what}: a temporary file was left"
    );
    true
}

/// `mirage ARGS` in `cwd`, every file write held for 20 s so that a signal
/// lands mid-write ([`signal_mid_write`] reads its stderr).
fn slow_writer(cwd: &Path, args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(args)
        .current_dir(cwd)
        .env("MIRAGE_TEST_WRITE_DELAY_MS", "20000")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

fn interrupt_a_write(args: &[&str], signal: i32) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.png");
    std::fs::write(&out, b"the old file").unwrap();
    let args: Vec<&str> = args.iter().copied().chain(["-o", "out.png"]).collect();
    let child = slow_writer(dir.path(), &args);
    if !signal_mid_write(child, dir.path(), signal, &format!("{args:?}")) {
        return;
    }
    assert_eq!(
        std::fs::read(&out).unwrap(),
        b"the old file",
        "{args:?}: the old file changed"
    );
}

#[test]
fn a_signal_during_a_write_leaves_no_temporary_and_the_old_file() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/textured.toml");
    for signal in [libc::SIGINT, libc::SIGTERM] {
        interrupt_a_write(&["reference", scene, "--size", "64x48"], signal);
        interrupt_a_write(&["render", scene, "--size", "64x48"], signal);
    }
}

/// Several processes rendering to one path at once leave one whole PNG (one
/// of theirs) and no temporary file.
#[test]
fn concurrent_writers_of_one_path_leave_one_whole_image() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/textured.toml");
    let dir = tempfile::tempdir().unwrap();
    let sizes = ["64x48", "80x60", "96x72", "112x84"];
    let children: Vec<_> = sizes
        .iter()
        .map(|size| {
            Command::new(env!("CARGO_BIN_EXE_mirage"))
                .args(["render", scene, "--size", size, "-o", "out.png"])
                .current_dir(dir.path())
                .output()
        })
        .collect();
    for (size, out) in sizes.iter().zip(children) {
        let out = out.unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        if out.status.code() == Some(1)
            && stderr.contains("Vulkan")
            && std::env::var_os("CI").is_none()
        {
            eprintln!("SKIPPED (no Vulkan here): {stderr}");
            return;
        }
        assert_eq!(out.status.code(), Some(0), "{size}: {stderr}");
    }
    let image = image::open(dir.path().join("out.png")).expect("a whole PNG");
    let size = format!("{}x{}", image.width(), image.height());
    assert!(
        sizes.contains(&size.as_str()),
        "one writer's image, not {size}"
    );
    assert!(temporaries(dir.path()).is_empty());
}

/// SIGINT or SIGTERM while `mirage capture` writes its images: the process
/// ends with 128 + the signal, no temporary file is left, and every PNG in
/// the output directory is whole (a capture written before the signal, or
/// none).
#[test]
fn a_signal_during_a_capture_leaves_whole_images_only() {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        let dir = tempfile::tempdir().unwrap();
        floor_mirror_set(dir.path(), "64x36", "0, 1, 2");
        let out = dir.path().join("caps");
        let args = ["capture", "set.toml", "-o", "caps", "--jobs", "1"];
        let child = slow_writer(dir.path(), &args);
        if !signal_mid_write(child, &out, signal, "capture") {
            return;
        }
        // Every write is held, so the signal lands in the first one: no PNG
        // may have reached its name, whole or not.
        let pngs: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .collect();
        assert!(
            pngs.is_empty(),
            "capture: PNGs written under the signal: {pngs:?}"
        );
    }
}

/// A capture stopped part way saves the index of the images it finished,
/// so that a rerun renders only the rest (it left no index, and a rerun
/// rendered everything again), and says so (it ended without a word).
#[test]
fn an_interrupted_capture_keeps_what_it_finished() {
    let dir = tempfile::tempdir().unwrap();
    floor_mirror_set(dir.path(), "32x18", "0, 1, 2, 3, 4, 5");
    let out = dir.path().join("caps");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["capture", "set.toml", "-o", "caps", "--jobs", "1"])
        .current_dir(dir.path())
        .env("MIRAGE_TEST_WRITE_DELAY_MS", "400")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pngs = |out: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(out)
            .map(|d| {
                d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                    .filter(|n| n.ends_with(".png"))
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    // Stopped once two images are whole and a third is being written.
    if !wait_until(&mut child, "capture", || pngs(&out).len() >= 2) {
        return;
    }
    // SAFETY: signalling our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    assert_eq!(child.wait().unwrap().code(), Some(130));
    assert!(temporaries(&out).is_empty(), "no temporary file left");
    let kept = pngs(&out);
    let index: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("index.json")).expect("an index")).unwrap();
    let mut listed: Vec<String> = index["captures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap().to_string())
        .collect();
    listed.sort();
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert!(
        stderr.contains(&format!(
            "interrupted: the {} finished image(s) are kept in",
            listed.len()
        )),
        "says what it kept: {stderr}"
    );
    // The index is what was finished when the signal came; an image the
    // encoder finished while it was being saved is whole but unlisted, and
    // is rendered again.
    assert!(kept.len() >= 2 && kept.len() < 6, "{kept:?}");
    assert!(!listed.is_empty(), "the index lists the images finished");
    assert!(
        listed.iter().all(|n| kept.contains(n)),
        "{listed:?} within {kept:?}"
    );
    let rerun = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["capture", "set.toml", "-o", "caps"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&rerun.stdout);
    assert!(rerun.status.success(), "{said}");
    let expected = format!("{} rendered, {} up to date", 6 - listed.len(), listed.len());
    assert!(said.contains(&expected), "{expected}: {said}");
}
