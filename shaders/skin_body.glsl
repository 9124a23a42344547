// The body shared by every GPU-skinning vertex shader: the blend of skin_blend.glsl (docs/math.md,
// "Skinning") applied to the vertex's inputs. Each variant (skin.vert, skin_ssbo.vert, ...)
// differs only in where the palette lives: it declares its palette block and
//   mat4 palette_bone(uint joint)    the skinning matrix T_anim,k * T_rest,k^-1 of bone k
// and then includes this file.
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
    skin_lbs(in_position, in_normal, in_weights, in_joints, skinned, skinned_normal);
    if (CAPTURE_POSITIONS) {
        captured.positions[gl_VertexIndex] = skinned;
    }
    emit_skinned(skinned, skinned_normal);
}
