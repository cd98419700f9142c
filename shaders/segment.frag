#version 330 core
// Analytic anti-aliasing as for discs: coverage = clamp(0.5 - d, 0, 1) with d the signed
// distance (pixels) to the shape: a capsule (round caps) or a box (butt caps), united with a
// triangle for an arrow head (tip at `to`). Output is premultiplied alpha.

flat in vec4 v_frame;
flat in vec4 v_params;
flat in float v_length;
flat in vec4 v_colour;

out vec4 o_colour;

const float kRoundCaps = 1.0;
const float kArrow = 2.0;

void main() {
    vec2 q = gl_FragCoord.xy - v_frame.xy;
    vec2 u = v_frame.zw;
    float t = dot(q, u);                        // along the segment, from `from`
    float s = abs(dot(q, vec2(-u.y, u.x)));     // across
    float flags = v_params.w;
    bool roundCaps = mod(flags, 2.0) >= 0.5;
    bool arrow = flags >= 1.5;
    // Lines thinner than a pixel are drawn one pixel wide and faded by width.
    float halfWidth = max(v_params.x, 0.5);
    float fade = v_params.x < halfWidth ? v_params.x / halfWidth : 1.0;

    float headLength = v_params.y;
    float headHalf = v_params.z;
    // The shaft of an arrow ends inside its head.
    float shaftEnd = arrow ? v_length - 0.5 * headLength : v_length;
    float dShaft;
    if (roundCaps) {
        dShaft = length(vec2(t - clamp(t, 0.0, shaftEnd), s)) - halfWidth;
    } else {
        dShaft = max(s - halfWidth, max(-t, t - shaftEnd));
    }
    float coverage = clamp(0.5 - dShaft, 0.0, 1.0) * fade;
    if (arrow) {
        float base = v_length - headLength;
        vec2 side = normalize(vec2(headHalf, headLength));
        float dHead = max(base - t, dot(vec2(t - v_length, s), side));
        coverage = max(coverage, clamp(0.5 - dHead, 0.0, 1.0));
    }
    if (coverage <= 0.0) discard;
    o_colour = vec4(v_colour.rgb * v_colour.a, v_colour.a) * coverage;
}
