// Linear blend skinning (docs/math.md, "Skinning"): the one copy of the formula, shared by every
// GPU-skinning vertex shader (through skin_body.glsl) and by the compute pre-skinning
// (skin.comp). The includer declares where the palette lives,
//   mat4 palette_bone(uint joint)    the skinning matrix T_anim,k * T_rest,k^-1 of bone k,
// and then includes this file.
//   S = sum_i w_i * bones[j_i]            (the 4 largest weights, renormalised on the CPU)
//   p' = S * p,   n' = mat3(S) * n        (normalised in the fragment shader)
// The four terms are summed left to right, as src/skin/batch.rs does on the CPU.
#ifndef MARIONETTE_SKIN_BLEND_GLSL
#define MARIONETTE_SKIN_BLEND_GLSL

void skin_lbs(vec3 position, vec3 normal, vec4 weights, uvec4 joints,
              out vec4 skinned, out vec3 skinned_normal) {
    mat4 skin = weights.x * palette_bone(joints.x)
              + weights.y * palette_bone(joints.y)
              + weights.z * palette_bone(joints.z)
              + weights.w * palette_bone(joints.w);
    skinned = skin * vec4(position, 1.0);
    skinned_normal = mat3(skin) * normal;
}

#endif
