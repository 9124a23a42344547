#version 450
// The ground: one large quad at the floor height, y = floor, drawn as a triangle strip of 4
// vertices generated from gl_VertexIndex (no vertex buffer). The fragment shader draws the grid.
#include "layout.glsl"

layout(push_constant) uniform Ground {
    vec4 center_floor_extent;   // x, z: centre of the quad; y: floor height; w: half extent
    vec4 spacing;               // x: grid line spacing (world units)
    vec4 background;            // rgb: the clear colour the floor fades into
} ground;

layout(location = 0) out vec2 out_plane;   // world x, z

void main() {
    vec2 corner = vec2(float(gl_VertexIndex & 1), float((gl_VertexIndex >> 1) & 1)) * 2.0 - 1.0;
    vec2 plane = ground.center_floor_extent.xz + corner * ground.center_floor_extent.w;
    out_plane = plane;
    gl_Position = scene.view_proj * vec4(plane.x, ground.center_floor_extent.y, plane.y, 1.0);
}
