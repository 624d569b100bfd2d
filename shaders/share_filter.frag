// One axis of the filter over the marched samples' light (all, visible) on the coarse
// grid, run along x and then along y (separable): the denoise divides the two for the
// visible share (denoise.frag). A gathered pixel marches a dozen segments, so its share is
// noisy, and averaged over the denoise's 3x3-7x7 window the noise read as smoke-like
// blotches in the bounce at 4x exposure (docs/design.md). The share itself varies slowly
// on a surface, so it is averaged over a wider Gaussian (sigma u_radius / 2 cells) than the
// irradiance is, with the same same-surface test and a reach bound, so it does not leak
// across edges or along grazing surfaces into far-away parts of the scene.
#include "same_surface.glsl"
uniform sampler2D u_source;    // irradiance; alpha > 0 where a gather ran
uniform sampler2D u_marched;   // (all, visible per channel): the gather's, or the first axis'
uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform int u_scale;           // G-buffer pixels per source pixel
uniform ivec2 u_axis;          // (1, 0) or (0, 1)
uniform int u_radius;          // in cells; RADIUS the same, a define, so the loop unrolls
uniform float u_reach;         // the taps' distance bound, in pixels at x (world)

out vec4 out_marched;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(u_source, 0);
    ivec2 gsize = textureSize(g_position, 0);
    if (texelFetch(u_source, p, 0).a <= 0.0) {
        out_marched = vec4(0.0);
        return;
    }
    ivec2 gp = min(p * u_scale + u_scale / 2, gsize - 1);
    vec4 x4 = texelFetch(g_position, gp, 0);
    vec3 n = tested_normal(texelFetch(g_normal, gp, 0));
    float pixel = pixel_size(x4.w);
    float tolerance = 0.5 * float(u_scale) * pixel;
    float reach = u_reach * pixel;
    vec4 sum = vec4(0.0);
    float falloff = -2.0 / float(u_radius * u_radius);
    for (int k = -RADIUS; k <= RADIUS; ++k) {
        ivec2 q = p + k * u_axis;
        if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
        if (texelFetch(u_source, q, 0).a <= 0.0) continue;
        ivec2 gq = min(q * u_scale + u_scale / 2, gsize - 1);
        vec3 delta = texelFetch(g_position, gq, 0).xyz - x4.xyz;
        if (length(delta) > reach
            || !same_surface(tested_normal(texelFetch(g_normal, gq, 0)), n, delta, tolerance,
                             true))
            continue;
        sum += exp(falloff * float(k * k)) * texelFetch(u_marched, q, 0);
    }
    out_marched = sum;
}
