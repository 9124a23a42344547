// Lambert plus hemispheric ambient, readable rather than fancy, the body of shade.frag and
// shade_shadowed.frag:
//   c = albedo * (max(dot(n, l), 0) * 0.75 * v + mix(ground, sky, 0.5 + 0.5 * n.y))
// v is the light's visibility at the fragment: 1 in shade.frag, the shadow map's PCF estimate in
// shade_shadowed.frag (docs/architecture.md, "Shadows"). Each declares
//   float light_visibility(vec3 world, vec3 n)
// and then includes this file; only the direct light is shadowed, the ambient is not.
// With BASE_COLOR_TEXTURE defined the albedo is also multiplied by the base-colour texture
// where the vertex's material has one (glTF's baseColorFactor x baseColorTexture):
//   albedo = in_albedo * mix(1, texture(uv), textured)
#include "layout.glsl"

layout(location = 0) in vec3 in_normal;
layout(location = 1) in vec4 in_albedo;   // per-vertex albedo, white unless a weight view
layout(location = 2) in vec3 in_world;    // world position (skin_output.glsl)
layout(location = 0) out vec4 out_color;

#ifdef BASE_COLOR_TEXTURE
// sRGB texels, read in linear light; 1x1 white for a mesh without a texture.
layout(set = 0, binding = BASE_COLOR_TEXTURE_BINDING) uniform sampler2D base_color_texture;
layout(location = 3) in vec3 in_uv;   // xy: TEXCOORD_0, z: 1 textured, 0 not (skin_output.glsl)
#endif

const float DIFFUSE_STRENGTH = 0.75;

void main() {
    vec3 n = normalize(in_normal);
    float lambert = max(dot(n, scene.light_dir.xyz), 0.0);
    vec3 ambient = mix(scene.ground_color.rgb, scene.sky_color.rgb, 0.5 + 0.5 * n.y);
    float direct = lambert * DIFFUSE_STRENGTH * light_visibility(in_world, n);
    vec3 albedo = in_albedo.rgb;
#ifdef BASE_COLOR_TEXTURE
    albedo *= mix(vec3(1.0), texture(base_color_texture, in_uv.xy).rgb, in_uv.z);
#endif
    vec3 color = scene.base_color.rgb * albedo * (direct + ambient);
    out_color = vec4(color, 1.0);
}
