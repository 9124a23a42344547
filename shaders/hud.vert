#version 450
// The HUD (src/render/hud.rs): colour-bar legends and panel labels, 2D quads in pixels with the
// origin at the top left of the target, drawn last in the pass without depth:
//   ndc = position / target_size * 2 - 1     (Vulkan's NDC has y pointing down, like pixels)

layout(push_constant) uniform Hud {
    vec2 target_size;   // pixels
} hud;

layout(location = 0) in vec2 in_position;   // pixels
layout(location = 1) in vec2 in_texel;      // glyph texels, 0..8 across an 8x8 cell
layout(location = 2) in vec4 in_color;      // linear RGBA (R8G8B8A8_UNORM)
layout(location = 3) in uvec2 in_rows;      // the glyph's rows, 8 bits each (see hud.frag)

layout(location = 0) noperspective out vec2 out_texel;
layout(location = 1) out vec4 out_color;
layout(location = 2) flat out uvec2 out_rows;

void main() {
    out_texel = in_texel;
    out_color = in_color;
    out_rows = in_rows;
    gl_Position = vec4(in_position / hud.target_size * 2.0 - 1.0, 0.0, 1.0);
}
