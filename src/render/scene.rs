//! The per-frame scene uniforms: camera, model transform and light. Mirrors the `Scene` block
//! of `shaders/layout.glsl` (std140); `tests/shader_layout.rs` checks the offsets against the
//! compiled SPIR-V.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct SceneUniforms {
    pub view_proj: Mat4,
    pub model: Mat4,
    /// xyz: unit vector towards the light (world space).
    pub light_dir: Vec4,
    pub base_color: Vec4,
    pub sky_color: Vec4,
    pub ground_color: Vec4,
}

/// A neutral clay albedo (linear).
pub const BASE_COLOR: Vec3 = Vec3::new(0.55, 0.47, 0.40);
/// Hemispheric ambient: cool from the sky, warm and dim from the ground.
pub const SKY_COLOR: Vec3 = Vec3::new(0.32, 0.35, 0.42);
pub const GROUND_COLOR: Vec3 = Vec3::new(0.12, 0.10, 0.09);
/// Towards the key light, from the upper front-left (world space; normalised where used). The
/// shadow map looks along it (`render::light`).
pub const LIGHT_TOWARDS: Vec3 = Vec3::new(0.4, 0.8, 0.45);
/// The plain background (linear; the sRGB target encodes it).
pub const BACKGROUND: [f32; 4] = [0.045, 0.05, 0.06, 1.0];

impl SceneUniforms {
    /// The house lighting: a key light from the upper front-left, over the given camera.
    pub fn lit(view_proj: Mat4, model: Mat4) -> SceneUniforms {
        SceneUniforms {
            view_proj,
            model,
            light_dir: LIGHT_TOWARDS.normalize().extend(0.0),
            base_color: BASE_COLOR.extend(1.0),
            sky_color: SKY_COLOR.extend(1.0),
            ground_color: GROUND_COLOR.extend(1.0),
        }
    }
}
