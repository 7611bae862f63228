//! Descriptor set layouts and a pool-plus-set pair, both RAII.

use std::sync::Arc;

use ash::vk;

use super::Context;
use crate::error::{Result, VkContext};

/// The stages every binding and push range is visible to.
pub const STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw()
        | vk::ShaderStageFlags::FRAGMENT.as_raw()
        | vk::ShaderStageFlags::COMPUTE.as_raw(),
);

/// A descriptor set layout.
pub struct SetLayout {
    ctx: Arc<Context>,
    layout: vk::DescriptorSetLayout,
    bindings: Vec<(vk::DescriptorType, u32)>,
}

impl SetLayout {
    /// Creates a layout with `bindings[i] = (type, count)` at binding `i`, visible
    /// to the vertex, fragment and compute stages. Any buffer or image type may be
    /// used, the `_DYNAMIC` buffer types included (their offsets are given
    /// when binding, see [`DescriptorSet::bind_graphics`]).
    pub fn new(ctx: &Arc<Context>, bindings: &[(vk::DescriptorType, u32)]) -> Result<SetLayout> {
        let raw: Vec<vk::DescriptorSetLayoutBinding> = bindings
            .iter()
            .enumerate()
            .map(|(i, &(ty, count))| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(ty)
                    .descriptor_count(count)
                    .stage_flags(STAGES)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&raw);
        // SAFETY: valid create info.
        let layout = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_descriptor_set_layout(&info, None) })
            .ctx("creating a descriptor set layout")?;
        Ok(SetLayout {
            ctx: ctx.clone(),
            layout,
            bindings: bindings.to_vec(),
        })
    }

    /// The raw handle.
    pub fn handle(&self) -> vk::DescriptorSetLayout {
        self.layout
    }
}

impl Drop for SetLayout {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: pipelines made with it are already destroyed or keep no reference.
        unsafe {
            self.ctx
                .device()
                .destroy_descriptor_set_layout(self.layout, None)
        };
    }
}

/// The distance between consecutive elements of `size` bytes in a buffer read
/// through a dynamic descriptor of type `ty`: `size` rounded up to the device's
/// minimum offset alignment for that kind of buffer.
pub fn dynamic_stride(ctx: &Context, ty: vk::DescriptorType, size: u64) -> u64 {
    let limits = ctx.limits();
    let align = match ty {
        vk::DescriptorType::STORAGE_BUFFER | vk::DescriptorType::STORAGE_BUFFER_DYNAMIC => {
            limits.min_storage_buffer_offset_alignment
        }
        _ => limits.min_uniform_buffer_offset_alignment,
    }
    .max(1);
    size.div_ceil(align) * align
}

/// A pool holding exactly one set of a given layout.
pub struct DescriptorSet {
    ctx: Arc<Context>,
    pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
}

