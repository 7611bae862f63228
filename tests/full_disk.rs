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
        TinyDisk::of("4k")
    }

    fn of(size: &str) -> Option<TinyDisk> {
        let dir = tempfile::tempdir().unwrap();
        let status = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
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

fn mirage_in(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let run = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    (run.status.code(), text)
}

fn noise(seed: u32, side: u32) -> image::RgbImage {
    image::RgbImage::from_fn(side, side, |x, y| {
        let h = (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663) ^ seed)
            .wrapping_mul(2_654_435_761);
        image::Rgb([(h >> 8) as u8, (h >> 16) as u8, (h >> 24) as u8])
    })
}

/// `diff --bless` onto a disk that fills up half way changes nothing: every
/// file is written before any replaces the base (it replaced the first
/// images, then failed, and said nothing of them).
#[test]
fn a_bless_that_fills_the_disk_leaves_the_base_as_it_was() {
    let Some(disk) = TinyDisk::of("128k") else {
        return;
    };
    let base = disk.path().join("base");
    std::fs::create_dir(&base).unwrap();
    let work = tempfile::tempdir().unwrap();
    let new = work.path().join("new");
    std::fs::create_dir(&new).unwrap();
    // `a` changes most, so it is blessed first; `big` (about 67 KB) then
    // has no room beside its old self.
    image::RgbImage::from_pixel(8, 8, image::Rgb([0, 0, 0]))
        .save(base.join("a.png"))
        .unwrap();
    image::RgbImage::from_pixel(8, 8, image::Rgb([255, 255, 255]))
        .save(new.join("a.png"))
        .unwrap();
    let big = noise(1, 150);
    big.save(base.join("big.png")).unwrap();
    let mut changed = big.clone();
    changed.put_pixel(0, 0, image::Rgb([1, 2, 3]));
    changed.save(new.join("big.png")).unwrap();
    let before: Vec<Vec<u8>> = ["a.png", "big.png"]
        .iter()
        .map(|n| std::fs::read(base.join(n)).unwrap())
        .collect();
    let (code, text) = mirage_in(
        work.path(),
        &["diff", base.to_str().unwrap(), "new", "--bless"],
    );
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("No space left") && text.contains("nothing was blessed"),
        "{text}"
    );
    for (name, old) in ["a.png", "big.png"].iter().zip(&before) {
        assert_eq!(&std::fs::read(base.join(name)).unwrap(), old, "{name} kept");
    }
    assert_eq!(files_in(&base), ["a.png", "big.png"], "no temporary file");
}

/// A capture onto a full disk cannot write its index either: the captures
/// that failed are still listed, and the error says what was left.
#[test]
fn a_capture_onto_a_full_disk_still_lists_its_failures() {
    let Some(disk) = TinyDisk::mount() else {
        return;
    };
    // Fill it: nothing more can be written there.
    let filler = disk.path().join("filler");
    let mut bytes = 0;
    while std::fs::write(&filler, vec![7u8; bytes + 1024]).is_ok() {
        bytes += 1024;
    }
    std::fs::write(&filler, vec![7u8; bytes]).unwrap();
    let work = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/prim_cube.toml");
    std::fs::write(
        work.path().join("set.toml"),
        format!("[[scene]]\nfile = \"{scene}\"\nsizes = [\"32x18\", \"48x27\"]\n"),
    )
    .unwrap();
    let out = disk.path().join("out");
    std::fs::create_dir(&out).unwrap_or(());
    let (code, text) = mirage_in(
        work.path(),
        &["capture", "set.toml", "-o", out.to_str().unwrap()],
    );
    if code == Some(1) && text.contains("Vulkan") && std::env::var_os("CI").is_none() {
        eprintln!("SKIPPED (no Vulkan here): {text}");
        return;
    }
    assert_eq!(code, Some(1), "{text}");
    assert!(
        text.contains("failed: prim_cube-32x18.png")
            && text.contains("failed: prim_cube-48x27.png"),
        "each failure listed: {text}"
    );
    assert!(
        text.contains("index.json")
            && text.contains("the index was not written")
            && text.contains("2 capture(s) failed"),
        "{text}"
    );
}
