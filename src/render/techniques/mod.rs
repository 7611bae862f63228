//! One file per reflection / refraction technique. Each implements
//! [`Technique`]: it owns its pipelines and its per-frame targets, and
//! records its steps at three points of a frame — offscreen passes before
//! the main pass, then inside the main pass before and after the real scene.
//! The stencil recursion through portal paths (`interreflection.rs`) is
//! shared: every portal whose [`Role`] is `Portal` is drawn by it.
//!
//! Adding a technique: its file here, its shader folder, its variant in
//! `scene/technique.rs`, and one line in [`Techniques::new`]
//! (see `docs/adding-a-technique.md`).
//!
//! Every technique of the scene format is here: planar mirrors (`stencil`,
//! `stencil-erase`, `texture`), planar refractors (`virtual-eye`, `exact`),
//! cube maps (`envmap`, `envmap-vertex`, `envmap-pixel`) and curved
//! reflectors by virtual objects (`facets`, `interpolated`, `explosion`).

pub mod curved;
pub mod envmap;
pub mod interreflection;
pub mod planar_refraction;
pub mod stencil;
pub mod stencil_erase;
pub mod texture;

use std::any::Any;
use std::cell::RefCell;
use std::sync::Arc;

use ash::vk;
use glam::Vec4;

use super::draw::Recorder;
use super::paths::{PathNode, PathTree};
use super::pipelines::Layouts;
use super::portal::{Kind, Portal};
use super::probe::Probe;
use super::resources::Piece;
use super::resources::SceneResources;
use crate::error::Result;
use crate::gpu::Context;

/// What a piece of the scene is in the camera's own region of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Ordinary geometry, shaded.
    Real,
    /// A portal the stencil recursion draws (mark, fill, recurse, surface).
    Portal,
    /// A portal whose region a technique finished before the real scene
    /// (`stencil-erase`): neither its depth nor its colour is drawn again.
    Finished,
    /// A portal its technique draws itself after the real scene, with an
    /// ordinary depth test (`texture`: with a shader of its own).
    Custom,
}

/// What every step of a frame may read.
#[derive(Clone, Copy)]
pub struct Frame<'a> {
    /// Records into the current render target.
    pub rec: Recorder<'a>,
    /// The root of the path tree: the camera's own view.
    pub camera: &'a PathNode,
    /// The whole path tree (with the cube faces of the probes).
    pub tree: &'a PathTree,
    /// Every probe of the scene (objects drawn through a cube map).
    pub probes: &'a [Probe],
    /// Every portal of the scene.
    pub portals: &'a [Portal],
    /// The role of each piece in the camera's region (see [`decide_roles`]).
    pub roles: &'a [Role],
    /// Colour of rays that hit nothing; alpha 1 (or, in a cube map, the
    /// distance it stores for them: far).
    pub background: Vec4,
    /// What the frame drew, filled in as it is recorded.
    pub stats: &'a RefCell<FrameStats>,
    /// `render.bounces` in force.
    pub bounces: u32,
    /// Per probe: whether its cube map is kept from an earlier frame of these
    /// targets, which drew the same faces (same views and paths, nothing
    /// else changed in the renderer), and so is not drawn again.
    pub kept_cubes: &'a [bool],
}

impl Frame<'_> {
    /// Counts one drawn portal path of length `depth` (0: the camera's own view).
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

    /// The portal of a (non-root) node.
    pub fn portal(&self, node: &PathNode) -> Option<&Portal> {
        node.portal.map(|i| &self.portals[i])
    }
}

/// What one frame drew: portal paths per depth, and draw calls.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// `paths[k]` = portal paths of length k + 1 whose region was drawn.
    pub paths: Vec<u32>,
    /// Draw calls recorded (scene pieces and full-screen passes).
    pub draws: u32,
}

impl FrameStats {
    /// Paths of every length.
    pub fn total_paths(&self) -> u32 {
        self.paths.iter().sum()
    }
}

/// One technique: its pipelines, its targets and its steps. Each step gets
/// a node of the camera's level of the path tree whose portal it draws.
pub trait Technique {
    /// Whether it draws portals of this scene-format technique.
    fn handles(&self, kind: Kind) -> bool;

    /// The role its portals take where the camera sees them.
    fn role(&self, bounces: u32) -> Role;

