#version 450
// Compute pre-skinning (compute-skin, src/gpu/compute_skin.rs) of 4 influences a vertex; the
// body, with the equations and buffer layouts, is skin_compute.glsl.
#include "skin_compute.glsl"
