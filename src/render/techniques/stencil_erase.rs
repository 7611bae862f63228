//! `stencil-erase`: draw the virtual scene everywhere, then erase all of it
//! that lies outside the mirror. One bounce only: with `bounces` > 1 these
//! mirrors fall back to the `stencil` recursion (interreflection.rs).

use glam::Vec3;

use super::stencil::draw_surface;
use super::Mirror;
use crate::render::draw::{Recorder, View};
use crate::render::state::{Depth, Stencil};

/// Records one mirror into the main pass, before the real scene is drawn, with
/// the same entry and exit conditions as [`super::stencil::record`]: "everywhere"
/// means everywhere outside finished mirror regions, so that several mirrors can
/// share one frame.
pub fn record(rec: &Recorder, mirror: &Mirror, view: &View, virtual_view: &View, background: Vec3) {
    let p = rec.pipelines;
    // 1. Draw the virtual scene (through R, clipped, winding flipped).
    rec.state(virtual_view.front_face, Depth::OPAQUE, Stencil::UNFINISHED);
    rec.draw_scene(virtual_view, |o| o != mirror.object);
    // 2. Clear depth (the stencil outside finished regions is still 0).
    rec.state(view.front_face, Depth::OVERWRITE, Stencil::UNFINISHED);
    rec.fill_depth();
    // 3. Draw the reflector with colour writes off, setting the stencil to 1.
    rec.state(view.front_face, Depth::TEST_ONLY, Stencil::MARK_MIRROR);
    rec.bind(&p.mark, &p.scene_layout);
    rec.draw(&p.scene_layout, mirror.object, view);
    // 4. Clear colour and depth to the background wherever the stencil is not
    //    set: a full-screen pass with the stencil test.
    rec.state(view.front_face, Depth::OVERWRITE, Stencil::equal(0));
    rec.fill(background);
    // 5. The reflector's surface. Its own geometry bounds what it covers, so the
    //    stencil test is not needed to clip it; the test is kept only to mark
    //    the region finished for the mirrors that follow.
    draw_surface(rec, mirror, view, Stencil::FINISH_MIRROR);
}
