//! The only module that owns raw Vulkan lifetimes. Everything here is RAII: a
//! resource holds an `Arc<Context>` and frees itself (and its memory) on drop.

pub mod buffer;
pub mod commands;
pub mod context;
pub mod descriptors;
mod device;
pub mod fault;
pub mod image;
pub mod pipeline;
pub mod pipeline_cache;
pub mod query;
pub mod readback;
pub mod rendering;
pub mod sampler;
pub mod shaders;
pub mod swapchain;
pub mod sync;
pub mod upload;
pub mod validation;

pub use buffer::{Buffer, TexelView};
pub use context::{Context, ContextOptions};
pub use image::{Image, ImageDesc};
pub use sampler::Sampler;
pub use validation::ValidationCounts;
