// Linear blend skinning (docs/math.md, "Skinning"): the one copy of the formula, shared by every
// GPU-skinning vertex shader (through skin_body.glsl) and by the compute pre-skinning
// (skin.comp). The includer declares where the palette lives,
//   mat4 palette_bone(uint joint)    the skinning matrix T_anim,k * T_rest,k^-1 of bone k,
// and then includes this file.
//   S = sum_i w_i * bones[j_i]            (the 4 largest weights, renormalised on the CPU;
//                                          or, skin_lbs8, up to 8 in two sets of 4)
//   p' = S * p,   n' = mat3(S) * n        (normalised in the fragment shader)
// The four terms are summed left to right, as src/skin/batch.rs does on the CPU; the 8-term
// blend adds the second set's sum to the first's.
#ifndef MARIONETTE_SKIN_BLEND_GLSL
#define MARIONETTE_SKIN_BLEND_GLSL

mat4 blend4(vec4 weights, uvec4 joints) {
    return weights.x * palette_bone(joints.x)
         + weights.y * palette_bone(joints.y)
         + weights.z * palette_bone(joints.z)
         + weights.w * palette_bone(joints.w);
}

void skin_lbs(vec3 position, vec3 normal, vec4 weights, uvec4 joints,
              out vec4 skinned, out vec3 skinned_normal) {
    mat4 skin = blend4(weights, joints);
    skinned = skin * vec4(position, 1.0);
    skinned_normal = mat3(skin) * normal;
}

// Eight influences: the first 4 (the largest, not renormalised: all 8 sum to 1) and the rest.
void skin_lbs8(vec3 position, vec3 normal, vec4 weights, uvec4 joints, vec4 weights1,
               uvec4 joints1, out vec4 skinned, out vec3 skinned_normal) {
    mat4 skin = blend4(weights, joints) + blend4(weights1, joints1);
    skinned = skin * vec4(position, 1.0);
    skinned_normal = mat3(skin) * normal;
}

#endif
