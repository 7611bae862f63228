//! The portal paths of one frame, built once before anything is recorded: a
//! tree whose root is the camera's view and whose node at depth k is a path
//! of k portals, each with its virtual view. Recording walks this tree, and
//! every view in it gets a slot in the frame's view buffer.

use super::portal::Portal;
use super::view::View;
use super::MirrorCorrections;

/// Longest portal path: a path of k portals has k + 1 segments, and the
/// scene format ends a path after 16 (`reference::MAX_SEGMENTS`).
pub const MAX_DEPTH: u32 = crate::reference::MAX_SEGMENTS - 1;

/// Most portal paths one frame may draw. The number of paths grows
/// exponentially with `bounces` when three or more mirrors see each other; past
/// this a frame would take minutes, so it is refused with an explanation.
pub const MAX_PATHS: u32 = 20_000;

/// One path of portals.
#[derive(Debug, Clone)]
pub struct PathNode {
    /// The last portal of the path (`None` at the root: the camera).
    pub portal: Option<usize>,
    /// What is seen through it.
    pub view: View,
    /// The view's slot in the frame's view buffer.
    pub slot: u32,
    /// Length of the path.
    pub depth: u32,
    /// The portals this view sees, nearest first, each with its own subtree.
    pub children: Vec<PathNode>,
}

/// The frame's path tree and its views, in slot order.
#[derive(Debug, Clone)]
pub struct PathTree {
    /// The camera's node.
    pub root: PathNode,
    /// Every node's view; `views[node.slot] == node.view`.
    pub views: Vec<View>,
}

/// Too many paths: how many were found before counting stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooManyPaths(pub u32);

impl PathTree {
    /// Follows `portals` from `camera` up to `bounces` deep. Fails when the
    /// tree would have more than `limit` paths.
    pub fn build(
        portals: &[Portal],
        camera: View,
        bounces: u32,
        corrections: MirrorCorrections,
        limit: u32,
    ) -> Result<PathTree, TooManyPaths> {
        let mut views = vec![camera];
        let mut builder = Builder {
            portals,
            corrections,
            views: &mut views,
            limit,
        };
        let children = builder.children(&camera, None, 1, bounces)?;
        Ok(PathTree {
            root: PathNode {
                portal: None,
                view: camera,
                slot: 0,
                depth: 0,
                children,
            },
            views,
        })
    }

    /// Number of paths (nodes other than the root).
    pub fn paths(&self) -> u32 {
        self.views.len() as u32 - 1
    }
}

struct Builder<'a> {
    portals: &'a [Portal],
    corrections: MirrorCorrections,
    views: &'a mut Vec<View>,
    limit: u32,
}

impl Builder<'_> {
    /// The portals `view` sees, nearest first, with their subtrees: not on
    /// the piece `exclude` (a portal never shows itself), facing the eye
    /// (paths that meet a one-sided portal's back are pruned), at least
    /// partly on the kept side of the view's clip plane, and inside the view
    /// volume. A reflection needs one of the `remaining` bounces; a
    /// refraction needs none; no path is longer than [`MAX_DEPTH`].
    fn children(
        &mut self,
        view: &View,
        exclude: Option<usize>,
        depth: u32,
        remaining: u32,
    ) -> Result<Vec<PathNode>, TooManyPaths> {
        if depth > MAX_DEPTH {
            return Ok(Vec::new());
        }
        let mut found: Vec<usize> = (0..self.portals.len())
            .filter(|&i| {
                let p = &self.portals[i];
                Some(p.piece) != exclude
                    && (remaining > 0 || !p.reflects())
                    && (depth == 1 || !p.camera_only)
                    && p.visible(view)
                    && p.in_front_of(view.clip_plane)
            })
            .collect();
        let distance = |i: &usize| {
            let (lo, hi) = self.portals[*i].bounds;
            ((lo + hi) * 0.5 - view.eye).length()
        };
        found.sort_by(|a, b| distance(a).total_cmp(&distance(b)));
        let mut nodes = Vec::with_capacity(found.len());
        for i in found {
            let portal = &self.portals[i];
            let Some(mut virtual_view) =
                portal.virtual_view(view, self.corrections.refraction_bending)
            else {
                continue;
            };
            if !self.corrections.clip_plane {
                virtual_view.clip_plane = view.clip_plane;
            }
            if !self.corrections.flip_winding {
                virtual_view.front_face = view.front_face;
            }
            let slot = self.views.len() as u32;
            if slot > self.limit {
                return Err(TooManyPaths(slot));
            }
            self.views.push(virtual_view);
            let left = remaining - u32::from(portal.reflects());
            let children = self.children(&virtual_view, Some(portal.piece), depth + 1, left)?;
            nodes.push(PathNode {
                portal: Some(i),
                view: virtual_view,
                slot,
                depth,
                children,
            });
        }
        Ok(nodes)
    }
}
