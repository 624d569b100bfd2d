// Geometry-aware filter over gathered irradiance. Neighbouring pixels used different
// shifts of the sample pattern (indirect.frag: 4x4 interleaved sets for a dense gather,
// a shift per pixel on the coarse grid and the listed pixels), so averaging neighbours on
// the same surface combines their sample sets. The window is (P+1)^2, P = u_period, with
// half weight on its outer rows and columns: centred (no shift along gradients) and, for
// the PxP interleave, giving each set the same weight.
uniform sampler2D u_source;   // irradiance; alpha > 0 where a gather ran
uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform int u_scale;          // G-buffer pixels per source pixel
uniform float u_footprint;    // as in interpolation_mask.frag
uniform bool u_ortho;
uniform int u_period;

#ifdef PIXEL_LIST
// Run over the compact list of listed pixels (indirect.frag's): the target is the list.
uniform sampler2D u_pixel_list;
#endif

out vec4 out_irradiance;

void main() {
#ifdef PIXEL_LIST
    vec2 listed = texelFetch(u_pixel_list, ivec2(gl_FragCoord.xy), 0).xy;
    if (listed.x < 0.0) {
        out_irradiance = vec4(0.0);
        return;
    }
    ivec2 p = ivec2(listed);
#else
    ivec2 p = ivec2(gl_FragCoord.xy);
#endif
    ivec2 size = textureSize(u_source, 0);
    ivec2 gsize = textureSize(g_position, 0);
    vec4 centre = texelFetch(u_source, p, 0);
    if (centre.a <= 0.0) {
        out_irradiance = centre;
        return;
    }
    ivec2 gp = min(p * u_scale + u_scale / 2, gsize - 1);
    vec4 x4 = texelFetch(g_position, gp, 0);
    vec3 n = texelFetch(g_normal, gp, 0).xyz;
    float tolerance = 0.5 * float(u_scale) * (u_ortho ? u_footprint : u_footprint * x4.w);
    vec3 sum = vec3(0.0);
    float total = 0.0;
    int h = u_period / 2;
    for (int j = -h; j <= h; ++j) {
        for (int i = -h; i <= h; ++i) {
            ivec2 q = p + ivec2(i, j);
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
            vec4 e = texelFetch(u_source, q, 0);
            if (e.a <= 0.0) continue;
            ivec2 gq = min(q * u_scale + u_scale / 2, gsize - 1);
            vec3 nq = texelFetch(g_normal, gq, 0).xyz;
            vec3 delta = texelFetch(g_position, gq, 0).xyz - x4.xyz;
            if (dot(nq, n) < 0.9 || abs(dot(delta, n)) > tolerance) continue;
            float w = (abs(i) == h ? 0.5 : 1.0) * (abs(j) == h ? 0.5 : 1.0);
            sum += w * e.rgb;
            total += w;
        }
    }
    out_irradiance = vec4(sum / total, centre.a);
}
