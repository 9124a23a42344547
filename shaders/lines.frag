#version 450
// The skeleton overlay's colour: flat, unlit, the vertex colour (adapted or dropped bone).
layout(location = 0) in vec4 in_color;
layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(in_color.rgb, 1.0);
}
