//! GPU timestamps around the passes of a frame, for the viewer's overlay and
//! `mirage bench --passes`.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu::query::QueryPool;
use crate::gpu::Context;

/// The passes of a frame, in the order they run: the offscreen work done
/// once per frame (explosion maps, curved placement, cube maps), each
/// portal's offscreen images, the main pass, the encode, the copy back.
pub const PASSES: [&str; 5] = [
    "frame offscreen",
    "portal images",
    "scene and mirrors",
    "sRGB encode",
    "copy back",
];

/// A timestamp query pool: one stamp before the frame and one after each pass.
pub struct PassTimer {
    pool: QueryPool,
}

impl PassTimer {
    /// `None` when the queue cannot write timestamps.
    pub fn new(ctx: &Arc<Context>) -> Result<Option<PassTimer>> {
        let pool = QueryPool::timestamps(ctx, PASSES.len() as u32 + 1)?;
        Ok(pool.map(|pool| PassTimer { pool }))
    }

    /// Resets the pool and stamps the start (outside any rendering scope).
    pub fn start(&self, cmd: vk::CommandBuffer) {
        self.pool.reset(cmd);
        self.stamp(cmd, 0);
    }

    /// Stamps the end of pass `pass` (0-based).
    pub fn end_of(&self, cmd: vk::CommandBuffer, pass: usize) {
        self.stamp(cmd, pass as u32 + 1);
    }

    fn stamp(&self, cmd: vk::CommandBuffer, query: u32) {
        self.pool
            .write_timestamp(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, query);
    }

    /// Milliseconds per pass of the last completed frame (call after its fence).
    pub fn read(&self) -> Option<Vec<f64>> {
        let ticks = self.pool.read().ok().flatten()?;
        let nanos_per_tick = self.pool.nanos_per_tick();
        Some(
            ticks
                .windows(2)
                .map(|w| w[1].saturating_sub(w[0]) as f64 * nanos_per_tick / 1e6)
                .collect(),
        )
    }
}
