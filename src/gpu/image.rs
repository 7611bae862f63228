//! Images described as plain data first (`ImageDesc`), then created as RAII
//! values that own their view and memory.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::Context;
use crate::error::{Error, Result, VkContext};

/// The one mip level and layer of a colour image (swapchain images, which
/// have no [`ImageDesc`], use it directly).
pub const COLOR_RANGE: vk::ImageSubresourceRange = vk::ImageSubresourceRange {
    aspect_mask: vk::ImageAspectFlags::COLOR,
    base_mip_level: 0,
    level_count: 1,
    base_array_layer: 0,
    layer_count: 1,
};

/// The defaults every single-layer constructor fills in (its extent, format,
/// usage and aspect are always overwritten).
const SINGLE_LAYER: ImageDesc = ImageDesc {
    extent: vk::Extent2D {
        width: 0,
        height: 0,
    },
    format: vk::Format::UNDEFINED,
    usage: vk::ImageUsageFlags::empty(),
    aspect: vk::ImageAspectFlags::COLOR,
    layers: 1,
    view_type: vk::ImageViewType::TYPE_2D,
    cube_compatible: false,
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
    /// Array layers (6 for a cube map).
    pub layers: u32,
    /// The type of [`Image::view`]: `TYPE_2D` (one layer), `TYPE_2D_ARRAY` or
    /// `CUBE` (six layers, `cube_compatible`).
    pub view_type: vk::ImageViewType,
    /// Created with `CUBE_COMPATIBLE`, so cube views of it may exist.
    pub cube_compatible: bool,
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
            ..SINGLE_LAYER
        }
    }

    /// The frame's own HDR target: an [`ImageDesc::hdr_target`] that the
    /// encode pass reads as a storage image too.
    pub fn frame_hdr_target(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        let desc = ImageDesc::hdr_target(width, height, format);
        ImageDesc {
            usage: desc.usage | vk::ImageUsageFlags::STORAGE,
            ..desc
        }
    }

    /// The 8-bit output image (sRGB-encoded by the encode pass) that is read back.
    pub fn output_target(width: u32, height: u32) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D { width, height },
            format: vk::Format::R8G8B8A8_UNORM,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            aspect: vk::ImageAspectFlags::COLOR,
            ..SINGLE_LAYER
        }
    }

    /// A depth + stencil attachment of the device's depth-stencil format.
    pub fn depth_stencil(width: u32, height: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D { width, height },
            format,
            usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            aspect: vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL,
            ..SINGLE_LAYER
        }
    }

    /// An sRGB texture filled by a transfer and sampled by shaders.
    pub fn texture_srgb(width: u32, height: u32) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D { width, height },
            format: vk::Format::R8G8B8A8_SRGB,
            usage: vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED,
            aspect: vk::ImageAspectFlags::COLOR,
            ..SINGLE_LAYER
        }
    }

    /// A cube map rendered face by face (or all at once with multiview) and
    /// sampled as a cube: `size`² texels, six layers in the order +X, −X, +Y,
    /// −Y, +Z, −Z. [`Image::view`] is a cube view, [`Image::layer_view`] gives
    /// each face.
    pub fn cube_target(size: u32, format: vk::Format) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D {
                width: size,
                height: size,
            },
            format,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            aspect: vk::ImageAspectFlags::COLOR,
            layers: 6,
            view_type: vk::ImageViewType::CUBE,
            cube_compatible: true,
        }
    }

    /// A colour target of `layers` layers seen as one 2D array (layered or
    /// multiview rendering, array sampling).
    pub fn array_target(width: u32, height: u32, format: vk::Format, layers: u32) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D { width, height },
            format,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            aspect: vk::ImageAspectFlags::COLOR,
            layers,
            view_type: vk::ImageViewType::TYPE_2D_ARRAY,
            cube_compatible: false,
        }
    }

    /// An integer colour target holding one `u32` per texel (object or
    /// primitive IDs), read back exactly; integer formats cannot blend.
    pub fn id_target(width: u32, height: u32) -> ImageDesc {
        ImageDesc {
            extent: vk::Extent2D { width, height },
            format: vk::Format::R32_UINT,
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            aspect: vk::ImageAspectFlags::COLOR,
            ..SINGLE_LAYER
        }
    }

    /// The same image with `usage` added (e.g. `TRANSFER_SRC` to read it back).
    pub fn with_usage(self, usage: vk::ImageUsageFlags) -> ImageDesc {
        ImageDesc {
            usage: self.usage | usage,
            ..self
        }
    }

    /// Why `self` cannot be created as it stands, if it cannot: view types
    /// the layer count or flags do not allow are caught here rather than by
    /// the validation layer (or not at all, without it).
    fn check(&self) -> Option<String> {
        let square = self.extent.width == self.extent.height;
        match self.view_type {
            _ if self.layers == 0 => Some("an image needs at least one layer".into()),
            vk::ImageViewType::TYPE_2D if self.layers != 1 => Some(format!(
                "a 2D view covers one layer, this image has {}",
                self.layers
            )),
            vk::ImageViewType::TYPE_2D | vk::ImageViewType::TYPE_2D_ARRAY => None,
            vk::ImageViewType::CUBE if self.layers == 6 && self.cube_compatible && square => None,
            vk::ImageViewType::CUBE => Some(format!(
                "a cube view needs 6 square layers of a cube-compatible image \
                 (layers {}, {}x{}, cube-compatible {})",
                self.layers, self.extent.width, self.extent.height, self.cube_compatible
            )),
            other => Some(format!("view type {other:?} is not supported")),
        }
    }
}

