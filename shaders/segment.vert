#version 330 core
// Segments (and polyline pieces, and arrows) as instanced quads around the segment, in pixel
// space (x right, y down; flipped projection, see disc.vert).

layout(location = 0) in vec4 a_ends;     // from x, from y, to x, to y (pixels)
layout(location = 1) in vec4 a_params;   // half width, head length, head half width, flags
layout(location = 2) in vec4 a_colour;   // straight RGBA

uniform vec2 u_viewport;

flat out vec4 v_frame;    // from x, from y, direction x, direction y
flat out vec4 v_params;   // half width, head length, head half width, flags
flat out float v_length;
flat out vec4 v_colour;

void main() {
    vec2 from = a_ends.xy;
    vec2 to = a_ends.zw;
    float len = length(to - from);
    vec2 u = len > 1e-6 ? (to - from) / len : vec2(1.0, 0.0);
    vec2 n = vec2(-u.y, u.x);
    float halfWidth = max(a_params.x, 0.5);
    float across = max(halfWidth, a_params.z) + 1.0;
    float along = halfWidth + 1.0;
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
    vec2 p = from + u * mix(-along, len + along, corner.x) + n * mix(-across, across, corner.y);
    gl_Position = vec4(p / u_viewport * 2.0 - 1.0, 0.0, 1.0);
    v_frame = vec4(from, u);
    v_params = a_params;
    v_length = len;
    v_colour = a_colour;
}
