#version 450
// GPU skinning from one storage buffer holding every instance's palette back to back
// (ssbo-indexed): bound once per frame, each draw pushes the index of its first bone.
//   bone k of instance i = bones[bone_base + k],   bone_base = i * bones_per_instance
// The body is skin_body.glsl.
#include "layout.glsl"

layout(std430, set = PALETTE_SET, binding = BONES_BINDING) readonly buffer Bones {
    mat4 bones[];
} palette;

layout(push_constant) uniform Instance {
    layout(offset = INSTANCE_PUSH_OFFSET) uint bone_base;
} instance;

mat4 palette_bone(uint joint) {
    return palette.bones[instance.bone_base + joint];
}

#include "skin_body.glsl"
