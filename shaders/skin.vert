#version 450
// GPU skinning with the palette in a uniform buffer: `mat4 bones[MAX_BONES]`, std140, 64 bytes
// per bone (glam's Mat4 as raw bytes). The palette source of the ubo-dynamic (the default),
// push-descriptor, staging-copy and update-buffer strategies; the body is skin_body.glsl.
#include "layout.glsl"

layout(std140, set = PALETTE_SET, binding = BONES_BINDING) uniform Bones {
    mat4 bones[MAX_BONES];
} palette;

mat4 palette_bone(uint joint) {
    return palette.bones[joint];
}

#include "skin_body.glsl"
