#version 450
// Compute pre-skinning of 8 influences a vertex (glTF's JOINTS_1/WEIGHTS_1 in a fourth buffer,
// binding SECOND_BINDING): compute-skin's shader for a mesh with a vertex of more than 4.
#define SKIN_INFLUENCES_8
#include "skin_compute.glsl"
