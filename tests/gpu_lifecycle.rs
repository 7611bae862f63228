//! Determinism and clean shutdown: the same scene renders to the same bytes,
//! and nothing is left alive when the renderer and context are dropped.

mod common;

use ash::vk;
use common::{gpu, render_validated, test_scene};
use mirage::Renderer;

#[test]
fn rendering_twice_gives_identical_bytes() {
    let scene = test_scene("textured");
    let Some(ctx) = gpu() else { return };
    let counts = ctx.validation();
    let mut renderer = Renderer::with_context(ctx, &scene).unwrap();
    let first = renderer.render().unwrap();
    let second = renderer.render().unwrap();
    drop(renderer);
    assert!(
        first.as_raw() == second.as_raw(),
        "two renders of one renderer differ"
    );
    // A second renderer (new device, new uploads) must agree too.
    let third = render_validated(&scene).unwrap();
    assert!(
        first.as_raw() == third.as_raw(),
        "renders from two renderers differ"
    );
    assert_eq!(counts.total(), 0);
}

#[test]
fn resizing_between_frames_reallocates_cleanly() {
    let scene = test_scene("prim_cube");
    let Some(ctx) = gpu() else { return };
    let counts = ctx.validation();
    let mut renderer = Renderer::with_context(ctx, &scene).unwrap();
    let small = renderer.render().unwrap();
    renderer.set_size(200, 100);
    let other = renderer.render().unwrap();
    assert_eq!(small.dimensions(), (320, 180));
    assert_eq!(other.dimensions(), (200, 100));
    drop(renderer);
    assert_eq!(
        counts.total(),
        0,
        "validation messages (leaks are reported at device destruction)"
    );
}

/// The leak check itself must work: a sampler deliberately not destroyed has to
/// be reported by the validation layer when the device is destroyed.
#[test]
fn a_leaked_vulkan_object_is_reported_at_shutdown() {
    let Some(ctx) = gpu() else { return };
    let counts = ctx.validation();
    let info = vk::SamplerCreateInfo::default();
    // SAFETY: a valid create info; the sampler is leaked on purpose.
    let _leaked = unsafe { ctx.device().create_sampler(&info, None) }.unwrap();
    assert_eq!(counts.total(), 0);
    drop(ctx);
    assert!(
        counts.errors() > 0,
        "the validation layer did not report the leaked sampler"
    );
}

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
        })
        .unwrap(),
    )
}

/// A soak: 3 000 frames in one process, the renderer (and with it every
/// pipeline, buffer and image) rebuilt from the scene every 100 frames, as a
/// viewer reloading its scene does. Resident memory after warm-up must stay
/// within 2 MiB; the renderer must drop cleanly each time.
#[test]
fn a_soak_of_frames_and_reloads_keeps_memory_flat() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/two_mirrors.toml");
    let Some(ctx) = unvalidated_gpu() else { return };
    let load = || {
        let mut scene = mirage::Scene::load(&path).unwrap();
        scene.set_size(32, 18).unwrap();
        scene
    };
    const RELOADS: usize = 100;
    const FRAMES: usize = 100;
    let mut baseline = None;
    let mut worst = 0u64;
    for reload in 0..RELOADS {
        let mut renderer = Renderer::with_context(ctx.clone(), &load()).unwrap();
        for _ in 0..FRAMES {
            renderer.time_frame().unwrap();
        }
        drop(renderer);
        let Some(now) = resident_bytes() else { return };
        // The first reloads fill the driver's caches and the allocator's pools.
        if reload == 4 {
            baseline = Some(now);
        }
        if let Some(base) = baseline {
            worst = worst.max(now.saturating_sub(base));
        }
    }
    eprintln!(
        "soak: resident memory grew by at most {} KiB after warm-up",
        worst >> 10
    );
    assert!(
        worst < 2 << 20,
        "{RELOADS} reloads of {FRAMES} frames grew resident memory by {} KiB after warm-up",
        worst >> 10
    );
}

/// A size whose frame targets cannot fit in the device's memory is refused
/// before anything is allocated, with the sizes in the message.
#[test]
fn a_frame_too_large_for_the_device_is_refused_up_front() {
    let scene = test_scene("prim_cube");
    let Some(ctx) = gpu() else { return };
    let side = ctx.limits().max_image_dimension2_d;
    let needed = u64::from(side) * u64::from(side) * 32;
    if ctx.device_memory() >= needed {
        eprintln!("SKIPPED: this device can hold a {side}x{side} frame");
        return;
    }
    let counts = ctx.validation();
    let mut renderer = Renderer::with_context(ctx, &scene).unwrap();
    renderer.set_size(side, side);
    let err = renderer.render().unwrap_err().to_string();
    assert!(err.contains("MiB") && err.contains("lower --size"), "{err}");
    // The renderer is still usable at a size that fits.
    renderer.set_size(32, 18);
    renderer.render().unwrap();
    drop(renderer);
    assert_eq!(counts.total(), 0);
}
