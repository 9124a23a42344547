#version 450
// The skeleton overlay (render --overlay skeleton): bones as lines, joints as points, from
// world-space positions the host writes each frame (one vertex buffer per frame in flight):
//   clip = view_proj * world
// POINT_SIZE (constant_id 0) is the joint diameter in pixels, already clamped by the host to
// the device's pointSizeRange (1 without largePoints); line pipelines ignore gl_PointSize.
#include "layout.glsl"

layout(constant_id = 0) const float POINT_SIZE = 1.0;

layout(location = 0) in vec3 in_position;   // world space
layout(location = 1) in vec4 in_color;      // linear RGBA (R8G8B8A8_UNORM)
layout(location = 0) out vec4 out_color;

void main() {
    out_color = in_color;
    gl_PointSize = POINT_SIZE;
    gl_Position = scene.view_proj * vec4(in_position, 1.0);
}
