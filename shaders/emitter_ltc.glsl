// ltc.glsl's corrected LTC integral (ltc_lobe_corrected, tested against tests/devkit/ltc.py)
// for a convex emitter given as area_lights.glsl gives it (centre and half axes relative to
// the shading point, `sides` a constant): the tables read once, the polygon clipped edge by
// edge (clipped_edges) and its vertices made where they are used, so that nothing is kept
// in a dynamically indexed array, which llvmpipe spills to memory.
#ifndef EMITTER_LTC_GLSL
#define EMITTER_LTC_GLSL
#include "area_lights.glsl"
#include "ltc.glsl"

float emitter_lobe(float roughness, vec3 n, vec3 v, vec3 centre, vec3 u, vec3 w, int sides,
                   out vec3 lobe_dir) {
    float cos_nv = clamp(dot(n, v), 0.0, 1.0);
    float x = clamp(roughness, 0.0, 1.0);
    float y = sqrt(1.0 - cos_nv);
    vec4 t = table2_rgba(u_ltc, x, y);
    vec4 amp = table2_rgba(u_ltc_amp, x, y);
    mat3 m_inv = mat3(vec3(t.x, 0.0, t.z), vec3(0.0, 1.0, 0.0), vec3(t.y, 0.0, t.w));
    mat3 frame = ltc_frame(n, v);
    mat3 to_lobe = m_inv * frame;
    // the polygon in the LTC's space, clipped to its upper hemisphere (ltc_lobe)
    vec3 f = clipped_edges(to_lobe * centre, to_lobe * u, to_lobe * w, sides, vec3(0, 0, 1))
             / (2.0 * PI);
    f = f.z < 0.0 ? -f : f;
    mat3 m = mat3(vec3(t.w, 0.0, -t.z), vec3(0.0, t.x * t.w - t.y * t.z, 0.0),
                  vec3(-t.y, 0.0, t.x));
    vec3 d = transpose(frame) * (m * f) * sign(t.x * t.w - t.y * t.z);
    lobe_dir = dot(d, d) > 0.0 ? normalize(d) : n;
    float value = f.z * amp.x;
    // the ratio of the true lobe to the LTC over the centre and the points halfway to each
    // vertex, and the polygon's solid angle as a fan (ltc_lobe_corrected)
    vec3 light_n = normalize(cross(u, w));
    vec3 vl = frame * v;
    float alpha = roughness * roughness;
    float weight_sum = 0.0, true_sum = 0.0, approx_sum = 0.0, solid_angle = 0.0;
    vec3 true_dir = vec3(0.0);  // where the true lobe meets the light, by the points
    vec3 first = emitter_vertex(centre, u, w, sides, 0);
    float l_first = length(first);
    vec3 prev = first;
    for (int i = -1; i < sides; ++i) {
        vec3 p = i < 0 ? centre : emitter_vertex(centre, u, w, sides, i);
        vec3 s = i < 0 ? centre : mix(centre, p, 0.5);
        float d2 = dot(s, s);
        vec3 dir = s * inversesqrt(d2);
        float weight = (i < 0 ? 1.0 : 1.0 / float(sides)) * abs(dot(dir, light_n)) / d2;
        vec3 dl = frame * dir;
        vec3 h = normalize(dl + vl);
        vec3 nxh = vec3(h.y, -h.x, 0.0);
        float lobe = weight * ggx_single(alpha, vl.z, dl.z, h.z, dot(nxh, nxh));
        true_sum += lobe;
        true_dir += lobe * dir;
        approx_sum += weight * amp.x * ltc_density(m_inv, dl);
        weight_sum += weight;
        if (i >= 2) {  // the fan's triangle (first, prev, p)
            float lb = length(prev), lc = length(p);
            float num = abs(dot(first, cross(prev, p)));
            float den = l_first * lb * lc + dot(first, prev) * lc + dot(first, p) * lb
                        + dot(prev, p) * l_first;
            solid_angle += 2.0 * atan(num, den);
        }
        if (i >= 0) prev = p;
    }
    float scale = solid_angle / weight_sum;
    true_sum *= scale;
    approx_sum *= scale;
    float share = min(amp.w / 0.1, 1.0);
    bool missed = approx_sum <= 0.25 * true_sum;
    float target = missed ? max(true_sum, value) : value * true_sum / approx_sum;
    // Where the LTC misses the light its own direction there is noise (the light a sliver
    // past its horizon): the Fresnel is taken where the true lobe meets the light instead.
    if (missed && share > 0.0 && dot(true_dir, true_dir) > 0.0) lobe_dir = normalize(true_dir);
    return mix(value, target, share);
}
#endif
