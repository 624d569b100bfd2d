// The highlights sharper than a pixel (direct.frag SHARP), added to the filtered passes:
// each render pixel's sharp glossy light as an energy at its centroid, weighed by the
// film's window there and, for a highlight that spreads over its pixel, by the window's
// curvature times that spread (the expected window to second order; Cycles' filter,
// normalised: its integral (0.35875 2 W)^2 per output pixel^2). The rest of the frame is
// filtered by film_resolve.frag and the splat.
#include "film_filter.glsl"

uniform sampler2D u_sharp;           // (rgb, luminance) per render pixel
uniform sampler2D u_sharp_centroid;  // luminance x (centroid from the centre, spread^2), render px
uniform int u_reach;                 // render pixels the window reaches from p's centre
uniform int u_skip_level;            // a mip level whose texels, two a side, cover them

out vec4 out_color;

// The window's second derivative along one axis.
float bh_second(float x) {
    if (abs(x) >= u_filter_size) return 0.0;
    float k = 6.28318530717959 / (2.0 * u_filter_size);
    float t = k * x + 3.14159265358979;
    return k * k * (0.48829 * cos(t) - 4.0 * 0.14128 * cos(2.0 * t) + 9.0 * 0.01168 * cos(3.0 * t));
}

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
            vec4 m = texelFetch(u_sharp_centroid, q, 0) / e.a;
            vec2 d = (vec2(q) + 0.5 + m.xy) / scale - p;
            float bx = blackman_harris(d.x), by = blackman_harris(d.y);
            // the energy's spread about its centroid (m.z, both axes) to second order
            float v = 0.5 * m.z / (scale * scale);  // per axis, output pixels^2
            float w = bx * by + 0.5 * v * (bh_second(d.x) * by + bx * bh_second(d.y));
            sum += e.rgb * w;
        }
    }
    out_color = vec4(sum / (norm * norm * scale * scale), 0.0);
}
