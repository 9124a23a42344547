#version 450
// The lit surface with the character's shadow (`--shadows on`): the direct light is scaled by
// the share of the shadow map's PCF taps that see the light (shadow.glsl, shade_body.glsl).
#include "shadow.glsl"

float light_visibility(vec3 world, vec3 n) {
    return shadow_visibility(world, n);
}

#include "shade_body.glsl"
