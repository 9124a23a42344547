#version 450
// The ground with the character's shadow (`--shadows on`, grid_body.glsl, shadow.glsl): where
// the light is hidden the floor keeps SHADOW_FLOOR of its colour.
#include "shadow.glsl"

const float SHADOW_FLOOR = 0.45;

float ground_visibility(vec3 world) {
    return mix(SHADOW_FLOOR, 1.0, shadow_visibility(world, vec3(0.0, 1.0, 0.0)));
}

#include "grid_body.glsl"
