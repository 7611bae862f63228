//! SPIR-V compiled by build.rs, and shader modules made from it.

use std::sync::Arc;

use ash::vk;

use super::Context;
use crate::error::{Error, Result, VkContext};

/// The compiled shaders, one `&[u8]` constant per file under `shaders/`.
pub mod spirv {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// A shader module.
pub struct ShaderModule {
    ctx: Arc<Context>,
    module: vk::ShaderModule,
}

impl ShaderModule {
    /// Creates a module from SPIR-V bytes.
    pub fn new(ctx: &Arc<Context>, spirv: &[u8]) -> Result<ShaderModule> {
        let words =
            ash::util::read_spv(&mut std::io::Cursor::new(spirv)).map_err(|_| Error::Vulkan {
                context: "reading built-in SPIR-V",
                result: vk::Result::ERROR_INVALID_SHADER_NV,
            })?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: the words are SPIR-V produced by glslang at build time.
        let module = super::fault::create()
            .and_then(|()| unsafe { ctx.device().create_shader_module(&info, None) })
            .ctx("creating a shader module")?;
        Ok(ShaderModule {
            ctx: ctx.clone(),
            module,
        })
    }

    /// The raw handle.
    pub fn handle(&self) -> vk::ShaderModule {
        self.module
    }
}

impl Drop for ShaderModule {
    fn drop(&mut self) {
        if self.ctx.is_stuck() {
            return; // the GPU may still use it: leak it (Context::is_stuck)
        }
        // SAFETY: modules are only needed during pipeline creation.
        unsafe { self.ctx.device().destroy_shader_module(self.module, None) };
    }
}
