//! Copying colour images back to the host: the whole of a single-layer RGBA8
//! image, or one layer at a time of any 4-byte-per-texel format (RGBA8,
//! BGRA8, R32_UINT, R32_SFLOAT), so cube faces and ID targets can be read.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::{Buffer, Context, Image};
use crate::error::{Error, Result};

/// A host-visible buffer sized for an RGBA8 copy of `image`.
pub fn readback_buffer(ctx: &Arc<Context>, image: &Image) -> Result<Buffer> {
    let e = image.desc().extent;
    Buffer::new(
        ctx,
        "readback",
        u64::from(e.width) * u64::from(e.height) * 4,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )
}

/// Bytes per texel of the formats the layer copies support.
pub fn texel_bytes(format: vk::Format) -> Option<u64> {
    match format {
        vk::Format::R8G8B8A8_UNORM
        | vk::Format::R8G8B8A8_SRGB
        | vk::Format::B8G8R8A8_UNORM
        | vk::Format::B8G8R8A8_SRGB
        | vk::Format::R32_UINT
        | vk::Format::R32_SINT
        | vk::Format::R32_SFLOAT => Some(4),
        _ => None,
    }
}

/// Bytes of one tightly packed layer of `image`, or an error for a format
/// [`texel_bytes`] does not know.
pub fn layer_bytes(image: &Image) -> Result<u64> {
    let desc = image.desc();
    let texel = texel_bytes(desc.format).ok_or_else(|| {
        Error::Usage(format!(
            "reading back {:?} images is not supported",
            desc.format
        ))
    })?;
    Ok(u64::from(desc.extent.width) * u64::from(desc.extent.height) * texel)
}

/// A host-visible buffer with room for every layer of `image`, layer `i` at
/// `i × layer_bytes(image)`.
pub fn layers_readback_buffer(ctx: &Arc<Context>, image: &Image) -> Result<Buffer> {
    let size = layer_bytes(image)? * u64::from(image.desc().layers);
    Buffer::new(
        ctx,
        "layer readback",
        size,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )
}

/// Records a copy of `image` (in TRANSFER_SRC_OPTIMAL) into `buffer`, tightly
/// packed rows, followed by a barrier that makes the data visible to the host.
pub fn record_copy(device: &ash::Device, cmd: vk::CommandBuffer, image: &Image, buffer: &Buffer) {
    copy_layer(device, cmd, image, 0, buffer, 0);
    record_host_barrier(device, cmd);
}

/// Records a copy of layer `layer` of `image` (in TRANSFER_SRC_OPTIMAL) into
/// `buffer` at `offset`, tightly packed rows. Follow the copies with
/// [`record_host_barrier`] before reading on the host. Fails for formats
/// other than those of [`texel_bytes`] and when the buffer is too small.
pub fn record_layer_copy(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: &Image,
    layer: u32,
    buffer: &Buffer,
    offset: u64,
) -> Result<()> {
    let bytes = layer_bytes(image)?;
    if layer >= image.desc().layers || offset + bytes > buffer.size() {
        return Err(Error::Usage(format!(
            "copying layer {layer} of {} ({bytes} bytes) to offset {offset} of a {}-byte buffer",
            image.desc().layers,
            buffer.size()
        )));
    }
    copy_layer(device, cmd, image, layer, buffer, offset);
    Ok(())
}

fn copy_layer(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: &Image,
    layer: u32,
    buffer: &Buffer,
    offset: u64,
) {
    let e = image.desc().extent;
    let region = [vk::BufferImageCopy::default()
        .buffer_offset(offset)
        .image_subresource(
            vk::ImageSubresourceLayers::default()
                .aspect_mask(vk::ImageAspectFlags::COLOR)
                .base_array_layer(layer)
                .layer_count(1),
        )
        .image_extent(vk::Extent3D {
            width: e.width,
            height: e.height,
            depth: 1,
        })];
    // SAFETY: cmd is recording; image is in TRANSFER_SRC_OPTIMAL; the buffer is
    // large enough (checked by the callers).
    unsafe {
        device.cmd_copy_image_to_buffer(
            cmd,
            image.handle(),
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            buffer.handle(),
            &region,
        )
    };
}

/// Records the barrier that makes earlier copies visible to host reads.
pub fn record_host_barrier(device: &ash::Device, cmd: vk::CommandBuffer) {
    let barrier = [vk::MemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::COPY)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::HOST)
        .dst_access_mask(vk::AccessFlags2::HOST_READ)];
    let dep = vk::DependencyInfo::default().memory_barriers(&barrier);
    // SAFETY: cmd is recording.
    unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
}

/// Little-endian 32-bit words of read-back bytes (R32_UINT texels, or RGBA8
/// texels as `r | g << 8 | b << 16 | a << 24`).
pub fn words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}