    /// Its targets for one frame slot of `extent`, for `portals` and
    /// `probes` (those it draws, with their indices in the renderer's lists).
    fn targets(
        &self,
        _ctx: &Arc<Context>,
        _portals: &[(usize, &Portal)],
        _probes: &[(usize, &Probe)],
        _extent: vk::Extent2D,
    ) -> Result<Option<Box<dyn Any>>> {
        Ok(None)
    }

    /// Once per frame, before the main pass (after the per-portal steps).
    fn frame_offscreen(&self, _frame: &Frame, _targets: Option<&dyn Any>) {}

    /// Once per frame, in the main pass after the per-portal steps.
    fn frame_after_scene(&self, _frame: &Frame, _targets: Option<&dyn Any>) {}

    /// Passes before the main pass (offscreen images).
    fn offscreen(&self, _frame: &Frame, _node: &PathNode, _targets: Option<&dyn Any>) {}

    /// In the main pass, before the real scene.
    fn before_scene(&self, _frame: &Frame, _node: &PathNode, _targets: Option<&dyn Any>) {}

    /// In the main pass, after the real scene and its stencil regions.
    fn after_scene(&self, _frame: &Frame, _node: &PathNode, _targets: Option<&dyn Any>) {}
}

/// The registered techniques.
pub struct Techniques {
    list: Vec<Box<dyn Technique>>,
}

impl Techniques {
    /// Builds the pipelines of every technique the scene can use
    /// (`pipelines.needs`); the others are not registered, as nothing of
    /// theirs can be drawn.
    pub fn new(
        ctx: &Arc<Context>,
        resources: &SceneResources,
        layouts: &Layouts,
    ) -> Result<Techniques> {
        let needs = layouts.needs;
        // The registration lines: one per technique.
        let mut list: Vec<Box<dyn Technique>> = vec![
            Box::new(stencil::StencilMirror),
            Box::new(stencil_erase::StencilErase),
            Box::new(texture::Texture::new(ctx, resources, layouts)?),
        ];
        if needs.refraction {
            list.push(Box::new(planar_refraction::PlanarRefraction::new(
                ctx, resources, layouts,
            )?));
        }
        // Before envmap: a cube map can see a curved reflector, whose
        // explosion maps must be written before any view reads them.
        if needs.curved {
            list.push(Box::new(curved::Curved::new(ctx, layouts)?));
        }
        if needs.cube_maps {
            list.push(Box::new(envmap::Envmap::new(ctx, resources, layouts)?));
        }
        Ok(Techniques { list })
    }

    /// The techniques, in registration order (the order of their steps
    /// within each point of a frame).
    pub fn iter(&self) -> impl Iterator<Item = &dyn Technique> {
        self.list.iter().map(|t| t.as_ref())
    }

    /// The index of the technique that draws `kind`.
    pub fn index_of(&self, kind: Kind) -> Option<usize> {
        self.list.iter().position(|t| t.handles(kind))
    }

    /// The technique at `index`.
    pub fn get(&self, index: usize) -> Option<&dyn Technique> {
        self.list.get(index).map(|t| t.as_ref())
    }
}

/// The one place a frame decides what each piece is in the camera's region:
/// a portal the camera sees takes its technique's role, a probe is drawn by
/// its technique; every other piece (including portals the camera does not
/// see) is real.
pub fn decide_roles(
    tree: &PathTree,
    portals: &[Portal],
    techniques: &Techniques,
    probes: &[Probe],
    pieces: &[Piece],
    bounces: u32,
) -> Vec<Role> {
    let mut roles = vec![Role::Real; pieces.len()];
    // A probe is drawn by its technique wherever the camera sees it — if
    // this frame has it (with virtual scenes off, the tree has no probes
    // and their objects are ordinary geometry).
    for probe in probes.iter().take(tree.probes.len()) {
        if techniques.index_of(probe.technique).is_some() {
            for (role, _) in roles
                .iter_mut()
                .zip(pieces)
                .filter(|(_, p)| p.object == probe.object)
            {
                *role = Role::Custom;
            }
        }
    }
    for node in &tree.root.children {
        let Some(portal) = node.portal.map(|i| &portals[i]) else {
            continue;
        };
        let role = techniques
            .index_of(portal.technique)
            .and_then(|t| techniques.get(t))
            .map_or(Role::Portal, |t| t.role(bounces));
        roles[portal.piece] = role;
    }
    roles
}
