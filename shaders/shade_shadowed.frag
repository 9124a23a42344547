#version 450
// The lit surface with the character's shadow (`--shadows on`): the direct light is scaled by
// the share of the shadow map's PCF taps that see the light (shadow.glsl, shade_body.glsl).
// The skinned renderer's only: its albedo takes the base-colour texture (set 0).
#define BASE_COLOR_TEXTURE
#include "shadow.glsl"

float light_visibility(vec3 world, vec3 n) {
    return shadow_visibility(world, n);
}

#include "shade_body.glsl"
