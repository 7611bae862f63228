//! Interreflection between any number of planar mirrors, by the stencil
//! buffer: each path of mirrors (m1, m2, …, mk) up to `bounces` long gets its
//! own region, marked by incrementing the stencil where mk is visible inside
//! the region of (m1, …, mk-1), so a region at depth k has stencil value k.
//!
//! Depth ordering: the deepest interreflection is drawn first. Within a region
//! the scene's depth is laid down first (without the mirrors in it), so each
//! mirror marks only where it is really visible; each mirror's own region is
//! then reset to the background at the far plane, filled recursively, and
//! covered by the mirror's surface — which leaves exactly the mirror's depth
//! there. Only then is the region's scene drawn in colour, with the depth
//! test letting it through wherever it is nearer than those surfaces. A
//! region without mirrors in it skips the depth-only pass. So no
//! region's depth ever mixes with another's, and sibling regions are ordered
//! by the ordinary depth test.

use super::{stencil, Frame, Role};
use crate::render::draw::Pass;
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
    let p = rec.pipelines;
    let front = node.view.front_face;
    // 1. The region's scene into depth only, without the portals in it, so
    //    that each portal marks only where it is really visible. A region
    //    with no portals needs no such pass: step 3 alone (less-or-equal,
    //    depth written) keeps the same fragments, the nearest and among equal
    //    depths the last drawn. That halves the vertex work of every leaf
    //    region, which for curved views is most of the frame.
    if !children.is_empty() {
        rec.state(front, Depth::OPAQUE, region);
        rec.bind_scene(node, Pass::Mark);
        rec.draw_pieces(&p.scene_layout, node, |piece| !hidden(piece));
    }
    // 2. Each portal in it, nearest first, deepest interreflection first.
    for child in &children {
        stencil::record_child(frame, node, child, level);
    }
    // 3. The region's scene in colour, where it is in front of those portals.
    rec.state(front, Depth::PREPASSED, region);
    rec.draw_scene(node, |piece| !hidden(piece));
}
