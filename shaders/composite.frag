// Final passes: Combined = emission + ambient * albedo + direct + indirect, plus Indirect,
// Shadow (light visibility) and Depth, and with LIGHT_PASSES the numerators and colours of
// Cycles' Diffuse and Glossy Direct passes (the lobes' albedo computed here for them); at
// every pixel centre or, with SAMPLE_LIST, at one of the film's extra samples of each
// listed edge pixel (edges.py), whose bounce is the coarse grid's interpolated at the
// sample's own point where its 4 grid samples lie on its surface, else the neighbouring
// centre's that lies best on its surface (the bounce is smooth and gathered coarsely).
// Both through write_passes() below. (With SPECULAR the G-buffer's emission holds the
// world's light on the lobes, and albedo is the diffuse closure's weight.)
#include "surface_sample.glsl"
#include "same_surface.glsl"

uniform sampler2D u_direct;
uniform sampler2D u_unshadowed;
#ifdef LIGHT_PASSES
uniform sampler2D u_glossy;  // the glossy part of u_direct (with SPECULAR)
#endif
uniform sampler2D u_grid_irradiance;  // the coarse grid's gather
uniform sampler2D u_weights;          // interpolation weights, zero where gathered in full
uniform sampler2D u_full_irradiance;  // full-resolution gather of the marked pixels
uniform int u_scale;
uniform bool u_interpolate;
uniform vec3 u_world;
uniform float u_indirect_strength;
uniform bool u_film_transparent;
#ifdef SAMPLE_LIST
uniform sampler2D u_pixel_list;  // per slot: its pixel (x, y); x < 0: an unused slot
uniform int u_tile_row;          // this sample's tile starts at this row of the target
uniform vec2 u_sample_offset;    // the sample's position in its pixel, in pixels
#endif

// Without ALL_OUTPUTS only Combined is written (the default passes, the viewport).
layout(location = 0) out vec4 out_combined;
#ifdef ALL_OUTPUTS
layout(location = 1) out vec4 out_indirect;
layout(location = 2) out vec4 out_aux;  // depth (first: read alone), shadow, recomputed
#endif
#ifdef LIGHT_PASSES  // with ALL_OUTPUTS; divided by their colours after the readback
layout(location = 3) out vec4 out_diffuse_light;  // the world's light included, as Cycles
layout(location = 4) out vec4 out_glossy_light;
layout(location = 5) out vec4 out_diffuse_color;
layout(location = 6) out vec4 out_glossy_color;
#endif

const float BACKGROUND_DEPTH = 1e10;  // what Cycles writes for the background

float luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

// The bounce's irradiance at pixel centre px; `recomputed` 1 where it was gathered there
// in full rather than interpolated from the grid.
vec3 irradiance_at(ivec2 px, out float recomputed) {
    vec4 w = u_interpolate ? texelFetch(u_weights, px, 0) : vec4(0.0);
    recomputed = 1.0;
    if (dot(w, vec4(1.0)) <= 0.0) return texelFetch(u_full_irradiance, px, 0).rgb;
    ivec2 lsize = textureSize(u_grid_irradiance, 0);
    vec2 q = vec2(px - u_scale / 2) / float(u_scale);  // interpolation_mask.frag's
    ivec2 i0 = ivec2(floor(q));
    vec3 irradiance = vec3(0.0);
    for (int k = 0; k < 4; ++k) {
        ivec2 c = clamp(i0 + ivec2(k & 1, k >> 1), ivec2(0), lsize - 1);
        irradiance += w[k] * texelFetch(u_grid_irradiance, c, 0).rgb;
    }
    recomputed = 0.0;
    return irradiance;
}

