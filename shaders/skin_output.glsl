// The end of every skinning vertex shader, GPU- or CPU-skinned: an object-space skinned position
// and normal to clip space (docs/math.md, "Skinning"):
//   world = model * p',   n_world = mat3(model) * n',   clip = view_proj * world
// One copy of this code for all of them, so the variants cannot drift apart.
#ifndef MARIONETTE_SKIN_OUTPUT_GLSL
#define MARIONETTE_SKIN_OUTPUT_GLSL
#include "layout.glsl"

layout(location = 0) out vec3 out_normal;
layout(location = 1) out vec4 out_albedo;

// Per-vertex albedo: white, or a weight view's colour (render --view).
layout(location = 4) in vec4 in_albedo;

void emit_skinned(vec4 skinned, vec3 skinned_normal) {
    out_albedo = in_albedo;
    vec4 world = scene.model * skinned;
    out_normal = mat3(scene.model) * skinned_normal;
    gl_Position = scene.view_proj * world;
}

#endif
