//! The portal paths of one frame, built once before anything is recorded: a
//! tree whose root is the camera's view and whose node at depth k is a path
//! of k portals, each with its virtual view. Recording walks this tree, and
//! every view in it gets a slot in the frame's view buffer.

use super::portal::Portal;
use super::probe::Probe;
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
    /// The last portal of the path (`None` at a root: the camera, a cube face).
    pub portal: Option<usize>,
    /// What this view never draws: its portal's piece (a portal never
    /// shows itself), or a cube map's whole object.
    pub excluded: Excluded,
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
    /// Per probe (in the renderer's order), the six faces of its cube map,
    /// each a root with the portals it sees; empty for a reflector at
    /// `bounces` = 0, which shows its local colour only.
    pub probes: Vec<Vec<PathNode>>,
    /// Every node's view; `views[node.slot] == node.view`.
    pub views: Vec<View>,
    /// Words of explosion maps the views need, each curved `explosion`
    /// view's maps starting at its `curved[2]` (views whose maps would be
    /// the same share them).
    pub map_words: u64,
}

/// What a view leaves out of its scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Excluded {
    /// Nothing (the camera).
    Nothing,
    /// One piece (a portal's own).
    Piece(usize),
    /// Every piece of one object (a cube map's object).
    Object(usize),
}

impl Excluded {
    /// Whether piece `piece`, of object `object`, is left out.
    pub fn hides(self, piece: usize, object: usize) -> bool {
        match self {
            Excluded::Nothing => false,
            Excluded::Piece(p) => p == piece,
            Excluded::Object(o) => o == object,
        }
    }
}

/// Too many paths: how many were found before counting stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooManyPaths(pub u32);

impl PathTree {
    /// Follows `portals` from `camera` up to `bounces` deep. Fails when the
    /// tree would have more than `limit` paths.
    pub fn build(
        portals: &[Portal],
        probes: &[Probe],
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
            map_words: 0,
            maps: Vec::new(),
        };
        let children = builder.children(&camera, Excluded::Nothing, 1, bounces)?;
        let mut faces = Vec::with_capacity(probes.len());
        for probe in probes {
            // A reflection seen in the map uses a bounce; a refraction none.
            let remaining = match (probe.reflects(), bounces) {
                (true, 0) => {
                    faces.push(Vec::new());
                    continue;
                }
                (true, b) => b - 1,
                (false, b) => b,
            };
            // Near: what touches the object is still seen; far: the camera's.
            let (near, far) = (probe.radius * 1e-3, camera_far(&camera));
            let mut six = Vec::with_capacity(6);
            for face in 0..6 {
                let view = View::cube_face(probe.centre, face, near.max(1e-4), far);
                let slot = builder.push(view)?;
                let excluded = Excluded::Object(probe.object);
                let children = builder.children(&view, excluded, 1, remaining)?;
                six.push(PathNode {
                    portal: None,
                    excluded,
                    view,
                    slot,
                    depth: 0,
                    children,
                });
            }
            faces.push(six);
        }
        let map_words = builder.map_words;
        Ok(PathTree {
            map_words,
            root: PathNode {
                portal: None,
                excluded: Excluded::Nothing,
                view: camera,
                slot: 0,
                depth: 0,
                children,
            },
            probes: faces,
            views,
        })
    }
}

struct Builder<'a> {
    portals: &'a [Portal],
    corrections: MirrorCorrections,
    views: &'a mut Vec<View>,
    limit: u32,
    map_words: u64,
    /// The explosion maps laid out so far: what each was made for, and its
    /// first word.
    maps: Vec<(MapKey, u32)>,
}

/// Everything a view's explosion maps depend on (`shaders/curved/map.vert`):
/// the eye and near radius, the centre and far radius, the reflector's
/// triangles and the map side, bit for bit. Views that differ only in what
/// applies before or after the program (mirrors seen inside the
/// reflection, the projection of a cube face) share their maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct MapKey([u32; 11]);

impl MapKey {
    fn of(view: &View) -> MapKey {
        let [p0, p1] = view.params.map(|p| p.to_array().map(f32::to_bits));
        let [first, count, _, side] = view.curved;
        MapKey([
            p0[0], p0[1], p0[2], p0[3], p1[0], p1[1], p1[2], p1[3], first, count, side,
        ])
    }
}

impl Builder<'_> {
    /// The first word of the explosion maps of `view` (`words` long): those
    /// of an earlier view with the same maps, else new ones.
    fn maps_of(&mut self, view: &View, words: u64) -> u32 {
        let key = MapKey::of(view);
        if let Some((_, first)) = self.maps.iter().find(|(k, _)| *k == key) {
            return *first;
        }
        let first = self.map_words as u32;
        self.map_words += words;
        self.maps.push((key, first));
        first
    }

    /// Gives `view` the next slot of the view buffer.
    fn push(&mut self, view: View) -> Result<u32, TooManyPaths> {
        let slot = self.views.len() as u32;
        if slot > self.limit {
            return Err(TooManyPaths(slot));
        }
        self.views.push(view);
        Ok(slot)
    }

    /// The portals `view` sees, nearest first, with their subtrees: not
    /// what `exclude` leaves out (a portal never shows itself), facing the eye
    /// (paths that meet a one-sided portal's back are pruned), at least
    /// partly on the kept side of the view's clip plane, and inside the view
    /// volume. A reflection needs one of the `remaining` bounces; a
    /// refraction needs none; no path is longer than [`MAX_DEPTH`].
    fn children(
        &mut self,
        view: &View,
        exclude: Excluded,
        depth: u32,
        remaining: u32,
    ) -> Result<Vec<PathNode>, TooManyPaths> {
        if depth > MAX_DEPTH {
            return Ok(Vec::new());
        }
        let mut found: Vec<usize> = (0..self.portals.len())
            .filter(|&i| {
                let p = &self.portals[i];
                !exclude.hides(p.piece, p.object)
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
            let words = virtual_view.map_words();
            if words > 0 {
                virtual_view.curved[2] = self.maps_of(&virtual_view, words);
            }
            let slot = self.push(virtual_view)?;
            let left = remaining - u32::from(portal.reflects());
            let excluded = Excluded::Piece(portal.piece);
            let children = self.children(&virtual_view, excluded, depth + 1, left)?;
            nodes.push(PathNode {
                portal: Some(i),
                excluded,
                view: virtual_view,
                slot,
                depth,
                children,
            });
        }
        Ok(nodes)
    }
}

/// The far plane of a camera view: where its clip matrix maps depth 1.
fn camera_far(view: &View) -> f32 {
    let inv = view.clip_from_world.inverse();
    let near = inv.project_point3(glam::Vec3::new(0.0, 0.0, 0.0));
    let far = inv.project_point3(glam::Vec3::new(0.0, 0.0, 1.0));
    (far - view.eye)
        .length()
        .max((near - view.eye).length() * 2.0)
}
