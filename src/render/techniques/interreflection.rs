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
//! test letting it through wherever it is nearer than those surfaces. So no
//! region's depth ever mixes with another's, and sibling regions are ordered
//! by the ordinary depth test.

use std::cell::RefCell;

use glam::Vec3;

use super::{stencil, Mirror};
use crate::render::draw::{Recorder, View};
use crate::render::state::{Depth, Stencil};
use crate::render::MirrorCorrections;

/// Most mirror paths one frame may draw. The number of paths grows
/// exponentially with `bounces` when three or more mirrors see each other; past
/// this a frame would take minutes, so it is refused with an explanation.
pub const MAX_PATHS: u32 = 20_000;

/// What one frame drew: mirror paths per depth, and draw calls.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// `paths[k]` = mirror paths of length k + 1 whose region was drawn.
    pub paths: Vec<u32>,
    /// Draw calls recorded (scene objects and full-screen passes).
    pub draws: u32,
}

impl FrameStats {
    /// Paths of every length.
    pub fn total_paths(&self) -> u32 {
        self.paths.iter().sum()
    }
}

/// The mirrors of a scene and how to follow them.
pub struct Paths<'a> {
    /// Every planar mirror.
    pub mirrors: &'a [Mirror],
    /// Colour of rays that hit nothing.
    pub background: Vec3,
    /// The virtual-scene corrections in force.
    pub corrections: MirrorCorrections,
    /// Filled in as the frame is recorded.
    pub stats: &'a RefCell<FrameStats>,
}

/// What the caller handles itself in a region (only at the top of a frame).
#[derive(Clone, Copy)]
pub struct Exclusions<'a> {
    /// Objects already final in the image (finished `stencil-erase` mirrors):
    /// neither their depth nor their colour is drawn again.
    pub finished: &'a dyn Fn(usize) -> bool,
    /// Objects the caller draws itself afterwards, with an ordinary depth test
    /// (texture mirrors: their shader differs from the pre-pass's, so equal
    /// depths could not be relied on).
    pub custom: &'a dyn Fn(usize) -> bool,
}

impl Exclusions<'_> {
    /// Nothing excluded.
    pub const NONE: Exclusions<'static> = Exclusions {
        finished: &|_| false,
        custom: &|_| false,
    };
}

impl Paths<'_> {
    /// How many mirror paths a frame seen by `view` will draw, up to `limit`
    /// (counting stops there), without recording anything.
    pub fn plan(&self, view: &View, exclude: Option<usize>, remaining: u32, limit: u32) -> u32 {
        if remaining == 0 {
            return 0;
        }
        let mut total = 0;
        for (mirror, virtual_view) in self.children(view, exclude, |_| true) {
            total += 1 + self.plan(
                &virtual_view,
                Some(mirror.object),
                remaining - 1,
                limit.saturating_sub(total + 1),
            );
            if total > limit {
                break;
            }
        }
        total
    }

    /// Counts one drawn mirror path of length `depth` (0: the camera's own view).
    pub fn count_path(&self, depth: u32) {
        if depth == 0 {
            return;
        }
        let mut stats = self.stats.borrow_mut();
        if stats.paths.len() < depth as usize {
            stats.paths.resize(depth as usize, 0);
        }
        stats.paths[depth as usize - 1] += 1;
    }

    /// The mirrors `view` sees, nearest first, each with its virtual view: not
    /// `exclude` (a mirror never reflects itself), facing the eye (paths that
    /// meet a mirror's back are pruned), at least partly on the kept side of
    /// the view's clip plane, and inside the view volume.
    pub fn children(
        &self,
        view: &View,
        exclude: Option<usize>,
        eligible: impl Fn(&Mirror) -> bool,
    ) -> Vec<(Mirror, View)> {
        let mut found: Vec<Mirror> = self
            .mirrors
            .iter()
            .filter(|m| {
                Some(m.object) != exclude
                    && eligible(m)
                    && m.visible(view)
                    && m.in_front_of(view.clip_plane)
            })
            .copied()
            .collect();
        let distance = |m: &Mirror| ((m.bounds.0 + m.bounds.1) * 0.5 - view.eye).length();
        found.sort_by(|a, b| distance(a).total_cmp(&distance(b)));
        found
            .into_iter()
            .map(|m| {
                let mut virtual_view = view.reflected(m.point, m.normal);
                if !self.corrections.clip_plane {
                    virtual_view.clip_plane = view.clip_plane;
                }
                if !self.corrections.flip_winding {
                    virtual_view.front_face = view.front_face;
                }
                (m, virtual_view)
            })
            .collect()
    }

    /// Draws the scene as `view` sees it into the region whose stencil is
    /// `level` (level 0: the whole target), with `remaining` more reflections
    /// through the stencil mirrors in it. `depth` is the length of the mirror
    /// path that leads here (for the statistics). On entry the region holds
    /// the background at the far plane.
    #[allow(clippy::too_many_arguments)]
    pub fn draw_region(
        &self,
        rec: &Recorder,
        view: &View,
        exclude: Option<usize>,
        level: u32,
        depth: u32,
        remaining: u32,
        skip: Exclusions,
    ) {
        let children = if remaining > 0 {
            self.children(view, exclude, |m| {
                !(skip.finished)(m.object) && !(skip.custom)(m.object)
            })
        } else {
            Vec::new()
        };
        self.count_path(depth);
        let is_child = |o: usize| children.iter().any(|(m, _)| m.object == o);
        let hidden =
            |o: usize| Some(o) == exclude || (skip.finished)(o) || (skip.custom)(o) || is_child(o);
        let region = if level == 0 {
            Stencil::OFF
        } else {
            Stencil::equal(level)
        };
        let p = rec.pipelines;
        // 1. The region's scene into depth only, without the mirrors in it.
        rec.state(view.front_face, Depth::OPAQUE, region);
        rec.bind(&p.mark, &p.scene_layout);
        for o in (0..rec.resources.draws.len()).filter(|&o| !hidden(o)) {
            rec.draw(&p.scene_layout, o, view);
        }
        // 2. Each mirror in it, nearest first, deepest interreflection first.
        for (mirror, virtual_view) in &children {
            stencil::record_child(
                rec,
                self,
                mirror,
                view,
                virtual_view,
                (level, depth),
                remaining - 1,
            );
        }
        // 3. The region's scene in colour, where it is in front of those mirrors.
        rec.state(view.front_face, Depth::PREPASSED, region);
        rec.draw_scene(view, |o| !hidden(o));
    }
}
