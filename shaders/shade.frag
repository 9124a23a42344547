#version 450
// Lambert plus hemispheric ambient, readable rather than fancy:
//   c = albedo * (max(dot(n, l), 0) * 0.75 + mix(ground, sky, 0.5 + 0.5 * n.y))
#include "layout.glsl"

layout(location = 0) in vec3 in_normal;
layout(location = 1) in vec4 in_albedo;   // per-vertex albedo, white unless a weight view
layout(location = 0) out vec4 out_color;

const float DIFFUSE_STRENGTH = 0.75;

void main() {
    vec3 n = normalize(in_normal);
    float lambert = max(dot(n, scene.light_dir.xyz), 0.0);
    vec3 ambient = mix(scene.ground_color.rgb, scene.sky_color.rgb, 0.5 + 0.5 * n.y);
    vec3 color = scene.base_color.rgb * in_albedo.rgb * (lambert * DIFFUSE_STRENGTH + ambient);
    out_color = vec4(color, 1.0);
}
