//! Images described as plain data first (`ImageDesc`), then created as RAII
//! values that own their view and memory.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::Context;
use crate::error::{Result, VkContext};

/// The one mip level and layer of a colour image (swapchain images, which
/// have no [`ImageDesc`], use it directly).
pub const COLOR_RANGE: vk::ImageSubresourceRange = vk::ImageSubresourceRange {
    aspect_mask: vk::ImageAspectFlags::COLOR,
    base_mip_level: 0,
    level_count: 1,
    base_array_layer: 0,
    layer_count: 1,
};

/// What an image is, before it exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageDesc {
    /// Width and height in texels.
    pub extent: vk::Extent2D,
    /// Texel format.
    pub format: vk::Format,
    /// How the image will be used.
    pub usage: vk::ImageUsageFlags,
    /// Aspects the view covers.
    pub aspect: vk::ImageAspectFlags,
}

impl ImageDesc {
    /// The linear, high-dynamic-range colour target every pass draws into and
    /// blends in; the encode pass samples it.
    pub fn hdr_target(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D { width, height },
            format,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            aspect: vk::ImageAspectFlags::COLOR,
        }
    }

    /// The 8-bit output image (sRGB-encoded by the encode pass) that is read back.
    pub fn output_target(width: u32, height: u32) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D { width, height },
            format: vk::Format::R8G8B8A8_UNORM,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            aspect: vk::ImageAspectFlags::COLOR,
        }
    }

    /// A depth + stencil attachment of the device's depth-stencil format.
    pub fn depth_stencil(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D { width, height },
            format,
            usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            aspect: vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL,
        }
    }

    /// An sRGB texture filled by a transfer and sampled by shaders.
    pub fn texture_srgb(width: u32, height: u32) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D { width, height },
            format: vk::Format::R8G8B8A8_SRGB,
            usage: vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED,
            aspect: vk::ImageAspectFlags::COLOR,
        }
    }
}

/// An image, its memory and a view of all of it.
pub struct Image {
    ctx: Arc<Context>,
    image: vk::Image,
    view: vk::ImageView,
    allocation: Option<Allocation>,
    desc: ImageDesc,
}

impl Image {
    /// Creates the image `desc` describes, in device-local memory.
    pub fn new(ctx: &Arc<Context>, name: &str, desc: ImageDesc) -> Result<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.extent.width,
                height: desc.extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; the handle is owned by the returned Image.
        let image = unsafe { ctx.device().create_image(&info, None) }.ctx("creating an image")?;
        let mut this = Image {
            ctx: ctx.clone(),
            image,
            view: vk::ImageView::null(),
            allocation: None,
            desc,
        };
        // SAFETY: image is a valid handle.
        let requirements = unsafe { ctx.device().get_image_memory_requirements(image) };
        let allocation = ctx.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the allocation satisfies the image's requirements and is bound once.
        unsafe {
            ctx.device()
                .bind_image_memory(image, allocation.memory(), allocation.offset())
        }
        .ctx("binding image memory")?;
        this.allocation = Some(allocation);
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(desc.format)
            .subresource_range(desc.full_range());
        // SAFETY: the image is bound to memory; the view is owned by `this`.
        this.view = unsafe { ctx.device().create_image_view(&view_info, None) }
            .ctx("creating an image view")?;
        Ok(this)
    }

    /// The raw image, valid while `self` lives.
    pub fn handle(&self) -> vk::Image {
        self.image
    }

    /// A view of the whole image.
    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    /// The description it was made from.
    pub fn desc(&self) -> &ImageDesc {
        &self.desc
    }
}

impl ImageDesc {
    /// The subresource range of the whole image.
    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default()
            .aspect_mask(self.aspect)
            .level_count(1)
            .layer_count(1)
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: GPU work using the image has completed (fenced submissions).
        unsafe {
            if self.view != vk::ImageView::null() {
                self.ctx.device().destroy_image_view(self.view, None);
            }
            self.ctx.device().destroy_image(self.image, None);
        }
        if let Some(allocation) = self.allocation.take() {
            if let Err(e) = self.ctx.allocator().free(allocation) {
                log::error!("freeing image memory: {e}");
            }
        }
    }
}

/// A sampler without mipmaps.
pub struct Sampler {
    ctx: Arc<Context>,
    sampler: vk::Sampler,
}

impl Sampler {
    fn new(
        ctx: &Arc<Context>,
        filter: vk::Filter,
        address: vk::SamplerAddressMode,
    ) -> Result<Sampler> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(address)
            .address_mode_v(address)
            .address_mode_w(address)
            .max_lod(0.0);
        // SAFETY: valid create info.
        let sampler =
            unsafe { ctx.device().create_sampler(&info, None) }.ctx("creating a sampler")?;
        Ok(Sampler {
            ctx: ctx.clone(),
            sampler,
        })
    }

    /// Bilinear filtering with repeat addressing and a single mip level: scene
    /// textures, as the reference tracer models them.
    pub fn bilinear_repeat(ctx: &Arc<Context>) -> Result<Sampler> {
        Sampler::new(ctx, vk::Filter::LINEAR, vk::SamplerAddressMode::REPEAT)
    }

    /// Bilinear filtering, clamped: reading rendered images.
    pub fn bilinear_clamp(ctx: &Arc<Context>) -> Result<Sampler> {
        Sampler::new(
            ctx,
            vk::Filter::LINEAR,
            vk::SamplerAddressMode::CLAMP_TO_EDGE,
        )
    }

    /// Nearest filtering, clamped: exact texel reads.
    pub fn nearest_clamp(ctx: &Arc<Context>) -> Result<Sampler> {
        Sampler::new(
            ctx,
            vk::Filter::NEAREST,
            vk::SamplerAddressMode::CLAMP_TO_EDGE,
        )
    }

    /// The raw handle.
    pub fn handle(&self) -> vk::Sampler {
        self.sampler
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: no pending GPU work uses it (fenced submissions).
        unsafe { self.ctx.device().destroy_sampler(self.sampler, None) };
    }
}
