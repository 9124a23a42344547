#version 450
// Static lit mesh: the first scene of the foundation issue.
// world = model * p;  clip = view_proj * world;  n_world = mat3(model) * n  (model is a rotation
// and uniform scale here, so its upper 3x3 transforms normals correctly up to length).
#include "layout.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 0) out vec3 out_normal;
layout(location = 1) out vec4 out_albedo;   // the static mesh has one colour: white
layout(location = 2) out vec3 out_world;    // shade.frag's input; it casts no shadow

void main() {
    vec4 world = scene.model * vec4(in_position, 1.0);
    out_normal = mat3(scene.model) * in_normal;
    out_albedo = vec4(1.0);
    out_world = world.xyz;
    gl_Position = scene.view_proj * world;
}
