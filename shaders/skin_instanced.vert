#version 450
// GPU skinning of every instance in one draw (instanced): one storage buffer holds every
// instance's palette back to back, bound once per frame; one vkCmdDrawIndexed with
// instanceCount = N draws them all, and each vertex finds its instance's palette from
// gl_InstanceIndex:
//   bone k of instance i = bones[i * bones_per_instance + k]
// (the palette length pushed once per frame). The body is skin_body.glsl.
#include "layout.glsl"

layout(std430, set = PALETTE_SET, binding = BONES_BINDING) readonly buffer Bones {
    mat4 bones[];
} palette;

layout(push_constant) uniform Instances {
    layout(offset = INSTANCE_PUSH_OFFSET) uint bones_per_instance;
} instances;

mat4 palette_bone(uint joint) {
    return palette.bones[uint(gl_InstanceIndex) * instances.bones_per_instance + joint];
}

#include "skin_body.glsl"