impl DescriptorSet {
    /// Allocates one set of `layout`.
    pub fn new(ctx: &Arc<Context>, layout: &SetLayout) -> Result<DescriptorSet> {
        let sizes: Vec<vk::DescriptorPoolSize> = layout
            .bindings
            .iter()
            .map(|&(ty, count)| vk::DescriptorPoolSize {
                ty,
                descriptor_count: count,
            })
            .collect();
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid create info.
        let pool = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_descriptor_pool(&info, None) })
            .ctx("creating a descriptor pool")?;
        let mut this = DescriptorSet {
            ctx: ctx.clone(),
            pool,
            set: vk::DescriptorSet::null(),
        };
        let layouts = [layout.handle()];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: the pool was sized for exactly this layout.
        this.set = super::fault::create()
            .and_then(|()| unsafe { ctx.device().allocate_descriptor_sets(&alloc) })
            .ctx("allocating a descriptor set")?[0];
        Ok(this)
    }

    /// Points storage-buffer `binding` at all of `buffer`.
    pub fn write_storage_buffer(&self, binding: u32, buffer: vk::Buffer) {
        self.write_buffer(
            binding,
            vk::DescriptorType::STORAGE_BUFFER,
            buffer,
            0,
            vk::WHOLE_SIZE,
        );
    }

    /// Points buffer `binding`, of descriptor type `ty` (as in the layout:
    /// UNIFORM_BUFFER, STORAGE_BUFFER or their _DYNAMIC forms), at `range`
    /// bytes of `buffer` from `offset`. For the dynamic types the offset given
    /// when binding the set is added to `offset`, so `range` is the size of
    /// one element (one view's data), not of the whole buffer.
    pub fn write_buffer(
        &self,
        binding: u32,
        ty: vk::DescriptorType,
        buffer: vk::Buffer,
        offset: u64,
        range: u64,
    ) {
        let info = [vk::DescriptorBufferInfo {
            buffer,
            offset,
            range,
        }];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(ty)
            .buffer_info(&info);
        // SAFETY: the set is not in use by pending GPU work (written before recording).
        unsafe { self.ctx.device().update_descriptor_sets(&[write], &[]) };
    }

    /// Points the UNIFORM_TEXEL_BUFFER at `binding` at `view`.
    pub fn write_texel_buffer(&self, binding: u32, view: vk::BufferView) {
        let views = [view];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
            .texel_buffer_view(&views);
        // SAFETY: the set is not in use by pending GPU work (written before
        // recording); the binding is a texel buffer in its layout.
        unsafe { self.ctx.device().update_descriptor_sets(&[write], &[]) };
    }

    /// Points UNIFORM_BUFFER_DYNAMIC `binding` at elements of `range` bytes of
    /// `buffer`; which element is read is the dynamic offset given at bind time.
    pub fn write_uniform_dynamic(&self, binding: u32, buffer: vk::Buffer, range: u64) {
        let ty = vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC;
        self.write_buffer(binding, ty, buffer, 0, range);
    }

    /// Points STORAGE_BUFFER_DYNAMIC `binding` at elements of `range` bytes of
    /// `buffer`, as [`DescriptorSet::write_uniform_dynamic`] does for uniforms.
    pub fn write_storage_dynamic(&self, binding: u32, buffer: vk::Buffer, range: u64) {
        let ty = vk::DescriptorType::STORAGE_BUFFER_DYNAMIC;
        self.write_buffer(binding, ty, buffer, 0, range);
    }

    /// Binds the set as set `index` of `layout` for graphics, with one offset
    /// per dynamic binding, in binding order (each a multiple of
    /// [`dynamic_stride`]'s alignment).
    pub fn bind_graphics(
        &self,
        cmd: vk::CommandBuffer,
        layout: vk::PipelineLayout,
        index: u32,
        dynamic_offsets: &[u32],
    ) {
        // SAFETY: cmd is recording; the set matches `layout`'s set `index`
        // (the caller's contract, checked by validation).
        unsafe {
            self.ctx.device().cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layout,
                index,
                &[self.set],
                dynamic_offsets,
            )
        };
    }

    /// Fills the combined-image-sampler array at `binding`, element `i` = `views[i]`.
    pub fn write_textures(&self, binding: u32, sampler: vk::Sampler, views: &[vk::ImageView]) {
        let infos: Vec<vk::DescriptorImageInfo> = views
            .iter()
            .map(|&view| vk::DescriptorImageInfo {
                sampler,
                image_view: view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            })
            .collect();
        self.write_images(binding, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, &infos);
    }

    /// Points the storage image at `binding` at `view` (in the GENERAL layout).
    pub fn write_storage_image(&self, binding: u32, view: vk::ImageView) {
        let info = [vk::DescriptorImageInfo {
            sampler: vk::Sampler::null(),
            image_view: view,
            image_layout: vk::ImageLayout::GENERAL,
        }];
        self.write_images(binding, vk::DescriptorType::STORAGE_IMAGE, &info);
    }

    /// Writes the image descriptors `infos` of type `ty` at `binding`.
    fn write_images(
        &self,
        binding: u32,
        ty: vk::DescriptorType,
        infos: &[vk::DescriptorImageInfo],
    ) {
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(ty)
            .image_info(infos);
        // SAFETY: the set is live and not in use by pending GPU work; the
        // binding's type and count match its layout (the caller's duty).
        unsafe { self.ctx.device().update_descriptor_sets(&[write], &[]) };
    }

    /// The raw set.
    pub fn handle(&self) -> vk::DescriptorSet {
        self.set
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: destroying the pool frees the set; no pending work uses it.
        unsafe { self.ctx.device().destroy_descriptor_pool(self.pool, None) };
    }
}
