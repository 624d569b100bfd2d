// Blender's Principled BSDF for direct light, as Cycles 5.0 evaluates it (docs/materials.md;
// the numpy reference is tests/devkit/principled.py, which tests hold this to).
// v: unit direction to the viewer, l: to the light, n: the shading normal. An eval is the
// BSDF times cos(n, l): a point light of intensity I at distance d gives eval * I / d^2.
// Needs PI (lights.glsl) and the tables of shaders/brdf_tables.npz bound as below.
#ifndef BRDF_GLSL
#define BRDF_GLSL
#ifndef PI
#define PI 3.14159265358979
#endif

uniform sampler2D u_ggx_e;     // 32 x 32: x roughness, y cos(n, v); the lobe's albedo E
uniform sampler2D u_ggx_eavg;  // 32 x 1: E's cosine-weighted mean per roughness
uniform sampler3D u_ior_s;     // 16^3: x roughness, y cos(n, v), z sqrt((eta-1)/(eta+1))

const float ROUGHNESS_SQ_THRESH = 2e-10;  // below it Cycles treats a lobe as a mirror

// sin2_nh = |n x h|^2, which float32 keeps where 1 - cos^2 would cancel (sharp highlights).
float ggx_d(float alpha2, float cos_nh, float sin2_nh) {
    float t = sin2_nh + alpha2 * min(cos_nh * cos_nh, 1.0);
    return alpha2 / (PI * t * t);
}

float ggx_lambda(float alpha2, float cos_n) {
    float c2 = max(cos_n * cos_n, 1e-30);
    return 0.5 * (sqrt(1.0 + alpha2 * max(1.0 / c2 - 1.0, 0.0)) - 1.0);
}

// D G2 / (4 cos_nv) with the height-correlated G2 = 1 / (1 + Lambda_v + Lambda_l).
float ggx_single(float alpha, float cos_nv, float cos_nl, float cos_nh, float sin2_nh) {
    if (cos_nv <= 0.0 || cos_nl <= 0.0) return 0.0;
    float a2 = alpha * alpha;
    float g2 = 1.0 / (1.0 + ggx_lambda(a2, cos_nv) + ggx_lambda(a2, cos_nl));
    return ggx_d(a2, cos_nh, sin2_nh) * g2 * 0.25 / cos_nv;
}

float f0_from_ior(float eta) {
    float r = (eta - 1.0) / (eta + 1.0);
    return r * r;
}

float ior_from_f0(float f0) {
    float s = sqrt(clamp(f0, 0.0, 0.99));
    return (1.0 + s) / (1.0 - s);
}

