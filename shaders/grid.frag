#version 450
// The ground without shadows (grid_body.glsl): fully lit.

float ground_visibility(vec3 world) {
    return 1.0;
}

#include "grid_body.glsl"
