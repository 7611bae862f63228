//! GPU timestamps around the passes of a frame, for the viewer's overlay.

use std::sync::Arc;

use ash::vk;

use crate::error::{Result, VkContext};
use crate::gpu::Context;

/// The passes of a frame, in the order they run.
pub const PASSES: [&str; 3] = ["mirror images", "scene and mirrors", "sRGB encode"];

/// A timestamp query pool: one stamp before the frame and one after each pass.
pub struct PassTimer {
    ctx: Arc<Context>,
    pool: vk::QueryPool,
    nanos_per_tick: f64,
}

impl PassTimer {
    /// `None` when the queue cannot write timestamps.
    pub fn new(ctx: &Arc<Context>) -> Result<Option<PassTimer>> {
        // SAFETY: plain query.
        let families = unsafe {
            ctx.instance()
                .get_physical_device_queue_family_properties(ctx.physical_device())
        };
        let valid_bits = families
            .get(ctx.queue_family() as usize)
            .map_or(0, |f| f.timestamp_valid_bits);
        if valid_bits == 0 || ctx.limits().timestamp_compute_and_graphics == vk::FALSE {
            return Ok(None);
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(PASSES.len() as u32 + 1);
        // SAFETY: valid create info; destroyed in Drop.
        let pool =
            unsafe { ctx.device().create_query_pool(&info, None) }.ctx("creating a query pool")?;
        Ok(Some(PassTimer {
            ctx: ctx.clone(),
            pool,
            nanos_per_tick: f64::from(ctx.limits().timestamp_period),
        }))
    }

    /// Resets the pool and stamps the start (outside any rendering scope).
    pub fn start(&self, cmd: vk::CommandBuffer) {
        // SAFETY: cmd is recording, outside a rendering scope.
        unsafe {
            self.ctx
                .device()
                .cmd_reset_query_pool(cmd, self.pool, 0, PASSES.len() as u32 + 1);
        }
        self.stamp(cmd, 0);
    }

    /// Stamps the end of pass `pass` (0-based).
    pub fn end_of(&self, cmd: vk::CommandBuffer, pass: usize) {
        self.stamp(cmd, pass as u32 + 1);
    }

    fn stamp(&self, cmd: vk::CommandBuffer, query: u32) {
        // SAFETY: cmd is recording; the query was reset in `start`.
        unsafe {
            self.ctx.device().cmd_write_timestamp2(
                cmd,
                vk::PipelineStageFlags2::ALL_COMMANDS,
                self.pool,
                query,
            )
        };
    }

    /// Milliseconds per pass of the last completed frame (call after its fence).
    pub fn read(&self) -> Option<Vec<f64>> {
        let mut ticks = vec![0u64; PASSES.len() + 1];
        // SAFETY: the frame that wrote the queries has completed.
        unsafe {
            self.ctx.device().get_query_pool_results(
                self.pool,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64,
            )
        }
        .ok()?;
        Some(
            ticks
                .windows(2)
                .map(|w| w[1].saturating_sub(w[0]) as f64 * self.nanos_per_tick / 1e6)
                .collect(),
        )
    }
}

impl Drop for PassTimer {
    fn drop(&mut self) {
        // SAFETY: the owner idles the GPU before dropping the renderer.
        unsafe { self.ctx.device().destroy_query_pool(self.pool, None) };
    }
}
