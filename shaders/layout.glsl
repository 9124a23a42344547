// Layout constants shared by the shaders and by Rust. The Rust mirror is
// `marionette::render::layout`; `tests/shader_layout.rs` checks that the two agree (the
// #defines below are parsed, the block offsets are read from the compiled SPIR-V).
#ifndef MARIONETTE_LAYOUT_GLSL
#define MARIONETTE_LAYOUT_GLSL

// Descriptor set 0 (the renderer's): the scene uniforms, the captured positions and the
// base-colour texture (shade_body.glsl with BASE_COLOR_TEXTURE; 1x1 white without one).
#define SCENE_BINDING 0
#define CAPTURE_BINDING 2
#define BASE_COLOR_TEXTURE_BINDING 3

// Descriptor set 1 (the upload strategy's, src/gpu/palette/): the bone palette.
#define PALETTE_SET 1
#define BONES_BINDING 0

// Push constants: the ground (grid.vert, grid.frag) in bytes 0..48, then the per-draw instance
// data of the strategies that index one big palette (skin_ssbo_indexed.vert).
#define INSTANCE_PUSH_OFFSET 48
#define PUSH_CONSTANT_BYTES 64

// Bones in one palette. 1024 mat4 = 65536 bytes, the smallest maxUniformBufferRange that
// lavapipe and most desktop GPUs offer; the renderer checks the device limit at start-up.
#define MAX_BONES 1024

// std140 block with the camera and the light, rewritten every frame.
layout(std140, set = 0, binding = SCENE_BINDING) uniform Scene {
    mat4 view_proj;      // clip = view_proj * world
    mat4 model;          // world = model * object
    vec4 light_dir;      // xyz: unit vector towards the light, world space
    vec4 base_color;     // rgb: albedo of the surface
    vec4 sky_color;      // hemispheric ambient, from above
    vec4 ground_color;   // hemispheric ambient, from below
} scene;

#endif
