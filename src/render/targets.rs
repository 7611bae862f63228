//! The images one frame renders into, the buffer it is read back through, the
//! frame's view buffer, and each technique's own targets.

use std::any::Any;
use std::cell::Cell;
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::layouts::{block_size, VIEW};
use super::pipelines::Pipelines;
use super::portal::Portal;
use super::probe::Probe;
use super::timing::PassTimer;
use super::view::View;
use super::Renderer;
use crate::error::Result;
use crate::gpu::descriptors::{dynamic_stride, DescriptorSet};
use crate::gpu::{readback, Buffer, Context, Image, ImageDesc, TexelView};

/// Attachments of one size: linear HDR colour and depth-stencil for the passes,
/// the 8-bit output the encode pass writes, a readback buffer, the views of
/// the frame, and what each technique renders offscreen.
pub struct FrameTargets {
    /// Linear colour every pass draws and blends into.
    pub hdr: Image,
    /// Depth and 8-bit stencil.
    pub depth: Image,
    /// 8-bit sRGB-encoded result.
    pub output: Image,
    /// Host-visible copy of `output`.
    pub readback: Buffer,
    /// The encode pass's view of `hdr`.
    pub encode_set: DescriptorSet,
    /// One `ViewData` block per node of the frame's path tree.
    pub views: ViewBuffer,
    /// Each registered technique's targets, in registration order.
    pub techniques: Vec<Option<Box<dyn Any>>>,
    /// GPU timestamps of the passes (when the queue supports them).
    pub timer: Option<PassTimer>,
    /// Whether `timer` holds a recorded frame.
    pub timed: Cell<bool>,
    /// Per probe: what its cube map holds (the key of the faces last drawn
    /// into it), if anything.
    pub cubes: Vec<Cell<Option<u64>>>,
}

impl Renderer {
    /// Frame targets of `width` × `height` with room for `views` views, and
    /// each technique's targets for its portals.
    pub(super) fn new_targets(
        &self,
        (width, height): (u32, u32),
        views: usize,
        map_words: u64,
        placed: u64,
    ) -> Result<FrameTargets> {
        let ctx = &self.ctx;
        let hdr = Image::new(
            ctx,
            "frame hdr",
            ImageDesc::frame_hdr_target(width, height, ctx.hdr_format()),
        )?;
        let depth = Image::new(
            ctx,
            "frame depth",
            ImageDesc::depth_stencil(width, height, ctx.depth_format()),
        )?;
        let output = Image::new(ctx, "frame output", ImageDesc::output_target(width, height))?;
        let readback = readback::readback_buffer(ctx, &output)?;
        let encode_set = self.encoder.bind(&hdr)?;
        let extent = vk::Extent2D { width, height };
        let techniques = self
            .techniques
            .iter()
            .map(|t| {
                let mine: Vec<(usize, &Portal)> = self
                    .portals
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| t.handles(p.technique))
                    .collect();
                let probes: Vec<(usize, &Probe)> = self
                    .probes
                    .iter()
                    .enumerate()
                    .filter(|(_, p)| t.handles(p.technique))
                    .collect();
                if mine.is_empty() && probes.is_empty() {
                    Ok(None)
                } else {
                    t.targets(ctx, &mine, &probes, extent)
                }
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(FrameTargets {
            hdr,
            depth,
            output,
            readback,
            encode_set,
            views: ViewBuffer::new(ctx, &self.pipelines, views, map_words, placed)?,
            techniques,
            timer: PassTimer::new(ctx)?,
            timed: Cell::new(false),
            cubes: self.probes.iter().map(|_| Cell::new(None)).collect(),
        })
    }
}

impl FrameTargets {
    /// Their size.
    pub fn extent(&self) -> vk::Extent2D {
        self.hdr.desc().extent
    }
}

/// A host-visible uniform buffer of `ViewData` blocks, one every `stride`
/// bytes, the frame's explosion maps (per-view data the GPU writes), and
/// the set that reads one view at a dynamic offset, with the maps.
pub struct ViewBuffer {
    buffer: Buffer,
    // The texel views the set reads `maps` and `placed` through (dropped
    // before them).
    _map_texels: TexelView,
    _placed_texels: TexelView,
    /// The explosion maps of the frame's curved views (`View::map_words`).
    pub maps: Buffer,
    map_capacity: u64,
    /// The placed vertices of the frame's `interpolated` and `explosion`
    /// views, two vec4 per vertex and view (`shaders/curved/place.comp`).
    _placed: Buffer,
    placed_capacity: u64,
    /// Set 1 of every scene pipeline.
    pub set: DescriptorSet,
    /// Bytes between two views (the block rounded up to the device's
    /// uniform-offset alignment).
    pub stride: u32,
    capacity: usize,
}

impl ViewBuffer {
    /// Room for at least `views` views (rounded up, so that small changes in
    /// the path count do not remake it).
    pub fn new(
        ctx: &Arc<Context>,
        pipelines: &Pipelines,
        views: usize,
        map_words: u64,
        placed: u64,
    ) -> Result<ViewBuffer> {
        let block = block_size(VIEW) as u64;
        let stride = dynamic_stride(ctx, vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC, block);
        let capacity = views.max(1).next_power_of_two().max(16);
        let buffer = Buffer::new(
            ctx,
            "views",
            stride * capacity as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        let set = DescriptorSet::new(ctx, &pipelines.view_set_layout)?;
        set.write_uniform_dynamic(0, buffer.handle(), block);
        let map_capacity = map_words.max(4).next_power_of_two();
        let maps = Buffer::new(
            ctx,
            "explosion maps",
            map_capacity * 4,
            vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        let map_texels = TexelView::new(ctx, &maps, vk::Format::R32_UINT)?;
        set.write_texel_buffer(1, map_texels.handle());
        let placed_capacity = placed.max(2).next_power_of_two();
        let placed = Buffer::new(
            ctx,
            "placed vertices",
            placed_capacity * 16,
            // Written by the placement pass, read by the curved vertex program.
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER,
            MemoryLocation::GpuOnly,
        )?;
        set.write_storage_buffer(2, placed.handle());
        let placed_texels = TexelView::new(ctx, &placed, vk::Format::R32G32B32A32_SFLOAT)?;
        set.write_texel_buffer(3, placed_texels.handle());
        Ok(ViewBuffer {
            buffer,
            _map_texels: map_texels,
            _placed_texels: placed_texels,
            maps,
            map_capacity,
            _placed: placed,
            placed_capacity,
            set,
            stride: stride as u32,
            capacity,
        })
    }

    /// Whether `views` views, `map_words` words of maps and `placed` vec4
    /// of placed vertices fit.
    pub fn fits(&self, views: usize, map_words: u64, placed: u64) -> bool {
        views <= self.capacity && map_words <= self.map_capacity && placed <= self.placed_capacity
    }

    /// Writes `views` in order, one per stride. The slot's previous frame
    /// must have completed.
    pub fn write(&mut self, views: &[View]) -> Result<()> {
        let mut bytes = Vec::with_capacity(views.len() * self.stride as usize);
        for view in views.iter().take(self.capacity) {
            view.write(&mut bytes);
            bytes.resize(bytes.len().next_multiple_of(self.stride as usize), 0);
        }
        self.buffer.write(&bytes)
    }
}
