// Layout constants shared by the shaders and by Rust (src/gpu/layout.rs mirrors them; the test
// `shader_layout_constants_match_rust` checks that the two agree).
#ifndef MARIONETTE_LAYOUT_GLSL
#define MARIONETTE_LAYOUT_GLSL

// Descriptor set 0 binding of the per-frame scene uniforms (camera and light).
#define SCENE_BINDING 0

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
