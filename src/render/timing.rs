//! GPU timestamps around the passes of a frame, for the viewer's overlay and
//! `mirage bench --passes`.

use std::cell::Cell;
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

/// A timestamp query pool: one stamp before the frame and one after each
/// pass; and where the device has them, the main pass's draw counts.
pub struct PassTimer {
    pool: QueryPool,
    counts: Option<QueryPool>,
    /// Whether the frame last recorded counted (see [`PassTimer::count_from`]).
    counted: Cell<bool>,
}

impl PassTimer {
    /// `None` when the queue cannot write timestamps.
    pub fn new(ctx: &Arc<Context>) -> Result<Option<PassTimer>> {
        let Some(pool) = QueryPool::timestamps(ctx, PASSES.len() as u32 + 1)? else {
            return Ok(None);
        };
        let counts = QueryPool::draw_counts(ctx)?;
        Ok(Some(PassTimer {
            pool,
            counts,
            counted: Cell::new(false),
        }))
    }

    /// Resets the pools and stamps the start (outside any rendering scope).
    pub fn start(&self, cmd: vk::CommandBuffer) {
        self.pool.reset(cmd);
        if let Some(counts) = &self.counts {
            counts.reset(cmd);
        }
        self.stamp(cmd, 0);
    }

    /// Starts counting the main pass's triangles and fragments (before its
    /// rendering scope begins), unless `unsafe_here`: the frame draws what
    /// the driver cannot count without crashing
    /// ([`Context::statistics_crash_interpolated`]); such a frame has no counts.
    pub fn count_from(&self, cmd: vk::CommandBuffer, unsafe_here: bool) {
        self.counted.set(false);
        if let Some(counts) = self.counts.as_ref().filter(|_| !unsafe_here) {
            counts.begin(cmd);
            self.counted.set(true);
        }
    }

    /// Stops counting (after the main pass's rendering scope ends).
    pub fn count_to(&self, cmd: vk::CommandBuffer) {
        if let Some(counts) = self.counts.as_ref().filter(|_| self.counted.get()) {
            counts.end(cmd);
        }
    }

    /// The main pass's (triangles, fragments) of the last completed frame,
    /// where the device counted them.
    pub fn read_counts(&self) -> Option<[u64; 2]> {
        if !self.counted.get() {
            return None;
        }
        self.counts.as_ref()?.read_counts().ok().flatten()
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
