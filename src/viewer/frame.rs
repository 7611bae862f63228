//! The blit of a frame to the swapchain and the hand-over to presentation
//! (the per-frame synchronisation is `gpu::sync::FrameSync`).

use ash::vk;

use crate::gpu::commands::{transition, Transition};
use crate::gpu::image::COLOR_RANGE;

/// An image blitted over part of the frame: the reference (split mode, from
/// `from_column` of the window on, the same part of the image scaled to
/// it) or the heatmap (from column 0).
#[derive(Debug, Clone, Copy)]
pub struct Overlay {
    /// The image, in TRANSFER_SRC_OPTIMAL.
    pub image: vk::Image,
    /// Its size (a reference still being refined is smaller than the window).
    pub extent: vk::Extent2D,
    /// First window column it covers.
    pub from_column: u32,
}

/// Records the blit of the frame's output (TRANSFER_SRC_OPTIMAL) into the
/// swapchain image, then the overlay's over it, leaving the swapchain image
/// in COLOR_ATTACHMENT_OPTIMAL for the UI.
pub fn record_blit(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    src: (vk::Image, vk::Extent2D),
    dst: (vk::Image, vk::Extent2D),
    overlay: Option<Overlay>,
) {
    let (dst, dst_extent) = dst;
    transition(
        device,
        cmd,
        dst,
        COLOR_RANGE,
        Transition {
            old: vk::ImageLayout::UNDEFINED,
            new: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            // Chained to the acquire semaphore, which the submission waits on at this stage.
            src_stage: vk::PipelineStageFlags2::BLIT,
            src_access: vk::AccessFlags2::NONE,
            dst_stage: vk::PipelineStageFlags2::BLIT,
            dst_access: vk::AccessFlags2::TRANSFER_WRITE,
        },
    );
    let layers = vk::ImageSubresourceLayers::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .layer_count(1);
    let corner = |e: vk::Extent2D| vk::Offset3D {
        x: e.width as i32,
        y: e.height as i32,
        z: 1,
    };
    let region = [vk::ImageBlit::default()
        .src_subresource(layers)
        .src_offsets([vk::Offset3D::default(), corner(src.1)])
        .dst_subresource(layers)
        .dst_offsets([vk::Offset3D::default(), corner(dst_extent)])];
    // SAFETY: cmd is recording; both images are in the layouts named; the
    // formats are both 8-bit UNORM, so values pass unchanged.
    unsafe {
        device.cmd_blit_image(
            cmd,
            src.0,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            dst,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &region,
            vk::Filter::NEAREST,
        )
    };
    if let Some(o) = overlay.filter(|o| o.from_column < dst_extent.width) {
        // The overlay's columns that land from `from_column` on.
        let src_x = (u64::from(o.from_column) * u64::from(o.extent.width)
            / u64::from(dst_extent.width.max(1))) as i32;
        let region = [vk::ImageBlit::default()
            .src_subresource(layers)
            .src_offsets([
                vk::Offset3D {
                    x: src_x,
                    y: 0,
                    z: 0,
                },
                corner(o.extent),
            ])
            .dst_subresource(layers)
            .dst_offsets([
                vk::Offset3D {
                    x: o.from_column as i32,
                    y: 0,
                    z: 0,
                },
                corner(dst_extent),
            ])];
        // SAFETY: as above; the overlay is an 8-bit UNORM image in
        // TRANSFER_SRC_OPTIMAL. The barrier orders the first blit's writes
        // before this one's, which overwrite some of the same pixels.
        unsafe {
            device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().memory_barriers(&[vk::MemoryBarrier2::default()
                    .src_stage_mask(vk::PipelineStageFlags2::BLIT)
                    .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                    .dst_stage_mask(vk::PipelineStageFlags2::BLIT)
                    .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)]),
            );
            device.cmd_blit_image(
                cmd,
                o.image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &region,
                vk::Filter::NEAREST,
            )
        };
    }
    transition(
        device,
        cmd,
        dst,
        COLOR_RANGE,
        Transition {
            old: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            new: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            src_stage: vk::PipelineStageFlags2::BLIT,
            src_access: vk::AccessFlags2::TRANSFER_WRITE,
            dst_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            dst_access: vk::AccessFlags2::COLOR_ATTACHMENT_READ
                | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        },
    );
}

/// Records the swapchain image's move from the UI pass to presentation.
pub fn record_present(device: &ash::Device, cmd: vk::CommandBuffer, image: vk::Image) {
    transition(
        device,
        cmd,
        image,
        COLOR_RANGE,
        Transition {
            old: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            new: vk::ImageLayout::PRESENT_SRC_KHR,
            src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
            dst_stage: vk::PipelineStageFlags2::NONE,
            dst_access: vk::AccessFlags2::NONE,
        },
    );
}
