//! Fences, semaphores and command pools as RAII values, and the set of them
//! one frame in flight needs ([`FrameSync`]).

use std::sync::Arc;

use ash::vk;

use super::Context;
use crate::error::{Error, Result, VkContext};

/// A fence.
pub struct Fence {
    ctx: Arc<Context>,
    fence: vk::Fence,
}

impl Fence {
    /// A fence, already signalled when `signaled` (nothing pending yet).
    pub fn new(ctx: &Arc<Context>, signaled: bool) -> Result<Fence> {
        let flags = if signaled {
            vk::FenceCreateFlags::SIGNALED
        } else {
            vk::FenceCreateFlags::empty()
        };
        let info = vk::FenceCreateInfo::default().flags(flags);
        // SAFETY: valid create info; destroyed in Drop.
        let fence = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_fence(&info, None) })
            .ctx("creating a fence")?;
        Ok(Fence {
            ctx: ctx.clone(),
            fence,
        })
    }

    /// Waits until it is signalled, at most `timeout_ns`; `what` names the
    /// work waited for in the timeout error.
    pub fn wait(&self, timeout_ns: u64, what: &'static str) -> Result<()> {
        // SAFETY: the fence is valid.
        match unsafe {
            self.ctx
                .device()
                .wait_for_fences(&[self.fence], true, timeout_ns)
        } {
            Ok(()) => super::fault::completed().ctx("waiting for a fence"),
            Err(vk::Result::TIMEOUT) => {
                self.ctx.mark_stuck();
                Err(Error::Timeout {
                    what,
                    seconds: timeout_ns as f64 * 1e-9,
                })
            }
            Err(result) => Err(Error::Vulkan {
                context: "waiting for a fence",
                result,
            }),
        }
    }

    /// Unsignals it (no submission using it may be pending).
    pub fn reset(&self) -> Result<()> {
        // SAFETY: the caller has waited for the submission that signals it.
        unsafe { self.ctx.device().reset_fences(&[self.fence]) }.ctx("resetting a fence")
    }

    /// The raw handle, valid while `self` lives.
    pub fn handle(&self) -> vk::Fence {
        self.fence
    }
}

impl Drop for Fence {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: the owner waits for the work that signals it first.
        unsafe { self.ctx.device().destroy_fence(self.fence, None) };
    }
}

/// A binary semaphore.
pub struct Semaphore {
    ctx: Arc<Context>,
    semaphore: vk::Semaphore,
}

impl Semaphore {
    /// A new, unsignalled semaphore.
    pub fn new(ctx: &Arc<Context>) -> Result<Semaphore> {
        let info = vk::SemaphoreCreateInfo::default();
        // SAFETY: valid create info; destroyed in Drop.
        let semaphore = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_semaphore(&info, None) })
            .ctx("creating a semaphore")?;
        Ok(Semaphore {
            ctx: ctx.clone(),
            semaphore,
        })
    }

    /// The raw handle, valid while `self` lives.
    pub fn handle(&self) -> vk::Semaphore {
        self.semaphore
    }
}

impl Drop for Semaphore {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: the owner waits for the device to be idle first.
        unsafe { self.ctx.device().destroy_semaphore(self.semaphore, None) };
    }
}

/// A command pool on the graphics queue's family; its buffers are freed with it.
pub struct CommandPool {
    ctx: Arc<Context>,
    pool: vk::CommandPool,
}

impl CommandPool {
    /// A pool with `flags` (e.g. RESET_COMMAND_BUFFER to re-record buffers).
    pub fn new(ctx: &Arc<Context>, flags: vk::CommandPoolCreateFlags) -> Result<CommandPool> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family())
            .flags(flags);
        // SAFETY: valid create info; destroyed in Drop.
        let pool = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_command_pool(&info, None) })
            .ctx("creating a command pool")?;
        Ok(CommandPool {
            ctx: ctx.clone(),
            pool,
        })
    }

    /// Allocates one primary command buffer, valid while `self` lives.
    pub fn allocate(&self) -> Result<vk::CommandBuffer> {
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is valid; the buffer is freed with it.
        let buffers = super::fault::create()
            .and_then(|()| unsafe { self.ctx.device().allocate_command_buffers(&alloc) })
            .ctx("allocating a command buffer")?;
        buffers.first().copied().ok_or(Error::Vulkan {
            context: "allocating a command buffer",
            result: vk::Result::ERROR_UNKNOWN,
        })
    }

    /// The raw handle, valid while `self` lives.
    pub fn handle(&self) -> vk::CommandPool {
        self.pool
    }
}

impl Drop for CommandPool {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: the owner waits for the buffers' work to complete first.
        unsafe { self.ctx.device().destroy_command_pool(self.pool, None) };
    }
}

/// How long to wait for a frame in flight before calling the GPU stuck.
const FRAME_TIMEOUT_NS: u64 = 10_000_000_000;

/// Command pool, buffer, fence and acquire semaphore of one frame in flight.
pub struct FrameSync {
    pool: CommandPool,
    cmd: vk::CommandBuffer,
    done: Fence,
    acquired: Semaphore,
    ctx: Arc<Context>,
}

impl FrameSync {
    /// Creates them; the fence starts signalled (no frame pending).
    pub fn new(ctx: &Arc<Context>) -> Result<FrameSync> {
        let pool = CommandPool::new(ctx, vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)?;
        Ok(FrameSync {
            cmd: pool.allocate()?,
            pool,
            done: Fence::new(ctx, true)?,
            acquired: Semaphore::new(ctx)?,
            ctx: ctx.clone(),
        })
    }

    /// Waits (bounded) for this slot's previous frame to finish.
    pub fn wait(&self) -> Result<()> {
        self.done.wait(FRAME_TIMEOUT_NS, "the previous frame")
    }

    /// Starts recording a new frame into the command buffer: unsignals the
    /// fence and resets the buffer. Call after [`FrameSync::wait`].
    pub fn begin(&self) -> Result<vk::CommandBuffer> {
        self.done.reset()?;
        let device = self.ctx.device();
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the fence said the buffer is no longer in use; its pool
        // allows resetting single buffers.
        unsafe {
            device
                .reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty())
                .ctx("resetting commands")?;
            device
                .begin_command_buffer(self.cmd, &begin)
                .ctx("beginning commands")?;
        }
        Ok(self.cmd)
    }

    /// The pool the command buffer comes from (the UI uploads textures with it).
    pub fn pool(&self) -> vk::CommandPool {
        self.pool.handle()
    }

    /// The frame's command buffer.
    pub fn cmd(&self) -> vk::CommandBuffer {
        self.cmd
    }

    /// Signalled when the frame's commands finish.
    pub fn done(&self) -> vk::Fence {
        self.done.handle()
    }

    /// Signalled when the acquired swapchain image may be written.
    pub fn acquired(&self) -> vk::Semaphore {
        self.acquired.handle()
    }
}
