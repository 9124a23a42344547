#version 450
// Linear blend skinning (docs/math.md, "Skinning"):
//   S = sum_i w_i * bones[j_i]            (the 4 largest weights, renormalised on the CPU)
//   p' = S * p,   n' = normalize(mat3(S) * n)
// bones[k] = T_anim,k * T_rest,k^-1 is the skinning matrix of bone k, rewritten every frame.
//
// With the specialization constant CAPTURE_POSITIONS the same shader also stores each skinned
// position (object space) in a storage buffer, which `marionette skin --gpu` reads back: the
// positions that are checked are the ones that are drawn.
#include "layout.glsl"

layout(std140, set = 0, binding = BONES_BINDING) uniform Bones {
    mat4 bones[MAX_BONES];
} palette;

layout(std430, set = 0, binding = CAPTURE_BINDING) writeonly buffer Captured {
    vec4 positions[];
} captured;

layout(constant_id = 0) const bool CAPTURE_POSITIONS = false;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_weights;
layout(location = 3) in uvec4 in_joints;

layout(location = 0) out vec3 out_normal;

void main() {
    mat4 skin = in_weights.x * palette.bones[in_joints.x]
              + in_weights.y * palette.bones[in_joints.y]
              + in_weights.z * palette.bones[in_joints.z]
              + in_weights.w * palette.bones[in_joints.w];
    vec4 skinned = skin * vec4(in_position, 1.0);
    if (CAPTURE_POSITIONS) {
        captured.positions[gl_VertexIndex] = skinned;
    }
    vec4 world = scene.model * skinned;
    out_normal = mat3(scene.model) * (mat3(skin) * in_normal);
    gl_Position = scene.view_proj * world;
}
