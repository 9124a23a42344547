#version 450
// The HUD's pixels: a glyph of the 8x8 bitmap font, or a solid (or vertically graded) quad.
// Row r of the glyph is byte r % 4 of rows.x (r < 4) or rows.y (r >= 4); bit c of that byte is
// column c, the least significant bit leftmost (the font8x8 crate's layout). A solid quad has
// every bit set. Pixels whose bit is clear are discarded, so the frame shows through.

layout(location = 0) noperspective in vec2 in_texel;
layout(location = 1) in vec4 in_color;
layout(location = 2) flat in uvec2 in_rows;
layout(location = 0) out vec4 out_color;

void main() {
    ivec2 t = clamp(ivec2(floor(in_texel)), ivec2(0), ivec2(7));
    uint rows = t.y < 4 ? in_rows.x : in_rows.y;
    uint bit = (rows >> (8u * uint(t.y & 3) + uint(t.x))) & 1u;
    if (bit == 0u) {
        discard;
    }
    out_color = vec4(in_color.rgb, 1.0);
}
