//! The portal paths of one frame, built once before anything is recorded: a
//! tree whose root is the camera's view and whose node at depth k is a path
//! of k portals, each with its virtual view. Recording walks this tree, and
//! every view in it gets a slot in the frame's view buffer.

use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::portal::{Kind, Portal, PortalTransform};
use super::probe::Probe;
use super::screen::ndc_rect;
use super::shaft::Shaft;
use super::view::View;
use super::MirrorCorrections;
use crate::scene::ReflectTechnique;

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
    /// A mirror seen in a curved reflector (and mirrors seen in it): the
    /// shaft its view shows, in the unfolded space of `view.pre`. What lies
    /// wholly outside it is neither placed nor drawn ([`Shaft`]).
    pub shaft: Option<Arc<Shaft>>,
}

/// What a view lies inside, for shaft culling.
#[derive(Debug, Clone)]
enum Inside {
    /// Nothing that bounds what the view sees.
    Nothing,
    /// The view is a curved reflector's, whose bounds these are.
    Reflector((Vec3, Vec3)),
    /// The view is seen through a mirror in a curved reflector (whose
    /// bounds these are).
    Shaft((Vec3, Vec3), Arc<Shaft>),
}

impl Inside {
    fn shaft(&self) -> Option<&Arc<Shaft>> {
        match self {
            Inside::Shaft(_, s) => Some(s),
            _ => None,
        }
    }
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
    /// Slots of placed vertices the views need: one per `interpolated` or
    /// `explosion` view, at its `placed`.
    pub placed_views: u32,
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

/// Where on its view's screen a path can show anything, in normalized
/// device coordinates: within the screen bounds of each portal on it, as
/// seen from the view before it (where those are known: from linear views).
/// Everything drawn for a path lies inside its last portal, which is seen
/// only through the portals before it, so a portal whose screen bounds miss
/// the window of the view that sees it changes no pixel: its path and what
/// lies beyond it are left out of the tree.
#[derive(Debug, Clone, Copy)]
struct Window {
    min: Vec2,
    max: Vec2,
    /// The slack applied to what is seen through it.
    margin: f32,
}

/// Slack around a portal's screen bounds before it counts as off its
/// window, in NDC: the bounds are projected here and the portal drawn on the
/// GPU, which may round differently. 1 % of the screen, far more than that
/// rounding (a pixel only covers what its centre sees, so no pixel-sized
/// slack is needed).
const WINDOW_MARGIN: f32 = 0.02;

impl Window {
    /// A root view's whole screen.
    const WHOLE: Window = Window {
        min: Vec2::splat(-1.0),
        max: Vec2::splat(1.0),
        margin: WINDOW_MARGIN,
    };

