#version 450
// The skeleton overlay's joints: each point is drawn as a round disc of the vertex colour
// (flat, unlit). gl_PointCoord runs 0..1 across the point's square; the corners outside the
// inscribed circle are discarded.
layout(location = 0) in vec4 in_color;
layout(location = 0) out vec4 out_color;

void main() {
    if (length(gl_PointCoord - vec2(0.5)) > 0.5) {
        discard;
    }
    out_color = vec4(in_color.rgb, 1.0);
}
