// The body shared by every GPU-skinning vertex shader: the blend of skin_blend.glsl (docs/math.md,
// "Skinning") applied to the vertex's inputs. Each variant (skin.vert, skin_ssbo.vert, ...)
// differs only in where the palette lives: it declares its palette block and
//   mat4 palette_bone(uint joint)    the skinning matrix T_anim,k * T_rest,k^-1 of bone k
// and then includes this file. With SKIN_INFLUENCES_8 defined first, it blends the vertex's
// 8 influences (skin_lbs8), else its 4.
//
// With the specialization constant CAPTURE_POSITIONS the same shader also stores each skinned
// position (object space) in a storage buffer, which `marionette skin --gpu` reads back: the
// positions that are checked are the ones that are drawn.
#include "skin_blend.glsl"
#include "skin_inputs.glsl"
#include "skin_output.glsl"

void main() {
    vec4 skinned;
    vec3 skinned_normal;
#ifdef SKIN_INFLUENCES_8
    skin_lbs8(in_position, in_normal, in_weights, in_joints, in_weights1, in_joints1, skinned,
              skinned_normal);
#else
    skin_lbs(in_position, in_normal, in_weights, in_joints, skinned, skinned_normal);
#endif
    if (CAPTURE_POSITIONS) {
        captured.positions[gl_VertexIndex] = skinned;
    }
    emit_skinned(skinned, skinned_normal);
}
