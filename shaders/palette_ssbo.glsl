// The palette in a storage buffer: `mat4 bones[]`, std430, 64 bytes per bone, one instance's
// palette selected by the dynamic offset, and the palette_bone that skin_blend.glsl reads it
// through. Included by skin_ssbo.vert and skin_ssbo8.vert.
#ifndef MARIONETTE_PALETTE_SSBO_GLSL
#define MARIONETTE_PALETTE_SSBO_GLSL
#include "layout.glsl"

layout(std430, set = PALETTE_SET, binding = BONES_BINDING) readonly buffer Bones {
    mat4 bones[];
} palette;

mat4 palette_bone(uint joint) {
    return palette.bones[joint];
}

#endif
