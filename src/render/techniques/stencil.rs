//! `stencil`: the virtual scene clipped to the mirror by the stencil buffer.
//! With `bounces` > 1 the same steps recurse through the mirrors the virtual
//! scene contains (see `interreflection.rs`).

use glam::Vec3;

use super::interreflection::{Exclusions, Paths};
use super::Mirror;
use crate::render::draw::{Recorder, View};
use crate::render::state::{Depth, Stencil};

/// Records `mirror`, seen by `view` inside the region whose stencil is `level`
/// (reached by a mirror path of length `depth`), after the region's depth has
/// been laid down without the mirror.
pub fn record_child(
    rec: &Recorder,
    paths: &Paths,
    mirror: &Mirror,
    view: &View,
    virtual_view: &View,
    (level, depth): (u32, u32),
    remaining: u32,
) {
    let p = rec.pipelines;
    // 1. Draw the reflector into the stencil only (level -> level + 1 where it
    //    is visible); colour and depth writes off.
    rec.state(view.front_face, Depth::TEST_ONLY, Stencil::increment(level));
    rec.bind(&p.mark, &p.scene_layout);
    rec.draw(&p.scene_layout, mirror.object, view);
    // 2. Its region starts as the background at the far plane.
    rec.state(view.front_face, Depth::OVERWRITE, Stencil::equal(level + 1));
    rec.fill(paths.background);
    // 3. The virtual scene — through R, clipped to the real side of the mirror
    //    plane, winding flipped — only where the stencil is set, with the
    //    mirrors it contains in turn. The mirror itself lies in its own plane
    //    and is not part of its reflection.
    paths.draw_region(
        rec,
        virtual_view,
        Some(mirror.object),
        level + 1,
        depth + 1,
        remaining,
        Exclusions::NONE,
    );
    // 4. The reflector's own surface over it, and the stencil back to the
    //    parent's level for the mirrors that follow.
    draw_surface(rec, mirror, view, Stencil::decrement(level + 1));
}

/// Draws the mirror's own surface over its reflection: local colour plus
/// `reflectance` × what is behind it, by blending. Inside the region nothing
/// nearer is drawn yet, so the mirror's depth simply overwrites.
pub(super) fn draw_surface(rec: &Recorder, mirror: &Mirror, view: &View, stencil: Stencil) {
    let p = rec.pipelines;
    rec.state(view.front_face, Depth::OVERWRITE, stencil);
    rec.blend_constants(mirror.reflectance);
    rec.bind(&p.surface, &p.scene_layout);
    rec.draw(&p.scene_layout, mirror.object, view);
    rec.blend_constants(Vec3::ZERO);
}