#ifdef LIGHT_PASSES
// Cycles' light passes' numerators and colours (composite.py divides them).
void write_light_passes(SurfaceSample s, vec3 direct, vec3 glossy) {
    if (!s.hit) {
        out_diffuse_light = out_glossy_light = vec4(0.0, 0.0, 0.0, 1.0);
        out_diffuse_color = out_glossy_color = vec4(0.0, 0.0, 0.0, 1.0);
        return;
    }
#ifdef SPECULAR
    float mu = clamp(dot(s.normal, view_direction(s.position)), 0.0, 1.0);
    vec3 glossy_albedo = lobes_albedo(s.lobes, mu);
#else
    vec3 glossy_albedo = vec3(0.0);
    glossy = vec3(0.0);
#endif
    out_diffuse_light = vec4(direct - glossy + u_world * s.albedo, 1.0);
    out_glossy_light = vec4(glossy + u_world * glossy_albedo, 1.0);
    out_diffuse_color = vec4(s.albedo, 1.0);
    out_glossy_color = vec4(glossy_albedo, 1.0);
}
#endif

void write_passes(SurfaceSample s, vec3 direct, vec3 unshadowed, vec3 irradiance,
                  float recomputed) {
    if (!s.hit) {
        out_combined = u_film_transparent ? vec4(0.0) : vec4(u_world, 1.0);
#ifdef ALL_OUTPUTS
        out_indirect = vec4(0.0, 0.0, 0.0, 1.0);
        out_aux = vec4(BACKGROUND_DEPTH, 1.0, 0.0, 0.0);
#endif
        return;
    }
#ifdef SPECULAR
    // the lobes' share of the bounce as Cycles' reference splits it (lobes.glsl)
    vec3 glossy_bounce;
    vec3 bounce_albedo = lobes_bounce(
        s.lobes, s.albedo, clamp(dot(s.normal, view_direction(s.position)), 0.0, 1.0),
        glossy_bounce);
#else
    vec3 bounce_albedo = s.albedo;
#endif
    vec3 indirect = bounce_albedo / 3.14159265358979 * irradiance * u_indirect_strength;
    out_combined = vec4(s.emission + u_world * s.albedo + direct + indirect, 1.0);
#ifdef ALL_OUTPUTS
    float open = luminance(unshadowed);
    float shadow = open > 0.0 ? clamp(luminance(direct) / open, 0.0, 1.0) : 1.0;
    out_indirect = vec4(indirect, 1.0);
    out_aux = vec4(s.depth, shadow, recomputed, 0.0);
#endif
}

#ifdef SAMPLE_OWN_GATHER
uniform sampler2D u_sample_bounce;      // the sample's own gather (sample_gather.py)
uniform sampler2D u_sample_mask;        // 8 bits a pixel: the samples that have one
uniform int u_sample_bit;               // this sample's bit (0: it has none)
#ifdef SAMPLE_OWN_SHARE
uniform sampler2D u_sample_visibility;  // and its marched samples' light (all, visible)
#endif
#endif
#ifdef SAMPLE_LIST
// The grid's bounce interpolated at the sample's own position, by the interpolation
// mask's rule (interpolation_mask.frag) tested against the sample's own point and normal;
// false where one of its 4 grid samples is off its surface (taking the usable ones alone
// lost on the silhouettes, where a listed neighbour's full gather does better: fidelity.md).
bool own_irradiance(ivec2 pixel, SurfaceSample s, out vec3 irradiance) {
    irradiance = vec3(0.0);
    if (!u_interpolate) return false;
    ivec2 gsize = textureSize(g_position, 0);
    ivec2 lsize = textureSize(u_grid_irradiance, 0);
    float spacing = float(u_scale) * pixel_size(s.depth);
    vec2 q = (vec2(pixel - u_scale / 2) + u_sample_offset) / float(u_scale);
    ivec2 i0 = ivec2(floor(q));
    vec2 f = q - vec2(i0);
    float w[4] = float[4]((1.0 - f.x) * (1.0 - f.y), f.x * (1.0 - f.y),
                          (1.0 - f.x) * f.y, f.x * f.y);
    float total = 0.0;
    for (int k = 0; k < 4; ++k) {
        ivec2 c = clamp(i0 + ivec2(k & 1, k >> 1), ivec2(0), lsize - 1);
        ivec2 cpx = min(c * u_scale + u_scale / 2, gsize - 1);
        vec4 cn = texelFetch(g_normal, cpx, 0);
        vec3 delta = texelFetch(g_position, cpx, 0).xyz - s.position;
        if (!(cn.w > 0.0
              && same_surface(tested_normal(cn), s.surface_normal, delta, 0.5 * spacing, false)
              && dot(tested_normal(cn), s.surface_normal) > INTERPOLATION_COS
              && length(delta) < 8.0 * spacing)) return false;
        total += w[k];
        irradiance += w[k] * texelFetch(u_grid_irradiance, c, 0).rgb;
    }
    if (total <= 0.0) return false;
    irradiance /= total;
    return true;
}

