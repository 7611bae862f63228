//! `stencil-erase`: draw the virtual scene everywhere, then erase all of it
//! that lies outside the mirror. One bounce only: with `bounces` > 1 these
//! mirrors take the `stencil` recursion's role (interreflection.rs).

use std::any::Any;

use super::stencil::draw_surface;
use super::{Frame, Role, Technique};
use crate::render::draw::Pass;
use crate::render::paths::PathNode;
use crate::render::portal::Kind;
use crate::render::shading::Shading;
use crate::render::state::{Depth, Stencil};
use crate::scene::ReflectTechnique;

/// The `stencil-erase` technique.
pub struct StencilErase;

impl Technique for StencilErase {
    fn handles(&self, kind: Kind) -> bool {
        kind == Kind::Reflect(ReflectTechnique::StencilErase)
    }

    fn role(&self, bounces: u32) -> Role {
        if bounces == 1 {
            Role::Finished
        } else {
            Role::Portal
        }
    }

    /// Each of its mirrors, nearest first, before the real scene is drawn:
    /// it needs the untouched image around it. "Everywhere" means everywhere
    /// outside regions already finished, so several mirrors share a frame.
    fn before_scene(&self, frame: &Frame, node: &PathNode, _targets: Option<&dyn Any>) {
        let Some(mirror) = frame.portal(node) else {
            return;
        };
        if frame.roles[mirror.piece] != Role::Finished {
            return; // at bounces > 1 the stencil recursion draws it
        }
        frame.count_path(1);
        let rec = &frame.rec;
        let p = rec.pipelines;
        let camera = frame.camera;
        // 0. The background everywhere unfinished: the main pass does not
        //    clear colour (frame.rs, `Scope::Main`), and where the virtual
        //    scene leaves the mirror empty its surface blends over this.
        rec.state(
            camera.view.front_face,
            Depth::OVERWRITE,
            Stencil::UNFINISHED,
        );
        rec.fill(frame.background);
        // 1. Draw the virtual scene (through R, clipped, winding flipped).
        rec.state(node.view.front_face, Depth::OPAQUE, Stencil::UNFINISHED);
        rec.draw_scene(node, |piece| piece != mirror.piece);
        // 2. Clear depth (the stencil outside finished regions is still 0).
        rec.state(
            camera.view.front_face,
            Depth::OVERWRITE,
            Stencil::UNFINISHED,
        );
        rec.fill_depth();
        // 3. Draw the reflector with colour writes off, setting the stencil to 1.
        rec.state(
            camera.view.front_face,
            Depth::TEST_ONLY,
            Stencil::MARK_MIRROR,
        );
        rec.bind_scene(camera, Pass::Mark, Shading::ALL);
        rec.draw(&p.scene_layout, mirror.piece, camera);
        // 4. Clear colour and depth to the background wherever the stencil is
        //    not set: a full-screen pass with the stencil test.
        rec.state(camera.view.front_face, Depth::OVERWRITE, Stencil::equal(0));
        rec.fill(frame.background);
        // 5. The reflector's surface. Its own geometry bounds what it covers,
        //    so the stencil test is not needed to clip it; the test is kept
        //    only to mark the region finished for the mirrors that follow.
        draw_surface(frame, mirror, camera, Stencil::FINISH_MIRROR);
    }
}
