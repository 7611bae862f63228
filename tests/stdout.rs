//! A standard output or error that cannot be written is not a panic: a full
//! one (`/dev/full`) is an error with exit 1, a closed pipe (`| head`) ends
//! nothing the command still had to do, and a full standard error leaves
//! the exit status as it was.

use std::fs::File;
use std::process::{Command, Stdio};

fn mirage() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mirage"))
}

fn golden() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/light_point.png").into()
}

#[test]
fn a_full_standard_output_is_an_error_not_a_panic() {
    let out = mirage()
        .arg("--version")
        .stdout(File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("error: writing to standard output: No space left on device"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// `--help` too (clap printed it itself and exited 0 whatever happened).
#[test]
fn help_onto_a_full_standard_output_is_an_error() {
    for args in [&["--help"][..], &["render", "--help"][..]] {
        let out = mirage()
            .args(args)
            .stdout(File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains("writing to standard output"), "{stderr}");
        let ok = mirage().args(args).output().unwrap();
        assert_eq!(ok.status.code(), Some(0));
        assert!(String::from_utf8_lossy(&ok.stdout).contains("Usage:"));
        assert!(
            !String::from_utf8_lossy(&ok.stdout).contains('\x1b'),
            "no colour into a pipe"
        );
    }
    let bad = mirage().arg("--frobnicate").output().unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--frobnicate"));
}

#[test]
fn a_full_standard_error_keeps_the_exit_status() {
    let out = mirage()
        .args(["render", "there-is-no-such-scene.toml"])
        .stderr(File::create("/dev/full").unwrap())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_closed_pipe_still_lets_the_command_finish() {
    let dir = tempfile::tempdir().unwrap();
    let heatmap = dir.path().join("heat.png");
    let mut child = mirage()
        .args(["compare", &golden(), &golden(), "--heatmap"])
        .arg(&heatmap)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before mirage prints anything.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(heatmap.is_file(), "the heatmap is still written");
}
