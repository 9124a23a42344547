#version 450
// GPU skinning with the palette in a uniform buffer (palette_ubo.glsl). The palette source of
// the ubo-dynamic (the default), push-descriptor, staging-copy and update-buffer strategies;
// the body is skin_body.glsl. skin8.vert is the same with 8 influences a vertex.
#include "palette_ubo.glsl"
#include "skin_body.glsl"
