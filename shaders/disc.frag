#version 330 core
// Analytic anti-aliasing: coverage = clamp(0.5 - d, 0, 1) with d the signed distance (pixels)
// from the pixel centre to the disc edge, so edges stay sharp at any size without MSAA.
// The outline is a ring inside the disc edge. Output is premultiplied alpha.

flat in vec4 v_geometry;   // centre x, centre y, radius, outline width (pixels)
flat in vec4 v_fill;
flat in vec4 v_outline;

out vec4 o_colour;

void main() {
    float radius = v_geometry.z;
    float drawn = max(radius, 0.5);
    float dist = length(gl_FragCoord.xy - v_geometry.xy);
    float outer = clamp(0.5 - (dist - drawn), 0.0, 1.0);
    if (outer <= 0.0) discard;
    float inner = clamp(0.5 - (dist - (drawn - v_geometry.w)), 0.0, 1.0);
    // Below half a pixel, fade by area so the disc shows with its fractional coverage.
    float fade = radius < drawn ? (radius * radius) / (drawn * drawn) : 1.0;
    vec4 fill = vec4(v_fill.rgb * v_fill.a, v_fill.a);
    vec4 ring = vec4(v_outline.rgb * v_outline.a, v_outline.a);
    o_colour = (fill * inner + ring * max(outer - inner, 0.0)) * fade;
}
