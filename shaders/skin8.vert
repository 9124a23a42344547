#version 450
// skin.vert with 8 influences a vertex (glTF's JOINTS_1/WEIGHTS_1 at locations 5 and 7,
// skin_inputs.glsl): ubo-dynamic's shader for a mesh with a vertex of more than 4 influences
// (docs/gltf.md, "Import"). Meshes with 4 keep skin.vert and its vertex input.
#define SKIN_INFLUENCES_8
#include "palette_ubo.glsl"
#include "skin_body.glsl"