/// An image, its memory, a view of all of it and, for layered images, a 2D
/// view of each layer.
pub struct Image {
    ctx: Arc<Context>,
    image: vk::Image,
    view: vk::ImageView,
    /// One per layer when there are several (rendering one cube face at a
    /// time); empty for single-layer images, whose `view` already is that.
    layer_views: Vec<vk::ImageView>,
    allocation: Option<Allocation>,
    desc: ImageDesc,
}

impl Image {
    /// Creates the image `desc` describes, in device-local memory.
    pub fn new(ctx: &Arc<Context>, name: &str, desc: ImageDesc) -> Result<Image> {
        if let Some(why) = desc.check() {
            return Err(Error::Usage(format!("image `{name}`: {why}")));
        }
        let flags = if desc.cube_compatible {
            vk::ImageCreateFlags::CUBE_COMPATIBLE
        } else {
            vk::ImageCreateFlags::empty()
        };
        let info = vk::ImageCreateInfo::default()
            .flags(flags)
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.extent.width,
                height: desc.extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(desc.layers)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; the handle is owned by the returned Image.
        let image = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_image(&info, None) })
            .ctx("creating an image")?;
        // From here on `this` owns every handle, so an error below frees them.
        let mut this = Image {
            ctx: ctx.clone(),
            image,
            view: vk::ImageView::null(),
            layer_views: Vec::new(),
            allocation: None,
            desc,
        };
        // SAFETY: image is a valid handle.
        let requirements = unsafe { ctx.device().get_image_memory_requirements(image) };
        super::fault::allocate()?;
        let allocation = ctx.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the memory handle is only used to bind, while the allocation lives.
        let (memory, offset) = (unsafe { allocation.memory() }, allocation.offset());
        // Owned by `this` before binding, so a failed bind frees it too.
        this.allocation = Some(allocation);
        super::fault::create()
            // SAFETY: the allocation satisfies the image's requirements and is bound once.
            .and_then(|()| unsafe { ctx.device().bind_image_memory(image, memory, offset) })
            .ctx("binding image memory")?;
        this.view = this.create_view(desc.view_type, desc.full_range())?;
        if desc.layers > 1 {
            for layer in 0..desc.layers {
                let view = this.create_view(vk::ImageViewType::TYPE_2D, desc.layer_range(layer))?;
                this.layer_views.push(view);
            }
        }
        Ok(this)
    }

    fn create_view(
        &self,
        view_type: vk::ImageViewType,
        range: vk::ImageSubresourceRange,
    ) -> Result<vk::ImageView> {
        let info = vk::ImageViewCreateInfo::default()
            .image(self.image)
            .view_type(view_type)
            .format(self.desc.format)
            .subresource_range(range);
        // SAFETY: the image is bound to memory; the caller stores the view in
        // `self`, whose Drop destroys it.
        super::fault::create()
            .and_then(|()| unsafe { self.ctx.device().create_image_view(&info, None) })
            .ctx("creating an image view")
    }

    /// The raw image, valid while `self` lives.
    pub fn handle(&self) -> vk::Image {
        self.image
    }

    /// A view of the whole image, of the description's `view_type`.
    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    /// A 2D view of layer `layer` alone (for a cube, face `layer`), to render
    /// into one layer at a time; `None` past the last layer. For a
    /// single-layer image it is [`Image::view`].
    pub fn layer_view(&self, layer: u32) -> Option<vk::ImageView> {
        if self.desc.layers == 1 {
            return (layer == 0).then_some(self.view);
        }
        self.layer_views.get(layer as usize).copied()
    }

    /// The description it was made from.
    pub fn desc(&self) -> &ImageDesc {
        &self.desc
    }
}

impl ImageDesc {
    /// The subresource range of the whole image: every layer.
    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default()
            .aspect_mask(self.aspect)
            .level_count(1)
            .layer_count(self.layers)
    }

    /// The subresource range of layer `layer` alone.
    pub fn layer_range(&self, layer: u32) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default()
            .aspect_mask(self.aspect)
            .level_count(1)
            .base_array_layer(layer)
            .layer_count(1)
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: GPU work using the image has completed (fenced submissions).
        unsafe {
            for &view in &self.layer_views {
                self.ctx.device().destroy_image_view(view, None);
            }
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
