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
