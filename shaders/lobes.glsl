// The GGX lobes of one surface sample in the form the G-buffer keeps them (SPECULAR): the
// closures of brdf.glsl set up once a pixel for its view, folded so that the Principled
// BSDF's specular and metal lobes (one roughness) weigh their Fresnel as
//     k0 + q S(c) + t (1 - c)^5 - k3 c (1 - c)^6,   c = cos(h, v),
// S the dielectric Fresnel of eta remapped to [0, 1] (fresnel_schlick_ior), the rest F82-tint
// (fresnel_f82); the sum is exact, but F82's clamp at 0 is applied to the sum (it differs
// only for a pixel that is part metal, part dielectric, with Specular Tint near black). The
// coat is a lobe of its own roughness (COAT), whose weight is a scalar (it is the top layer).
// Evaluated for point-like lights with the microfacet eval and for emitters with LTC
// (emitter_ltc.glsl). Needs PI.
#ifndef LOBES_GLSL
#define LOBES_GLSL
#include "brdf.glsl"
#include "emitter_ltc.glsl"

struct Lobes {
    vec3 k0;
    vec3 q;
    vec3 t;
    vec3 k3;  // METAL_TINT, else 0
    float roughness;
    float eta;  // the dielectric's; 1: no dielectric lobe
    float coat_weight;  // COAT: its weight with the multiple-scattering compensation
    float coat_roughness;
    float coat_eta;
};

// The lobes of closures set up at a pixel (gbuffer.frag's PIXEL_CLOSURES: the path for
// inputs that vary over a surface; plain values come from material_table.glsl).
Lobes lobes_from_closures(Closures c) {
    Lobes l;
    l.k0 = c.spec_w * c.spec_f0 + c.metal_w * c.metal_f0;
    l.q = c.spec_w * (vec3(1.0) - c.spec_f0);
    l.t = c.metal_w * (vec3(1.0) - c.metal_f0);
    l.k3 = c.metal_w * c.metal_b;
    l.roughness = sqrt(c.alpha);
    l.eta = c.spec_eta;
    l.coat_weight = c.coat_w.x;  // the coat is the top layer: its weight is grey
    l.coat_roughness = sqrt(c.coat_alpha);
    l.coat_eta = c.coat_eta;
    return l;
}

// The lobes' Fresnel-weighted weight at c = cos(h, v).
vec3 lobes_fresnel(Lobes l, float c) {
    float s = clamp(1.0 - c, 0.0, 1.0);
    float s5 = s * s * s * s * s;
    float f0_real = f0_from_ior(l.eta);
    float remap = clamp((fresnel_dielectric(c, l.eta) - f0_real) / max(1.0 - f0_real, 1e-30),
                        0.0, 1.0);
    vec3 f = l.k0 + l.q * remap + l.t * s5;
#ifdef METAL_TINT
    f -= l.k3 * (c * s5 * s);
#endif
    return max(f, vec3(0.0));
}

// The glossy evals (BSDF times cos(n, l)) toward the light direction l: the lobes of the
// main roughness, and the coat's.
vec3 main_eval(Lobes l, vec3 n, vec3 v, vec3 to_light) {
    float cos_nv = dot(n, v);
    float cos_nl = dot(n, to_light);
    float alpha = l.roughness * l.roughness;
    // a mirror: no highlight of a point (Cycles)
    if (cos_nv <= 0.0 || cos_nl <= 0.0 || alpha * alpha <= ROUGHNESS_SQ_THRESH) return vec3(0.0);
    vec3 h = normalize(v + to_light);
    vec3 nxh = cross(n, h);
    return ggx_single(alpha, cos_nv, cos_nl, dot(n, h), dot(nxh, nxh))
           * lobes_fresnel(l, dot(h, v));
}

float coat_eval(Lobes l, vec3 n, vec3 v, vec3 to_light) {
    float cos_nv = dot(n, v);
    float cos_nl = dot(n, to_light);
    float alpha = l.coat_roughness * l.coat_roughness;
    if (cos_nv <= 0.0 || cos_nl <= 0.0 || l.coat_weight <= 0.0
        || alpha * alpha <= ROUGHNESS_SQ_THRESH) return 0.0;
    vec3 h = normalize(v + to_light);
    vec3 nxh = cross(n, h);
    return l.coat_weight * ggx_single(alpha, cos_nv, cos_nl, dot(n, h), dot(nxh, nxh))
           * fresnel_dielectric(dot(h, v), l.coat_eta);
}

vec3 lobes_eval(Lobes l, vec3 n, vec3 v, vec3 to_light) {
    vec3 glossy = main_eval(l, n, v, to_light);
#ifdef COAT
    glossy += coat_eval(l, n, v, to_light);
#endif
    return glossy;
}

// Whether an emitter of angular radius^2 `extent2` (relative to its distance^2) is small
// against a lobe of this roughness: then its light is the eval at its centre times its
// solid angle, within about 1% (the eval varies as (extent / alpha)^2 over it).
bool emitter_is_small(float roughness, float extent2) {
    float alpha = roughness * roughness;
    return extent2 < alpha * alpha * (1.0 / 64.0);
}

