//! A full disk: every command that writes an image fails with exit 1 and a
//! message, keeps the file that was at the path untouched and leaves no
//! temporary file behind. Runs on a real 4 KiB tmpfs, which needs root (as on
//! CI); elsewhere it is skipped, and under `CI` it fails.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A tmpfs of 4 KiB mounted on a temporary directory, unmounted on drop.
struct TinyDisk {
    dir: tempfile::TempDir,
}

impl TinyDisk {
    fn mount() -> Option<TinyDisk> {
        let dir = tempfile::tempdir().unwrap();
        let status = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=4k", "tmpfs"])
            .arg(dir.path())
            .status();
        match status {
            Ok(s) if s.success() => Some(TinyDisk { dir }),
            _ if std::env::var_os("CI").is_some() => {
                panic!("cannot mount a tmpfs for the full-disk test (CI runs as root)")
            }
            _ => {
                eprintln!("SKIPPED (cannot mount a tmpfs here; under CI this fails)");
                None
            }
        }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for TinyDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn a_full_disk_fails_the_write_and_keeps_the_old_file() {
    let Some(disk) = TinyDisk::mount() else {
        return;
    };
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/textured.toml");
    let work = tempfile::tempdir().unwrap();
    // Two different images for compare, written where there is room.
    let a = work.path().join("a.png");
    let b = work.path().join("b.png");
    image::RgbImage::from_fn(320, 180, |x, y| {
        image::Rgb([(x % 256) as u8, (y % 256) as u8, 7])
    })
    .save(&a)
    .unwrap();
    image::RgbImage::from_fn(320, 180, |x, y| {
        image::Rgb([(y % 256) as u8, (x % 256) as u8, 90])
    })
    .save(&b)
    .unwrap();
    let out: PathBuf = disk.path().join("out.png");
    let out_s = out.to_str().unwrap();
    let (a_s, b_s) = (a.to_str().unwrap(), b.to_str().unwrap());
    let commands: [Vec<&str>; 4] = [
        vec!["render", scene, "--size", "320x180", "-o", out_s],
        vec!["reference", scene, "--size", "320x180", "-o", out_s],
        vec!["compare", a_s, b_s, "--heatmap", out_s],
        vec![
            "render",
            scene,
            "--size",
            "320x180",
            "--compare",
            "-o",
            out_s,
        ],
    ];
    for args in commands {
        std::fs::write(&out, b"the old file").unwrap();
        let run = Command::new(env!("CARGO_BIN_EXE_mirage"))
            .args(&args)
            .current_dir(work.path())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        if run.status.code() == Some(1)
            && stderr.contains("Vulkan")
            && std::env::var_os("CI").is_none()
        {
            eprintln!("SKIPPED {args:?} (no Vulkan here): {stderr}");
            continue;
        }
        assert_eq!(run.status.code(), Some(1), "{args:?}: stderr: {stderr}");
        assert!(
            stderr.contains("No space left") && stderr.contains("out.png"),
            "{args:?}: says what and where: {stderr}"
        );
        assert_eq!(
            std::fs::read(&out).unwrap(),
            b"the old file",
            "{args:?}: the old file is untouched"
        );
        let left = files_in(disk.path());
        assert_eq!(left, ["out.png"], "{args:?}: no temporary file is left");
    }
}
