// The end of every skinning vertex shader, GPU- or CPU-skinned: an object-space skinned position
// and normal to clip space (docs/math.md, "Skinning"):
//   world = model * p',   n_world = mat3(model) * n',   clip = view_proj * world
// The world position also travels to the fragment shader, which looks it up in the shadow map
// when shadows are on (shade_shadowed.frag). A shadow pass binds the light's scene uniforms, so
// the same code puts the vertex in the light's clip space.
// One copy of this code for all of them, so the variants cannot drift apart.
#ifndef MARIONETTE_SKIN_OUTPUT_GLSL
#define MARIONETTE_SKIN_OUTPUT_GLSL
#include "layout.glsl"

layout(location = 0) out vec3 out_normal;
layout(location = 1) out vec4 out_albedo;
layout(location = 2) out vec3 out_world;

// Per-vertex albedo: white, or a weight view's colour (render --view).
layout(location = 4) in vec4 in_albedo;

// The base-colour texture coordinate (TEXCOORD_0) in xy, and in z whether the vertex's material
// is textured (1) or not (0); the albedo stream's second attribute. Passed on unchanged.
layout(location = 6) in vec3 in_uv;
layout(location = 3) out vec3 out_uv;

void emit_skinned(vec4 skinned, vec3 skinned_normal) {
    out_albedo = in_albedo;
    out_uv = in_uv;
    vec4 world = scene.model * skinned;
    out_normal = mat3(scene.model) * skinned_normal;
    out_world = world.xyz;
    gl_Position = scene.view_proj * world;
}

#endif
