//! The renderer: GPU resources built once per scene; per frame, the path
//! tree of portals is built, then every technique's offscreen passes, the
//! main pass with its stencil regions, and the encode and readback are
//! recorded (see `docs/architecture.md`).

pub mod draw;
mod encode;
mod frame;
mod gpu_data;
pub mod layouts;
pub mod paths;
pub mod pipelines;
pub mod portal;
pub mod probe;
pub mod resources;
pub mod state;
mod targets;
pub mod techniques;
pub mod timing;
pub mod view;

use std::sync::Arc;

use ash::vk;
use glam::Vec3;
use image::RgbImage;

use encode::Encoder;
pub use frame::begin_rendering;
pub use gpu_data::Push;
use paths::{PathTree, TooManyPaths, MAX_PATHS};
use pipelines::Pipelines;
use portal::{Kind, Portal, PortalTransform};
use probe::Probe;
use resources::{Piece, SceneResources};
use targets::FrameTargets;
pub use techniques::FrameStats;
use techniques::Techniques;
pub use view::{View, NO_CLIP};

use crate::error::{Error, Result};
use crate::gpu::commands::submit_once;
use crate::gpu::validation::validation_requested_by_env;
use crate::gpu::{Context, ContextOptions, ImageDesc, ValidationCounts};
use crate::scene::{self, Camera, ReflectTechnique, RefractTechnique, Scene};

/// How to create a [`Renderer`].
#[derive(Debug, Clone, Default)]
pub struct RenderOptions {
    /// Turn on the Khronos validation layer (also on when `MIRAGE_VALIDATION=1`).
    pub validation: bool,
    /// Device index or name substring (else `MIRAGE_DEVICE`, else a discrete GPU).
    pub device: Option<String>,
}

/// The two corrections every virtual scene needs, switchable to show that each
/// is needed (tests and demonstrations; both are on by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MirrorCorrections {
    /// Clip real geometry behind the mirror plane out of the virtual scene.
    pub clip_plane: bool,
    /// Flip the front face, since the reflection matrix has determinant −1.
    pub flip_winding: bool,
    /// Bend rays at refractors; off, a refractor shows what lies straight
    /// behind it (the baseline an approximate refraction must beat).
    pub refraction_bending: bool,
}

impl Default for MirrorCorrections {
    fn default() -> Self {
        MirrorCorrections {
            clip_plane: true,
            flip_winding: true,
            refraction_bending: true,
        }
    }
}

/// Renders one scene, headless, as often as asked.
pub struct Renderer {
    ctx: Arc<Context>,
    resources: SceneResources,
    pipelines: Pipelines,
    techniques: Techniques,
    encoder: Encoder,
    /// Per frame in flight: its targets, and whether they must be remade
    /// before use (set while another frame may still be using them).
    slots: Vec<Slot>,
    camera: Camera,
    background: Vec3,
    bounces: u32,
    /// What can be drawn: one piece per object, plus the pieces that
    /// triangle-range portals split off.
    pieces: Vec<Piece>,
    portals: Vec<Portal>,
    /// Objects drawn through a cube map.
    probes: Vec<Probe>,
    corrections: MirrorCorrections,
    /// Whether portals show their virtual scenes at all (off: every portal
    /// is drawn as ordinary geometry, the baseline of `mirage bench`).
    portals_on: bool,
    size: (u32, u32),
    stats: FrameStats,
}

#[derive(Default)]
struct Slot {
    targets: Option<FrameTargets>,
    stale: bool,
}

impl Renderer {
    /// Creates a Vulkan context and uploads `scene`.
    pub fn new(scene: &Scene, options: &RenderOptions) -> Result<Renderer> {
        let ctx = Context::new(&ContextOptions {
            validation: options.validation || validation_requested_by_env(),
            device: options.device.clone(),
            window: None,
        })?;
        Renderer::with_context(ctx, scene)
    }

    /// Uploads `scene` to an existing context.
    pub fn with_context(ctx: Arc<Context>, scene: &Scene) -> Result<Renderer> {
        let mut portals = portal::planar_mirrors(scene);
        let mirrors = portals.len();
        portals.extend(portal::planar_refractors(scene));
        scene::check_bounces(scene.render.bounces, mirrors)
            .map_err(|m| Error::input(&scene.source, "render.bounces", m))?;
        let resources = SceneResources::new(&ctx, scene)?;
        let pipelines = Pipelines::new(&ctx, &resources)?;
        let techniques = Techniques::new(&ctx, &resources, &pipelines)?;
        let encoder = Encoder::new(&ctx, ImageDesc::output_target(1, 1).format)?;
        techniques::announce_fallbacks(scene);
        Ok(Renderer {
            ctx,
            pieces: resources.objects.clone(),
            resources,
            pipelines,
            techniques,
            encoder,
            slots: vec![Slot::default()],
            camera: scene.camera,
            background: scene.render.background,
            bounces: scene.render.bounces,
            portals,
            probes: probe::probes(scene),
            corrections: MirrorCorrections::default(),
            portals_on: true,
            size: (scene.render.width, scene.render.height),
            stats: FrameStats::default(),
        })
    }

