//! Frames in flight (`Renderer::submit_frame`, `finish_frame`,
//! `read_frame`): a frame recorded while the one before it is still on the
//! GPU, each in a frame slot of its own, gives the same image as frames
//! rendered one at a time, and a slot is not reused before its frame is
//! finished.
//!
//! The showcase at 160×90: a cube map (kept per slot), explosion maps and
//! placed vertices, and mirror paths, all per frame.

mod common;

use mirage::scene::Camera;
use mirage::{Renderer, Scene};

/// The camera orbited `k` tenths of a turn about the scene's target.
fn orbit(scene: &Scene, k: u32) -> Camera {
    let c = scene.camera;
    let turn = glam::Quat::from_rotation_y(k as f32 * std::f32::consts::TAU / 10.0);
    Camera {
        eye: c.target + turn * (c.eye - c.target),
        ..c
    }
}

#[test]
fn frames_in_flight_give_the_images_of_frames_one_at_a_time() {
    let Some(ctx) = common::gpu() else { return };
    let counts = ctx.validation();
    let scene = common::small_showcase();
    let mut serial = Renderer::with_context(ctx.clone(), &scene).unwrap();
    let expected: Vec<_> = (0..4)
        .map(|k| {
            serial.set_camera(orbit(&scene, k));
            serial.render().unwrap()
        })
        .collect();

    let mut r = Renderer::with_context(ctx.clone(), &scene).unwrap();
    r.set_frames_in_flight(2);
    r.set_camera(orbit(&scene, 0));
    r.submit_frame(0).unwrap();
    for k in 1..=4u32 {
        let (slot, previous) = (k as usize % 2, (k as usize - 1) % 2);
        if k < 4 {
            r.set_camera(orbit(&scene, k));
            // The slot of the frame still in flight is refused.
            assert!(
                r.submit_frame(previous).is_err(),
                "slot {previous} reused in flight"
            );
            r.submit_frame(slot).unwrap();
        }
        r.finish_frame(previous).unwrap();
        let image = r.read_frame(previous).unwrap();
        assert!(
            image == expected[k as usize - 1],
            "frame {} differs from the one rendered alone",
            k - 1
        );
    }
    // Nothing in flight: nothing to finish or read in a fresh slot.
    assert!(r.finish_frame(0).is_err());
    assert_eq!(counts.total(), 0, "validation messages");
    // The cameras differ: the frames are not all one image.
    assert!(expected[0] != expected[1]);
}

/// A renderer dropped with a frame still on the GPU waits for it before it
/// frees what the frame uses (the validation layer reports destroying a
/// pipeline or buffer that a submitted command buffer still uses).
#[test]
fn a_renderer_dropped_with_a_frame_in_flight_waits_for_it() {
    let Some(ctx) = common::gpu() else { return };
    let counts = ctx.validation();
    let mut r = Renderer::with_context(ctx.clone(), &common::small_showcase()).unwrap();
    r.set_frames_in_flight(2);
    r.submit_frame(0).unwrap();
    r.submit_frame(1).unwrap();
    drop(r);
    assert_eq!(counts.total(), 0, "validation messages");
}
