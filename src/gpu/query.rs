//! GPU timestamps: a query pool of `TIMESTAMP` queries, read after the submission's fence.
//!
//! A timestamp records when all work submitted before it has passed `stage`. On lavapipe the clock
//! is the CPU's (timestampPeriod 1 ns), and transfer commands (copies, updates) run on the host
//! before the draw they feed, outside any timestamp pair (docs/architecture.md, "The platform"):
//! there the host-side spans are the figures to trust.

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::{GpuError, GpuResult, VkCall};
use super::owned::Owned;

pub struct TimestampPool {
    pool: Owned<vk::QueryPool>,
    count: u32,
}

impl TimestampPool {
    /// `count` timestamp queries; fails when the queue family has no timestamps.
    pub fn new(ctx: &Arc<Context>, name: &str, count: u32) -> GpuResult<TimestampPool> {
        if ctx.info().timestamp_valid_bits == 0 || count == 0 {
            return Err(GpuError::Unsupported(
                "the graphics queue family has no timestamps (timestampValidBits 0)".into(),
            ));
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(count);
        // SAFETY: valid create info; destroyed in Drop.
        let raw =
            unsafe { ctx.device().create_query_pool(&info, None) }.call("vkCreateQueryPool")?;
        Ok(TimestampPool {
            pool: Owned::created(ctx, name, raw),
            count,
        })
    }

    pub fn raw(&self) -> vk::QueryPool {
        self.pool.raw
    }

    pub fn count(&self) -> u32 {
        self.count
    }

    /// Every query's value in nanoseconds; call after the fence of the submission that wrote
    /// them has signalled.
    pub fn read_nanoseconds(&self) -> GpuResult<Vec<f64>> {
        let mut ticks = vec![0u64; self.count as usize];
        // SAFETY: the pool is alive; the fence of the writing submission signalled, so every
        // query is available (WAIT returns at once).
        unsafe {
            self.pool.ctx.device().get_query_pool_results(
                self.pool.raw,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .call("vkGetQueryPoolResults")?;
        let bits = self.pool.ctx.info().timestamp_valid_bits;
        let mask = if bits >= 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        let period = f64::from(self.pool.ctx.limits().timestamp_period);
        Ok(ticks.iter().map(|&t| (t & mask) as f64 * period).collect())
    }
}