    /// The part of this window where `portal` can show in `view` (the view
    /// that sees it); None where it shows nowhere. Unchanged where its
    /// screen bounds are unknown. `texels`: the side of the image a texture
    /// mirror's reflection is drawn into, where `portal` is one.
    fn through(self, view: &View, portal: &Portal, texels: Option<u32>) -> Option<Window> {
        let Some((lo, hi)) = ndc_rect(view, portal.bounds) else {
            return Some(self);
        };
        let min = self.min.max(lo - self.margin);
        let max = self.max.min(hi + self.margin);
        // A texture mirror samples its image bilinearly: a texel past the
        // mirror's bounds still shows, so what lies beyond it is kept two
        // texels (an NDC width of 2 / side each) further out.
        let margin = texels.map_or(self.margin, |n| self.margin.max(4.0 / n.max(1) as f32));
        (min.x < max.x && min.y < max.y).then_some(Window { min, max, margin })
    }
}

/// How a path tree is bounded.
#[derive(Debug, Clone, Copy)]
pub struct TreeOptions {
    /// Most paths (see [`MAX_PATHS`]).
    pub limit: u32,
    /// How far the boxes of the shafts that bound what a mirror seen in a
    /// curved reflector shows are grown ([`Shaft::between`]): the
    /// subdivided scene's longest edge, since its chords can reach that far
    /// past a curve.
    pub shaft_margin: f32,
    /// How much further a curved reflector's box is grown for its shafts:
    /// how far outside its triangles its programs may find a reflection
    /// point (`curved::reflection_point_slack`).
    pub reflector_margin: f32,
}

/// Too many paths: how many were found before counting stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooManyPaths(pub u32);

impl PathTree {
    /// Follows `portals` from `camera` (of a frame of `size` pixels) up to
    /// `bounces` deep. Fails when the tree would have more than
    /// `options.limit` paths.
    pub fn build(
        portals: &[Portal],
        probes: &[Probe],
        camera: View,
        size: (u32, u32),
        bounces: u32,
        corrections: MirrorCorrections,
        options: TreeOptions,
    ) -> Result<PathTree, TooManyPaths> {
        let mut views = vec![camera];
        let mut builder = Builder {
            portals,
            corrections,
            views: &mut views,
            size,
            map_words: 0,
            maps: Vec::new(),
            placed_views: 0,
            options,
        };
        let children = builder.children(
            &camera,
            Excluded::Nothing,
            1,
            bounces,
            Window::WHOLE,
            &Inside::Nothing,
        )?;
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
                let children = builder.children(
                    &view,
                    excluded,
                    1,
                    remaining,
                    Window::WHOLE,
                    &Inside::Nothing,
                )?;
                six.push(PathNode {
                    portal: None,
                    excluded,
                    view,
                    slot,
                    depth: 0,
                    children,
                    shaft: None,
                });
            }
            faces.push(six);
        }
        let (map_words, placed_views) = (builder.map_words, builder.placed_views);
        Ok(PathTree {
            map_words,
            placed_views,
            root: PathNode {
                portal: None,
                excluded: Excluded::Nothing,
                view: camera,
                slot: 0,
                depth: 0,
                children,
                shaft: None,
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
    /// The frame's size in pixels (a texture mirror's image without a
    /// resolution of its own has it).
    size: (u32, u32),
    map_words: u64,
    /// The explosion maps laid out so far: what each was made for, and its
    /// first word.
    maps: Vec<(MapKey, u32)>,
    /// Placed-vertex slots handed out so far.
    placed_views: u32,
    /// The path limit and the shafts' margins.
    options: TreeOptions,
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

    /// What the virtual view of `portal`, seen in `view` (which lies
    /// `inside`), lies inside: a curved reflector's view is its reflector's;
    /// a mirror seen in it bounds what its view shows by the shaft from the
    /// reflector through the mirror, and a mirror seen beyond it by that
    /// shaft and its own (a point shown there lies on a ray through both).
    /// Only mirrors are followed in a curved view; anything else bounds
    /// nothing.
    fn inside(&self, view: &View, inside: &Inside, portal: &Portal) -> Inside {
        let through = |(lo, hi): (Vec3, Vec3)| {
            let grown = Vec3::splat(self.options.reflector_margin);
            Shaft::between(
                (lo - grown, hi + grown),
                Shaft::moved(view.pre, portal.bounds),
                self.options.shaft_margin,
            )
        };
        // A curved portal is followed only from a linear view and a mirror
        // in a curved view gives a curved view again, so every view below
        // is a curved one.
        match (portal.transform, inside) {
            (PortalTransform::Curved(_), _) => Inside::Reflector(portal.bounds),
            (PortalTransform::Reflect { .. }, Inside::Reflector(reflector)) => through(*reflector)
                .map_or(Inside::Nothing, |s| Inside::Shaft(*reflector, Arc::new(s))),
            (PortalTransform::Reflect { .. }, Inside::Shaft(reflector, s)) => {
                let both = through(*reflector).map_or_else(|| s.clone(), |t| Arc::new(s.and(&t)));
                Inside::Shaft(*reflector, both)
            }
            _ => Inside::Nothing,
        }
    }

    /// Gives `view` the next slot of the view buffer.
    fn push(&mut self, view: View) -> Result<u32, TooManyPaths> {
        let slot = self.views.len() as u32;
        if slot > self.options.limit {
            return Err(TooManyPaths(slot));
        }
        self.views.push(view);
        Ok(slot)
    }

    /// The portals `view` sees, nearest first, with their subtrees: not
    /// what `exclude` leaves out (a portal never shows itself), facing the eye
    /// (paths that meet a one-sided portal's back are pruned), at least
    /// partly on the kept side of the view's clip plane, and inside the view
    /// volume and the `window` the view shows through (see [`Window`]). A
    /// reflection needs one of the `remaining` bounces; a refraction needs
    /// none; no path is longer than [`MAX_DEPTH`].
    fn children(
        &mut self,
        view: &View,
        exclude: Excluded,
        depth: u32,
        remaining: u32,
        window: Window,
        inside: &Inside,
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
                    && inside
                        .shaft()
                        .is_none_or(|s| s.may_hold(view.pre, p.bounds))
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
            let texels = (portal.technique == Kind::Reflect(ReflectTechnique::Texture))
                .then(|| portal.resolution.unwrap_or(self.size.0.min(self.size.1)));
            let Some(seen) = window.through(view, portal, texels) else {
                continue;
            };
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
            if virtual_view.program.places_first() {
                virtual_view.placed = self.placed_views;
                self.placed_views += 1;
            }
            let slot = self.push(virtual_view)?;
            let left = remaining - u32::from(portal.reflects());
            let excluded = Excluded::Piece(portal.piece);
            let within = self.inside(view, inside, portal);
            let children =
                self.children(&virtual_view, excluded, depth + 1, left, seen, &within)?;
            nodes.push(PathNode {
                portal: Some(i),
                excluded,
                view: virtual_view,
                slot,
                depth,
                children,
                shaft: within.shaft().cloned(),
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

#[cfg(test)]
mod tests {
    use glam::{Mat4, Vec3};

    use super::*;
    use crate::render::portal::PortalTransform;
    use crate::scene::{Camera, ReflectTechnique};

    /// A stencil mirror facing `normal` through `point`, spanning `lo`..`hi`.
    fn mirror(piece: usize, point: Vec3, normal: Vec3, lo: Vec3, hi: Vec3) -> Portal {
        Portal {
            object: piece,
            piece,
            transform: PortalTransform::Reflect { point, normal },
            weight: Vec3::splat(0.9),
            technique: Kind::Reflect(ReflectTechnique::Stencil),
            two_sided: false,
            camera_only: false,
            internal: None,
            bounds: (lo, hi),
            resolution: None,
        }
    }

    fn depths(portals: &[Portal]) -> Vec<Vec<usize>> {
        let camera = Camera {
            eye: Vec3::ZERO,
            target: Vec3::new(0.0, 0.0, -1.0),
            up: Vec3::Y,
            fov_y: 60.0,
            near: 0.1,
            far: 100.0,
        };
        let view = View::camera(&camera, 1.0);
        let tree = PathTree::build(
            portals,
            &[],
            view,
            (320, 320),
            2,
            MirrorCorrections::default(),
            TreeOptions {
                limit: 100,
                shaft_margin: 0.0,
                reflector_margin: 0.0,
            },
        )
        .unwrap();
        let mut out = vec![Vec::new(); 2];
        for a in &tree.root.children {
            out[0].push(a.portal.unwrap());
            for b in &a.children {
                out[1].push(b.portal.unwrap());
            }
        }
        out
    }

    #[test]
    fn a_mirror_seen_beside_the_mirror_it_would_show_in_is_left_out() {
        let back = Vec3::new(0.0, 0.0, 1.0);
        // A small mirror ahead, in the middle of the screen, and two behind
        // the camera facing it: one whose image lies inside it, one whose
        // image lies beside it in the reflected view (in that view's volume,
        // facing its eye, but off the small mirror's part of the screen).
        let ahead = mirror(
            0,
            Vec3::new(0.0, 0.0, -5.0),
            back,
            Vec3::new(-0.5, -0.5, -5.0),
            Vec3::new(0.5, 0.5, -5.0),
        );
        let behind = |piece, x0: f32, x1: f32| {
            mirror(
                piece,
                Vec3::new(0.0, 0.0, 1.0),
                -back,
                Vec3::new(x0, -0.5, 1.0),
                Vec3::new(x1, 0.5, 1.0),
            )
        };
        let inside = behind(1, -0.2, 0.2);
        let beside = behind(2, 3.0, 4.0);
        assert_eq!(depths(&[ahead, inside, beside]), [vec![0], vec![1]]);
        // A texture mirror samples its image bilinearly: with 8 texels a
        // side, one texel is a quarter of the screen, and the image beside
        // it (0.3 of the screen's half-width away) is kept.
        let coarse = Portal {
            technique: Kind::Reflect(ReflectTechnique::Texture),
            resolution: Some(8),
            ..ahead
        };
        assert_eq!(depths(&[coarse, inside, beside]), [vec![0], vec![1, 2]]);
        // Widened until its image reaches into the small mirror, it is kept.
        let overlapping = behind(2, 0.3, 4.0);
        assert_eq!(depths(&[ahead, overlapping]), [vec![0], vec![1]]);
    }

    #[test]
    fn a_mirror_outside_the_shaft_a_curved_reflector_sees_through_a_mirror_is_left_out() {
        use crate::render::view::CurvedReflector;
        // A curved reflector at the origin, seen by a camera on +z; a mirror
        // M1 in the plane x = 4 facing it; two small mirrors at x = -2, M2 on
        // the axis and M3 far off to the side. Through M1 (unfolded: x' = 8
        // - x = 10) M2 lies in the shaft of rays from the reflector through
        // M1, M3 (at y = 20) does not: no ray from the reflector through M1
        // reaches it, though the reflector sees it directly.
        let reflector = Portal {
            object: 0,
            piece: 0,
            transform: PortalTransform::Curved(CurvedReflector {
                centre: Vec3::ZERO,
                near: 0.9,
                far: 40.0,
                first: 0,
                count: 12,
                map_size: 64,
            }),
            weight: Vec3::splat(0.9),
            technique: Kind::Reflect(ReflectTechnique::Explosion),
            two_sided: false,
            camera_only: false,
            internal: None,
            bounds: (Vec3::splat(-0.5), Vec3::splat(0.5)),
            resolution: None,
        };
        let x = Vec3::X;
        let m1 = mirror(
            1,
            Vec3::new(4.0, 0.0, 0.0),
            -x,
            Vec3::new(4.0, -1.0, -1.0),
            Vec3::new(4.0, 1.0, 1.0),
        );
        let small = |piece, y: f32| {
            let (lo, hi) = (
                Vec3::new(-2.0, y - 0.5, -0.5),
                Vec3::new(-2.0, y + 0.5, 0.5),
            );
            mirror(piece, Vec3::new(-2.0, y, 0.0), x, lo, hi)
        };
        let (m2, m3) = (small(2, 0.0), small(3, 20.0));
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 10.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 60.0,
            near: 0.1,
            far: 100.0,
        };
        let options = TreeOptions {
            limit: 1000,
            shaft_margin: 0.01,
            reflector_margin: 0.0,
        };
        let portals = [reflector, m1, m2, m3];
        let view = View::camera(&camera, 1.0);
        let tree = PathTree::build(
            &portals,
            &[],
            view,
            (320, 320),
            3,
            MirrorCorrections::default(),
            options,
        )
        .unwrap();
        let curved = tree
            .root
            .children
            .iter()
            .find(|n| n.portal == Some(0))
            .unwrap();
        let seen = |node: &PathNode| {
            node.children
                .iter()
                .map(|c| c.portal.unwrap())
                .collect::<Vec<_>>()
        };
        // Directly, the reflector sees all three mirrors, and bounds nothing.
        assert_eq!(seen(curved).len(), 3, "{:?}", seen(curved));
        assert!(curved.shaft.is_none());
        let through_m1 = curved
            .children
            .iter()
            .find(|n| n.portal == Some(1))
            .unwrap();
        assert!(through_m1.shaft.is_some());
        assert!(seen(through_m1).contains(&2), "{:?}", seen(through_m1));
        assert!(!seen(through_m1).contains(&3), "{:?}", seen(through_m1));
        // Past M2 the shaft through M1 still bounds what is seen, and the
        // one through M2 narrows it; past a mirror the camera sees directly
        // (a linear view) there is none.
        let through_m2 = through_m1
            .children
            .iter()
            .find(|n| n.portal == Some(2))
            .unwrap();
        let (outer, inner) = (
            through_m1.shaft.as_ref().unwrap(),
            through_m2.shaft.as_ref().unwrap(),
        );
        let far_off = (Vec3::new(10.0, 20.0, 0.0), Vec3::new(10.0, 21.0, 0.0));
        assert!(!outer.may_hold(Mat4::IDENTITY, far_off));
        assert!(!inner.may_hold(Mat4::IDENTITY, far_off));
        // M2 lies at x' = 10 unfolded (|y|, |z| ≤ 0.5). A box there beside
        // it, at y = 2, is still in the shaft through M1 (which reaches
        // y ≈ 3.6 at x' = 10) but not beyond M2.
        let beside = (Vec3::new(10.0, 2.0, 0.0), Vec3::new(10.0, 2.5, 0.0));
        assert!(outer.may_hold(Mat4::IDENTITY, beside));
        assert!(!inner.may_hold(Mat4::IDENTITY, beside));
        for direct in tree.root.children.iter().filter(|n| n.portal != Some(0)) {
            assert!(direct.shaft.is_none());
        }
    }
}
