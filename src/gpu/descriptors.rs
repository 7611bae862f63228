//! Descriptor set layouts and a pool-plus-set pair, both RAII.

use std::sync::Arc;

use ash::vk;

use super::Context;
use crate::error::{Result, VkContext};

/// A descriptor set layout.
pub struct SetLayout {
    ctx: Arc<Context>,
    layout: vk::DescriptorSetLayout,
    bindings: Vec<(vk::DescriptorType, u32)>,
}

impl SetLayout {
    /// Creates a layout with `bindings[i] = (type, count)` at binding `i`, visible
    /// to the vertex and fragment stages.
    pub fn new(ctx: &Arc<Context>, bindings: &[(vk::DescriptorType, u32)]) -> Result<SetLayout> {
        let raw: Vec<vk::DescriptorSetLayoutBinding> = bindings
            .iter()
            .enumerate()
            .map(|(i, &(ty, count))| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(ty)
                    .descriptor_count(count)
                    .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&raw);
        // SAFETY: valid create info.
        let layout = unsafe { ctx.device().create_descriptor_set_layout(&info, None) }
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
        // SAFETY: pipelines made with it are already destroyed or keep no reference.
        unsafe {
            self.ctx
                .device()
                .destroy_descriptor_set_layout(self.layout, None)
        };
    }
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
        let pool = unsafe { ctx.device().create_descriptor_pool(&info, None) }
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
        this.set = unsafe { ctx.device().allocate_descriptor_sets(&alloc) }
            .ctx("allocating a descriptor set")?[0];
        Ok(this)
    }

    /// Points storage-buffer `binding` at all of `buffer`.
    pub fn write_storage_buffer(&self, binding: u32, buffer: vk::Buffer) {
        let info = [vk::DescriptorBufferInfo {
            buffer,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .buffer_info(&info);
        // SAFETY: the set is not in use by pending GPU work (written before recording).
        unsafe { self.ctx.device().update_descriptor_sets(&[write], &[]) };
    }

    /// Points dynamic uniform-buffer `binding` at `range` bytes of `buffer`
    /// from its start; each bind adds its own dynamic offset.
    pub fn write_dynamic_uniform_buffer(&self, binding: u32, buffer: vk::Buffer, range: u64) {
        let info = [vk::DescriptorBufferInfo {
            buffer,
            offset: 0,
            range,
        }];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC)
            .buffer_info(&info);
        // SAFETY: the set is not in use by pending GPU work (written before recording).
        unsafe { self.ctx.device().update_descriptor_sets(&[write], &[]) };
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
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&infos);
        // SAFETY: as above.
        unsafe { self.ctx.device().update_descriptor_sets(&[write], &[]) };
    }

    /// The raw set.
    pub fn handle(&self) -> vk::DescriptorSet {
        self.set
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        // SAFETY: destroying the pool frees the set; no pending work uses it.
        unsafe { self.ctx.device().destroy_descriptor_pool(self.pool, None) };
    }
}
