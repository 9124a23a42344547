#version 450
// Dual quaternion skinning (docs/math.md §9, Kavan et al.; the CPU reference is skin::dqs):
//   bone k's palette entry is its unit dual quaternion: dq[2k] = real q0 = quat(R_k),
//   dq[2k+1] = dual qe = 0.5 * (t_k, 0) * q0   (xyz the vector part, w the scalar part);
//   q = sum_i w_i sign_i dq_{j_i}, sign_i = -1 where q0_{j_i} . q0_pivot < 0 (antipodality:
//   q and -q are the same rotation), the pivot being the largest weight (slot 0: the CPU sorts
//   the 4 weights in decreasing order); q := q / |q.real|;
//   p' = p + 2 v x (v x p + w p) + 2 (w ve - we v + v x ve),   n' = rotate(q.real, n).
// 32 bytes a bone against 64 for a mat4.
#include "layout.glsl"

layout(std140, set = PALETTE_SET, binding = BONES_BINDING) uniform Bones {
    vec4 dq[2 * MAX_BONES];
} palette;

#include "skin_inputs.glsl"
#include "skin_output.glsl"

vec3 rotate(vec4 q, vec3 v) {
    return v + 2.0 * cross(q.xyz, cross(q.xyz, v) + q.w * v);
}

void main() {
    vec4 pivot = palette.dq[2u * in_joints.x];
    vec4 real = vec4(0.0);
    vec4 dual = vec4(0.0);
    for (int i = 0; i < 4; ++i) {
        uint joint = in_joints[i];
        float w = in_weights[i];
        vec4 r = palette.dq[2u * joint];
        vec4 d = palette.dq[2u * joint + 1u];
        float s = dot(r, pivot) < 0.0 ? -w : w;
        real += s * r;
        dual += s * d;
    }
    float norm = length(real);
    real /= norm;
    dual /= norm;
    vec3 v = real.xyz;
    vec3 ve = dual.xyz;
    vec3 p = in_position;
    vec3 skinned = p + 2.0 * cross(v, cross(v, p) + real.w * p)
                 + 2.0 * (real.w * ve - dual.w * v + cross(v, ve));
    vec4 position = vec4(skinned, 1.0);
    if (CAPTURE_POSITIONS) {
        captured.positions[gl_VertexIndex] = position;
    }
    emit_skinned(position, rotate(real, in_normal));
}
