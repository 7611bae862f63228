//! One-shot command submission with a bounded fence wait, and the barrier helper
//! every pass uses (synchronization2).

use std::sync::Arc;
use std::time::Duration;

use ash::vk;

use super::Context;
use crate::error::{Error, Result, VkContext};

/// How long a submission may take before it is reported as a stuck GPU,
/// unless `MIRAGE_GPU_TIMEOUT` says otherwise.
pub const SUBMIT_TIMEOUT: Duration = Duration::from_secs(120);

/// Environment variable: seconds a submission may take (a positive number;
/// default [`SUBMIT_TIMEOUT`]), for slow CPUs (lavapipe) or impatient CI.
pub const TIMEOUT_ENV: &str = "MIRAGE_GPU_TIMEOUT";

/// [`SUBMIT_TIMEOUT`], or what `MIRAGE_GPU_TIMEOUT` sets (ignored with a
/// warning when it is not a number of seconds of at least a nanosecond).
pub fn submit_timeout() -> Duration {
    // Read once: it is asked on every submission, and a bad value warns once.
    static TIMEOUT: std::sync::OnceLock<Duration> = std::sync::OnceLock::new();
    *TIMEOUT.get_or_init(read_timeout)
}

fn read_timeout() -> Duration {
    let Some(v) = std::env::var_os(TIMEOUT_ENV) else {
        return SUBMIT_TIMEOUT;
    };
    match v.to_str().and_then(|s| s.trim().parse::<f64>().ok()) {
        // At least a nanosecond: 1e-300 rounded to a timeout of 0, which
        // means "do not wait". (The tests use a microsecond to play a
        // stuck GPU.)
        Some(s) if (1e-9..).contains(&s) && s.is_finite() => Duration::from_secs_f64(s.min(1e6)),
        _ => {
            log::warn!(
                "{TIMEOUT_ENV}={v:?} is not a number of seconds of at least 1e-9; using {SUBMIT_TIMEOUT:?}"
            );
            SUBMIT_TIMEOUT
        }
    }
}

/// Records commands with `record`, submits them and waits for completion.
pub fn submit_once<T>(
    ctx: &Arc<Context>,
    what: &'static str,
    record: impl FnOnce(vk::CommandBuffer) -> Result<T>,
) -> Result<T> {
    let (value, pending) = submit(ctx, what, record)?;
    pending.wait()?;
    Ok(value)
}

/// Records commands with `record` and submits them, without waiting: the
/// returned [`Pending`] waits for them (and frees their command pool).
pub fn submit<T>(
    ctx: &Arc<Context>,
    what: &'static str,
    record: impl FnOnce(vk::CommandBuffer) -> Result<T>,
) -> Result<(T, Pending)> {
    if ctx.is_stuck() {
        return Err(Error::Timeout {
            what,
            seconds: submit_timeout().as_secs_f64(),
        });
    }
    let device = ctx.device();
    let pool_info = vk::CommandPoolCreateInfo::default()
        .queue_family_index(ctx.queue_family())
        .flags(vk::CommandPoolCreateFlags::TRANSIENT);
    // SAFETY: valid create info; the pool is owned by the guard below.
    let pool = super::fault::create()
        .and_then(|()| unsafe { device.create_command_pool(&pool_info, None) })
        .ctx("creating a command pool")?;
    let mut guard = Pending {
        ctx: ctx.clone(),
        what,
        pool,
        fence: vk::Fence::null(),
        in_flight: false,
    };
    let alloc = vk::CommandBufferAllocateInfo::default()
        .command_pool(pool)
        .level(vk::CommandBufferLevel::PRIMARY)
        .command_buffer_count(1);
    // SAFETY: the pool is valid; buffers are freed with the pool.
    let cmd = super::fault::create()
        .and_then(|()| unsafe { device.allocate_command_buffers(&alloc) })
        .ctx("allocating a command buffer")?[0];
    // SAFETY: valid create info; owned by the guard.
    guard.fence = super::fault::create()
        .and_then(|()| unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) })
        .ctx("creating a fence")?;
    let begin =
        vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    // SAFETY: cmd is a fresh primary command buffer.
    unsafe { device.begin_command_buffer(cmd, &begin) }.ctx("beginning a command buffer")?;
    let value = record(cmd)?;
    // SAFETY: recording began above.
    unsafe { device.end_command_buffer(cmd) }.ctx("ending a command buffer")?;
    let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
    let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
    {
        let queue = ctx.queue();
        // SAFETY: the queue is externally synchronised by the mutex guard.
        unsafe { device.queue_submit2(*queue, &submit, guard.fence) }.ctx("submitting commands")?;
    }
    guard.in_flight = true;
    Ok((value, guard))
}

/// Submitted work, with its command pool and fence. [`Pending::wait`] waits
/// for it; dropped unwaited, it is waited for then (bounded by
/// [`submit_timeout`]), since freeing the pool earlier would be a use after
/// free on the device.
pub struct Pending {
    ctx: Arc<Context>,
    what: &'static str,
    pool: vk::CommandPool,
    fence: vk::Fence,
    in_flight: bool,
}

impl Pending {
    /// Waits for the work to complete, at most [`submit_timeout`].
    pub fn wait(mut self) -> Result<()> {
        self.wait_here()
    }