// The glossy radiance of an emitter of unit radiance (area_lights.glsl's centre and half
// axes relative to the shading point, `sides` a constant): each lobe's corrected LTC
// integral times its Fresnel where the lobe meets the light (docs/materials.md, section 2),
// or for an emitter small against the lobe its eval at the centre times its solid angle.
vec3 lobes_emitter(Lobes l, vec3 n, vec3 v, vec3 centre, vec3 u, vec3 w, int sides) {
    float d2 = dot(centre, centre);
    float extent2 = max(dot(u, u), dot(w, w)) / d2;
    vec3 to_centre = centre * inversesqrt(d2);
    float area = (sides == 4 ? 4.0 : PI) * length(cross(u, w));
    float solid_angle = area * abs(dot(to_centre, normalize(cross(u, w)))) / d2;
    vec3 dir;
    vec3 glossy;
    if (emitter_is_small(l.roughness, extent2)) {
        glossy = main_eval(l, n, v, to_centre) * solid_angle;
    } else {
        float lobe = emitter_lobe(l.roughness, n, v, centre, u, w, sides, dir);
        glossy = lobe * lobes_fresnel(l, clamp(dot(normalize(v + dir), v), 0.0, 1.0));
    }
#ifdef COAT
    if (l.coat_weight > 0.0) {
        if (emitter_is_small(l.coat_roughness, extent2)) {
            glossy += coat_eval(l, n, v, to_centre) * solid_angle;
        } else {
            float coat = emitter_lobe(l.coat_roughness, n, v, centre, u, w, sides, dir);
            glossy += l.coat_weight * coat * fresnel_dielectric(
                clamp(dot(normalize(v + dir), v), 0.0, 1.0), l.coat_eta);
        }
    }
#endif
    return glossy;
}

// The lobes' albedo seen at cos(n, v) = mu, the Fresnel averaged over each lobe as Cycles'
// layering estimates it: what a uniform world reflects, and Cycles' Glossy Color.
vec3 lobes_albedo(Lobes l, float mu) {
    float y = sqrt(clamp(1.0 - mu, 0.0, 1.0));
    vec4 amp = table2_rgba(u_ltc_amp, l.roughness, y);  // E, <(1 - c)^5>, <c (1 - c)^6>
    float e = table2(u_ggx_e, l.roughness, mu);
    vec3 f = l.k0 + l.q * ior_s(l.roughness, mu, l.eta) + l.t * amp.y;
#ifdef METAL_TINT
    f -= l.k3 * amp.z;
#endif
    vec3 albedo = e * max(f, vec3(0.0));
#ifdef COAT
    if (l.coat_weight > 0.0) {
        float f0 = f0_from_ior(l.coat_eta);
        albedo += l.coat_weight * table2(u_ggx_e, l.coat_roughness, mu)
                  * mix(f0, 1.0, ior_s(l.coat_roughness, mu, l.coat_eta));
    }
#endif
    return albedo;
}
// How Cycles' one-bounce reference splits a diffuse bounce of irradiance E arriving here:
// only paths that picked the diffuse closure at this hit bounce, and they carry ALL the
// closures' evals over the sample-weighted sum of pdfs (docs/materials.md "The bounce on a
// surface with lobes"). For a bounce light uniform over the hemisphere the reflected light
// is E / pi times what this returns: the diffuse weight times T_d (the diffuse-picked share
// of the cosine lobe) plus the lobes' albedo times U (the share of the lobe's reflection the
// diffuse-picked directions reach), tabulated by scripts/fit_bounce_share.py over roughness,
// cos(n, v) and z, the lobes' share of the sample weights. `glossy` gets the lobes' part
// (Cycles' Glossy Indirect). A coat takes the main lobe's T_d and its own U at the same z.
uniform sampler3D u_bounce_share;  // 16^3: x roughness, y cos(n, v), z; (T_d, U); LINEAR

// Read with the hardware's trilinear filter (one fetch): the table is smooth, so filtering
// weights of 8 bits (some GPUs) move it by under 0.002.
vec2 bounce_share(float rough, float mu, float z) {
    vec3 n = vec3(textureSize(u_bounce_share, 0));
    vec3 at = clamp(vec3(rough, mu, z), 0.0, 1.0);
    return texture(u_bounce_share, (at * (n - 1.0) + 0.5) / n).rg;
}

vec3 lobes_bounce(Lobes l, vec3 diffuse, float mu, out vec3 glossy) {
    vec3 albedo = lobes_albedo(l, mu);
    float lobe_weight = dot(albedo, vec3(1.0 / 3.0));  // Cycles' sample weights: the means
    float diffuse_weight = dot(diffuse, vec3(1.0 / 3.0));
    glossy = vec3(0.0);
    if (diffuse_weight <= 0.0) return vec3(0.0);  // no path bounces off this surface
    float z = lobe_weight / (lobe_weight + diffuse_weight);
    vec2 main = bounce_share(l.roughness, mu, z);
#ifdef COAT
    vec3 coat = vec3(0.0);
    if (l.coat_weight > 0.0) {
        float f0 = f0_from_ior(l.coat_eta);
        coat = vec3(l.coat_weight * table2(u_ggx_e, l.coat_roughness, mu)
                    * mix(f0, 1.0, ior_s(l.coat_roughness, mu, l.coat_eta)));
        albedo -= coat;
        glossy = coat * bounce_share(l.coat_roughness, mu, z).y;
    }
#endif
    glossy += albedo * main.y;
    return diffuse * main.x + glossy;
}
#endif
