// What an edge pixel's extra samples add to an output pixel p near it (additive blending
// over film_resolve.frag's filter): sum over the samples of w_k (sample_k - centre). The
// pixel's weight in p (the window integrated over the pixel) is shared by its samples,
// the centre included, in proportion to the window at each one's position, so a pixel
// whose samples agree with its centre adds nothing and the weights of p still sum to 1.
#include "film_filter.glsl"

#define MAX_FILM_SAMPLES 16
flat in ivec2 v_pixel;
flat in ivec2 v_slot;
uniform vec2 u_offsets[MAX_FILM_SAMPLES];  // the samples in their pixel, the centre first
// SAMPLES: the film's samples a pixel, the centre included (a define: the loops unroll
// and the shares stay in registers)
uniform int u_rows;  // the list's tile height: sample k of slot s is at s + (0, (k-1) rows)
#ifdef SHARE_TABLE  // its length: each sample's share of the pixel's weight, tabulated
uniform float u_shares[SHARE_TABLE];  // film.splat_shares
uniform int u_splat_half;             // film.Film.splat_size / 2
#endif
uniform sampler2D u_combined;  // the pixel centres (the frame's composite) ...
uniform sampler2D s_combined;  // ... and the extra samples, laid out as the list
#ifdef ALL_OUTPUTS
uniform sampler2D u_direct;
uniform sampler2D u_indirect;
uniform sampler2D u_aux;
uniform sampler2D s_direct;
uniform sampler2D s_indirect;
uniform sampler2D s_aux;
#endif

layout(location = 0) out vec4 out_combined;
#ifdef ALL_OUTPUTS
layout(location = 1) out vec4 out_direct;
layout(location = 2) out vec4 out_indirect;
layout(location = 3) out vec4 out_aux;
#endif

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 size = textureSize(u_combined, 0);
    float weight = tap_weight(v_pixel.x, p.x, size.x) * tap_weight(v_pixel.y, p.y, size.y);
    if (weight == 0.0) discard;
    float share[MAX_FILM_SAMPLES];  // each sample's share of the pixel's weight in p
#ifdef SHARE_TABLE  // (the window's cosines at each sample were 90% of the splat's time)
    ivec2 sub = v_pixel % u_scale;
    ivec2 o = p - v_pixel / u_scale + u_splat_half;
    int side = 2 * u_splat_half + 1;
    int base = (((sub.y * u_scale + sub.x) * side + o.y) * side + o.x) * SAMPLES;
    for (int k = 1; k < SAMPLES; ++k) share[k] = u_shares[base + k];
#else  // the window at each sample, relative to p's centre, in output pixels
    vec2 centre = (vec2(v_pixel) + 0.5) / float(u_scale) - (vec2(p) + 0.5);
    float total = 0.0;
    for (int k = 0; k < SAMPLES; ++k) {
        vec2 d = centre + u_offsets[k] / float(u_scale);
        share[k] = blackman_harris(d.x) * blackman_harris(d.y);
        total += share[k];
    }
    for (int k = 0; k < SAMPLES; ++k)
        share[k] = total > 0.0 ? share[k] / total : 1.0 / float(SAMPLES);
#endif
    vec4 combined = vec4(0.0), direct = vec4(0.0), indirect = vec4(0.0), aux = vec4(0.0);
    vec4 c_combined = texelFetch(u_combined, v_pixel, 0);
#ifdef ALL_OUTPUTS
    vec4 c_direct = texelFetch(u_direct, v_pixel, 0);
    vec4 c_indirect = texelFetch(u_indirect, v_pixel, 0);
    vec4 c_aux = texelFetch(u_aux, v_pixel, 0);
#endif
    for (int k = 1; k < SAMPLES; ++k) {
        float w = weight * share[k];
        ivec2 s = v_slot + ivec2(0, (k - 1) * u_rows);
        combined += w * (texelFetch(s_combined, s, 0) - c_combined);
#ifdef ALL_OUTPUTS
        direct += w * (texelFetch(s_direct, s, 0) - c_direct);
        indirect += w * (texelFetch(s_indirect, s, 0) - c_indirect);
        aux += w * (texelFetch(s_aux, s, 0) - c_aux);
#endif
    }
    out_combined = combined;
#ifdef ALL_OUTPUTS
    out_direct = direct;
    out_indirect = indirect;
    out_aux = aux;
#endif
}
