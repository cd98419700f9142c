#version 330 core
// FreeType's coverage from the atlas (one channel) times the label colour; premultiplied.

in vec2 v_uv;
flat in vec4 v_colour;

uniform sampler2D u_atlas;

out vec4 o_colour;

void main() {
    float coverage = texture(u_atlas, v_uv).r * v_colour.a;
    if (coverage <= 0.0) discard;
    o_colour = vec4(v_colour.rgb * coverage, coverage);
}
