// The film's edge test (edges.py): 1 where a pixel takes its extra samples. Those are
// where the surface under one of them differs from the centre's (the background against
// geometry, a normal more than about 26 degrees off, or a point more than half a pixel
// off the centre's tangent plane), and, in the first draw, where the light's visibility
// differs from a neighbour's (the background's counts as 1) by more than
// u_visibility_step, or (HIGHLIGHTS) where a glossy highlight steps. Frames with more
// samples than one draw can read run further draws that add their flags.
#include "surface_sample.glsl"
#include "same_surface.glsl"

// SAMPLES: how many samples this draw tests (a define: the loop over them unrolls).
uniform sampler2D u_geometry[SAMPLES];  // the samples' view depth + normal
uniform vec2 u_offsets[SAMPLES];        // their positions in the pixel, px
uniform bool u_shadow_test;
uniform sampler2D u_luminance;  // of the direct light, shadowed and not (direct.frag)
uniform float u_visibility_step;

layout(location = 0) out float out_flag;

// Visibility: the luminance of the shadowed light over the unshadowed one's, every light
// added up; 1 where no light reaches.
float visibility(ivec2 px) {
    vec2 l = texelFetch(u_luminance, px, 0).xy;
    return l.y > 0.0 ? clamp(l.x / l.y, 0.0, 1.0) : 1.0;
}

#ifdef HIGHLIGHTS
uniform float u_highlight_step;
#endif

// A shadow edge: the visibility steps between neighbours; with HIGHLIGHTS (glossy lobes)
// also a highlight too narrow for the centres alone: the shadowed light's luminance steps
// by more than u_highlight_step of the larger of the two.
bool shadow_edge(ivec2 px) {
    ivec2 last = textureSize(g_normal, 0) - 1;
    float v = visibility(px);
    float step = 0.0;
#ifdef HIGHLIGHTS
    float l = texelFetch(u_luminance, px, 0).x;
    bool highlight = false;
#endif
    for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
            ivec2 q = clamp(px + ivec2(i, j), ivec2(0), last);
            step = max(step, abs(visibility(q) - v));
#ifdef HIGHLIGHTS
            float lq = texelFetch(u_luminance, q, 0).x;
            highlight = highlight || abs(lq - l) > u_highlight_step * max(lq, l);
#endif
        }
    }
#ifdef HIGHLIGHTS
    if (highlight) return true;
#endif
    return step > u_visibility_step;
}

bool surface_edge(ivec2 px, SurfaceSample c) {
    // The height of a sample's point over the centre's tangent plane, affine in the
    // sample's offset for a given depth (surface_sample.glsl's camera_point): P + depth Q.
    vec3 w = vec3(1.0, vec2(px) + 0.5);
    vec3 po = transpose(u_camera_origins) * c.normal;
    vec3 pr = transpose(u_camera_rays) * c.normal;
    float h0 = dot(po, w) - dot(c.position, c.normal);
    float r0 = dot(pr, w);
    float tolerance = 0.5 * pixel_size(c.depth);
    bool edge = false;
    for (int i = 0; i < SAMPLES; ++i) {
        vec2 g = texelFetch(u_geometry[i], px, 0).xy;
        vec2 o = u_offsets[i];
        float height = h0 + dot(po.yz, o) + g.x * (r0 + dot(pr.yz, o));
        bool off = abs(height) >= tolerance
            || dot(unpack_normal(g.y), c.normal) <= SAME_SURFACE_COS;
        edge = edge || (g.x != 0.0) != c.hit || (c.hit && off);
    }
    return edge;
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    SurfaceSample c = centre_sample(px);
    bool edge = surface_edge(px, c) || (u_shadow_test && c.hit && shadow_edge(px));
    out_flag = edge ? 1.0 : 0.0;
}
