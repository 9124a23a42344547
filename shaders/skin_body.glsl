// Linear blend skinning (docs/math.md, "Skinning"), the body shared by every GPU-skinning vertex
// shader. Each variant (skin.vert, skin_ssbo.vert, ...) differs only in where the palette lives:
// it declares its palette block and
//   mat4 palette_bone(uint joint)    the skinning matrix T_anim,k * T_rest,k^-1 of bone k
// and then includes this file.
//   S = sum_i w_i * bones[j_i]            (the 4 largest weights, renormalised on the CPU)
//   p' = S * p,   n' = mat3(S) * n        (normalised in the fragment shader)
//
// With the specialization constant CAPTURE_POSITIONS the same shader also stores each skinned
// position (object space) in a storage buffer, which `marionette skin --gpu` reads back: the
// positions that are checked are the ones that are drawn.
#include "skin_inputs.glsl"
#include "skin_output.glsl"

void main() {
    mat4 skin = in_weights.x * palette_bone(in_joints.x)
              + in_weights.y * palette_bone(in_joints.y)
              + in_weights.z * palette_bone(in_joints.z)
              + in_weights.w * palette_bone(in_joints.w);
    vec4 skinned = skin * vec4(in_position, 1.0);
    if (CAPTURE_POSITIONS) {
        captured.positions[gl_VertexIndex] = skinned;
    }
    emit_skinned(skinned, mat3(skin) * in_normal);
}
