//! The renderer: GPU resources built once per scene, then per frame each pass
//! records "draw the scene as seen through this transform".

pub mod draw;
mod encode;
mod frame;
mod gpu_data;
pub mod pipelines;
mod resources;
pub mod state;
mod targets;
pub mod techniques;
pub mod timing;

use std::sync::Arc;

use ash::vk;
use glam::Vec3;
use image::RgbImage;

use encode::Encoder;
pub use frame::{begin_color_rendering, begin_rendering};
pub use gpu_data::{Push, NO_CLIP};
use pipelines::Pipelines;
use resources::SceneResources;
use targets::FrameTargets;
pub use techniques::interreflection::FrameStats;
use techniques::Mirror;

use crate::error::{Error, Result};
use crate::gpu::commands::submit_once;
use crate::gpu::validation::validation_requested_by_env;
use crate::gpu::{Context, ContextOptions, ImageDesc, ValidationCounts};
use crate::scene::{self, Camera, ReflectTechnique, Scene};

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
}

impl Default for MirrorCorrections {
    fn default() -> Self {
        MirrorCorrections {
            clip_plane: true,
            flip_winding: true,
        }
    }
}

/// Renders one scene, headless, as often as asked.
pub struct Renderer {
    ctx: Arc<Context>,
    resources: SceneResources,
    pipelines: Pipelines,
    encoder: Encoder,
    /// Per frame in flight: its targets, and whether they must be remade
    /// before use (set while another frame may still be using them).
    slots: Vec<Slot>,
    camera: Camera,
    background: Vec3,
    bounces: u32,
    mirrors: Vec<Mirror>,
    corrections: MirrorCorrections,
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
        let mirrors = techniques::planar_mirrors(scene);
        scene::check_bounces(scene.render.bounces, mirrors.len())
            .map_err(|m| Error::input(&scene.source, "render.bounces", m))?;
        let resources = SceneResources::new(&ctx, scene)?;
        let pipelines = Pipelines::new(&ctx, &resources)?;
        let encoder = Encoder::new(&ctx, ImageDesc::output_target(1, 1).format)?;
        techniques::announce_fallbacks(scene);
        Ok(Renderer {
            ctx,
            resources,
            pipelines,
            encoder,
            slots: vec![Slot::default()],
            camera: scene.camera,
            background: scene.render.background,
            bounces: scene.render.bounces,
            mirrors,
            corrections: MirrorCorrections::default(),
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
        scene::check_bounces(bounces, self.mirrors.len())
            .map_err(|m| Error::Usage(format!("bounces = {m}")))?;
        self.bounces = bounces;
        Ok(())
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
        self.mirrors
            .iter()
            .map(|m| (m.object, m.technique, m.resolution))
            .collect()
    }

    /// Changes one planar mirror's technique and texture resolution for later frames.
    pub fn set_mirror(
        &mut self,
        object: usize,
        technique: ReflectTechnique,
        resolution: Option<u32>,
    ) {
        let mut changed = false;
        for m in self.mirrors.iter_mut().filter(|m| m.object == object) {
            changed |= (m.technique, m.resolution) != (technique, resolution);
            (m.technique, m.resolution) = (technique, resolution);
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

    /// Whether the scene has planar mirrors.
    pub fn has_planar_mirrors(&self) -> bool {
        !self.mirrors.is_empty()
    }

    /// Draws every planar mirror with `technique` in later frames.
    pub fn set_planar_technique(&mut self, technique: ReflectTechnique) {
        for mirror in &mut self.mirrors {
            mirror.technique = technique;
        }
        self.remake_targets(); // texture mirrors need (or no longer need) their images
    }

    /// Renders one frame without reading it back and returns how long it took,
    /// from the start of recording to the GPU's fence (for `mirage bench`).
    pub fn time_frame(&mut self) -> Result<std::time::Duration> {
        let targets = self.take_targets(0)?;
        let start = std::time::Instant::now();
        let result = submit_once(&self.ctx, "rendering a frame", |cmd| {
            self.record_frame(cmd, &targets, true)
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
        let targets = self.take_targets(slot)?;
        let result = self.record_frame(cmd, &targets, false);
        let output = (targets.output.handle(), targets.extent());
        self.slots[slot].targets = Some(targets);
        result.map(|stats| {
            self.stats = stats;
            output
        })
    }

    /// Marks every slot's targets for remaking at its next use (another
    /// frame may still be using them now).
    fn remake_targets(&mut self) {
        for slot in &mut self.slots {
            slot.stale = true;
        }
    }

    /// The targets of `slot` for the current size, made or remade as needed.
    /// The slot's previous frame must have completed.
    fn take_targets(&mut self, slot: usize) -> Result<FrameTargets> {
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
            Some(t) => Ok(t),
            None => FrameTargets::new(
                &self.ctx,
                &self.encoder,
                &self.pipelines,
                &self.mirrors,
                width,
                height,
            ),
        }
    }

    /// Renders one frame and reads it back as 8-bit sRGB.
    pub fn render(&mut self) -> Result<RgbImage> {
        let (width, height) = self.size;
        let targets = self.take_targets(0)?;
        let result = submit_once(&self.ctx, "rendering a frame", |cmd| {
            self.record_frame(cmd, &targets, true)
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
