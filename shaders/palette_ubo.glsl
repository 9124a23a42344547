// The palette in a uniform buffer: `mat4 bones[MAX_BONES]`, std140, 64 bytes per bone (glam's
// Mat4 as raw bytes), and the palette_bone that skin_blend.glsl reads it through. Included by
// skin.vert and skin8.vert.
#ifndef MARIONETTE_PALETTE_UBO_GLSL
#define MARIONETTE_PALETTE_UBO_GLSL
#include "layout.glsl"

layout(std140, set = PALETTE_SET, binding = BONES_BINDING) uniform Bones {
    mat4 bones[MAX_BONES];
} palette;

mat4 palette_bone(uint joint) {
    return palette.bones[joint];
}

#endif
