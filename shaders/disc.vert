#version 330 core
// Discs as instanced impostor quads. Pixel space: x right, y down from the top-left corner of
// the image. The projection is flipped (pixel y = 0 goes to GL window row 0) so that
// glReadPixels returns the top row first and gl_FragCoord.xy is the pixel position directly.

layout(location = 0) in vec4 a_geometry;  // centre x, centre y, radius, outline width (pixels)
layout(location = 1) in vec4 a_fill;      // straight RGBA
layout(location = 2) in vec4 a_outline;   // straight RGBA

uniform vec2 u_viewport;                  // image width, height (pixels)

flat out vec4 v_geometry;
flat out vec4 v_fill;
flat out vec4 v_outline;

void main() {
    // Triangle strip of 4 vertices: (-1,-1) (1,-1) (-1,1) (1,1).
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1)) * 2.0 - 1.0;
    // A sub-pixel disc is drawn with radius 0.5 and faded by area (disc.frag); one pixel of
    // margin leaves room for the anti-aliased edge.
    float extent = max(a_geometry.z, 0.5) + 1.0;
    vec2 p = a_geometry.xy + corner * extent;
    gl_Position = vec4(p / u_viewport * 2.0 - 1.0, 0.0, 1.0);
    v_geometry = a_geometry;
    v_fill = a_fill;
    v_outline = a_outline;
}
