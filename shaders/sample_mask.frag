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
// The 3x3 centres around the pixel (positions, normals; w 0: the background), read once a
// pixel, at its first sample off the centre's surface.
vec4 near_position[9];
vec4 near_normal[9];

void read_neighbours(ivec2 pixel) {
    ivec2 last = textureSize(g_normal, 0) - 1;
    for (int k = 0; k < 9; ++k) {
        ivec2 q = clamp(pixel + ivec2(k % 3 - 1, k / 3 - 1), ivec2(0), last);
        near_position[k] = texelFetch(g_position, q, 0);
        near_normal[k] = texelFetch(g_normal, q, 0);
    }
}

bool neighbour_holds(ivec2 pixel, vec3 xs, vec3 ns, float depth) {
    float scale = 1.0 / pixel_size(depth);
    int best = 4;  // the pixel itself
    float best_score = 1e30;
    ivec2 last = textureSize(g_normal, 0) - 1;
    for (int k = 0; k < 9; ++k) {
        if (near_normal[k].w == 0.0) continue;
        vec3 delta = xs - near_position[k].xyz;
        vec3 nq = near_normal[k].xyz;
        float score = abs(dot(delta, nq)) * scale + 4.0 * (1.0 - dot(ns, nq))
            + 0.1 * length(delta) * scale;
        if (score < best_score) {
            best_score = score;
            best = k;
        }
    }
    // (clamped at the frame's border, a neighbour may be the pixel itself)
    if (clamp(pixel + ivec2(best % 3 - 1, best / 3 - 1), ivec2(0), last) == pixel) return false;
    vec3 delta = xs - near_position[best].xyz;
    return dot(near_normal[best].xyz, ns) > SAME_SURFACE_COS
        && abs(dot(delta, ns)) < 0.5 * pixel_size(depth);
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
#ifdef NEIGHBOUR_HOLDS
    bool near_read = false;
#endif
    for (int i = 0; i < SAMPLES; ++i) {
        vec2 g = texelFetch(u_geometry[i], px, 0).xy;
        if (g.x == 0.0) continue;  // the background takes no bounce
        vec3 w = vec3(1.0, vec2(px) + 0.5 + u_offsets[i]);
        vec3 xs = u_camera_origins * w + g.x * (u_camera_rays * w);
        bool on = n4.w != 0.0 && dot(unpack_normal(g.y), n4.xyz) > SAME_SURFACE_COS
            && abs(dot(xs - c4.xyz, n4.xyz)) < 0.5 * pixel_size(c4.w);
#ifdef NEIGHBOUR_HOLDS
        if (!on) {
            if (!near_read) read_neighbours(px);
            near_read = true;
            on = neighbour_holds(px, xs, unpack_normal(g.y), g.x);
        }
#endif
#ifdef ALL_SAMPLES
        on = false;
#endif
        if (!on) bits |= 1 << i;
    }
    out_mask = vec4(float(bits) / 255.0);
}
