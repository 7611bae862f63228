//! `stencil`: the virtual scene clipped to the mirror by the stencil buffer.

use glam::Vec3;

use super::Mirror;
use crate::render::draw::{Recorder, View};
use crate::render::state::{Depth, Stencil};

/// Records one mirror into the main pass, before the real scene is drawn.
/// On entry the pixels outside finished mirror regions hold the background and
/// far depth; on exit the mirror's region is finished.
pub fn record(rec: &Recorder, mirror: &Mirror, view: &View, virtual_view: &View) {
    let p = rec.pipelines;
    // 1. Draw the reflector into the stencil only (stencil = 1 where it is
    //    visible and no nearer mirror has finished); colour and depth writes off.
    rec.state(view.front_face, Depth::TEST_ONLY, Stencil::MARK_MIRROR);
    rec.bind(&p.mark, &p.scene_layout);
    rec.draw(&p.scene_layout, mirror.object, view);
    // 2. Draw the virtual scene — through R, clipped to the real side of the
    //    mirror plane, winding flipped — only where the stencil is set. The
    //    mirror itself lies in its own plane and is not part of its reflection.
    rec.state(virtual_view.front_face, Depth::OPAQUE, Stencil::IN_MIRROR);
    rec.draw_scene(virtual_view, |o| o != mirror.object);
    finish_surface(rec, mirror, view);
}

/// Draws the mirror's own surface over its reflection — local colour plus
/// `reflectance` × what is behind it, by blending — and finishes its region.
/// Within the region nothing real is drawn yet, so the mirror is in front of
/// everything there: its depth simply overwrites the virtual scene's.
pub(super) fn finish_surface(rec: &Recorder, mirror: &Mirror, view: &View) {
    let p = rec.pipelines;
    rec.state(view.front_face, Depth::OVERWRITE, Stencil::FINISH_MIRROR);
    rec.blend_constants(mirror.reflectance);
    rec.bind(&p.surface, &p.scene_layout);
    rec.draw(&p.scene_layout, mirror.object, view);
    rec.blend_constants(Vec3::ZERO);
}
