//! Samplers, RAII.

use std::sync::Arc;

use ash::vk;

use super::Context;
use crate::error::{Result, VkContext};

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
        let sampler = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_sampler(&info, None) })
            .ctx("creating a sampler")?;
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
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: no pending GPU work uses it (fenced submissions).
        unsafe { self.ctx.device().destroy_sampler(self.sampler, None) };
    }
}
