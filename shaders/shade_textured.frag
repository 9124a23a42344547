#version 450
// The skinned renderer's lit surface without shadows: shade.frag's, with the albedo multiplied
// by the base-colour texture (shade_body.glsl, BASE_COLOR_TEXTURE).
#define BASE_COLOR_TEXTURE

float light_visibility(vec3 world, vec3 n) {
    return 1.0;
}

#include "shade_body.glsl"
