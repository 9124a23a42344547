// Grid lines on the ground, anti-aliased with screen-space derivatives, the body of grid.frag and
// grid_shadowed.frag:
//   line = 1 - min(|fract(p/s - 0.5) - 0.5| / fwidth(p/s), 1), per axis, max of the two,
// faded with distance from the quad's centre so the floor ends softly in the background.
// A shadow darkens the floor before the fade: floor *= ground_visibility(world), which each
// variant declares before including this file (1 in grid.frag, mix(SHADOW_FLOOR, 1, v) in
// grid_shadowed.frag, v the light's visibility).
#include "layout.glsl"

layout(push_constant) uniform Ground {
    vec4 center_floor_extent;
    vec4 spacing;
    vec4 background;
} ground;

layout(location = 0) in vec2 in_plane;
layout(location = 0) out vec4 out_color;

const vec3 FLOOR_COLOR = vec3(0.085, 0.09, 0.10);
const vec3 LINE_COLOR = vec3(0.30, 0.32, 0.35);

void main() {
    vec2 cell = in_plane / ground.spacing.x;
    vec2 dist = abs(fract(cell - 0.5) - 0.5) / max(fwidth(cell), vec2(1e-6));
    float line = 1.0 - min(min(dist.x, dist.y), 1.0);
    float r = length(in_plane - ground.center_floor_extent.xz) / ground.center_floor_extent.w;
    float fade = 1.0 - smoothstep(0.55, 1.0, r);
    vec3 floor_color = mix(FLOOR_COLOR, LINE_COLOR, line);
    vec3 world = vec3(in_plane.x, ground.center_floor_extent.y, in_plane.y);
    floor_color *= ground_visibility(world);
    out_color = vec4(mix(ground.background.rgb, floor_color, fade), 1.0);
}
