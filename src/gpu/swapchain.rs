//! The window's swapchain: made for the surface's current size, remade when
//! it goes out of date, with one "rendered" semaphore per image.

use std::sync::Arc;

use ash::{khr, vk};

use super::image::COLOR_RANGE;
use super::sync::Semaphore;
use super::Context;
use crate::error::{Error, Result, VkContext};

/// A swapchain and what presenting to it needs.
pub struct Swapchain {
    ctx: Arc<Context>,
    loader: khr::swapchain::Device,
    swapchain: vk::SwapchainKHR,
    /// Its images (owned by the swapchain).
    pub images: Vec<vk::Image>,
    /// A view of each image (the UI draws into it).
    pub views: Vec<vk::ImageView>,
    /// Signalled when rendering into image `i` is done; waited on by presentation.
    pub rendered: Vec<Semaphore>,
    /// Pixel format (an 8-bit UNORM one: frames arrive already sRGB-encoded).
    pub format: vk::Format,
    /// Pixel size.
    pub extent: vk::Extent2D,
}

impl Swapchain {
    /// A swapchain for the context's surface at `size` (used when the surface
    /// leaves the size to the application).
    pub fn new(ctx: &Arc<Context>, size: (u32, u32), old: Option<&Swapchain>) -> Result<Swapchain> {
        let surface = ctx
            .surface()
            .ok_or(Error::Usage("the context has no window surface".into()))?;
        let pd = ctx.physical_device();
        // SAFETY: plain queries on valid handles.
        let (caps, formats) = unsafe {
            (
                surface
                    .loader
                    .get_physical_device_surface_capabilities(pd, surface.surface),
                surface
                    .loader
                    .get_physical_device_surface_formats(pd, surface.surface),
            )
        };
        let (caps, formats) = (
            caps.ctx("querying the surface")?,
            formats.ctx("querying surface formats")?,
        );
        // Frames are encoded to sRGB by mirage itself; a *_SRGB swapchain would
        // encode them a second time.
        let format = formats
            .iter()
            .find(|f| {
                matches!(
                    f.format,
                    vk::Format::B8G8R8A8_UNORM | vk::Format::R8G8B8A8_UNORM
                )
            })
            .ok_or_else(|| {
                Error::NoVulkan("the window offers no 8-bit UNORM format to present in".into())
            })?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: size
                    .0
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: size
                    .1
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.surface)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::COLOR_ATTACHMENT)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |o| o.swapchain));
        let loader = khr::swapchain::Device::new(ctx.instance(), ctx.device());
        // SAFETY: valid create info; the old swapchain (if any) is retired, not destroyed, here.
        let swapchain = super::fault::create()
            .and_then(|()| unsafe { loader.create_swapchain(&info, None) })
            .ctx("creating the swapchain")?;
        let mut this = Swapchain {
            ctx: ctx.clone(),
            loader,
            swapchain,
            images: Vec::new(),
            views: Vec::new(),
            rendered: Vec::new(),
            format: format.format,
            extent,
        };
        // SAFETY: the swapchain is valid.
        this.images = unsafe { this.loader.get_swapchain_images(swapchain) }
            .ctx("listing swapchain images")?;
        for &image in &this.images.clone() {
            let info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format.format)
                .subresource_range(COLOR_RANGE);
            // SAFETY: the image belongs to the swapchain; the view is destroyed in Drop.
            this.views.push(
                super::fault::create()
                    .and_then(|()| unsafe { ctx.device().create_image_view(&info, None) })
                    .ctx("creating a swapchain view")?,
            );
            this.rendered.push(Semaphore::new(ctx)?);
        }
        Ok(this)
    }

    /// Acquires the next image; `None` when the swapchain must be remade.
    pub fn acquire(&self, signal: vk::Semaphore) -> Result<Option<u32>> {
        // SAFETY: valid swapchain and semaphore; a bounded wait.
        match unsafe {
            self.loader
                .acquire_next_image(self.swapchain, 5_000_000_000, signal, vk::Fence::null())
        } {
            Ok((index, false)) => Ok(Some(index)),
            // Suboptimal: the semaphore is signalled; present this one, remake after.
            Ok((index, true)) => Ok(Some(index)),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(None),
            Err(vk::Result::TIMEOUT | vk::Result::NOT_READY) => Err(Error::Timeout {
                what: "acquiring a swapchain image",
                seconds: 5.0,
            }),
            Err(result) => Err(Error::Vulkan {
                context: "acquiring a swapchain image",
                result,
            }),
        }
    }

    /// Presents image `index` after `rendered[index]`; false when the swapchain
    /// is out of date or suboptimal and should be remade.
    pub fn present(&self, queue: vk::Queue, index: u32) -> Result<bool> {
        let waits = [self.rendered[index as usize].handle()];
        let swapchains = [self.swapchain];
        let indices = [index];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the queue is externally synchronised by the caller.
        match unsafe { self.loader.queue_present(queue, &info) } {
            Ok(false) => Ok(true),
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(false),
            Err(result) => Err(Error::Vulkan {
                context: "presenting",
                result,
            }),
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // The `rendered` semaphores free themselves after this.
        // SAFETY: the owner waits for the device to be idle before dropping it.
        unsafe {
            for &v in &self.views {
                self.ctx.device().destroy_image_view(v, None);
            }
            self.loader.destroy_swapchain(self.swapchain, None);
        }
    }
}