    fn wait_here(&mut self) -> Result<()> {
        if !self.in_flight {
            return Ok(());
        }
        let timeout = submit_timeout();
        if self.ctx.is_stuck() {
            // Earlier work never finished: this cannot either.
            return Err(Error::Timeout {
                what: self.what,
                seconds: timeout.as_secs_f64(),
            });
        }
        let nanos = timeout.as_nanos() as u64;
        let device = self.ctx.device();
        // SAFETY: the fence was submitted with the work.
        match unsafe { device.wait_for_fences(&[self.fence], true, nanos) } {
            Ok(()) => {
                self.in_flight = false;
                super::fault::completed().ctx("waiting for the GPU")
            }
            Err(vk::Result::TIMEOUT) => {
                self.ctx.mark_stuck();
                Err(Error::Timeout {
                    what: self.what,
                    seconds: timeout.as_secs_f64(),
                })
            }
            Err(result) => Err(Error::Vulkan {
                context: "waiting for the GPU",
                result,
            }),
        }
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        // Stuck, the wait would only fail at once: the error that made it
        // stuck has reached the user already.
        if self.in_flight && !self.ctx.is_stuck() {
            if let Err(e) = self.wait_here() {
                log::error!("{}: {e}", self.what);
            }
        }
        if self.in_flight {
            // The GPU may still be executing: freeing now would be a use after
            // free on the device, so leak them and let the error reach the user.
            log::error!("leaving a command pool alive: its work never finished");
            self.ctx.mark_stuck();
            return;
        }
        // SAFETY: the work finished (or was never submitted).
        unsafe {
            if self.fence != vk::Fence::null() {
                self.ctx.device().destroy_fence(self.fence, None);
            }
            self.ctx.device().destroy_command_pool(self.pool, None);
        }
    }
}

/// One image layout transition with its synchronisation scopes.
#[derive(Debug, Clone, Copy)]
pub struct Transition {
    /// Layout before.
    pub old: vk::ImageLayout,
    /// Layout after.
    pub new: vk::ImageLayout,
    /// Stages that must finish first.
    pub src_stage: vk::PipelineStageFlags2,
    /// Writes that must be made available.
    pub src_access: vk::AccessFlags2,
    /// Stages that wait.
    pub dst_stage: vk::PipelineStageFlags2,
    /// Accesses that must see the writes.
    pub dst_access: vk::AccessFlags2,
}

impl Transition {
    /// Discard a depth-stencil image's contents and make it a writable attachment.
    pub const DEPTH_STENCIL_ATTACHMENT: Transition = Transition {
        old: vk::ImageLayout::UNDEFINED,
        new: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        src_stage: vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
        src_access: vk::AccessFlags2::NONE,
        dst_stage: vk::PipelineStageFlags2::from_raw(
            vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
                | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
        ),
        dst_access: vk::AccessFlags2::from_raw(
            vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
                | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ.as_raw(),
        ),
    };

    /// A rendered colour attachment becomes an image fragment shaders sample.
    pub const COLOR_ATTACHMENT_TO_SAMPLED: Transition = Transition {
        old: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        new: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        dst_stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
        dst_access: vk::AccessFlags2::SHADER_SAMPLED_READ,
    };

    /// The frame's HDR target, rendered, is read by the encode pass as a
    /// storage image.
    pub const COLOR_ATTACHMENT_TO_STORAGE_READ: Transition = Transition {
        old: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        new: vk::ImageLayout::GENERAL,
        src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        dst_stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
        dst_access: vk::AccessFlags2::SHADER_STORAGE_READ,
    };

    /// The frame's output, rendered, becomes the source of a copy back to
    /// the host or of the viewer's blit to the swapchain.
    pub const OUTPUT_TO_TRANSFER: Transition = Transition {
        old: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        new: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        dst_stage: vk::PipelineStageFlags2::from_raw(
            vk::PipelineStageFlags2::COPY.as_raw() | vk::PipelineStageFlags2::BLIT.as_raw(),
        ),
        dst_access: vk::AccessFlags2::TRANSFER_READ,
    };

    /// A depth-stencil attachment's writes, made visible to the depth tests
    /// of a later rendering scope that reads it (same layout).
    pub const DEPTH_WRITTEN_TO_TESTED: Transition = Transition {
        old: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        new: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        src_stage: vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
        src_access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
        dst_stage: vk::PipelineStageFlags2::from_raw(
            vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
                | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
        ),
        dst_access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
    };

    /// Discard a colour image's contents and make it a writable attachment,
    /// after earlier reads of it (sampling, copies, blits) have finished.
    pub const COLOR_ATTACHMENT: Transition = Transition {
        old: vk::ImageLayout::UNDEFINED,
        new: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        src_stage: vk::PipelineStageFlags2::from_raw(
            vk::PipelineStageFlags2::FRAGMENT_SHADER.as_raw()
                | vk::PipelineStageFlags2::COPY.as_raw()
                | vk::PipelineStageFlags2::BLIT.as_raw(),
        ),
        src_access: vk::AccessFlags2::NONE,
        dst_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        dst_access: vk::AccessFlags2::from_raw(
            vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw()
                | vk::AccessFlags2::COLOR_ATTACHMENT_READ.as_raw(),
        ),
    };
}

/// Records `transition` for `range` of `image`.
pub fn transition(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    t: Transition,
) {
    let barrier = [vk::ImageMemoryBarrier2::default()
        .image(image)
        .subresource_range(range)
        .old_layout(t.old)
        .new_layout(t.new)
        .src_stage_mask(t.src_stage)
        .src_access_mask(t.src_access)
        .dst_stage_mask(t.dst_stage)
        .dst_access_mask(t.dst_access)];
    let dep = vk::DependencyInfo::default().image_memory_barriers(&barrier);
    // SAFETY: cmd is recording; the image and range are valid.
    unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
}
