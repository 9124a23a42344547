//! Rust mirrors of `shaders/layout.glsl`. `tests/shader_layout.rs` parses the GLSL `#define`s
//! and the compiled SPIR-V and checks that these agree.

/// Descriptor set 0 (the renderer's) bindings.
pub const SCENE_BINDING: u32 = 0;
pub const CAPTURE_BINDING: u32 = 2;
/// The base-colour texture (a combined image sampler; 1×1 white for a mesh without one).
pub const BASE_COLOR_TEXTURE_BINDING: u32 = 3;

/// Descriptor set 1 holds the bone palette; the upload strategy (`crate::gpu::palette`) owns it.
pub const PALETTE_SET: u32 = 1;
pub const BONES_BINDING: u32 = 0;

/// Push constants: the ground in bytes 0..48, the instance's first bone (ssbo-indexed) at 48.
pub const INSTANCE_PUSH_OFFSET: u32 = 48;
pub const PUSH_CONSTANT_BYTES: u32 = 64;

/// Matrices in one bone palette (`mat4 bones[MAX_BONES]`, std140: 64 bytes each).
pub const MAX_BONES: usize = 1024;

/// Bytes of one palette entry: a column-major `mat4`, which is also glam's `Mat4` layout.
pub const BONE_STRIDE: usize = 64;

/// Bytes of one `ubo-mat3x4` palette entry: a std140 `mat3x4`, three vec4 (the affine rows).
pub const BONE_STRIDE_MAT3X4: usize = 48;

/// Bytes of the whole `Bones` block.
pub const PALETTE_BYTES: usize = MAX_BONES * BONE_STRIDE;
