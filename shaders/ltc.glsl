// Linearly transformed cosines (Heitz et al. 2016) for polygonal lights: the GGX lobe of
// brdf.glsl integrated over a polygon, and the Lambertian form factor of the same polygon.
// The numpy reference is tests/devkit/ltc.py; the tables come from scripts/fit_ltc.py
// (shaders/brdf_tables.npz), indexed by (roughness, sqrt(1 - cos(n, v))), grid point i at
// i / (n - 1). Needs PI (lights.glsl) and table_cell (brdf.glsl).
#ifndef LTC_GLSL
#define LTC_GLSL

uniform sampler2D u_ltc;      // RGBA: M^-1 entries a, b, c, d: [[a, 0, b], [0, 1, 0], [c, 0, d]]
uniform sampler2D u_ltc_amp;  // RGBA: the lobe's albedo E, Fresnel moments s5, s6, fit error

const int LTC_MAX_VERTICES = 9;  // an octagon clipped by the horizon

vec4 table2_rgba(sampler2D table, float x, float y) {
    ivec2 size = textureSize(table, 0);
    int x0, x1, y0, y1;
    float wx, wy;
    table_cell(x, size.x, x0, x1, wx);
    table_cell(y, size.y, y0, y1, wy);
    return mix(mix(texelFetch(table, ivec2(x0, y0), 0), texelFetch(table, ivec2(x1, y0), 0), wx),
               mix(texelFetch(table, ivec2(x0, y1), 0), texelFetch(table, ivec2(x1, y1), 0), wx),
               wy);
}

// Rows x, y, z of the frame with z = n and v in the xz-plane (x towards v), as a matrix
// that takes world vectors to it.
mat3 ltc_frame(vec3 n, vec3 v) {
    vec3 t = v - n * dot(n, v);
    if (dot(t, t) < 1e-14) t = cross(n, abs(n.x) > 0.5 ? vec3(0, 1, 0) : vec3(1, 0, 0));
    vec3 x = normalize(t);
    return transpose(mat3(x, cross(n, x), n));
}

// The clamped cosine over the polygon's projection on the upper hemisphere (z >= 0), after
// clipping at the horizon: its vector form factor, the sum of the edges' angle times their
// unit normal / 2pi. Its z is the integral (Lambert's edge formula); its direction is the
// cosine-weighted mean direction. atan(|a x b|, a.b) keeps short edges (small or distant
// lights) precise, where acos would not.
vec3 polygon_vector(vec3 p[LTC_MAX_VERTICES], int k) {
    vec3 q[LTC_MAX_VERTICES + 1];
    int m = 0;
    for (int i = 0; i < LTC_MAX_VERTICES; ++i) {
        if (i >= k) break;
        vec3 a = p[i];
        vec3 b = p[i + 1 < k ? i + 1 : 0];
        if (a.z >= 0.0 && m <= LTC_MAX_VERTICES) q[m++] = a;
        if ((a.z >= 0.0) != (b.z >= 0.0) && m <= LTC_MAX_VERTICES)
            q[m++] = mix(a, b, a.z / (a.z - b.z));
    }
    if (m < 3) return vec3(0.0);
    vec3 sum = vec3(0.0);
    for (int i = 0; i <= LTC_MAX_VERTICES; ++i) {
        if (i >= m) break;
        vec3 a = normalize(q[i]);
        vec3 b = normalize(q[i + 1 < m ? i + 1 : 0]);
        vec3 c = cross(a, b);
        float s = length(c);
        if (s > 1e-12) sum += atan(s, dot(a, b)) / s * c;
    }
    sum /= 2.0 * PI;
    return sum.z < 0.0 ? -sum : sum;  // either winding
}

// The single-scattering GGX lobe (no Fresnel) of roughness over the polygon p (k vertices,
// world positions relative to the shading point): (LTC integral * E, s5, s6), and in
// lobe_dir where the lobe meets the light (the polygon's LTC-space mean direction taken
// back through M, as a world unit vector). The lobe's weight times the Fresnel at the half
// vector of v and lobe_dir then gives its radiance per unit emitted radiance (within 6% of
// brute force for 90% of cases with roughness >= 0.2, docs/materials.md); s5, s6 are the
// lobe's mean Schlick and F82 terms, for a Fresnel averaged over the whole lobe instead.
vec3 ltc_lobe(float roughness, vec3 n, vec3 v, vec3 p[LTC_MAX_VERTICES], int k,
              out vec3 lobe_dir) {
    float cos_nv = clamp(dot(n, v), 0.0, 1.0);
    float x = clamp(roughness, 0.0, 1.0);
    float y = sqrt(1.0 - cos_nv);
    vec4 t = table2_rgba(u_ltc, x, y);
    vec4 amp = table2_rgba(u_ltc_amp, x, y);
    mat3 m_inv = mat3(vec3(t.x, 0.0, t.z), vec3(0.0, 1.0, 0.0), vec3(t.y, 0.0, t.w));
    mat3 frame = ltc_frame(n, v);
    mat3 to_lobe = m_inv * frame;
    for (int i = 0; i < LTC_MAX_VERTICES; ++i) {
        if (i >= k) break;
        p[i] = to_lobe * p[i];
    }
    vec3 f = polygon_vector(p, k);
    // M up to scale: the adjugate of m_inv ([[a, 0, b], [0, 1, 0], [c, 0, d]])
    mat3 m = mat3(vec3(t.w, 0.0, -t.z), vec3(0.0, t.x * t.w - t.y * t.z, 0.0),
                  vec3(-t.y, 0.0, t.x));
    vec3 d = transpose(frame) * (m * f) * sign(t.x * t.w - t.y * t.z);
    lobe_dir = dot(d, d) > 0.0 ? normalize(d) : n;
    return vec3(f.z * amp.x, amp.y, amp.z);
}

