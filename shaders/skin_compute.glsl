// Compute pre-skinning (compute-skin, src/gpu/compute_skin.rs): linear blend skinning of every
// instance's vertices into a vertex buffer, which a pass-through draw (cpu_skinned.vert) reads
// as it reads the CPU's skinned vertices, and any other pass (a shadow map) can read again.
// The blend is skin_blend.glsl's, the one the vertex shaders use (docs/math.md, "Skinning"):
//   invocation (v, i): vertex v of instance i, palette bones[i * bones_per_instance + k],
//   out[i * vertex_count + v] = (S * p, mat3(S) * n)   (out: this frame slot's region)
// The rest vertices and joints are the mesh's own vertex buffers, read here as storage:
//   rest:    SkinVertex, 10 floats: position xyz, normal xyz, weights xyzw
//   joints:  4 indices per vertex, 8 bits each in one uint (joint_words = 1) or 16 bits each
//            in two (joint_words = 2), little-endian, as the vertex input reads them
//   out:     SkinnedVertex, 7 floats: position xyzw (w = the sum of the weights), normal xyz
// With SKIN_INFLUENCES_8 defined (skin8.comp) each vertex also has a second set of 4 (glTF's
// JOINTS_1/WEIGHTS_1, docs/gltf.md "Import"):
//   second:  SecondInfluences, 6 words: weights xyzw (float bits), 4 joints of 16 bits in two
//            uints, little-endian; the first set then holds the 4 largest, not renormalised
// skin.comp and skin8.comp define nothing else; this file is their body.
#ifndef MARIONETTE_SKIN_COMPUTE_GLSL
#define MARIONETTE_SKIN_COMPUTE_GLSL
#include "layout.glsl"

// Bindings of the compute set (set 0 of the compute pipeline layout); the Rust mirror is
// src/gpu/compute_skin.rs.
#define REST_BINDING 0
#define JOINTS_BINDING 1
#define SKINNED_BINDING 2
#define SECOND_BINDING 3
#define WORKGROUP_SIZE 64

layout(local_size_x = WORKGROUP_SIZE) in;

const uint REST_FLOATS = 10u;
const uint SKINNED_FLOATS = 7u;

layout(std430, set = 0, binding = REST_BINDING) readonly buffer Rest {
    float rest[];
};

layout(std430, set = 0, binding = JOINTS_BINDING) readonly buffer Joints {
    uint joints[];
};

layout(std430, set = 0, binding = SKINNED_BINDING) writeonly buffer Skinned {
    float skinned[];
};

#ifdef SKIN_INFLUENCES_8
const uint SECOND_WORDS = 6u;

layout(std430, set = 0, binding = SECOND_BINDING) readonly buffer Second {
    uint second[];
};
#endif

layout(std430, set = PALETTE_SET, binding = BONES_BINDING) readonly buffer Bones {
    mat4 bones[];
} palette;

layout(push_constant) uniform Dispatch {
    uint vertex_count;
    uint bones_per_instance;
    uint joint_words;
} job;

mat4 palette_bone(uint joint) {
    return palette.bones[gl_GlobalInvocationID.y * job.bones_per_instance + joint];
}

#include "skin_blend.glsl"

uvec4 vertex_joints(uint v) {
    if (job.joint_words == 1u) {
        uint w = joints[v];
        return uvec4(w & 0xffu, (w >> 8) & 0xffu, (w >> 16) & 0xffu, w >> 24);
    }
    uint lo = joints[2u * v];
    uint hi = joints[2u * v + 1u];
    return uvec4(lo & 0xffffu, lo >> 16, hi & 0xffffu, hi >> 16);
}

void main() {
    uint v = gl_GlobalInvocationID.x;
    if (v >= job.vertex_count) {
        return;
    }
    uint r = v * REST_FLOATS;
    vec3 position = vec3(rest[r], rest[r + 1u], rest[r + 2u]);
    vec3 normal = vec3(rest[r + 3u], rest[r + 4u], rest[r + 5u]);
    vec4 weights = vec4(rest[r + 6u], rest[r + 7u], rest[r + 8u], rest[r + 9u]);
    vec4 p;
    vec3 n;
#ifdef SKIN_INFLUENCES_8
    uint s = v * SECOND_WORDS;
    vec4 weights1 = uintBitsToFloat(uvec4(second[s], second[s + 1u], second[s + 2u], second[s + 3u]));
    uint lo = second[s + 4u];
    uint hi = second[s + 5u];
    uvec4 joints1 = uvec4(lo & 0xffffu, lo >> 16, hi & 0xffffu, hi >> 16);
    skin_lbs8(position, normal, weights, vertex_joints(v), weights1, joints1, p, n);
#else
    skin_lbs(position, normal, weights, vertex_joints(v), p, n);
#endif
    uint o = (gl_GlobalInvocationID.y * job.vertex_count + v) * SKINNED_FLOATS;
    skinned[o] = p.x;
    skinned[o + 1u] = p.y;
    skinned[o + 2u] = p.z;
    skinned[o + 3u] = p.w;
    skinned[o + 4u] = n.x;
    skinned[o + 5u] = n.y;
    skinned[o + 6u] = n.z;
}

#endif
