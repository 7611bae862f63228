//! An output path that names a FIFO (or a device, or a socket) is refused,
//! never replaced by a regular file: outputs are renamed into place, and as
//! root that would have replaced even `/dev/null`.

use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::Command;

fn mirage() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mirage"))
}

fn golden(name: &str) -> String {
    format!("{}/tests/golden/{name}.png", env!("CARGO_MANIFEST_DIR"))
}

fn fifo(path: &Path) {
    let made = Command::new("mkfifo").arg(path).status().unwrap();
    assert!(made.success(), "mkfifo {}", path.display());
}

fn assert_refused_and_kept(out: std::process::Output, target: &Path) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is not a regular file"), "{stderr}");
    let kind = std::fs::symlink_metadata(target).unwrap().file_type();
    assert!(kind.is_fifo(), "{} is still a FIFO", target.display());
}

#[test]
fn a_heatmap_onto_a_fifo_is_refused_before_comparing() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("heat.png");
    fifo(&target);
    let a = golden("light_point");
    let out = mirage()
        .args(["compare", &a, &a, "--heatmap"])
        .arg(&target)
        .output()
        .unwrap();
    assert_refused_and_kept(out, &target);
}

#[test]
fn diff_reports_onto_a_fifo_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (run, image) in [("base", "light_point"), ("new", "light_directional")] {
        std::fs::create_dir(dir.path().join(run)).unwrap();
        std::fs::copy(golden(image), dir.path().join(run).join("x.png")).unwrap();
    }
    for flag in ["--junit", "--report"] {
        let target = dir.path().join(format!("out{flag}"));
        fifo(&target);
        let out = mirage()
            .current_dir(dir.path())
            .args(["diff", "base", "new", flag])
            .arg(&target)
            .output()
            .unwrap();
        assert_refused_and_kept(out, &target);
    }
}
