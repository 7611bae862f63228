//! The per-frame synchronisation of the viewer (one frame in flight: the
//! renderer's targets are reused every frame) and the blit to the swapchain.

use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result, VkContext};
use crate::gpu::commands::{transition, Transition};
use crate::gpu::image::COLOR_RANGE;
use crate::gpu::Context;

/// How long to wait for the previous frame before calling the GPU stuck.
const FRAME_TIMEOUT_NS: u64 = 10_000_000_000;

/// Command pool, buffer, fence and acquire semaphore of the frame in flight.
pub struct FrameSync {
    ctx: Arc<Context>,
    /// The pool `cmd` comes from (the UI uploads its textures with it too).
    pub pool: vk::CommandPool,
    /// The frame's command buffer.
    pub cmd: vk::CommandBuffer,
    /// Signalled when the frame's commands finish.
    pub done: vk::Fence,
    /// Signalled when the acquired swapchain image is ready to be written.
    pub acquired: vk::Semaphore,
}

impl FrameSync {
    /// Creates them; the fence starts signalled (no frame pending).
    pub fn new(ctx: &Arc<Context>) -> Result<FrameSync> {
        let device = ctx.device();
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family())
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create infos; everything is destroyed in Drop (created
        // in order, so a failure part-way leaks nothing that Drop would miss:
        // null handles are skipped there).
        let mut this = FrameSync {
            ctx: ctx.clone(),
            pool: unsafe { device.create_command_pool(&pool_info, None) }
                .ctx("creating a command pool")?,
            cmd: vk::CommandBuffer::null(),
            done: vk::Fence::null(),
            acquired: vk::Semaphore::null(),
        };
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(this.pool)
            .command_buffer_count(1);
        // SAFETY: as above.
        unsafe {
            this.cmd = device
                .allocate_command_buffers(&alloc)
                .ctx("allocating a command buffer")?[0];
            this.done = device
                .create_fence(
                    &vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED),
                    None,
                )
                .ctx("creating a fence")?;
            this.acquired = device
                .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                .ctx("creating a semaphore")?;
        }
        Ok(this)
    }

    /// Waits (bounded) for the previous frame to finish.
    pub fn wait(&self) -> Result<()> {
        // SAFETY: the fence is valid.
        match unsafe {
            self.ctx
                .device()
                .wait_for_fences(&[self.done], true, FRAME_TIMEOUT_NS)
        } {
            Ok(()) => Ok(()),
            Err(vk::Result::TIMEOUT) => Err(Error::Timeout {
                what: "the previous frame",
                seconds: FRAME_TIMEOUT_NS / 1_000_000_000,
            }),
            Err(result) => Err(Error::Vulkan {
                context: "waiting for the previous frame",
                result,
            }),
        }
    }
}

impl Drop for FrameSync {
    fn drop(&mut self) {
        // SAFETY: the owner waits for the device to be idle first.
        unsafe {
            let device = self.ctx.device();
            if self.acquired != vk::Semaphore::null() {
                device.destroy_semaphore(self.acquired, None);
            }
            if self.done != vk::Fence::null() {
                device.destroy_fence(self.done, None);
            }
            device.destroy_command_pool(self.pool, None);
        }
    }
}

/// Records the blit of the frame's output (TRANSFER_SRC_OPTIMAL) into the
/// swapchain image, leaving the latter in COLOR_ATTACHMENT_OPTIMAL for the UI.
pub fn record_blit(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    src: (vk::Image, vk::Extent2D),
    dst: vk::Image,
    dst_extent: vk::Extent2D,
) {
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
