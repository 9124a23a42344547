//! The SPIR-V that `build.rs` compiled from `shaders/`, embedded in the binary.

use std::sync::Arc;

use ash::vk;

use super::context::Context;
use super::error::{GpuError, GpuResult, VkCall};
use super::owned::Owned;

macro_rules! spirv {
    ($file:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $file, ".spv"))
    };
}

pub const MESH_VERT: &[u8] = spirv!("mesh.vert");
pub const SHADE_FRAG: &[u8] = spirv!("shade.frag");
/// `shade.frag` with the base-colour texture (the skinned renderer's, set 0).
pub const SHADE_TEXTURED_FRAG: &[u8] = spirv!("shade_textured.frag");
/// GPU skinning, palette in a uniform buffer of mat4 (ubo-dynamic, push-descriptor,
/// staging-copy, update-buffer).
pub const SKIN_VERT: &[u8] = spirv!("skin.vert");
/// `skin.vert` with 8 influences a vertex (ubo-dynamic, for meshes with a vertex of more than 4).
pub const SKIN8_VERT: &[u8] = spirv!("skin8.vert");
/// GPU skinning, one instance's palette in a storage buffer (ssbo-dynamic).
pub const SKIN_SSBO_VERT: &[u8] = spirv!("skin_ssbo.vert");
/// `skin_ssbo.vert` with 8 influences a vertex (ssbo-dynamic, the large-rig fallback).
pub const SKIN_SSBO8_VERT: &[u8] = spirv!("skin_ssbo8.vert");
/// GPU skinning, every instance's palette in one storage buffer, base index pushed (ssbo-indexed).
pub const SKIN_SSBO_INDEXED_VERT: &[u8] = spirv!("skin_ssbo_indexed.vert");
/// GPU skinning, 48-byte palette entries (ubo-mat3x4).
pub const SKIN_MAT3X4_VERT: &[u8] = spirv!("skin_mat3x4.vert");
/// GPU skinning of every instance in one draw, palette from gl_InstanceIndex (instanced).
pub const SKIN_INSTANCED_VERT: &[u8] = spirv!("skin_instanced.vert");
pub const SKIN_DQS_VERT: &[u8] = spirv!("skin_dqs.vert");
/// Pass-through for pre-skinned vertices (cpu-skinning, compute-skin).
pub const CPU_SKINNED_VERT: &[u8] = spirv!("cpu_skinned.vert");
/// Linear blend skinning of every instance's vertices into a vertex buffer (compute-skin).
pub const SKIN_COMP: &[u8] = spirv!("skin.comp");
/// `skin.comp` with 8 influences a vertex, the second set in a fourth buffer (compute-skin).
pub const SKIN8_COMP: &[u8] = spirv!("skin8.comp");
pub const GRID_VERT: &[u8] = spirv!("grid.vert");
pub const GRID_FRAG: &[u8] = spirv!("grid.frag");
/// The lit surface and the ground with the directional light's shadow map (`--shadows on`).
pub const SHADE_SHADOWED_FRAG: &[u8] = spirv!("shade_shadowed.frag");
pub const GRID_SHADOWED_FRAG: &[u8] = spirv!("grid_shadowed.frag");
/// The skeleton overlay: world-space lines and points in a flat colour.
pub const LINES_VERT: &[u8] = spirv!("lines.vert");
pub const LINES_FRAG: &[u8] = spirv!("lines.frag");
/// The overlay's joints: round discs cut from the point squares.
pub const JOINTS_FRAG: &[u8] = spirv!("joints.frag");
/// The HUD: legends and panel labels in pixel coordinates, with an 8x8 bitmap font.
pub const HUD_VERT: &[u8] = spirv!("hud.vert");
pub const HUD_FRAG: &[u8] = spirv!("hud.frag");

pub type ShaderModule = Owned<vk::ShaderModule>;

impl ShaderModule {
    pub fn new(ctx: &Arc<Context>, name: &str, spirv: &[u8]) -> GpuResult<ShaderModule> {
        // include_bytes! gives no 4-byte alignment; read_spv copies into aligned words and checks the magic.
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
            .map_err(|e| GpuError::Unsupported(format!("shader {name}: invalid SPIR-V: {e}")))?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: words is SPIR-V produced by glslang at build time; destroyed in Drop.
        let raw = unsafe { ctx.device().create_shader_module(&info, None) }
            .call("vkCreateShaderModule")?;
        Ok(Owned::created(ctx, name, raw))
    }
}
