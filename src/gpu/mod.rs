//! The Vulkan layer on raw ash. It knows nothing of skeletons: it offers a context, memory,
//! buffers, images, pipelines, command submission and readback, each an RAII wrapper that holds
//! an `Arc<Context>` and destroys its Vulkan object in `Drop`.
//!
//! All `unsafe` of the project lives here, each block with a `// SAFETY:` comment.

pub mod buffer;
pub mod command;
pub mod compute_skin;
pub mod context;
pub mod descriptor;
pub mod error;
pub mod image;
pub mod owned;
pub mod palette;
pub mod pass;
pub mod pipeline;
pub mod present;
pub mod query;
pub mod readback;
pub mod recorder;
pub mod ring;
pub mod semaphore;
pub mod shaders;
pub mod shadow_map;
pub mod submit;
pub mod surface;
pub mod swapchain;
pub mod texture;
pub mod upload;
pub mod validation;

pub use context::{Context, ContextOptions, DeviceInfo};
pub use error::{GpuError, GpuResult};
pub use validation::{Validation, ValidationCounter};
