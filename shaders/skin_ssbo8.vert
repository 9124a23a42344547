#version 450
// skin_ssbo.vert with 8 influences a vertex (glTF's JOINTS_1/WEIGHTS_1 at locations 5 and 7,
// skin_inputs.glsl): ssbo-dynamic's shader for a mesh with a vertex of more than 4 influences,
// so that a glTF rig too large for ubo-dynamic's uniform block keeps its 8 when it falls back
// to a storage buffer (docs/gltf.md, "Import").
#define SKIN_INFLUENCES_8
#include "palette_ssbo.glsl"
#include "skin_body.glsl"
