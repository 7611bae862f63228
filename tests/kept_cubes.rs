//! A cube map sees the scene from its object's centre, whatever the camera
//! does, so a renderer keeps it from one frame to the next while its faces
//! see the same. A frame after a camera move must equal a fresh renderer's
//! frame byte for byte while drawing fewer calls (the faces are not drawn
//! again), and a change to anything else must draw the map again.
//!
//! The showcase: its glass ball's cube faces see both mirrors and the
//! explosion-map knot (whose maps a kept face no longer needs).

mod common;

use std::sync::Arc;

use glam::Vec3;
use image::RgbImage;
use mirage::gpu::Context;
use mirage::render::FrameStats;
use mirage::{Renderer, Scene};

/// One frame of a fresh renderer of `scene`: the image and what it drew.
fn fresh(ctx: &Arc<Context>, scene: &Scene) -> (RgbImage, FrameStats) {
    let mut r = Renderer::with_context(ctx.clone(), scene).unwrap_or_else(|e| panic!("{e}"));
    let image = r.render().unwrap_or_else(|e| panic!("{e}"));
    (image, r.last_frame_stats().clone())
}

#[test]
fn a_cube_map_is_kept_while_its_faces_see_the_same() {
    let Some(ctx) = common::gpu() else { return };
    let counts = ctx.validation();
    let mut scene = common::small_showcase();
    let mut kept = Renderer::with_context(ctx.clone(), &scene).unwrap_or_else(|e| panic!("{e}"));
    kept.render().unwrap_or_else(|e| panic!("{e}"));
    let first = kept.last_frame_stats().clone();

    // The camera moves: the map is kept, and the frame is what a renderer
    // that never saw the old camera makes.
    scene.camera.eye += Vec3::new(0.8, 0.3, -0.5);
    kept.set_camera(scene.camera);
    let moved = kept.render().unwrap_or_else(|e| panic!("{e}"));
    let kept_stats = kept.last_frame_stats().clone();
    let (expected, fresh_stats) = fresh(&ctx, &scene);
    assert!(
        moved == expected,
        "a frame with a kept cube map differs from a fresh one"
    );
    assert_eq!(
        kept_stats.paths, fresh_stats.paths,
        "paths are counted as drawn"
    );
    assert!(
        kept_stats.draws < fresh_stats.draws,
        "the cube map was drawn again: {} draw calls, {} in a fresh renderer (first frame {})",
        kept_stats.draws,
        fresh_stats.draws,
        first.draws
    );

    // Any other change draws it again: fewer bounces change what its faces see...
    kept.set_bounces(1).unwrap_or_else(|e| panic!("{e}"));
    scene.render.bounces = 1;
    let fewer = kept.render().unwrap_or_else(|e| panic!("{e}"));
    let (expected, fresh_stats) = fresh(&ctx, &scene);
    assert!(
        fewer == expected,
        "after a change of bounces the frame differs from a fresh one"
    );
    assert_eq!(kept.last_frame_stats().draws, fresh_stats.draws);

    // ...and so does a change that leaves every face view as it was.
    let (object, technique, size, ior) = kept.probes()[0];
    kept.set_probe(object, technique, size, ior);
    kept.render().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(kept.last_frame_stats().draws, fresh_stats.draws);

    drop(kept);
    assert_eq!(
        (counts.errors(), counts.warnings()),
        (0, 0),
        "validation errors / warnings"
    );
}
