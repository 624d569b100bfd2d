// From the light: the reflective shadow map (position + texel area, normal, reflected flux)
// and the VSM moments, all float32.
#include "lights.glsl"
#include "surface.glsl"
#ifdef POLYGON_EMITTER
// An area light's flux on a patch from the whole emitter (its projected solid angle times
// its radiance), as the direct light takes it: the light's centre as a point with the
// emitter's cosine overstates the patches near it, 8% under a 0.8 m square at 1.6 m and
// 5.6% 0.5 m aside, which lit the objects' bounce as much too brightly (area_mesh:
// docs/fidelity.md "The bounce map's flux under an area light").
#include "area_lights.glsl"
uniform vec3 u_emitter_radiance;  // light_views.emitter_uniforms
uniform vec3 u_emitter_u;
uniform vec3 u_emitter_v;
#endif
#ifdef SPECULAR
uniform vec3 u_rsm_weight;  // the diffuse weight per unit base colour (material_table.py)
#endif

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

// 2D maps: light view space per texel; the solid angle (local lights) or area (sun) of a
// texel comes from it. Cube faces are 2D maps with a 90 degree frustum.
uniform mat4 u_light_view;
uniform float u_texel_size;  // spot/cube: texel width on the unit-distance plane; sun: metres
uniform float u_texel_height;

#ifdef COVERAGE_SAMPLES  // the multisample draw of the normals (rsm_coverage.frag)
layout(location = 0) out vec4 out_normal;
#else
layout(location = 0) out vec4 out_position;  // xyz world, w = world area of the texel
layout(location = 1) out vec4 out_normal;    // xyz facing the light, w = 1 on geometry
layout(location = 2) out vec4 out_flux;      // rgb reflected flux in W
layout(location = 3) out vec2 out_moments;   // (d, d^2) with the slope bias
#endif

void main() {
    vec3 n = surface_normal(v_normal, v_world);
    vec3 w;      // unit direction from the light to the point
    float dist2;
    if (u_light_type == LIGHT_SUN) {
        w = u_light_dir;
        dist2 = 1.0;
    } else {
        vec3 to_p = v_world - u_light_pos;
        dist2 = max(dot(to_p, to_p), 1e-12);
        w = to_p * inversesqrt(dist2);
    }
    float side = dot(n, w) > 0.0 ? -1.0 : 1.0;  // the side the light sees
    // the bounce leaves the mapped (and bumped) normal
    vec3 mapped = bumped_normal(side * mapped_normal(n, v_uv), v_world, v_uv);
    n *= side;
    float cos_p = max(-dot(n, w), 0.0);

    // Incident flux on the texel's patch = intensity * texel solid angle (local lights)
    // or irradiance * perpendicular texel area (sun): independent of the patch's slope.
    float measure;
    float area;
    if (u_light_type == LIGHT_SUN) {
        measure = u_texel_size * u_texel_height;
        area = measure / max(cos_p, 0.02);
    } else {
        vec3 lv = (u_light_view * vec4(v_world, 1.0)).xyz;
        vec2 st = lv.xy / max(-lv.z, 1e-12);
        float r2 = 1.0 + dot(st, st);
        measure = u_texel_size * u_texel_size / (r2 * sqrt(r2));
        area = measure * dist2 / max(cos_p, 0.02);
    }
#ifdef PIXEL_CLOSURES  // the same weight of closures set up here (images into them)
    vec3 albedo = material_bounce_diffuse(v_uv, 0.5);
#elif defined(SPECULAR)
    // The bounce is diffuse: the diffuse closure's weight at a point a diffuse ray reached,
    // where Cycles without Reflective Caustics builds no specular or coat lobe above it
    // (brdf.glsl principled_bounce_diffuse); the coat tint's view, unknown here, taken at
    // cos(n, v) = 0.5 (docs/materials.md); metal reflects nothing into it.
    vec3 albedo = base_color(v_uv) * u_rsm_weight;
#else
    vec3 albedo = base_color(v_uv);
#endif
#ifdef POLYGON_EMITTER
    vec3 flux = albedo * u_emitter_radiance * area
              * area_light_projected(v_world, n, u_light_pos, u_light_dir, u_emitter_u,
                                     u_emitter_v, POLYGON_EMITTER);
#else
    vec3 flux = albedo * light_intensity_at(w, sqrt(dist2)) * measure;
#endif

    // Within the map's depth range: a sliver of a face the light sees edge-on (the sun room's
    // +y wall, its inner face parallel to the sun) may cover a texel centre far outside
    // itself, its interpolated position extrapolated (moment depth -35 found there with the
    // map rolled 0.1): its variance then lit the floor in the wall's shadow.
    float d = clamp(moment_depth(v_world), -1.0, 0.0);
    float dx = dFdx(d);
    float dy = dFdy(d);
    // Slope bias of the second moment, clamped: unstable derivatives at grazing angles
    // would otherwise flash (GPU Gems 3, ch. 8).
    float bias = min(0.25 * (dx * dx + dy * dy), 1e-4);

    if (cut_out(v_uv)) discard;  // leaves cast leaf-shaped shadows and bounce nothing
    out_normal = vec4(mapped, 1.0);
#ifndef COVERAGE_SAMPLES
    out_flux = vec4(flux, 0.0);
    out_position = vec4(v_world, area);
    out_moments = vec2(d, d * d + bias);
#endif
}
