//! Buffers with their memory: created, filled and freed as one RAII value.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::Context;
use crate::error::{Error, Result, VkContext};

/// A buffer and its allocation. Host-visible buffers can be written and read.
pub struct Buffer {
    ctx: Arc<Context>,
    buffer: vk::Buffer,
    allocation: Option<Allocation>,
    size: u64,
}

impl Buffer {
    /// Creates a buffer of `size` bytes in `location`.
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Buffer> {
        let size = size.max(4);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info; the handle is owned by the returned Buffer.
        let buffer = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_buffer(&info, None) })
            .ctx("creating a buffer")?;
        // From here on `this` owns the handle, so an error below frees it.
        let mut this = Buffer {
            ctx: ctx.clone(),
            buffer,
            allocation: None,
            size,
        };
        // SAFETY: buffer is a valid handle.
        let requirements = unsafe { ctx.device().get_buffer_memory_requirements(buffer) };
        super::fault::allocate()?;
        let allocation = ctx.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the memory handle is only used to bind, while the allocation lives.
        let (memory, offset) = (unsafe { allocation.memory() }, allocation.offset());
        // Owned by `this` before binding, so a failed bind frees it too.
        this.allocation = Some(allocation);
        super::fault::create()
            // SAFETY: the allocation satisfies the buffer's requirements and is bound once.
            .and_then(|()| unsafe { ctx.device().bind_buffer_memory(buffer, memory, offset) })
            .ctx("binding buffer memory")?;
        Ok(this)
    }

    /// A host-visible buffer holding `data`.
    pub fn with_data(
        ctx: &Arc<Context>,
        name: &str,
        data: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> Result<Buffer> {
        let mut buffer = Buffer::new(
            ctx,
            name,
            data.len() as u64,
            usage,
            MemoryLocation::CpuToGpu,
        )?;
        buffer.write(data)?;
        Ok(buffer)
    }

    /// Copies `data` to the start of a host-visible buffer.
    pub fn write(&mut self, data: &[u8]) -> Result<()> {
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or(Error::Vulkan {
                context: "writing a buffer that is not host-visible",
                result: vk::Result::ERROR_MEMORY_MAP_FAILED,
            })?;
        slice[..data.len()].copy_from_slice(data);
        Ok(())
    }

    /// The contents of a host-visible buffer.
    pub fn read(&self) -> Result<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..self.size as usize])
            .ok_or(Error::Vulkan {
                context: "reading a buffer that is not host-visible",
                result: vk::Result::ERROR_MEMORY_MAP_FAILED,
            })
    }

    /// The raw handle, valid while `self` lives.
    pub fn handle(&self) -> vk::Buffer {
        self.buffer
    }

    /// Size in bytes.
    pub fn size(&self) -> u64 {
        self.size
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: the owner drops a buffer only after the GPU work using it has
        // completed (submissions wait on their fence before returning).
        unsafe { self.ctx.device().destroy_buffer(self.buffer, None) };
        if let Some(allocation) = self.allocation.take() {
            if let Err(e) = self.ctx.allocator().free(allocation) {
                log::error!("freeing buffer memory: {e}");
            }
        }
    }
}

/// A buffer seen as an array of texels of one format: a uniform texel
/// buffer, which shaders read with `texelFetch`.
///
/// Why not a storage buffer: llvmpipe (Mesa 22) loads a storage buffer at
/// an index that differs between lanes one lane and one component at a
/// time, each behind a branch, where a texel fetch gathers the whole texel
/// of every lane without branching (docs/performance.md, change 23).
pub struct TexelView {
    ctx: Arc<Context>,
    view: vk::BufferView,
}

impl TexelView {
    /// A view of all of `buffer` (made with UNIFORM_TEXEL_BUFFER usage) as
    /// `format`, one texel per `format`'s size in bytes.
    pub fn new(ctx: &Arc<Context>, buffer: &Buffer, format: vk::Format) -> Result<TexelView> {
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer.handle())
            .format(format)
            .offset(0)
            .range(vk::WHOLE_SIZE);
        // SAFETY: valid create info; the view is owned by the returned value,
        // whose owner keeps `buffer` alive at least as long.
        let view = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_buffer_view(&info, None) })
            .ctx("creating a buffer view")?;
        Ok(TexelView {
            ctx: ctx.clone(),
            view,
        })
    }

    /// The raw handle.
    pub fn handle(&self) -> vk::BufferView {
        self.view
    }
}

impl Drop for TexelView {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: dropped only after the GPU work reading it has completed.
        unsafe { self.ctx.device().destroy_buffer_view(self.view, None) };
    }
}
