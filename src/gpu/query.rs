//! Timestamp and pipeline-statistics query pools, RAII.

use std::sync::Arc;

use ash::vk;

use super::Context;
use crate::error::{Error, Result, VkContext};

/// A pool of `count` timestamp queries on the graphics queue, or of one
/// pipeline-statistics query ([`QueryPool::draw_counts`]).
pub struct QueryPool {
    ctx: Arc<Context>,
    pool: vk::QueryPool,
    count: u32,
    nanos_per_tick: f64,
}

impl QueryPool {
    /// `count` timestamp queries; `None` when the graphics queue cannot
    /// write timestamps (no valid bits, or not on graphics and compute).
    pub fn timestamps(ctx: &Arc<Context>, count: u32) -> Result<Option<QueryPool>> {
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
            .query_count(count);
        let nanos_per_tick = f64::from(ctx.limits().timestamp_period);
        QueryPool::create(ctx, &info, nanos_per_tick).map(Some)
    }

    /// One pipeline-statistics query counting the triangles drawn (input
    /// assembly) and the fragments shaded, in that order (the order of
    /// their flag bits); `None` where the device has no such queries.
    pub fn draw_counts(ctx: &Arc<Context>) -> Result<Option<QueryPool>> {
        if !ctx.pipeline_statistics() {
            return Ok(None);
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::PIPELINE_STATISTICS)
            .pipeline_statistics(
                vk::QueryPipelineStatisticFlags::INPUT_ASSEMBLY_PRIMITIVES
                    | vk::QueryPipelineStatisticFlags::FRAGMENT_SHADER_INVOCATIONS,
            )
            .query_count(1);
        QueryPool::create(ctx, &info, 0.0).map(Some)
    }

    /// The pool `info` describes (its `query_count` queries).
    fn create(
        ctx: &Arc<Context>,
        info: &vk::QueryPoolCreateInfo,
        nanos_per_tick: f64,
    ) -> Result<QueryPool> {
        // SAFETY: valid create info; destroyed in Drop.
        let pool = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_query_pool(info, None) })
            .ctx("creating a query pool")?;
        Ok(QueryPool {
            ctx: ctx.clone(),
            pool,
            count: info.query_count,
            nanos_per_tick,
        })
    }

    /// Begins query 0 (of a [`QueryPool::draw_counts`] pool, reset, outside
    /// a rendering scope).
    pub fn begin(&self, cmd: vk::CommandBuffer) {
        // SAFETY: cmd is recording; the query exists and was reset.
        unsafe {
            self.ctx
                .device()
                .cmd_begin_query(cmd, self.pool, 0, vk::QueryControlFlags::empty())
        };
    }

    /// Ends query 0, begun by [`QueryPool::begin`] in this command buffer.
    pub fn end(&self, cmd: vk::CommandBuffer) {
        // SAFETY: cmd is recording, and the query is active in it.
        unsafe { self.ctx.device().cmd_end_query(cmd, self.pool, 0) };
    }

    /// The two counts of a [`QueryPool::draw_counts`] pool, once the
    /// commands that wrote them have completed; `None` while not available.
    pub fn read_counts(&self) -> Result<Option<[u64; 2]>> {
        let mut counts = [[0u64; 2]; 1];
        Ok(self
            .results(&mut counts, "reading pipeline statistics")?
            .then_some(counts[0]))
    }

    /// Copies every query's results into `data` (one element a query):
    /// false while some are not available yet.
    fn results<T>(&self, data: &mut [T], context: &'static str) -> Result<bool> {
        // SAFETY: `data` holds one element per query of the pool (the
        // callers size it so), each the size of that query's results.
        let result = unsafe {
            self.ctx.device().get_query_pool_results(
                self.pool,
                0,
                data,
                vk::QueryResultFlags::TYPE_64,
            )
        };
        match result {
            Ok(()) => Ok(true),
            Err(vk::Result::NOT_READY) => Ok(false),
            Err(result) => Err(Error::Vulkan { context, result }),
        }
    }

    /// Records the reset of every query (outside any rendering scope, before
    /// they are written again).
    pub fn reset(&self, cmd: vk::CommandBuffer) {
        // SAFETY: cmd is recording, outside a rendering scope.
        unsafe {
            self.ctx
                .device()
                .cmd_reset_query_pool(cmd, self.pool, 0, self.count)
        };
    }

    /// Records a timestamp into `query`, taken once all earlier commands
    /// have passed `stage`. Out-of-range queries are ignored (and logged).
    pub fn write_timestamp(
        &self,
        cmd: vk::CommandBuffer,
        stage: vk::PipelineStageFlags2,
        query: u32,
    ) {
        if query >= self.count {
            log::error!("timestamp query {query} of a pool of {}", self.count);
            return;
        }
        // SAFETY: cmd is recording; the query exists and was reset.
        unsafe {
            self.ctx
                .device()
                .cmd_write_timestamp2(cmd, stage, self.pool, query)
        };
    }

    /// The raw ticks of every query, once the commands that wrote them have
    /// completed; `None` while some are not available yet.
    pub fn read(&self) -> Result<Option<Vec<u64>>> {
        let mut ticks = vec![0u64; self.count as usize];
        Ok(self
            .results(&mut ticks, "reading timestamps")?
            .then_some(ticks))
    }

    /// Nanoseconds per timestamp tick.
    pub fn nanos_per_tick(&self) -> f64 {
        self.nanos_per_tick
    }

    /// How many queries the pool has.
    pub fn count(&self) -> u32 {
        self.count
    }

    /// The raw handle, valid while `self` lives.
    pub fn handle(&self) -> vk::QueryPool {
        self.pool
    }
}

impl Drop for QueryPool {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: the owner drops it only after the work writing it has completed.
        unsafe { self.ctx.device().destroy_query_pool(self.pool, None) };
    }
}
