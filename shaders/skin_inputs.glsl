// The inputs every GPU-skinning vertex shader reads (LBS in skin_body.glsl, DQS in
// skin_dqs.vert): the rest vertex, its 4 weights and joints, and the capture buffer that the
// specialization constant CAPTURE_POSITIONS switches on (`marionette skin --gpu`).
// With SKIN_INFLUENCES_8 defined (skin8.vert, skin_ssbo8.vert) a second set of 4 follows
// (glTF's JOINTS_1/WEIGHTS_1, docs/gltf.md "Import"), in binding 3 of the vertex input at
// locations 5 and 7: 4 is the albedo (skin_output.glsl), 6 the texture coordinate.
#ifndef MARIONETTE_SKIN_INPUTS_GLSL
#define MARIONETTE_SKIN_INPUTS_GLSL
#include "layout.glsl"

layout(std430, set = 0, binding = CAPTURE_BINDING) writeonly buffer Captured {
    vec4 positions[];
} captured;

layout(constant_id = 0) const bool CAPTURE_POSITIONS = false;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_weights;
layout(location = 3) in uvec4 in_joints;
#ifdef SKIN_INFLUENCES_8
layout(location = 5) in vec4 in_weights1;
layout(location = 7) in uvec4 in_joints1;
#endif

#endif
