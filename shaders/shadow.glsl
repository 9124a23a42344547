// The shadow map of the directional light, as the main pass's fragment shaders read it
// (docs/architecture.md, "Shadows"). Descriptor set 2, written by src/render/shadow.rs, whose
// constants mirror these defines (tests/shader_layout.rs checks them and the block's offsets).
//   light clip = light.view_proj * world         (orthographic: w = 1, depth 0..1)
//   uv = clip.xy / 2 + 1/2,  ref = min(clip.z, 1)
//   v = 1/9 sum over the 3x3 texel offsets o of texture(map, (uv + o / size, ref))
// Each tap is itself a comparison of the 2x2 texels around it, weighted bilinearly where the
// format filters linearly, so v ramps smoothly across a shadow's edge (percentage-closer
// filtering). Before projecting, the point moves NORMAL_OFFSET texels along its normal, so a lit
// surface does not shadow itself where the map's texels are coarser than its slope. A receiver
// beyond the far plane (ref clamped to 1) is shadowed by whatever the map holds in front of it;
// outside the map the border (depth 1) lets the light through.
#ifndef MARIONETTE_SHADOW_GLSL
#define MARIONETTE_SHADOW_GLSL

#define SHADOW_SET 2
#define SHADOW_MAP_BINDING 0
#define SHADOW_LIGHT_BINDING 1

layout(set = SHADOW_SET, binding = SHADOW_MAP_BINDING) uniform sampler2DShadow shadow_map;

layout(std140, set = SHADOW_SET, binding = SHADOW_LIGHT_BINDING) uniform ShadowLight {
    mat4 view_proj;   // light clip = view_proj * world
    vec4 texel;       // x: one texel in uv units (1 / size); y: one texel in world units
} shadow_light;

const float NORMAL_OFFSET = 1.5;

float shadow_visibility(vec3 world, vec3 n) {
    vec3 p = world + n * (NORMAL_OFFSET * shadow_light.texel.y);
    vec4 clip = shadow_light.view_proj * vec4(p, 1.0);
    vec2 uv = clip.xy * 0.5 + 0.5;
    // Beyond two texels outside the map every tap's 2x2 footprint is on the border, which is
    // lit: the result is exactly 1, without the 9 lookups (most of the ground is out there).
    float margin = 2.0 * shadow_light.texel.x;
    if (any(lessThan(uv, vec2(-margin))) || any(greaterThan(uv, vec2(1.0 + margin)))) {
        return 1.0;
    }
    float ref = min(clip.z, 1.0);
    float lit = 0.0;
    for (int y = -1; y <= 1; ++y) {
        for (int x = -1; x <= 1; ++x) {
            vec2 o = vec2(float(x), float(y)) * shadow_light.texel.x;
            lit += texture(shadow_map, vec3(uv + o, ref));
        }
    }
    return lit / 9.0;
}

#endif
