#version 450
// Pass-through for pre-skinned vertices: skinned on the CPU (cpu-skinning; src/skin/batch.rs
// computes them with the same formula as skin_blend.glsl, in f32) or by the compute shader
// (compute-skin; skin.comp includes skin_blend.glsl). The position and normal arrive already
// skinned, in object space, and go through the same output code.
#include "layout.glsl"

layout(location = 0) in vec4 in_position;   // p' = S * p, w = sum of the weights
layout(location = 1) in vec3 in_normal;     // n' = mat3(S) * n

#include "skin_output.glsl"

void main() {
    emit_skinned(in_position, in_normal);
}
