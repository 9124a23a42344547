#version 450
// The lit surface without shadows: the light reaches every fragment (shade_body.glsl).

float light_visibility(vec3 world, vec3 n) {
    return 1.0;
}

#include "shade_body.glsl"
