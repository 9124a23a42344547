#version 450
// GPU skinning with the palette in a storage buffer (ssbo-dynamic, palette_ssbo.glsl). The
// body is skin_body.glsl. skin_ssbo8.vert is the same with 8 influences a vertex.
#include "palette_ssbo.glsl"
#include "skin_body.glsl"
