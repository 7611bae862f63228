//! `mirage compare`: the figures it prints for known differences, its
//! threshold exit status, and its errors.

use std::path::Path;
use std::process::{Command, Output};

use image::{Rgb, RgbImage};

fn mirage(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Left half black, right half white, with the edge at column `edge`.
fn edge_image(edge: u32) -> RgbImage {
    RgbImage::from_fn(100, 50, |x, _| {
        if x < edge {
            Rgb([0, 0, 0])
        } else {
            Rgb([255, 255, 255])
        }
    })
}

#[test]
fn identical_images_compare_as_zero() {
    let dir = tempfile::tempdir().unwrap();
    edge_image(50).save(dir.path().join("a.png")).unwrap();
    let out = mirage(
        dir.path(),
        &["compare", "a.png", "a.png", "--max-flip", "0"],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(
        stdout.contains(
            "FLIP mean 0.00000  max delta 0/255  >2/255: 0.000%  >8/255: 0.000%  >32/255: 0.000%"
        ),
        "{stdout}"
    );
}

#[test]
fn a_one_pixel_shift_gives_one_column_of_differences() {
    let dir = tempfile::tempdir().unwrap();
    edge_image(50).save(dir.path().join("a.png")).unwrap();
    edge_image(51).save(dir.path().join("b.png")).unwrap();
    let out = mirage(
        dir.path(),
        &["compare", "a.png", "b.png", "--heatmap", "heat.png"],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    // One column of 50 pixels out of 5000 differs by the full range: 1 %.
    assert!(
        stdout.contains("max delta 255/255  >2/255: 1.000%  >8/255: 1.000%  >32/255: 1.000%"),
        "{stdout}"
    );
    let heat = image::open(dir.path().join("heat.png")).unwrap();
    assert_eq!((heat.width(), heat.height()), (100, 50));
}

#[test]
fn a_colour_change_gives_its_size_and_extent() {
    let dir = tempfile::tempdir().unwrap();
    let a = RgbImage::from_pixel(40, 40, Rgb([100, 100, 100]));
    let mut b = a.clone();
    for x in 0..40 {
        for y in 0..4 {
            b.put_pixel(x, y, Rgb([100, 112, 100])); // 10 % of pixels, 12 steps
        }
    }
    a.save(dir.path().join("a.png")).unwrap();
    b.save(dir.path().join("b.png")).unwrap();
    let out = mirage(dir.path(), &["compare", "a.png", "b.png"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("max delta 12/255  >2/255: 10.000%  >8/255: 10.000%  >32/255: 0.000%"),
        "{stdout}"
    );
    // The same pair fails a tight FLIP bound with exit status 1.
    let out = mirage(
        dir.path(),
        &["compare", "a.png", "b.png", "--max-flip", "0.0001"],
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("above --max-flip"));
}

#[test]
fn bad_input_is_exit_2_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    edge_image(50).save(dir.path().join("a.png")).unwrap();
    RgbImage::new(10, 10)
        .save(dir.path().join("small.png"))
        .unwrap();
    std::fs::write(dir.path().join("junk.png"), "not an image").unwrap();
    // Wider than any image mirage makes: refused from its header, before
    // the other image is read or either is decoded.
    RgbImage::new(20000, 1)
        .save(dir.path().join("wide.png"))
        .unwrap();
    for (args, want) in [
        (vec!["compare", "wide.png", "a.png"], "at most 16384 a side"),
        (
            vec!["compare", "a.png", "wide.png"],
            "wide.png: image: it is 20000x1",
        ),
        (vec!["compare", "a.png", "missing.png"], "missing.png"),
        (vec!["compare", "junk.png", "a.png"], "junk.png"),
        (vec!["compare", "a.png", "small.png"], "small.png"),
        (
            vec!["compare", "a.png", "a.png", "--max-flip", "3"],
            "--max-flip",
        ),
        (
            vec!["compare", "a.png", "a.png", "--heatmap", "heat.bmp"],
            ".png",
        ),
        (vec!["compare", "a.png"], "Usage"),
    ] {
        let out = mirage(dir.path(), &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        if args.get(2) == Some(&"small.png") {
            // Both files and both sizes are named.
            assert!(
                stderr.contains("a.png") && stderr.contains("10x10") && stderr.contains("one size"),
                "{stderr}"
            );
        }
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(want), "{args:?}: `{want}` not in {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

#[test]
fn reference_command_writes_the_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/prim_torus.toml");
    let out = mirage(dir.path(), &["reference", scene, "--size", "80x45"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(dir.path().join("prim_torus-reference.png")).unwrap();
    assert_eq!((img.width(), img.height()), (80, 45));
    let bad = mirage(dir.path(), &["reference", "nothere.toml"]);
    assert_eq!(bad.status.code(), Some(2));
}
