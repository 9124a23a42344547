//! Rust mirrors of `shaders/layout.glsl`. `tests/shader_layout.rs` parses the GLSL `#define`s
//! and the compiled SPIR-V and checks that these agree.

/// Descriptor set 0 bindings.
pub const SCENE_BINDING: u32 = 0;
pub const BONES_BINDING: u32 = 1;
pub const CAPTURE_BINDING: u32 = 2;

/// Matrices in one bone palette (`mat4 bones[MAX_BONES]`, std140: 64 bytes each).
pub const MAX_BONES: usize = 1024;

/// Bytes of one palette entry: a column-major `mat4`, which is also glam's `Mat4` layout.
pub const BONE_STRIDE: usize = 64;

/// Bytes of the whole `Bones` block.
pub const PALETTE_BYTES: usize = MAX_BONES * BONE_STRIDE;
