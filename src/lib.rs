//! mirage: classic real-time reflection and refraction techniques on raw
//! Vulkan, measured against a ray-traced ground truth.

pub mod accuracy;
pub mod bench;
pub mod capture;
pub mod compare;
pub mod console;
pub mod diff;
pub mod error;
pub mod gpu;
pub mod host;
pub mod interrupt;
pub mod optics;
pub mod output;
pub mod reference;
pub mod render;
pub mod render_compare;
pub mod scene;
pub mod viewer;

pub use error::{Error, Result};
pub use render::{render_to_image, RenderOptions, Renderer};
pub use scene::Scene;