    /// The Vulkan context.
    pub fn context(&self) -> &Arc<Context> {
        &self.ctx
    }

    /// Validation message counts of this renderer's context.
    pub fn validation(&self) -> Arc<ValidationCounts> {
        self.ctx.validation()
    }

    /// Replaces the camera for later frames.
    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = camera;
    }

    /// Changes the output size for later frames.
    pub fn set_size(&mut self, width: u32, height: u32) {
        self.size = (width, height);
    }

    /// Changes the most mirror reflections per path for later frames.
    pub fn set_bounces(&mut self, bounces: u32) -> Result<()> {
        scene::check_bounces(bounces, self.mirror_count())
            .map_err(|m| Error::Usage(format!("bounces = {m}")))?;
        self.bounces = bounces;
        Ok(())
    }

    /// Turns every virtual scene (mirrors and refractors) on or off for later
    /// frames; off, reflectors and refractors show their local colour only.
    pub fn set_virtual_scenes(&mut self, on: bool) {
        self.portals_on = on;
    }

    /// Switches the virtual-scene corrections (see [`MirrorCorrections`]).
    pub fn set_mirror_corrections(&mut self, corrections: MirrorCorrections) {
        self.corrections = corrections;
    }

    /// GPU milliseconds of each pass of [`timing::PASSES`] in the last frame
    /// recorded in `slot` (call only once that frame's work has finished).
    pub fn pass_times(&self, slot: usize) -> Option<Vec<f64>> {
        let targets = self.slots.get(slot)?.targets.as_ref()?;
        targets
            .timer
            .as_ref()
            .filter(|_| targets.timed.get())
            .and_then(|t| t.read())
    }

    /// How many frames may be in flight at once (each gets its own targets).
    /// Call only while no frame is in flight.
    pub fn set_frames_in_flight(&mut self, frames: usize) {
        self.slots.resize_with(frames.max(1), Slot::default);
    }

    /// The planar mirrors: (object index, technique, `reflect.resolution`).
    pub fn mirrors(&self) -> Vec<(usize, ReflectTechnique, Option<u32>)> {
        self.portals
            .iter()
            .filter_map(|m| match m.technique {
                Kind::Reflect(t) => Some((m.object, t, m.resolution)),
                Kind::Refract(_) => None,
            })
            .collect()
    }

    /// The planar refractors: (object index, technique, `ior`).
    pub fn refractors(&self) -> Vec<(usize, RefractTechnique, f32)> {
        self.portals
            .iter()
            .filter_map(|p| match (p.technique, p.transform) {
                (Kind::Refract(t), PortalTransform::Refract { ior, .. }) => {
                    Some((p.object, t, ior))
                }
                _ => None,
            })
            .collect()
    }

    /// Changes one planar refractor's technique and index of refraction for
    /// later frames (the reference tracer keeps the scene's `ior`).
    pub fn set_refractor(&mut self, object: usize, technique: RefractTechnique, ior: f32) {
        let mut changed = false;
        for p in self.portals.iter_mut().filter(|p| p.object == object) {
            if let Kind::Refract(old) = p.technique {
                changed |= old != technique;
                p.technique = Kind::Refract(technique);
            }
            if let PortalTransform::Refract { ior: old, .. } = &mut p.transform {
                *old = ior;
            }
        }
        if changed {
            self.remake_targets(); // another technique may need other targets
        }
    }

    /// The objects drawn through a cube map: (object index, technique, cube
    /// face size, `ior`).
    pub fn probes(&self) -> Vec<(usize, Kind, u32, f32)> {
        self.probes
            .iter()
            .map(|p| (p.object, p.technique, p.resolution, p.ior))
            .collect()
    }

    /// Changes a cube-map object's technique (within its kind: a refractor
    /// stays a refractor), face size and `ior` for later frames.
    pub fn set_probe(&mut self, object: usize, technique: Kind, resolution: u32, ior: f32) {
        let mut remake = false;
        for p in self.probes.iter_mut().filter(|p| p.object == object) {
            let same_kind = matches!(
                (p.technique, technique),
                (Kind::Reflect(_), Kind::Reflect(_)) | (Kind::Refract(_), Kind::Refract(_))
            );
            if same_kind {
                remake |= p.resolution != resolution.max(1);
                p.technique = technique;
            }
            p.resolution = resolution.max(1);
            p.ior = ior;
        }
        if remake {
            self.remake_targets(); // the cube map's size changed
        }
    }

    /// Draws every planar refractor with `technique` in later frames.
    pub fn set_planar_refraction(&mut self, technique: RefractTechnique) {
        for p in &mut self.portals {
            if let Kind::Refract(_) = p.technique {
                p.technique = Kind::Refract(technique);
            }
        }
        self.remake_targets();
    }

    /// Whether the scene has planar refractors.
    pub fn has_planar_refractors(&self) -> bool {
        self.portals
            .iter()
            .any(|p| matches!(p.technique, Kind::Refract(_)))
    }

    /// Changes one planar mirror's technique and texture resolution for later frames.
    pub fn set_mirror(
        &mut self,
        object: usize,
        technique: ReflectTechnique,
        resolution: Option<u32>,
    ) {
        let mut changed = false;
        let kind = Kind::Reflect(technique);
        for m in self.portals.iter_mut().filter(|m| m.object == object) {
            if let Kind::Reflect(_) = m.technique {
                changed |= (m.technique, m.resolution) != (kind, resolution);
                (m.technique, m.resolution) = (kind, resolution);
            }
        }
        if changed {
            self.remake_targets(); // texture mirrors need (or no longer need) their images
        }
    }

    /// The most mirror reflections per path of later frames.
    pub fn bounces(&self) -> u32 {
        self.bounces
    }

    /// What the last frame drew (mirror paths per depth, draw calls).
    pub fn last_frame_stats(&self) -> &FrameStats {
        &self.stats
    }

    /// How many planar mirrors there are (the count the bounce limit is for).
    fn mirror_count(&self) -> usize {
        self.portals
            .iter()
            .filter(|p| matches!(p.technique, Kind::Reflect(_)))
            .count()
    }

    /// Whether the scene has planar mirrors.
    pub fn has_planar_mirrors(&self) -> bool {
        self.portals
            .iter()
            .any(|p| matches!(p.technique, Kind::Reflect(_)))
    }

    /// Makes triangles `triangles` of object `object` a planar mirror of
    /// their own, drawn with `technique` and weighted by the object's
    /// material `reflectance`; the rest of the object stays ordinary
    /// geometry. The triangles must lie in one plane.
    pub fn add_triangle_mirror(
        &mut self,
        scene: &Scene,
        object: usize,
        triangles: std::ops::Range<usize>,
        technique: ReflectTechnique,
    ) -> Result<()> {
        let mut mirror = portal::triangle_mirror(scene, object, triangles.clone(), technique)?;
        scene::check_bounces(self.bounces, self.mirror_count() + 1)
            .map_err(|m| Error::Usage(format!("bounces = {m}")))?;
        let whole = self.resources.objects[object];
        let taken: Vec<usize> = self.portals.iter().map(|p| p.piece).collect();
        mirror.piece = portal::split_piece(&mut self.pieces, whole, triangles.clone(), &taken)
            .ok_or_else(|| {
                Error::Usage(format!(
                    "object {object}: triangles {triangles:?} already belong to another portal"
                ))
            })?;
        self.portals.push(mirror);
        self.remake_targets();
        Ok(())
    }

    /// Draws every planar mirror with `technique` in later frames.
    pub fn set_planar_technique(&mut self, technique: ReflectTechnique) {
        for mirror in &mut self.portals {
            if let Kind::Reflect(_) = mirror.technique {
                mirror.technique = Kind::Reflect(technique);
            }
        }
        self.remake_targets(); // texture mirrors need (or no longer need) their images
    }

    /// Renders one frame without reading it back and returns how long it took,
    /// from the start of recording to the GPU's fence (for `mirage bench`).
    pub fn time_frame(&mut self) -> Result<std::time::Duration> {
        let start = std::time::Instant::now();
        let (tree, targets) = self.prepare(0)?;
        let result = submit_once(&self.ctx, "rendering a frame", |cmd| {
            Ok(self.record_frame(cmd, &targets, &tree, true))
        });
        let elapsed = start.elapsed();
        self.slots[0].targets = Some(targets);
        result.map(|stats| {
            self.stats = stats;
            elapsed
        })
    }

    /// Records one frame into `cmd` for presentation and returns the 8-bit
    /// output image (left in TRANSFER_SRC_OPTIMAL) and its size. The caller
    /// submits `cmd` and waits for it before recording the next frame or
    /// dropping the renderer.
    pub fn record_for_present(
        &mut self,
        cmd: vk::CommandBuffer,
        slot: usize,
    ) -> Result<(vk::Image, vk::Extent2D)> {
        let (tree, targets) = self.prepare(slot)?;
        self.stats = self.record_frame(cmd, &targets, &tree, false);
        let output = (targets.output.handle(), targets.extent());
        self.slots[slot].targets = Some(targets);
        Ok(output)
    }

    /// The path tree of the next frame, and the targets of `slot` with its
    /// views written. The slot's previous frame must have completed.
    fn prepare(&mut self, slot: usize) -> Result<(PathTree, FrameTargets)> {
        let tree = self.plan()?;
        let mut targets = self.take_targets(slot, tree.views.len())?;
        let written = targets.views.write(&tree.views);
        match written {
            Ok(()) => Ok((tree, targets)),
            Err(e) => {
                self.slots[slot].targets = Some(targets);
                Err(e)
            }
        }
    }

    /// Every portal path the camera's view leads to, up to the bounces.
    fn plan(&self) -> Result<PathTree> {
        let (width, height) = self.size;
        let camera = View::camera(&self.camera, width as f32 / height.max(1) as f32);
        let bounces = self.bounces;
        let (portals, probes) = if self.portals_on {
            (&self.portals[..], &self.probes[..])
        } else {
            (&[][..], &[][..])
        };
        PathTree::build(portals, probes, camera, bounces, self.corrections, MAX_PATHS).map_err(
            |TooManyPaths(_)| {
                Error::Usage(format!(
                    "bounces = {bounces}: the mirrors in view make more than {MAX_PATHS} mirror paths per frame \
                     (the count grows exponentially when three or more mirrors see each other); lower the bounces"
                ))
            },
        )
    }

    /// Marks every slot's targets for remaking at its next use (another
    /// frame may still be using them now).
    fn remake_targets(&mut self) {
        for slot in &mut self.slots {
            slot.stale = true;
        }
    }

    /// The targets of `slot` for the current size with room for `views`
    /// views, made or remade as needed. The slot's previous frame must have
    /// completed.
    fn take_targets(&mut self, slot: usize, views: usize) -> Result<FrameTargets> {
        let (width, height) = self.size;
        let max = self.ctx.limits().max_image_dimension2_d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(Error::Usage(format!(
                "{width}x{height}: width and height must be between 1 and this device's maximum image size {max}"
            )));
        }
        let slot = self
            .slots
            .get_mut(slot)
            .ok_or(Error::Usage(format!("no frame slot {slot}")))?;
        let fits = slot
            .targets
            .as_ref()
            .is_some_and(|t| t.extent() == vk::Extent2D { width, height });
        if slot.stale || !fits {
            slot.targets = None; // free the old ones before allocating the new
            slot.stale = false;
        }
        match slot.targets.take() {
            Some(mut t) => {
                if !t.views.fits(views) {
                    t.views = targets::ViewBuffer::new(&self.ctx, &self.pipelines, views)?;
                }
                Ok(t)
            }
            None => self.new_targets((width, height), views),
        }
    }

    /// Renders one frame and reads it back as 8-bit sRGB.
    pub fn render(&mut self) -> Result<RgbImage> {
        let (width, height) = self.size;
        let (tree, targets) = self.prepare(0)?;
        let result = submit_once(&self.ctx, "rendering a frame", |cmd| {
            Ok(self.record_frame(cmd, &targets, &tree, true))
        })
        .and_then(|stats| {
            log::info!(
                "frame: mirror paths per depth {:?}, {} draw calls",
                stats.paths,
                stats.draws
            );
            self.stats = stats;
            read_rgb(&targets, width, height)
        });
        self.slots[0].targets = Some(targets);
        result
    }
}

/// The frame just rendered into `targets`, without its alpha channel.
fn read_rgb(targets: &FrameTargets, width: u32, height: u32) -> Result<RgbImage> {
    let rgba = targets.readback.read()?;
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    RgbImage::from_raw(width, height, rgb).ok_or(Error::Vulkan {
        context: "reading back a frame of the wrong size",
        result: vk::Result::ERROR_UNKNOWN,
    })
}

/// Renders `scene` once with a fresh renderer.
pub fn render_to_image(scene: &Scene, options: &RenderOptions) -> Result<RgbImage> {
    Renderer::new(scene, options)?.render()
}
