//! Interreflection between any number of planar mirrors, by the stencil
//! buffer: each path of mirrors (m1, m2, …, mk) up to `bounces` long gets its
//! own region, marked by incrementing the stencil where mk is visible inside
//! the region of (m1, …, mk-1), so a region at depth k has stencil value k.
//!
//! Depth ordering: within a region the scene is drawn first, in colour and
//! depth, without the mirrors in it, so each mirror then marks only where it
//! is nearer than the scene: where it is really visible. Each mirror's own
//! region is then reset to the background at the far plane, filled
//! recursively, and covered by the mirror's surface — which leaves exactly
//! the mirror's depth there. Nothing of the region's scene is lost by the
//! reset: where the mirror is marked, it is the nearest surface. So no
//! region's depth ever mixes with another's, sibling regions are ordered by
//! the ordinary depth test, and no two pipelines need to agree on a depth
//! (an earlier order laid the region's depth down in a depth-only pass and
//! then drew colour where depths were equal, which cost a second pass of the
//! scene and let a fragment through where the two pipelines' curved vertex
//! programs rounded differently).

use super::{stencil, Frame, Role};
use crate::render::paths::PathNode;
use crate::render::state::{Depth, Stencil};

/// Draws the scene as `node`'s view sees it into the region whose stencil is
/// `level` (level 0: the whole target), with the portals of its subtree in
/// it, deepest interreflection first. On entry the region holds the
/// background at the far plane.
///
/// `roles` are the pieces' roles in the camera's region (only at the root):
/// there, only `Portal` portals recurse, and pieces that are not `Real` are
/// left to their techniques. Deeper, every child portal recurses and the
/// node's own portal (which lies in its own plane) is not drawn.
pub fn draw_region(frame: &Frame, node: &PathNode, level: u32, roles: Option<&[Role]>) {
    let portal_piece = |n: &PathNode| frame.portal(n).map(|p| p.piece);
    let children: Vec<&PathNode> = node
        .children
        .iter()
        .filter(|c| roles.is_none_or(|r| portal_piece(c).is_some_and(|p| r[p] == Role::Portal)))
        .collect();
    frame.count_path(node.depth);
    let own = node.excluded;
    let hidden = |piece: usize| match roles {
        Some(r) => r[piece] != Role::Real,
        None => {
            own.hides(piece, frame.rec.pieces[piece].object)
                || children.iter().any(|c| portal_piece(c) == Some(piece))
        }
    };
    let region = if level == 0 {
        Stencil::OFF
    } else {
        Stencil::equal(level)
    };
    let rec = &frame.rec;
    let front = node.view.front_face;
    // 1. The region's scene in colour, without the portals in it
    //    (less-or-equal, depth written: the nearest fragments, and among
    //    equal depths the last drawn).
    rec.state(front, Depth::NEAREST_LAST, region);
    rec.draw_scene(node, |piece| !hidden(piece));
    // 2. Each portal in it, nearest first, deepest interreflection first:
    //    it marks only where it is nearer than that scene, and all it draws
    //    stays there.
    for child in &children {
        stencil::record_child(frame, node, child, level);
    }
}
