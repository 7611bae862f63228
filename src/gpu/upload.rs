//! Uploading texels into a sampled image.

use std::sync::Arc;

use ash::vk;

use super::commands::{submit_once, transition, Transition};
use super::{Buffer, Context, Image, ImageDesc};
use crate::error::Result;

/// Creates an sRGB texture from tightly packed RGBA8 texels and leaves it in
/// SHADER_READ_ONLY_OPTIMAL.
pub fn texture_rgba8(
    ctx: &Arc<Context>,
    name: &str,
    width: u32,
    height: u32,
    rgba: &[u8],
) -> Result<Image> {
    let image = Image::new(ctx, name, ImageDesc::texture_srgb(width, height))?;
    let staging = Buffer::with_data(
        ctx,
        "texture staging",
        rgba,
        vk::BufferUsageFlags::TRANSFER_SRC,
    )?;
    let device = ctx.device();
    let range = image.desc().full_range();
    submit_once(ctx, "a texture upload", |cmd| {
        transition(
            device,
            cmd,
            image.handle(),
            range,
            Transition {
                old: vk::ImageLayout::UNDEFINED,
                new: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::NONE,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: vk::PipelineStageFlags2::COPY,
                dst_access: vk::AccessFlags2::TRANSFER_WRITE,
            },
        );
        let region = [vk::BufferImageCopy::default()
            .image_subresource(
                vk::ImageSubresourceLayers::default()
                    .aspect_mask(vk::ImageAspectFlags::COLOR)
                    .layer_count(1),
            )
            .image_extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })];
        // SAFETY: cmd is recording; the image is in TRANSFER_DST_OPTIMAL.
        unsafe {
            device.cmd_copy_buffer_to_image(
                cmd,
                staging.handle(),
                image.handle(),
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &region,
            )
        };
        transition(
            device,
            cmd,
            image.handle(),
            range,
            Transition {
                old: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                new: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::COPY,
                src_access: vk::AccessFlags2::TRANSFER_WRITE,
                dst_stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
                dst_access: vk::AccessFlags2::SHADER_SAMPLED_READ,
            },
        );
        Ok(())
    })?;
    Ok(image)
}
