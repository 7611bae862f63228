//! The renderer: GPU resources built once per scene; per frame, the path
//! tree of portals is built, then every technique's offscreen passes, the
//! main pass with its stencil regions, and the encode and readback are
//! recorded (see `docs/architecture.md`).

pub mod curved;
pub mod draw;
mod encode;
mod frame;
mod gpu_data;
mod image_limits;
pub mod layouts;
pub mod paths;
pub mod pipelines;
pub mod portal;
pub mod probe;
pub mod resources;
mod screen;
mod settings;
pub mod shading;
pub mod shaft;
mod srgb;
pub mod state;
mod subdivision;
mod submit;
mod targets;
pub mod techniques;
pub mod timing;
pub mod view;
pub mod view_image;

use std::sync::Arc;

use ash::vk;
use glam::Vec3;
use image::RgbImage;

use encode::Encoder;
pub use frame::{begin_rendering, Scope};
pub use gpu_data::Push;
use paths::{PathTree, TooManyPaths, TreeOptions, MAX_PATHS};
use pipelines::{Needs, Pipelines};
use portal::{Kind, Portal};
use probe::Probe;
use resources::{Piece, SceneResources};
use targets::FrameTargets;
pub use techniques::FrameStats;
use techniques::Techniques;
pub use view::{View, NO_CLIP};

use crate::error::{Error, Result};
use crate::gpu::validation::validation_requested_by_env;
use crate::gpu::{Context, ContextOptions, ImageDesc, ValidationCounts};
use crate::scene::{self, Camera, Scene};

/// Most words of explosion maps one frame may hold (256 MiB): the maps of
/// about 500 curved views at 256².
pub const MAX_MAP_WORDS: u64 = 64 << 20;

/// Most vec4 of placed vertices one frame may hold (512 MiB): two per
/// subdivided vertex and `interpolated` or `explosion` view, about 680
/// views of the showcase's 24 400 vertices.
pub const MAX_PLACED: u64 = 32 << 20;

