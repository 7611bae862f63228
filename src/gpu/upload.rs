//! Uploading texels into a sampled image.

use std::sync::Arc;

use ash::vk;

use super::commands::{submit_once, transition, Transition};
use super::{Buffer, Context, Image, ImageDesc};
use crate::error::Result;

/// Largest staging buffer an upload uses. A texture larger than this goes up
/// in bands of rows through the one buffer, so a 16384² texture (1 GiB of
/// texels) needs 64 MiB of staging, not a second GiB.
const STAGING_BYTES: u64 = 64 << 20;

/// Creates an sRGB texture from tightly packed RGBA8 texels and leaves it in
/// SHADER_READ_ONLY_OPTIMAL.
pub fn texture_rgba8(
    ctx: &Arc<Context>,
    name: &str,
    width: u32,
    height: u32,
    rgba: &[u8],
) -> Result<Image> {
    let desc = ImageDesc::texture_srgb(width, height);
    upload_in_bands(ctx, name, desc, rgba, STAGING_BYTES, TO_SHADER)
}

/// Creates an 8-bit UNORM image from tightly packed RGBA8 bytes (already
/// sRGB-encoded, like the renderer's output) and leaves it in
/// TRANSFER_SRC_OPTIMAL, to be blitted to the screen.
pub fn blit_source_rgba8(
    ctx: &Arc<Context>,
    name: &str,
    width: u32,
    height: u32,
    rgba: &[u8],
) -> Result<Image> {
    let desc = ImageDesc::texture_srgb(width, height);
    let desc = ImageDesc {
        format: vk::Format::R8G8B8A8_UNORM,
        // Sampled only because every image gets a view.
        usage: vk::ImageUsageFlags::TRANSFER_DST
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::SAMPLED,
        ..desc
    };
    upload_in_bands(ctx, name, desc, rgba, STAGING_BYTES, TO_BLIT_SOURCE)
}

/// [`texture_rgba8`] into an image of `desc`, through at most `staging_bytes`
/// of staging (one row at least).
fn upload_in_bands(
    ctx: &Arc<Context>,
    name: &str,
    desc: ImageDesc,
    rgba: &[u8],
    staging_bytes: u64,
    finally: Transition,
) -> Result<Image> {
    let vk::Extent2D { width, height } = desc.extent;
    let image = Image::new(ctx, name, desc)?;
    let row_bytes = u64::from(width) * 4;
    let band_rows = (staging_bytes / row_bytes.max(1)).clamp(1, u64::from(height.max(1))) as u32;
    let mut staging = Buffer::new(
        ctx,
        "texture staging",
        u64::from(band_rows) * row_bytes,
        vk::BufferUsageFlags::TRANSFER_SRC,
        gpu_allocator::MemoryLocation::CpuToGpu,
    )?;
    let device = ctx.device();
    let range = image.desc().full_range();
    let mut y0 = 0;
    while y0 < height {
        let y1 = (y0 + band_rows).min(height);
        let (first, last) = (y0 == 0, y1 == height);
        let bytes = (u64::from(y0) * row_bytes) as usize..(u64::from(y1) * row_bytes) as usize;
        // submit_once waited for the previous band's copy: the buffer is free.
        staging.write(&rgba[bytes])?;
        submit_once(ctx, "a texture upload", |cmd| {
            if first {
                transition(device, cmd, image.handle(), range, TO_TRANSFER);
            }
            let region = [vk::BufferImageCopy::default()
                .image_subresource(
                    vk::ImageSubresourceLayers::default()
                        .aspect_mask(vk::ImageAspectFlags::COLOR)
                        .layer_count(1),
                )
                .image_offset(vk::Offset3D {
                    x: 0,
                    y: y0 as i32,
                    z: 0,
                })
                .image_extent(vk::Extent3D {
                    width,
                    height: y1 - y0,
                    depth: 1,
                })];
            // SAFETY: cmd is recording; the image is in TRANSFER_DST_OPTIMAL
            // (the first band's transition, or the earlier bands' submissions).
            unsafe {
                device.cmd_copy_buffer_to_image(
                    cmd,
                    staging.handle(),
                    image.handle(),
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &region,
                )
            };
            if last {
                transition(device, cmd, image.handle(), range, finally);
            }
            Ok(())
        })?;
        y0 = y1;
    }
    Ok(image)
}

const TO_TRANSFER: Transition = Transition {
    old: vk::ImageLayout::UNDEFINED,
    new: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
    src_stage: vk::PipelineStageFlags2::NONE,
    src_access: vk::AccessFlags2::NONE,
    dst_stage: vk::PipelineStageFlags2::COPY,
    dst_access: vk::AccessFlags2::TRANSFER_WRITE,
};

const TO_BLIT_SOURCE: Transition = Transition {
    old: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
    new: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
    src_stage: vk::PipelineStageFlags2::COPY,
    src_access: vk::AccessFlags2::TRANSFER_WRITE,
    dst_stage: vk::PipelineStageFlags2::BLIT,
    dst_access: vk::AccessFlags2::TRANSFER_READ,
};

const TO_SHADER: Transition = Transition {
    old: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
    new: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    src_stage: vk::PipelineStageFlags2::COPY,
    src_access: vk::AccessFlags2::TRANSFER_WRITE,
    dst_stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
    dst_access: vk::AccessFlags2::SHADER_SAMPLED_READ,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::readback::{readback_buffer, record_copy};

    /// A texture uploaded in bands of 3 rows (and a last band of 2) reads
    /// back exactly as given.
    #[test]
    fn banded_upload_places_every_row() {
        let Some(ctx) = crate::gpu::context::validated_test_context() else {
            return;
        };
        let counts = ctx.validation();
        let (w, h) = (37u32, 50u32);
        let texels: Vec<u8> = (0..w * h * 4).map(|i| (i * 7 + i / 4) as u8).collect();
        let desc = ImageDesc::texture_srgb(w, h).with_usage(
            vk::ImageUsageFlags::TRANSFER_DST
                | vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::TRANSFER_SRC,
        );
        let image = upload_in_bands(
            &ctx,
            "banded",
            desc,
            &texels,
            u64::from(w) * 4 * 3,
            TO_SHADER,
        )
        .unwrap();
        let buffer = readback_buffer(&ctx, &image).unwrap();
        let device = ctx.device();
        let range = image.desc().full_range();
        submit_once(&ctx, "a test readback", |cmd| {
            let to_src = Transition {
                old: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                new: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::FRAGMENT_SHADER,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: vk::PipelineStageFlags2::COPY,
                dst_access: vk::AccessFlags2::TRANSFER_READ,
            };
            transition(device, cmd, image.handle(), range, to_src);
            record_copy(device, cmd, &image, &buffer);
            Ok(())
        })
        .unwrap();
        assert!(
            buffer.read().unwrap() == texels.as_slice(),
            "rows misplaced"
        );
        drop((buffer, image, ctx));
        assert_eq!(counts.total(), 0, "validation messages");
    }
}
