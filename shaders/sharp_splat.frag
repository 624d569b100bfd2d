// The highlights sharper than a pixel (direct.frag SHARP), added to the filtered passes:
// each render pixel's sharp glossy light as an energy at its centroid, weighed by the
// film's window there (Cycles' filter, normalised: its integral (0.35875 2 W)^2 per
// output pixel^2). The rest of the frame is filtered by film_resolve.frag and the splat.
#include "film_filter.glsl"

uniform sampler2D u_sharp;           // (rgb, luminance) per render pixel
uniform sampler2D u_sharp_centroid;  // luminance x centroid, render pixels from the centre
uniform int u_reach;                 // render pixels the window reaches from p's centre
uniform int u_skip_level;            // a mip level whose texels, two a side, cover them

out vec4 out_color;

void main() {
    vec2 p = gl_FragCoord.xy;  // the output pixel's centre
    ivec2 size = textureSize(u_sharp, 0);
    ivec2 q0 = ivec2(floor(p * float(u_scale)));
    float scale = float(u_scale);
    float norm = 0.35875 * 2.0 * u_filter_size;
    // Most pixels have no sharp highlight near: the mipmap's means over the reach say so.
    ivec2 lo = max(q0 - u_reach, ivec2(0)) >> u_skip_level;
    ivec2 hi = min(min(q0 + u_reach, size - 1) >> u_skip_level,
                   textureSize(u_sharp, u_skip_level) - 1);
    float near = texelFetch(u_sharp, lo, u_skip_level).a + texelFetch(u_sharp, hi, u_skip_level).a
               + texelFetch(u_sharp, ivec2(lo.x, hi.y), u_skip_level).a
               + texelFetch(u_sharp, ivec2(hi.x, lo.y), u_skip_level).a;
    if (near <= 0.0) discard;
    vec3 sum = vec3(0.0);
    for (int dy = -u_reach; dy <= u_reach; ++dy) {
        for (int dx = -u_reach; dx <= u_reach; ++dx) {
            ivec2 q = q0 + ivec2(dx, dy);
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
            vec4 e = texelFetch(u_sharp, q, 0);
            if (e.a <= 0.0) continue;
            vec2 c = texelFetch(u_sharp_centroid, q, 0).xy / e.a;
            vec2 d = (vec2(q) + 0.5 + c) / scale - p;
            sum += e.rgb * (blackman_harris(d.x) * blackman_harris(d.y));
        }
    }
    out_color = vec4(sum / (norm * norm * scale * scale), 0.0);
}
