// Final passes: Combined = emission + ambient * albedo + direct + indirect, plus Indirect,
// Shadow (light visibility) and Depth, and with LIGHT_PASSES the numerators and colours of
// Cycles' Diffuse and Glossy Direct passes (the lobes' albedo computed here for them).
#include "surface_sample.glsl"
#ifdef EMISSION
uniform sampler2D g_emission;
#endif
uniform sampler2D u_direct;
uniform sampler2D u_unshadowed;
#ifdef SPECULAR
uniform sampler2D u_glossy;  // the glossy part of u_direct
#endif
uniform sampler2D u_grid_irradiance;  // the coarse grid's gather
uniform sampler2D u_weights;          // interpolation weights, zero where gathered in full
uniform sampler2D u_full_irradiance;  // full-resolution gather of the marked pixels
uniform int u_scale;
uniform bool u_interpolate;
uniform vec3 u_world;
uniform float u_indirect_strength;
uniform bool u_film_transparent;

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

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 n4 = texelFetch(g_normal, px, 0);
    if (n4.w == 0.0) {
        out_combined = u_film_transparent ? vec4(0.0) : vec4(u_world, 1.0);
#ifdef ALL_OUTPUTS
        out_indirect = vec4(0.0, 0.0, 0.0, 1.0);
        out_aux = vec4(BACKGROUND_DEPTH, 1.0, 0.0, 0.0);
#endif
#ifdef LIGHT_PASSES
        out_diffuse_light = out_glossy_light = vec4(0.0, 0.0, 0.0, 1.0);
        out_diffuse_color = out_glossy_color = vec4(0.0, 0.0, 0.0, 1.0);
#endif
        return;
    }
    vec3 albedo = texelFetch(g_albedo, px, 0).rgb;
    vec3 irradiance = vec3(0.0);
    float recomputed = 1.0;
    vec4 w = u_interpolate ? texelFetch(u_weights, px, 0) : vec4(0.0);
    if (dot(w, vec4(1.0)) > 0.0) {
        ivec2 lsize = textureSize(u_grid_irradiance, 0);
        vec2 q = (vec2(px) + 0.5) / float(u_scale) - 0.5;
        ivec2 i0 = ivec2(floor(q));
        for (int k = 0; k < 4; ++k) {
            ivec2 c = clamp(i0 + ivec2(k & 1, k >> 1), ivec2(0), lsize - 1);
            irradiance += w[k] * texelFetch(u_grid_irradiance, c, 0).rgb;
        }
        recomputed = 0.0;
    } else {
        irradiance = texelFetch(u_full_irradiance, px, 0).rgb;
    }
    vec3 indirect = albedo / 3.14159265358979 * irradiance * u_indirect_strength;
    vec3 direct = texelFetch(u_direct, px, 0).rgb;
    float unshadowed = luminance(texelFetch(u_unshadowed, px, 0).rgb);
    float shadow = unshadowed > 0.0 ? clamp(luminance(direct) / unshadowed, 0.0, 1.0) : 1.0;
#ifdef EMISSION
    vec3 emission = texelFetch(g_emission, px, 0).rgb;
#else
    vec3 emission = vec3(0.0);
#endif
    // (with SPECULAR the G-buffer's emission holds the world's light on the lobes)
    out_combined = vec4(emission + u_world * albedo + direct + indirect, 1.0);
#ifdef LIGHT_PASSES
#ifdef SPECULAR
    SurfaceSample s;
    read_surface_sample(px, s);
    float mu = clamp(dot(s.normal, view_direction(s.position)), 0.0, 1.0);
    vec3 glossy_albedo = lobes_albedo(s.lobes, mu);
    vec3 glossy = texelFetch(u_glossy, px, 0).rgb;
#else
    vec3 glossy_albedo = vec3(0.0);
    vec3 glossy = vec3(0.0);
#endif
    out_diffuse_light = vec4(direct - glossy + u_world * albedo, 1.0);
    out_glossy_light = vec4(glossy + u_world * glossy_albedo, 1.0);
    out_diffuse_color = vec4(albedo, 1.0);
    out_glossy_color = vec4(glossy_albedo, 1.0);
#endif
#ifdef ALL_OUTPUTS
    out_indirect = vec4(indirect, 1.0);
    out_aux = vec4(texelFetch(g_position, px, 0).w, shadow, recomputed, 0.0);
#endif
}
