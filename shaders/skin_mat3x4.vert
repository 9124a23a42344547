#version 450
// GPU skinning from 48-byte palette entries (ubo-mat3x4): a skinning matrix is affine, its last
// row always 0 0 0 1, so only its top three rows travel. `mat3x4` is three vec4 columns in
// GLSL; the upload stores row r of the matrix in column r, so rows[r] is row r:
//   S = | rows[0] |        rows[r].w is the translation's component r
//       | rows[1] |
//       | rows[2] |
//       | 0 0 0 1 |
// Rebuilt as a mat4 here, the blend in skin_body.glsl is the same arithmetic on the same values
// as skin.vert's.
#include "layout.glsl"

layout(std140, set = PALETTE_SET, binding = BONES_BINDING) uniform Bones {
    mat3x4 bones[MAX_BONES];
} palette;

mat4 palette_bone(uint joint) {
    mat3x4 rows = palette.bones[joint];
    return mat4(vec4(rows[0].x, rows[1].x, rows[2].x, 0.0),
                vec4(rows[0].y, rows[1].y, rows[2].y, 0.0),
                vec4(rows[0].z, rows[1].z, rows[2].z, 0.0),
                vec4(rows[0].w, rows[1].w, rows[2].w, 1.0));
}

#include "skin_body.glsl"
