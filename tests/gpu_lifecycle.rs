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
