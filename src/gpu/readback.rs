//! Copying a colour image back to the host.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::{Buffer, Context, Image};
use crate::error::Result;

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

/// Records a copy of `image` (in TRANSFER_SRC_OPTIMAL) into `buffer`, tightly
/// packed rows, followed by a barrier that makes the data visible to the host.
pub fn record_copy(device: &ash::Device, cmd: vk::CommandBuffer, image: &Image, buffer: &Buffer) {
    let e = image.desc().extent;
    let region = [vk::BufferImageCopy::default()
        .image_subresource(
            vk::ImageSubresourceLayers::default()
                .aspect_mask(vk::ImageAspectFlags::COLOR)
                .layer_count(1),
        )
        .image_extent(vk::Extent3D {
            width: e.width,
            height: e.height,
            depth: 1,
        })];
    // SAFETY: cmd is recording; image is in TRANSFER_SRC_OPTIMAL; buffer is large enough.
    unsafe {
        device.cmd_copy_image_to_buffer(
            cmd,
            image.handle(),
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            buffer.handle(),
            &region,
        )
    };
    let barrier = [vk::MemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::COPY)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::HOST)
        .dst_access_mask(vk::AccessFlags2::HOST_READ)];
    let dep = vk::DependencyInfo::default().memory_barriers(&barrier);
    // SAFETY: cmd is recording.
    unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
}
