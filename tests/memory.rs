//! Resident memory over many frames. These tests measure the whole
//! process, so they live in a test binary of their own, beside nothing that
//! allocates: the curved-frames test in this process, the soak in a process
//! of its own (it says why).

mod common;

use common::gpu;
use mirage::Renderer;

/// Resident memory of this process in bytes (Linux; `None` elsewhere).
fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// Frames of a curved reflector must not keep memory: lavapipe (Mesa 22)
/// compiled and kept a shader variant for every bind whose uniform values
/// decide a branch, which grew this loop by about 13 MB a frame until the
/// process was killed (scene_data.glsl says how the shaders avoid it).
#[test]
fn curved_frames_do_not_grow_memory() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/chrome_sphere.toml");
    let mut scene = mirage::Scene::load(&path).unwrap();
    scene.set_size(64, 36).unwrap();
    let Some(ctx) = gpu() else { return };
    let counts = ctx.validation();
    let mut renderer = Renderer::with_context(ctx, &scene).unwrap();
    for _ in 0..5 {
        renderer.time_frame().unwrap();
    }
    let Some(before) = resident_bytes() else {
        return;
    };
    const FRAMES: u64 = 30;
    for _ in 0..FRAMES {
        renderer.time_frame().unwrap();
    }
    let grown = resident_bytes().unwrap().saturating_sub(before);
    drop(renderer);
    assert!(
        grown < 16 << 20,
        "{FRAMES} frames of an explosion-map reflector grew resident memory by {} MiB",
        grown >> 20
    );
    assert_eq!(counts.total(), 0);
}

/// A context without the validation layer, for measuring memory: the layer's
/// own bookkeeping grows by about 5.6 KiB a frame (`mirage bench` of 300 and
/// 3 000 frames: 128.0 MB both without it, 153 and 168 MB with it). `None`
/// where there is no Vulkan device (and under `CI` that fails).
fn unvalidated_gpu() -> Option<std::sync::Arc<mirage::gpu::Context>> {
    gpu()?; // skips or fails as every GPU test does
    Some(
        mirage::gpu::Context::new(&mirage::gpu::ContextOptions {
            validation: false,
            device: None,
            window: None,
            pipeline_statistics: false,
            ..Default::default()
        })
        .unwrap(),
    )
}

/// A soak: 10 000 frames in one process, the renderer (and with it every
/// pipeline, buffer and image) rebuilt from the scene every 100 frames, as a
/// viewer reloading its scene does. Resident memory must not grow by 2 MiB
/// after warm-up; the renderer must drop cleanly each time.
///
/// It runs in a process of its own, started with two of glibc's adaptive
/// choices pinned, which moved resident memory by megabytes with nothing
/// leaked (measured on an AMD EPYC machine): the mmap threshold, which
/// glibc raises to the size of each mapped block freed and from then on
/// serves such blocks from the heap, whose pages it keeps or trims as
/// fragmentation allows (swings of up to 8 MiB between rebuilds), and the
/// arena count, which grows when the threads a rebuild starts to make
/// pipelines find every arena busy (a lasting step of about 6 MiB at a
/// random rebuild). Run beside the other test of this file, what that one
/// left in the allocator moved it as much. Alone, with the threshold at its
/// default (128 KiB) and one arena, it grew by 0 to 0.84 MiB in seven runs.
#[test]
fn a_soak_of_frames_and_reloads_keeps_memory_flat() {
    const CHILD: &str = "MIRAGE_SOAK_PROCESS";
    if std::env::var_os(CHILD).is_none() {
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "a_soak_of_frames_and_reloads_keeps_memory_flat"])
            .args(["--nocapture", "--test-threads=1"])
            .env(CHILD, "1")
            .env("MALLOC_MMAP_THRESHOLD_", "131072")
            .env("MALLOC_ARENA_MAX", "1")
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        eprint!("{stdout}{}", String::from_utf8_lossy(&out.stderr));
        assert!(
            out.status.success(),
            "the soak's own process failed: {}",
            out.status
        );
        // A filter that matches nothing also exits 0.
        assert!(
            stdout.contains("1 passed"),
            "the soak's own process did not run the soak"
        );
        return;
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/two_mirrors.toml");
    let Some(ctx) = unvalidated_gpu() else { return };
    let load = || {
        let mut scene = mirage::Scene::load(&path).unwrap();
        scene.set_size(32, 18).unwrap();
        scene
    };
    const RELOADS: usize = 100;
    const FRAMES: usize = 100;
    let mut samples = Vec::with_capacity(RELOADS);
    for _ in 0..RELOADS {
        let mut renderer = Renderer::with_context(ctx.clone(), &load()).unwrap();
        for _ in 0..FRAMES {
            renderer.time_frame().unwrap();
        }
        drop(renderer);
        let Some(now) = resident_bytes() else { return };
        samples.push(now);
    }
    // Resident memory swings by up to 2.5 MiB from one rebuild to the next as
    // the allocator returns and takes pages, so single samples cannot be
    // compared: growth is the highest level of the last quarter over the
    // highest of the first quarter after warm-up (the first five rebuilds
    // fill the driver's caches and the allocator's pools). A leak raises the
    // level the swings reach; the swings themselves do not.
    let quarter = RELOADS / 4;
    let early = samples[5..5 + quarter].iter().max().copied().unwrap_or(0);
    let late = samples[RELOADS - quarter..]
        .iter()
        .max()
        .copied()
        .unwrap_or(0);
    let worst = late.saturating_sub(early);
    eprintln!(
        "soak: resident memory grew by {} KiB after warm-up (lowest {} KiB, highest {} KiB)",
        worst >> 10,
        samples[5..].iter().min().copied().unwrap_or(0) >> 10,
        samples[5..].iter().max().copied().unwrap_or(0) >> 10
    );
    assert!(
        worst < 2 << 20,
        "{RELOADS} reloads of {FRAMES} frames grew resident memory by {} KiB after warm-up",
        worst >> 10
    );
}
