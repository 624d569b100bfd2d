// The study switch sample_gather.py's mask, over the listed pixels' compact list: bit k - 1
// set where film sample k lies off the centre's surface (film_edges.frag's test: another
// normal, or more than half a pixel off its tangent plane, or the background's edge);
// NEIGHBOUR_HOLDS: not where a neighbouring centre holds its bounce (below);
// ALL_SAMPLES: every sample that sees geometry.
#include "same_surface.glsl"
uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform sampler2D u_pixel_list;
uniform sampler2D u_geometry[SAMPLES];  // the samples' view depth + normal
uniform vec2 u_offsets[SAMPLES];        // their positions in the pixel, px
uniform mat3 u_camera_origins;
uniform mat3 u_camera_rays;
layout(location = 0) out vec4 out_mask;

#ifdef NEIGHBOUR_HOLDS
// On larger frames (sample_gather.NEIGHBOUR_ROWS) a sample keeps no bit where the centre
// that composite.frag's bounce_source picks for it (the same score) is a neighbour's that
// lies on the sample's surface (the test above, from the sample): its bounce is then that
// centre's, a pixel away, where a pixel is a small piece of the picture.
bool neighbour_holds(ivec2 pixel, vec3 xs, vec3 ns, float depth) {
    ivec2 last = textureSize(g_normal, 0) - 1;
    float scale = 1.0 / pixel_size(depth);
    ivec2 best = pixel;
    float best_score = 1e30;
    for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
            ivec2 q = clamp(pixel + ivec2(i, j), ivec2(0), last);
            vec4 nq = texelFetch(g_normal, q, 0);
            if (nq.w == 0.0) continue;
            vec3 delta = xs - texelFetch(g_position, q, 0).xyz;
            float score = abs(dot(delta, nq.xyz)) * scale + 4.0 * (1.0 - dot(ns, nq.xyz))
                + 0.1 * length(delta) * scale;
            if (score < best_score) {
                best_score = score;
                best = q;
            }
        }
    }
    if (best == pixel) return false;
    vec4 nb = texelFetch(g_normal, best, 0);
    vec3 delta = xs - texelFetch(g_position, best, 0).xyz;
    return dot(nb.xyz, ns) > SAME_SURFACE_COS && abs(dot(delta, ns)) < 0.5 * pixel_size(depth);
}
#endif

void main() {
    vec2 listed = texelFetch(u_pixel_list, ivec2(gl_FragCoord.xy), 0).xy;
    out_mask = vec4(0.0);
    if (listed.x < 0.0) return;
    ivec2 px = ivec2(listed);
    vec4 c4 = texelFetch(g_position, px, 0);
    vec4 n4 = texelFetch(g_normal, px, 0);
    int bits = 0;
    for (int i = 0; i < SAMPLES; ++i) {
        vec2 g = texelFetch(u_geometry[i], px, 0).xy;
        if (g.x == 0.0) continue;  // the background takes no bounce
        vec3 w = vec3(1.0, vec2(px) + 0.5 + u_offsets[i]);
        vec3 xs = u_camera_origins * w + g.x * (u_camera_rays * w);
        bool on = n4.w != 0.0 && dot(unpack_normal(g.y), n4.xyz) > SAME_SURFACE_COS
            && abs(dot(xs - c4.xyz, n4.xyz)) < 0.5 * pixel_size(c4.w);
#ifdef NEIGHBOUR_HOLDS
        if (!on) on = neighbour_holds(px, xs, unpack_normal(g.y), g.x);
#endif
#ifdef ALL_SAMPLES
        on = false;
#endif
        if (!on) bits |= 1 << i;
    }
    out_mask = vec4(float(bits) / 255.0);
}
