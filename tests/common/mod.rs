//! Shared test harness: GPU contexts with validation forced on, validation
//! accounting, and golden-image checks (goldens guard against regressions; accuracy
//! is measured against the reference tracer, docs/accuracy.md).
#![allow(dead_code)] // each test binary uses a different part of the harness

use std::path::{Path, PathBuf};
use std::sync::Arc;

use image::RgbImage;
use mirage::compare;
use mirage::gpu::{Context, ContextOptions};
use mirage::{Error, Renderer, Scene};

/// Directory of the golden images.
pub fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// Loads `tests/scenes/<name>.toml`.
pub fn test_scene(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scenes")
        .join(format!("{name}.toml"));
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The showcase at 160×90 and bounces 2: a cube map, explosion maps and
/// placed vertices, and mirror paths, in a small frame.
pub fn small_showcase() -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/showcase.toml");
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.render.width = 160;
    scene.render.height = 90;
    scene.render.bounces = 2;
    scene
}

fn init_logging() {
    let _ = env_logger::builder()
        .is_test(true)
        .filter_level(log::LevelFilter::Warn)
        .try_init();
}

/// A context with the validation layer on. Without a Vulkan device or the
/// layer, the test is skipped locally (returns None) and fails under `CI`.
pub fn gpu() -> Option<Arc<Context>> {
    gpu_with(ContextOptions::default())
}

/// [`gpu`] with `options` (the validation layer always on).
pub fn gpu_with(options: ContextOptions) -> Option<Arc<Context>> {
    init_logging();
    match Context::new(&ContextOptions {
        validation: true,
        ..options
    }) {
        Ok(ctx) => Some(ctx),
        Err(Error::NoVulkan(why)) if std::env::var_os("CI").is_none() => {
            eprintln!("SKIPPED (no Vulkan device or validation layer; under CI this fails): {why}");
            None
        }
        Err(e) => panic!("cannot create a Vulkan context with validation: {e}"),
    }
}

/// Renders `scene` with a fresh validated context, tears everything down and
/// fails on any validation message, including leak reports at device destruction.
pub fn render_validated(scene: &Scene) -> Option<RgbImage> {
    let ctx = gpu()?;
    let counts = ctx.validation();
    let image = {
        let mut renderer = Renderer::with_context(ctx, scene).unwrap_or_else(|e| panic!("{e}"));
        renderer.render().unwrap_or_else(|e| panic!("{e}"))
    };
    assert_eq!(
        (counts.errors(), counts.warnings()),
        (0, 0),
        "validation errors / warnings while rendering {}",
        scene.source.display()
    );
    Some(image)
}

/// How far an image may stray from its golden before the test fails.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    /// Largest allowed per-channel difference anywhere.
    pub max_delta: u8,
    /// A pixel "differs" when a channel is off by more than this.
    pub threshold: u8,
    /// Largest allowed fraction of differing pixels.
    pub max_fraction: f64,
}

/// Goldens are made on lavapipe; the same driver reproduces them exactly, so
/// this only absorbs rounding differences between driver versions.
pub const GOLDEN: Tolerance = Tolerance {
    max_delta: 32,
    threshold: 4,
    max_fraction: 0.001,
};

/// The verdict of comparing an image with a golden.
pub fn judge(
    golden: &RgbImage,
    actual: &RgbImage,
    tol: Tolerance,
) -> Result<compare::Metrics, String> {
    let m = compare::compare(golden, actual).map_err(|e| e.to_string())?;
    let fraction = compare::Metrics::fraction_over(golden, actual, tol.threshold);
    let summary = format!(
        "FLIP mean {:.5}, max delta {}, {:.3}% of pixels over {}/255 (allowed: max delta {}, {:.3}%)",
        m.flip_mean,
        m.max_delta,
        fraction * 100.0,
        tol.threshold,
        tol.max_delta,
        tol.max_fraction * 100.0
    );
    if m.max_delta > tol.max_delta || fraction > tol.max_fraction {
        Err(summary)
    } else {
        eprintln!("{summary}");
        Ok(m)
    }
}

/// Checks `actual` against `tests/golden/<name>.png`. A missing golden fails and
/// writes `<name>.new.png`; `MIRAGE_BLESS=1` writes the golden instead; a
/// mismatch writes `<name>-actual.png` and `<name>-diff.png` (FLIP heatmap).
pub fn check_golden(name: &str, actual: &RgbImage) {
    let dir = golden_dir();
    let golden_path = dir.join(format!("{name}.png"));
    if std::env::var("MIRAGE_BLESS").is_ok_and(|v| v == "1") {
        actual.save(&golden_path).expect("write golden");
        eprintln!("blessed {}", golden_path.display());
        return;
    }
    let Ok(golden) = image::open(&golden_path) else {
        let new = dir.join(format!("{name}.new.png"));
        actual.save(&new).expect("write .new.png");
        panic!(
            "no golden {}; wrote {} — inspect it, then bless with MIRAGE_BLESS=1",
            golden_path.display(),
            new.display()
        );
    };
    let golden = golden.to_rgb8();
    if let Err(summary) = judge(&golden, actual, GOLDEN) {
        let actual_path = dir.join(format!("{name}-actual.png"));
        let diff_path = dir.join(format!("{name}-diff.png"));
        actual.save(&actual_path).expect("write -actual.png");
        if let Ok(heat) = compare::heatmap(&golden, actual) {
            heat.save(&diff_path).expect("write -diff.png");
        }
        panic!(
            "{name} differs from its golden: {summary}; see {} and {}",
            actual_path.display(),
            diff_path.display()
        );
    }
}

/// The PNG files in `dir` (none if it does not exist), name and bytes, by name.
pub fn pngs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .map(|d| d.flatten().collect::<Vec<_>>())
        .unwrap_or_default()
        .into_iter()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".png"))
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}