// The Lambertian form factor of the polygon at normal n (diffuse: times albedo, radiance).
float polygon_form_factor(vec3 n, vec3 p[LTC_MAX_VERTICES], int k) {
    vec3 x = normalize(cross(n, abs(n.x) > 0.5 ? vec3(0, 1, 0) : vec3(1, 0, 0)));
    mat3 frame = transpose(mat3(x, cross(n, x), n));  // any tangent
    for (int i = 0; i < LTC_MAX_VERTICES; ++i) {
        if (i >= k) break;
        p[i] = frame * p[i];
    }
    return polygon_vector(p, k).z;
}

// Solid angle of a convex polygon seen from the origin (a fan of triangles, Van Oosterom &
// Strackee).
float polygon_solid_angle(vec3 p[LTC_MAX_VERTICES], int k) {
    float total = 0.0;
    vec3 a = p[0];
    float la = length(a);
    for (int i = 1; i + 1 < LTC_MAX_VERTICES; ++i) {
        if (i + 1 >= k) break;
        vec3 b = p[i], c = p[i + 1];
        float lb = length(b), lc = length(c);
        float num = abs(dot(a, cross(b, c)));
        float den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
        total += 2.0 * atan(num, den);
    }
    return total;
}

// The LTC distribution at the local direction l: D_o(M^-1 l / |M^-1 l|) |det M^-1| / |M^-1 l|^3.
float ltc_density(mat3 m_inv, vec3 l) {
    vec3 lo = m_inv * l;
    float len = length(lo);
    return max(lo.z / len, 0.0) / PI * abs(determinant(m_inv)) / (len * len * len);
}

// ltc_lobe's integral corrected by the ratio of the true lobe (ggx_single, brdf.glsl) to
// the LTC summed over the light's centre and the points halfway to each vertex, in
// proportion to the fit's L1 error (full from 0.1): the LTC's support is narrower than
// GGX's tails, which matters at grazing views and for metals. Where the LTC misses the
// light altogether, the points' own quadrature, in the same proportion. The numpy reference is
// ltc.lobe_polygon_sampled; on sphere rows under a spot and an area light it brings every
// sphere within 0.013 rRMSE of Cycles (docs/materials.md).
float ltc_lobe_corrected(float roughness, vec3 n, vec3 v, vec3 p[LTC_MAX_VERTICES], int k,
                         out vec3 lobe_dir) {
    float value = ltc_lobe(roughness, n, v, p, k, lobe_dir).x;
    float cos_nv = clamp(dot(n, v), 0.0, 1.0);
    float x = clamp(roughness, 0.0, 1.0);
    float y = sqrt(1.0 - cos_nv);
    vec4 t = table2_rgba(u_ltc, x, y);
    vec4 amp = table2_rgba(u_ltc_amp, x, y);
    mat3 m_inv = mat3(vec3(t.x, 0.0, t.z), vec3(0.0, 1.0, 0.0), vec3(t.y, 0.0, t.w));
    mat3 frame = ltc_frame(n, v);
    vec3 centre = vec3(0.0);
    for (int i = 0; i < LTC_MAX_VERTICES; ++i) {
        if (i >= k) break;
        centre += p[i];
    }
    centre /= float(k);
    vec3 light_n = normalize(cross(p[1] - p[0], p[2] - p[0]));
    vec3 vl = frame * v;
    float alpha = roughness * roughness;
    float weight_sum = 0.0, true_sum = 0.0, approx_sum = 0.0;
    for (int i = -1; i < LTC_MAX_VERTICES; ++i) {
        if (i >= k) break;
        vec3 s = i < 0 ? centre : mix(centre, p[i], 0.5);
        float d2 = dot(s, s);
        vec3 dir = s * inversesqrt(d2);
        float w = (i < 0 ? 1.0 : 1.0 / float(k)) * abs(dot(dir, light_n)) / d2;
        vec3 dl = frame * dir;
        vec3 h = normalize(dl + vl);
        vec3 nxh = vec3(h.y, -h.x, 0.0);  // cross((0, 0, 1), h)
        true_sum += w * ggx_single(alpha, vl.z, dl.z, h.z, dot(nxh, nxh));
        approx_sum += w * amp.x * ltc_density(m_inv, dl);
        weight_sum += w;
    }
    float scale = polygon_solid_angle(p, k) / weight_sum;
    true_sum *= scale;
    approx_sum *= scale;
    float share = min(amp.w / 0.1, 1.0);
    // where the LTC misses the light, the points' own quadrature (continuous at the switch)
    float target = approx_sum <= 0.25 * true_sum ? max(true_sum, value)
                                                 : value * true_sum / approx_sum;
    return mix(value, target, share);
}
#endif