/// How to create a [`Renderer`].
#[derive(Debug, Clone, Default)]
pub struct RenderOptions {
    /// Turn on the Khronos validation layer (also on when `MIRAGE_VALIDATION=1`).
    pub validation: bool,
    /// Device index or name substring (else `MIRAGE_DEVICE`, else a discrete GPU).
    pub device: Option<String>,
    /// Count the main pass's triangles and fragments in each frame
    /// ([`FrameTime::counts`], `mirage bench --passes`), where the device
    /// has pipeline statistics.
    pub draw_counts: bool,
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

/// How long one frame of [`Renderer::time_frame`] took.
#[derive(Debug, Clone)]
pub struct FrameTime {
    /// From the start of planning to the GPU's fence.
    pub wall: std::time::Duration,
    /// CPU time spent recording the command buffer.
    pub record: std::time::Duration,
    /// GPU milliseconds of each pass of [`timing::PASSES`], where the queue
    /// has timestamps.
    pub passes: Option<Vec<f64>>,
    /// The main pass's triangles drawn and fragments shaded, where the
    /// device counts them (pipeline statistics).
    pub counts: Option<[u64; 2]>,
}

/// Renders one scene, headless, as often as asked.
pub struct Renderer {
    ctx: Arc<Context>,
    /// The scene file, for messages.
    source: std::path::PathBuf,
    /// Each object's name, for messages.
    names: Vec<String>,
    resources: SceneResources,
    pipelines: Pipelines,
    techniques: Techniques,
    encoder: Encoder,
    /// What the encode pass makes of the background, for the pixels it
    /// leaves to a clear.
    encoded_background: [f32; 4],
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
    /// Every curved reflector's portal, whatever its technique (what a
    /// switch of technique starts from).
    curved: Vec<Portal>,
    /// How far outside its triangles a curved reflector's programs may find
    /// a reflection point, for the shafts of the path tree.
    reflector_slack: f32,
    size: (u32, u32),
    stats: FrameStats,
    /// Bumped by every change to what is drawn other than the camera and
    /// the size: a kept cube map is valid only in the generation it was
    /// drawn in (`frame.rs`, `cube_key`).
    generation: u64,
}

#[derive(Default)]
struct Slot {
    /// The frame submitted into it and not yet finished
    /// ([`Renderer::submit_frame`]); dropped before the targets it uses,
    /// which waits for it.
    pending: Option<submit::InFlight>,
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
            pipeline_statistics: options.draw_counts,
            ..Default::default()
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
        let mut pieces = resources.objects.clone();
        let curved = curved::curved_portals(scene, &mut pieces);
        portals.extend(
            curved
                .iter()
                .filter(|p| curved::is_virtual_object(p.technique))
                .copied(),
        );
        let start = std::time::Instant::now();
        let probes = probe::probes(scene);
        let needs = Needs {
            refraction: portals
                .iter()
                .any(|p| matches!(p.technique, Kind::Refract(_))),
            curved: !curved.is_empty(),
            cube_maps: !probes.is_empty() || !curved.is_empty(),
        };
        let (pipelines, techniques) = Pipelines::new(&ctx, &resources, needs, |layouts| {
            Techniques::new(&ctx, &resources, layouts)
        })?;
        log::debug!("pipelines made in {:.1?}", start.elapsed());
        let encoder = Encoder::new(
            &ctx,
            ImageDesc::output_target(1, 1).format,
            ctx.depth_format(),
        )?;
        let encoded_background = encoder.encode_on_device(scene.render.background.extend(1.0))?;
        Ok(Renderer {
            ctx,
            source: scene.source.clone(),
            names: scene.objects.iter().map(|o| o.name.clone()).collect(),
            pieces,
            resources,
            pipelines,
            techniques,
            encoder,
            encoded_background,
            slots: vec![Slot::default()],
            camera: scene.camera,
            background: scene.render.background,
            bounces: scene.render.bounces,
            portals,
            probes,
            reflector_slack: curved::reflection_point_slack(scene),
            curved,
            corrections: MirrorCorrections::default(),
            portals_on: true,
            size: (scene.render.width, scene.render.height),
            stats: FrameStats::default(),
            generation: 0,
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
        let placed = u64::from(tree.placed_views) * u64::from(self.resources.fine_vertices()) * 2;
        let mut targets = self.take_targets(slot, tree.views.len(), tree.map_words, placed)?;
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
        let margin = self.resources.fine.as_ref().map_or(0.0, |f| f.max_edge);
        let options = TreeOptions {
            limit: MAX_PATHS,
            shaft_margin: margin,
            reflector_margin: self.reflector_slack,
        };
        PathTree::build(portals, probes, camera, self.size, bounces, self.corrections, options).map_err(
            |TooManyPaths(_)| {
                Error::input(
                    &self.source,
                    "render.bounces",
                    format!(
                        "bounces = {bounces}: the mirrors in view make more than {MAX_PATHS} mirror paths per frame \
                         (the count grows exponentially when three or more mirrors see each other); lower the bounces"
                    ),
                )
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
    fn take_targets(
        &mut self,
        slot: usize,
        views: usize,
        map_words: u64,
        placed: u64,
    ) -> Result<FrameTargets> {
        let (width, height) = self.size;
        if map_words > MAX_MAP_WORDS {
            return Err(Error::input(
                &self.source,
                "reflect.resolution",
                format!(
                    "the curved reflectors in view need {} MiB of explosion maps per frame (at most {} MiB); \
                     lower reflect.resolution or the bounces",
                    (map_words * 4) >> 20,
                    (MAX_MAP_WORDS * 4) >> 20
                ),
            ));
        }
        if placed > MAX_PLACED {
            return Err(Error::input(
                &self.source,
                "render.max_edge",
                format!(
                    "the curved reflectors in view need {} MiB of placed vertices per frame (at most {} MiB); \
                     raise render.max_edge or lower the bounces",
                    (placed * 16) >> 20,
                    (MAX_PLACED * 16) >> 20
                ),
            ));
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
                if !t.views.fits(views, map_words, placed) {
                    t.views = targets::ViewBuffer::new(
                        &self.ctx,
                        &self.pipelines,
                        views,
                        map_words,
                        placed,
                    )?;
                }
                Ok(t)
            }
            None => {
                self.check_size(width, height)?;
                self.check_images((width, height))?;
                self.new_targets((width, height), views, map_words, placed)
            }
        }
    }

    /// Refuses a frame size the device cannot hold, before anything is
    /// allocated (only when targets are made: a size in use has passed).
    fn check_size(&self, width: u32, height: u32) -> Result<()> {
        let max = self.ctx.limits().max_image_dimension2_d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(Error::Usage(format!(
                "{width}x{height}: width and height must be between 1 and this device's maximum image size {max}"
            )));
        }
        // The frame's own targets: RGBA32F colour, depth-stencil (up to 8
        // bytes), the 8-bit output and its read-back buffer. Refused before
        // any allocation when they cannot fit in the device's memory.
        let needed = u64::from(width) * u64::from(height) * (16 + 8 + 4 + 4);
        let memory = self.ctx.device_memory();
        if needed > memory {
            return Err(Error::Usage(format!(
                "{width}x{height}: the frame's targets alone need {} MiB, more than the {} MiB of \
                 memory this device has; lower --size",
                needed >> 20,
                memory >> 20
            )));
        }
        Ok(())
    }
}

/// Renders `scene` once with a fresh renderer.
pub fn render_to_image(scene: &Scene, options: &RenderOptions) -> Result<RgbImage> {
    Renderer::new(scene, options)?.render()
}
