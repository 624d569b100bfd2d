// A material's closures at a surface point from its rows of the material table
// (material_table.frag): the diffuse weight, the GGX lobes in lobes.glsl's form and their
// albedo, with the base colour's share (the metal's F0 and multiple scattering) added here.
// Needs surface.glsl (base_color and the material's uniforms) and SPECULAR.
#ifndef MATERIAL_TABLE_GLSL
#define MATERIAL_TABLE_GLSL
#include "lobes.glsl"

uniform sampler2D u_material_table;
uniform int u_material_row;  // the material's first row

// Row k of the material at cos(n, v) = mu, linear between the texels.
vec4 material_row(int k, float mu) {
    int width = textureSize(u_material_table, 0).x;
    float t = clamp(mu, 0.0, 1.0) * float(width - 1);
    int i = min(int(t), width - 2);
    int y = u_material_row + k;
    return mix(texelFetch(u_material_table, ivec2(i, y), 0),
               texelFetch(u_material_table, ivec2(i + 1, y), 0), t - float(i));
}

// The closures at uv seen at mu: the diffuse weight, the lobes, their albedo.
void material_lobes(vec2 uv, float mu, out vec3 diffuse, out Lobes l, out vec3 albedo) {
    vec3 base = base_color(uv);
    vec4 r0 = material_row(0, mu), r1 = material_row(1, mu), r2 = material_row(2, mu);
    vec4 r3 = material_row(3, mu), r4 = material_row(4, mu), r5 = material_row(5, mu);
    diffuse = base * r0.rgb;
    bool glossy = u_glossy_weight > 0.0;
    // The metal lobe (a Glossy BSDF's: F0 1, its colour as the mean Fresnel)
    vec3 f0m = glossy ? vec3(1.0) : min(max(base, vec3(0.0)), vec3(1.0));
    vec3 tint = min(max(u_specular_tint, vec3(0.0)), vec3(1.0));
    vec3 b = glossy || tint == vec3(1.0) ? vec3(0.0) : f82_tint_b(f0m, tint);
    vec3 fss = glossy ? max(u_glossy_color, vec3(0.0)) : fresnel_f82_fss(f0m, b);
    vec3 metal_w = r2.rgb;
    if (u_multiscatter) {  // multiscatter() of brdf.glsl, from the rows' E and E_avg
        float e = r0.w, e_avg = r2.w;
        vec3 fms = fss * e_avg / (vec3(1.0) - fss * (1.0 - e_avg));
        metal_w *= vec3(1.0) + fms * ((1.0 - e) / e);
    }
    vec3 spec_w = r1.rgb;
    vec3 f0s = r5.rgb;
    l.k0 = spec_w * f0s + metal_w * f0m;
    l.q = spec_w * (vec3(1.0) - f0s);
    l.t = metal_w * (vec3(1.0) - f0m);
    l.k3 = metal_w * b;
    l.roughness = clamp(u_roughness, 0.0, 1.0);
    l.eta = r4.z;
    l.coat_weight = r1.w;
    l.coat_roughness = r5.w;
    l.coat_eta = r4.w;
    vec3 metal = r0.w * metal_w * (f0m + (vec3(1.0) - f0m) * r4.x - b * r4.y);
    albedo = r3.rgb + r3.w + max(metal, vec3(0.0));
}
#endif
