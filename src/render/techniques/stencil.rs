//! `stencil`: the virtual scene clipped to the mirror by the stencil buffer.
//! With `bounces` > 1 the same steps recurse through the mirrors the virtual
//! scene contains (see `interreflection.rs`). Every portal that the stencil
//! recursion draws goes through [`record_child`].

use glam::Vec3;

use super::interreflection::draw_region;
use super::{Frame, Role, Technique};
use ash::vk;

use crate::render::draw::Pass;
use crate::render::paths::PathNode;
use crate::render::portal::Kind;
use crate::render::portal::Portal;
use crate::render::shading::Shading;
use crate::render::state::{Depth, Stencil};
use crate::scene::ReflectTechnique;

/// The `stencil` technique: its portals are drawn by the stencil recursion
/// of the main pass, so it has no steps of its own.
pub struct StencilMirror;

impl Technique for StencilMirror {
    fn handles(&self, kind: Kind) -> bool {
        kind == Kind::Reflect(ReflectTechnique::Stencil)
    }

    fn role(&self, _bounces: u32) -> Role {
        Role::Portal
    }
}

/// Records the portal of `child`, seen by `parent`'s view inside the region
/// whose stencil is `level`, after the region's depth has been laid down
/// without the portal.
pub fn record_child(frame: &Frame, parent: &PathNode, child: &PathNode, level: u32) {
    let Some(portal) = frame.portal(child) else {
        return;
    };
    // Everything below stays inside the portal: narrow the scissor to it.
    let frame = &Frame {
        rec: frame.rec.narrowed_to(&parent.view, portal.bounds),
        ..*frame
    };
    let rec = &frame.rec;
    let p = rec.pipelines;
    let front = parent.view.front_face;
    // 1. Draw the reflector into the stencil only (level -> level + 1 where it
    //    is visible); colour and depth writes off.
    rec.state(front, Depth::TEST_ONLY, Stencil::increment(level));
    if portal.two_sided {
        rec.cull(vk::CullModeFlags::NONE); // an interface is seen from either side
    }
    rec.bind_scene(parent, Pass::Mark, Shading::ALL);
    rec.draw(&p.scene_layout, portal.piece, parent);
    // 2. Its region starts as the background at the far plane.
    rec.state(front, Depth::OVERWRITE, Stencil::equal(level + 1));
    rec.fill(frame.background);
    // 3. The virtual scene — through R, clipped to the real side of the mirror
    //    plane, winding flipped — only where the stencil is set, with the
    //    mirrors it contains in turn. The mirror itself lies in its own plane
    //    and is not part of its reflection.
    draw_region(frame, child, level + 1, None);
    // 4. The reflector's own surface over it, and the stencil back to the
    //    parent's level for the mirrors that follow.
    draw_surface(frame, portal, parent, Stencil::decrement(level + 1));
}

/// Draws a portal's own surface over its virtual scene: local colour plus
/// its constant weight × what is behind it, by blending. Inside the region
/// nothing nearer is drawn yet, so the surface's depth simply overwrites.
pub(super) fn draw_surface(frame: &Frame, portal: &Portal, seen_from: &PathNode, stencil: Stencil) {
    let rec = &frame.rec;
    let p = rec.pipelines;
    rec.state(seen_from.view.front_face, Depth::OVERWRITE, stencil);
    if portal.two_sided {
        rec.cull(vk::CullModeFlags::NONE);
    }
    rec.blend_constants(portal.weight);
    rec.bind_scene(seen_from, Pass::Surface, rec.shading(portal.piece));
    rec.draw(&p.scene_layout, portal.piece, seen_from);
    rec.blend_constants(Vec3::ZERO);
}
