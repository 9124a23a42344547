// The inputs every GPU-skinning vertex shader reads (LBS in skin_body.glsl, DQS in
// skin_dqs.vert): the rest vertex, its 4 weights and joints, and the capture buffer that the
// specialization constant CAPTURE_POSITIONS switches on (`marionette skin --gpu`).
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

#endif