// The pixel centre around `pixel` that lies best on the sample's surface: near its
// tangent plane, with a similar normal, and near it.
ivec2 bounce_source(ivec2 pixel, SurfaceSample s) {
    ivec2 last = textureSize(g_normal, 0) - 1;
    float scale = 1.0 / pixel_size(s.depth);
    ivec2 best = pixel;
    float best_score = 1e30;
    for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
            ivec2 q = clamp(pixel + ivec2(i, j), ivec2(0), last);
            vec4 n4 = texelFetch(g_normal, q, 0);
            if (n4.w == 0.0) continue;
            vec3 delta = s.position - texelFetch(g_position, q, 0).xyz;
            float score = abs(dot(delta, n4.xyz)) * scale + 4.0 * (1.0 - dot(s.normal, n4.xyz))
                + 0.1 * length(delta) * scale;
            if (score < best_score) {
                best_score = score;
                best = q;
            }
        }
    }
    return best;
}
#endif

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float recomputed = 0.0;
#ifdef SAMPLE_LIST
    vec2 pixel = texelFetch(u_pixel_list, px - ivec2(0, u_tile_row), 0).xy;
    SurfaceSample s;
    s.hit = false;
    vec3 irradiance = vec3(0.0);
    if (pixel.x >= 0.0) s = film_sample(ivec2(pixel), u_sample_offset);
    // its own point's interpolation where the grid serves it, else the neighbour's bounce
    // (NEIGHBOUR_BOUNCE: the rule before, for scripts/bench.py's side by side)
#ifdef NEIGHBOUR_BOUNCE
    bool own = false;
#else
    bool own = s.hit && own_irradiance(ivec2(pixel), s, irradiance);
#endif
#ifdef SAMPLE_OWN_GATHER  // sample_gather.py: a sample off a listed centre's surface, its own
    int bits = s.hit ? int(texelFetch(u_sample_mask, ivec2(pixel), 0).r * 255.0 + 0.5) : 0;
    if ((bits & u_sample_bit) != 0) {
        irradiance = texelFetch(u_sample_bounce, ivec2(pixel), 0).rgb;
#ifdef SAMPLE_OWN_SHARE  // voxel occlusion: times its marched samples' visible share
        vec4 v = texelFetch(u_sample_visibility, ivec2(pixel), 0);
        irradiance *= v.x > 0.0 ? v.yzw / v.x : vec3(1.0);
#endif
        own = true;
    }
#endif
    if (s.hit && !own) irradiance = irradiance_at(bounce_source(ivec2(pixel), s), recomputed);
#else
    SurfaceSample s = centre_sample(px);
    vec3 irradiance = s.hit ? irradiance_at(px, recomputed) : vec3(0.0);
#endif
    vec3 direct = texelFetch(u_direct, px, 0).rgb;
    write_passes(s, direct, texelFetch(u_unshadowed, px, 0).rgb, irradiance, recomputed);
#ifdef LIGHT_PASSES
    write_light_passes(s, direct, texelFetch(u_glossy, px, 0).rgb);
#endif
}
