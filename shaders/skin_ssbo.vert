#version 450
// GPU skinning with the palette in a storage buffer (ssbo-dynamic): `mat4 bones[]`, std430,
// 64 bytes per bone, one instance's palette selected by the dynamic offset. The body is
// skin_body.glsl.
#include "layout.glsl"

layout(std430, set = PALETTE_SET, binding = BONES_BINDING) readonly buffer Bones {
    mat4 bones[];
} palette;

mat4 palette_bone(uint joint) {
    return palette.bones[joint];
}

#include "skin_body.glsl"
