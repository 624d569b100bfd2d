// Screen-space interpolation check (RSM paper, section 4, generalised): a full-resolution
// pixel may take its indirect light from the 4 surrounding low-resolution samples when
// all 4 lie on its surface (similar normal, close to its tangent plane). The paper takes 3
// of 4; then pixels along a crease took the light of the 3 samples on their side and
// showed the grid's cells as a staircase (issue 14): all 4 lists 2.3% of the pixels
// instead of 1.2% at 1080p, and the listed ones are gathered in full.
// Out: the normalised bilinear weights of the usable samples, or a mark asking for a full
// gather (the renderer lists the marked pixels and gathers only those).
//
// Its normals' test is tighter than the denoise's (INTERPOLATION_COS, 9.9 degrees against
// 26): on a small curved receiver (a 0.3 m sphere at 128^2, 7 grid cells across) the 4
// samples' normals span up to 25 degrees, and where the bounce turns fast with the normal
// (a sphere's cap, lit from near its horizon) their bilinear blend read 1.1-1.2x Cycles';
// such pixels are now gathered in full (docs/fidelity.md "The small curved receivers").
#define SAME_SURFACE_COS INTERPOLATION_COS  // (same_surface.glsl defines it)
#include "same_surface.glsl"
uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform int u_scale;            // full-resolution pixels per low-resolution sample
uniform ivec2 u_grid_size;     // low-resolution samples per axis

layout(location = 0) out vec4 out_weights;
layout(location = 1) out float out_mark;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    ivec2 gsize = textureSize(g_position, 0);
    vec4 n4 = texelFetch(g_normal, px, 0);
    out_mark = 0.0;
    out_weights = vec4(0.0);
    if (n4.w == 0.0) return;  // background: nothing to gather
    vec4 p4 = texelFetch(g_position, px, 0);
    vec3 n = tested_normal(n4);
    float spacing = float(u_scale) * pixel_size(p4.w);

    // Low-resolution sample i sits on full-resolution pixel i * scale + scale / 2
    // (indirect.frag), whose centre is a cell's centre only for odd scales: q counts from
    // that pixel, so the bilinear weights have their knots on the samples themselves.
    vec2 q = vec2(px - u_scale / 2) / float(u_scale);
    ivec2 i0 = ivec2(floor(q));
    vec2 f = q - vec2(i0);
    float w[4] = float[4]((1.0 - f.x) * (1.0 - f.y), f.x * (1.0 - f.y),
                          (1.0 - f.x) * f.y, f.x * f.y);
    int valid = 0;
    float total = 0.0;
    for (int k = 0; k < 4; ++k) {
        ivec2 c = clamp(i0 + ivec2(k & 1, k >> 1), ivec2(0), u_grid_size - 1);
        ivec2 cpx = min(c * u_scale + u_scale / 2, gsize - 1);
        vec4 cn = texelFetch(g_normal, cpx, 0);
        vec3 delta = texelFetch(g_position, cpx, 0).xyz - p4.xyz;
        bool usable = cn.w > 0.0
            && same_surface(tested_normal(cn), n, delta, 0.5 * spacing, false)
            && length(delta) < 8.0 * spacing;
        if (usable) {
            valid += 1;
            total += w[k];
        } else {
            w[k] = 0.0;
        }
    }
#ifdef THREE_VALID  // scripts/bench.py: the rule before issue 14, side by side
    if (valid < 3 || total <= 0.0) {
#else
    if (valid < 4 || total <= 0.0) {
#endif
        out_mark = 1.0;
        return;
    }
    out_weights = vec4(w[0], w[1], w[2], w[3]) / total;
}