float fresnel_dielectric(float cos_i, float eta) {
    cos_i = abs(cos_i);
    float t2 = eta * eta - (1.0 - cos_i * cos_i);
    if (t2 <= 0.0) return 1.0;  // total internal reflection
    float cos_t = -sqrt(t2) / eta;
    float rs = (cos_i + eta * cos_t) / (cos_i - eta * cos_t);
    float rp = (cos_t + eta * cos_i) / (eta * cos_i - cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

float fresnel_dielectric_fss(float eta) { return (eta - 1.0) / (4.08567 + 1.00071 * eta); }

// The real Fresnel curve of eta remapped to start at the (tinted) f0.
vec3 fresnel_schlick_ior(float cos_i, float eta, vec3 f0) {
    float f0_real = f0_from_ior(eta);
    float s = clamp((fresnel_dielectric(cos_i, eta) - f0_real) / max(1.0 - f0_real, 1e-30),
                    0.0, 1.0);
    return mix(f0, vec3(1.0), s);
}

vec3 f82_tint_b(vec3 f0, vec3 tint) {
    const float f = 6.0 / 7.0;
    float f5 = f * f * f * f * f;
    return mix(f0, vec3(1.0), f5) * (7.0 / (f5 * f)) * (vec3(1.0) - tint);
}

vec3 fresnel_f82(float cos_i, vec3 f0, vec3 b) {
    float s = clamp(1.0 - cos_i, 0.0, 1.0);
    float s5 = s * s * s * s * s;
    return clamp(mix(f0, vec3(1.0), s5) - b * (cos_i * s5 * s), 0.0, 1.0);
}

vec3 fresnel_f82_fss(vec3 f0, vec3 b) { return mix(f0, vec3(1.0), 1.0 / 21.0) - b / 126.0; }

// Cycles' lookup_table_read: grid point i at i / (n - 1), linear in between. Done by hand
// with texelFetch: hardware filtering has 8-bit weights on many GPUs.
void table_cell(float x, int n, out int i, out int j, out float w) {
    float t = clamp(x, 0.0, 1.0) * float(n - 1);
    i = min(int(t), n - 1);
    j = min(i + 1, n - 1);
    w = t - float(i);
}

float table2(sampler2D table, float x, float y) {
    ivec2 size = textureSize(table, 0);
    int x0, x1, y0, y1;
    float wx, wy;
    table_cell(x, size.x, x0, x1, wx);
    table_cell(y, size.y, y0, y1, wy);
    float a = mix(texelFetch(table, ivec2(x0, y0), 0).r, texelFetch(table, ivec2(x1, y0), 0).r, wx);
    float b = mix(texelFetch(table, ivec2(x0, y1), 0).r, texelFetch(table, ivec2(x1, y1), 0).r, wx);
    return mix(a, b, wy);
}

float ior_s(float rough, float mu, float eta) {
    ivec3 size = textureSize(u_ior_s, 0);
    int x0, x1, y0, y1, z0, z1;
    float wx, wy, wz;
    table_cell(rough, size.x, x0, x1, wx);
    table_cell(mu, size.y, y0, y1, wy);
    table_cell(sqrt(abs((eta - 1.0) / (eta + 1.0))), size.z, z0, z1, wz);
    float v[2];
    for (int k = 0; k < 2; ++k) {
        int z = k == 0 ? z0 : z1;
        float a = mix(texelFetch(u_ior_s, ivec3(x0, y0, z), 0).r,
                      texelFetch(u_ior_s, ivec3(x1, y0, z), 0).r, wx);
        float b = mix(texelFetch(u_ior_s, ivec3(x0, y1, z), 0).r,
                      texelFetch(u_ior_s, ivec3(x1, y1, z), 0).r, wx);
        v[k] = mix(a, b, wy);
    }
    return mix(v[0], v[1], wz);
}

// microfacet_ggx_preserve_energy: returns the eval's factor energy_scale * darkening =
// 1 + Fms (1 - E) / E, and gives energy_scale = 1 / E alone, which the layering's albedo
// estimate leaves out.
vec3 multiscatter(float alpha, float mu, vec3 fss, out float energy_scale) {
    float rough = sqrt(alpha);
    float e = table2(u_ggx_e, rough, mu);
    float e_avg = table2(u_ggx_eavg, rough, 0.0);
    vec3 fms = fss * e_avg / (vec3(1.0) - fss * (1.0 - e_avg));
    energy_scale = 1.0 / e;
    return vec3(1.0) + fms * ((1.0 - e) / e);
}

struct Principled {
    vec3 base_color;
    float metallic;
    float roughness;
    float ior;
    float specular_ior_level;
    vec3 specular_tint;
    float coat_weight;
    float coat_roughness;
    float coat_ior;
    vec3 coat_tint;
    bool multiscatter;
};

// What Cycles builds of a Principled BSDF seen at cos(n, v) = mu (svm/closure.h): the
// diffuse weight and up to three GGX lobes, their weights with the multiple-scattering
// compensation. Depends on the view, not on the light: set up once a pixel.
struct Closures {
    vec3 diffuse;
    vec3 coat_w;     // dielectric Fresnel of coat_eta
    float coat_alpha;
    float coat_eta;
    vec3 metal_w;    // F82-tint Fresnel of metal_f0, metal_b
    vec3 metal_weight;  // metal_w before its multiple-scattering factor (which needs F0)
    vec3 metal_f0;
    vec3 metal_b;
    vec3 spec_w;     // the real Fresnel of spec_eta remapped to spec_f0
    vec3 spec_f0;
    float spec_eta;
    float alpha;     // metal and spec
};

// Layering (closure_layering_weight): the layers below keep 1 - the top's albedo share.
vec3 layered(vec3 weight, vec3 albedo) {
    vec3 share = albedo / max(weight, vec3(1e-30));
    float top = weight.x > 0.0 || weight.y > 0.0 || weight.z > 0.0 ?
        max(max(weight.x > 0.0 ? share.x : 0.0, weight.y > 0.0 ? share.y : 0.0),
            weight.z > 0.0 ? share.z : 0.0) : 0.0;
    return weight * clamp(1.0 - top, 0.0, 1.0);
}

Closures principled_closures(Principled m, float mu) {
    Closures c;
    vec3 weight = vec3(1.0);
    vec3 base = max(m.base_color, vec3(0.0));
    float energy_scale;
    c.alpha = clamp(m.roughness, 0.0, 1.0);
    c.alpha *= c.alpha;
    c.coat_w = vec3(0.0);
    c.coat_alpha = 0.0;
    c.coat_eta = 1.0;
    if (m.coat_weight > 1e-5) {
        c.coat_alpha = clamp(m.coat_roughness, 0.0, 1.0);
        c.coat_alpha *= c.coat_alpha;
        c.coat_eta = max(m.coat_ior, 1.0);
        vec3 ms = multiscatter(c.coat_alpha, mu, vec3(fresnel_dielectric_fss(c.coat_eta)),
                               energy_scale);
        c.coat_w = m.coat_weight * weight * ms;
        float f0 = f0_from_ior(c.coat_eta);
        float est = mix(f0, 1.0, ior_s(sqrt(c.coat_alpha), mu, c.coat_eta));
        weight = layered(weight, c.coat_w / energy_scale * est);
        vec3 tint = max(m.coat_tint, vec3(0.0));
        if (tint != vec3(1.0)) {
            float cos_t = sqrt(1.0 - (1.0 - mu * mu) / (c.coat_eta * c.coat_eta));
            weight *= mix(vec3(1.0), pow(tint, vec3(1.0 / cos_t)), m.coat_weight);
        }
    }
    vec3 tint = max(m.specular_tint, vec3(0.0));
    float metallic = clamp(m.metallic, 0.0, 1.0);
    c.metal_w = vec3(0.0);
    c.metal_weight = vec3(0.0);
    c.metal_f0 = vec3(0.0);
    c.metal_b = vec3(0.0);
    if (metallic > 1e-5) {
        c.metal_f0 = min(base, vec3(1.0));
        vec3 f82 = min(tint, vec3(1.0));
        c.metal_b = f82 == vec3(1.0) ? vec3(0.0) : f82_tint_b(c.metal_f0, f82);
        c.metal_w = metallic * weight;
        c.metal_weight = c.metal_w;
        if (m.multiscatter)
            c.metal_w *= multiscatter(c.alpha, mu, fresnel_f82_fss(c.metal_f0, c.metal_b),
                                      energy_scale);
        weight *= 1.0 - metallic;
    }
    float eta = max(m.ior, 1e-5);
    float f0 = f0_from_ior(eta);
    if (m.specular_ior_level != 0.5) {
        f0 *= 2.0 * max(m.specular_ior_level, 0.0);
        eta = ior_from_f0(f0);
        if (m.ior < 1.0) eta = 1.0 / eta;
    }
    c.spec_w = vec3(0.0);
    c.spec_f0 = vec3(0.0);
    c.spec_eta = eta;
    if (eta != 1.0) {
        c.spec_f0 = clamp(f0 * tint, 0.0, 1.0);
        c.spec_w = weight;
        energy_scale = 1.0;
        if (m.multiscatter) {
            float f0_real = f0_from_ior(eta);
            float s_avg = clamp((fresnel_dielectric_fss(eta) - f0_real) / (1.0 - f0_real),
                                0.0, 1.0);
            c.spec_w *= multiscatter(c.alpha, mu, mix(c.spec_f0, vec3(1.0), s_avg),
                                     energy_scale);
        }
        vec3 est = mix(c.spec_f0, vec3(1.0), ior_s(sqrt(c.alpha), mu, eta));
        weight = layered(weight, c.spec_w / energy_scale * est);
    }
    c.diffuse = weight * base;
    return c;
}

// The diffuse weight where a diffuse bounce arrives, seen at cos(n, v) = mu: Cycles without
// Reflective Caustics (the references' setting) builds no specular or coat lobe at a point
// a diffuse ray reached, so nothing above the diffuse takes its share there; the coat's
// tint and the metal's share still do (svm_node_closure_bsdf's reflective_caustics).
vec3 principled_bounce_diffuse(Principled m, float mu) {
    vec3 weight = vec3(1.0);
    vec3 tint = max(m.coat_tint, vec3(0.0));
    if (m.coat_weight > 1e-5 && tint != vec3(1.0)) {
        float eta = max(m.coat_ior, 1.0);
        float cos_t = sqrt(1.0 - (1.0 - mu * mu) / (eta * eta));
        weight *= mix(vec3(1.0), pow(tint, vec3(1.0 / cos_t)), m.coat_weight);
    }
    return weight * (1.0 - clamp(m.metallic, 0.0, 1.0)) * max(m.base_color, vec3(0.0));
}

// The Diffuse and Glossy evals of the closures toward the light l (Cycles' Diffuse and
// Glossy Direct passes, before the light's colour and intensity).
void closures_eval(Closures c, vec3 n, vec3 v, vec3 l, out vec3 diffuse, out vec3 glossy) {
    float cos_nv = dot(n, v);
    float cos_nl = dot(n, l);
    diffuse = vec3(0.0);
    glossy = vec3(0.0);
    if (cos_nv <= 0.0 || cos_nl <= 0.0) return;
    vec3 h = normalize(v + l);
    float cos_nh = dot(n, h);
    vec3 nxh = cross(n, h);
    float sin2_nh = dot(nxh, nxh);
    float cos_hv = dot(h, v);
    diffuse = c.diffuse * (cos_nl / PI);
    if (c.alpha * c.alpha > ROUGHNESS_SQ_THRESH) {
        float f = ggx_single(c.alpha, cos_nv, cos_nl, cos_nh, sin2_nh);
        glossy += c.spec_w * f * fresnel_schlick_ior(cos_hv, c.spec_eta, c.spec_f0);
        glossy += c.metal_w * f * fresnel_f82(cos_hv, c.metal_f0, c.metal_b);
    }
    if (c.coat_alpha * c.coat_alpha > ROUGHNESS_SQ_THRESH) {
        float f = ggx_single(c.coat_alpha, cos_nv, cos_nl, cos_nh, sin2_nh);
        glossy += c.coat_w * f * fresnel_dielectric(cos_hv, c.coat_eta);
    }
}

// Cycles' softening of the diffuse eval on normal- or bump-mapped surfaces (bsdf.h
// bump_shadowing_term, with the material's Bump Map Correction, its default): 0 where l,
// the smooth normal and the mapped one disagree on the side, else the GGX G1 of
// alpha^2 = saturate(tan^2(smooth, mapped) / 8) at |cos(smooth, l)|. Glossy: the side test.
float bump_shadowing(vec3 smooth_n, vec3 mapped_n, vec3 l) {
    float cos_sl = dot(smooth_n, l);
    float cos_sm = dot(smooth_n, mapped_n);
    if (cos_sl * cos_sm * dot(mapped_n, l) < 0.0) return 0.0;
    float cos_d = abs(cos_sm);
    float cos_i = abs(cos_sl);
    if (cos_d >= 1.0 || cos_i >= 1.0) return 1.0;
    if (cos_i < 1e-6) return 0.0;
    float alpha2 = clamp(0.125 * (1.0 / (cos_d * cos_d) - 1.0), 0.0, 1.0);
    return 1.0 / (1.0 + ggx_lambda(alpha2, cos_i));
}

// A Glossy BSDF (no Fresnel) of Color, or a Mix Shader's share of it: one lobe.
Closures glossy_closures(vec3 color, float roughness, float mu, bool multiscatter_on) {
    Closures c;
    c.diffuse = vec3(0.0);
    c.coat_w = vec3(0.0);
    c.coat_alpha = 0.0;
    c.coat_eta = 1.0;
    c.metal_w = vec3(0.0);
    c.metal_f0 = vec3(1.0);
    c.metal_b = vec3(0.0);  // F82 with f0 = 1 and b = 0 is exactly 1
    c.spec_w = vec3(0.0);
    c.spec_f0 = vec3(0.0);
    c.spec_eta = 1.0;
    c.alpha = clamp(roughness, 0.0, 1.0);
    c.alpha *= c.alpha;
    color = max(color, vec3(0.0));
    float energy_scale;
    c.metal_weight = color;
    c.metal_w = multiscatter_on ? color * multiscatter(c.alpha, mu, color, energy_scale) : color;
    return c;
}
#endif
