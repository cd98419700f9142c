#version 330 core
// Glyphs as instanced textured quads from the glyph atlas, in pixel space (x right, y down;
// flipped projection, see disc.vert). Quads are placed on whole pixels, so each pixel samples
// exactly one atlas texel.

layout(location = 0) in vec4 a_rect;     // left, top, right, bottom (pixels)
layout(location = 1) in vec4 a_texels;   // atlas left, top, right, bottom (texels)
layout(location = 2) in vec4 a_colour;   // straight RGBA

uniform vec2 u_viewport;
uniform vec2 u_atlasSize;                // atlas width, height (texels)

out vec2 v_uv;
flat out vec4 v_colour;

void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
    vec2 p = mix(a_rect.xy, a_rect.zw, corner);
    gl_Position = vec4(p / u_viewport * 2.0 - 1.0, 0.0, 1.0);
    v_uv = mix(a_texels.xy, a_texels.zw, corner) / u_atlasSize;
    v_colour = a_colour;
}
