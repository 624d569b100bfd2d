// What one light sends to a surface point, ignoring shadows (direct.frag): the emitter's
// model, the diffuse closure's irradiance and the glossy lobes' light (emitter_light()),
// and the pieces that glossy_footprint.glsl takes at other points of a pixel (glossy_at(),
// light_direction()). Needs lights.glsl, with POLYGON_EMITTER or CONE_EMITTER
// area_lights.glsl, and surface_sample.glsl.
#ifndef EMITTER_LIGHT_GLSL
#define EMITTER_LIGHT_GLSL
#ifdef MAPPED_NORMALS  // some material has a normal or bump map: Cycles' terminator term
#include "brdf.glsl"
#endif

// The emitter (docs/light_units.md): lights of size 0 are points (the sun a direction);
// with POLYGON_EMITTER an area light with a size, a polygon; with CONE_EMITTER a point or
// spot light with a radius, a sphere (Soft Falloff off) or a disc facing the receiver (on,
// Cycles' default), or the sun's disc for an angle. A face that sees part of the emitter
// past its horizon gets that part. Program variants: the polygon's arrays cost a point
// light's pixels even where its branch is not taken (llvmpipe).
#define EMITTER_POINT 0
#define EMITTER_POLYGON 1
#define EMITTER_SPHERE 2
#define EMITTER_FACING_DISC 3
#define EMITTER_SUN_DISC 4
uniform int u_emitter;  // which cone, with CONE_EMITTER
uniform vec3 u_emitter_radiance;  // the emitting surface's radiance times the light's colour
uniform vec3 u_emitter_u;         // polygon: half axes in world space (the light's X and Y)
uniform vec3 u_emitter_v;
uniform float u_emitter_radius;   // sphere and disc: radius in m; sun: tan(angle / 2)

#ifdef POLYGON_EMITTER  // its value: the sides of the diffuse's polygon, 4 for rectangles
const int DIFFUSE_SIDES = POLYGON_EMITTER;
const int GLOSSY_SIDES = POLYGON_EMITTER == 4 ? 4 : 8;  // a disk's octagon for the LTC
#endif

// Cycles' bump shadowing of the diffuse closure (Bump Map Correction, on by default) where a
// normal or bump map tilted the sample's normal off the smooth one, for light from the unit
// direction l (an area light's centre). 1 elsewhere, and at the film's extra samples, which
// keep no smooth normal (edges only).
float terminator(SurfaceSample s, vec3 l) {
#ifdef MAPPED_NORMALS
    return bump_shadowing(s.surface_normal, s.normal, l);
#else
    return 1.0;
#endif
}

#ifndef POLYGON_EMITTER
// A point-like light (a cone, with CONE_EMITTER) as seen from a point x.
struct Incidence {
    vec3 l;          // unit direction to the light's centre
    float dist;      // to it (1 for the sun)
    vec3 incident;   // what a point there gives at normal incidence, W/m^2
    float sin2;      // the emitter's cone: sin^2 of its half angle; 0: a point
    vec3 radiance;   // CONE_EMITTER: the emitting surface's, towards x
};

Incidence incidence_at(vec3 x) {
    Incidence i;
    float r = u_emitter_radius;
    i.radiance = u_emitter_radiance;
    if (u_light_type == LIGHT_SUN) {
        i.l = -u_light_dir;
        i.dist = 1.0;
        i.incident = u_light_intensity;
        i.sin2 = r * r / (1.0 + r * r);
        return i;
    }
    vec3 to_x = x - u_light_pos;
    float d2 = max(dot(to_x, to_x), 1e-12);
    vec3 w = to_x * inversesqrt(d2);
    i.l = -w;
    i.dist = sqrt(d2);
#ifdef CONE_EMITTER
    if (u_light_type == LIGHT_SPOT) {
        float mask = spot_mask_over_disc(dot(w, u_light_dir), r / i.dist);
        i.incident = u_light_intensity * mask / (d2 + u_radius2);
        i.radiance *= mask;
    } else {
        i.incident = light_intensity(w) / (d2 + u_radius2);
    }
#else
    i.incident = light_intensity(w) / (d2 + u_radius2);
#endif
    i.sin2 = u_emitter == EMITTER_SPHERE ? (d2 > r * r ? r * r / d2 : 1.0) : r * r / (d2 + r * r);
    return i;
}

// The irradiance of the light on a surface of normal n: above the horizon the cone's light
// is a point's, exactly; where it straddles the horizon, the part above it.
vec3 irradiance_from(Incidence i, vec3 n) {
    float cos_l = dot(n, i.l);
#ifdef CONE_EMITTER
    if (cos_l * cos_l <= i.sin2) {
        float projected = u_emitter == EMITTER_SPHERE
            ? sphere_projected(n, i.l, i.dist, u_emitter_radius)
            : cone_projected_solid_angle(cos_l, i.sin2);
        return i.radiance * projected;
    }
#endif
    return i.incident * max(cos_l, 0.0);
}
#endif

#ifdef SPECULAR
#ifdef CONE_EMITTER
// The disc of radius r whose centre lies at distance dist along the unit direction l,
// facing the receiver, as an octagon for the LTC.
vec3 facing_disc_glossy(Lobes lobes, vec3 n, vec3 v, vec3 l, float dist, float r) {
    vec3 u = normalize(cross(l, abs(l.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    return lobes_emitter(lobes, n, v, l * dist, u * r, cross(l, u) * r, 8);
}
#endif

// The glossy radiance the lobes reflect towards v from x (normal n): what emitter_light()
// gives, alone, so that glossy_footprint.glsl can take it at other points of a pixel.
#ifdef POLYGON_EMITTER
vec3 glossy_at(Lobes lobes, vec3 x, vec3 n, vec3 v) {
    vec3 to_light = u_light_pos - x;
    if (dot(to_light, u_light_dir) >= 0.0) return vec3(0.0);  // behind the emitting side
    return u_emitter_radiance * lobes_emitter(lobes, n, v, to_light, u_emitter_u,
                                              u_emitter_v, GLOSSY_SIDES);
}
#else
vec3 glossy_from(Lobes lobes, Incidence i, vec3 n, vec3 v) {
#ifdef CONE_EMITTER
    if (i.sin2 < 1.0) {  // the disc that subtends the cone, at the light
        float r = u_emitter_radius;
        float rho = u_emitter == EMITTER_SPHERE ? r * i.dist / sqrt(i.dist * i.dist - r * r) : r;
        return i.radiance * facing_disc_glossy(lobes, n, v, i.l, i.dist, rho);
    }
#endif
    return i.incident * lobes_eval(lobes, n, v, i.l);  // a point, or inside a sphere light
}

vec3 glossy_at(Lobes lobes, vec3 x, vec3 n, vec3 v) {
    Incidence i = incidence_at(x);
    return glossy_from(lobes, i, n, v);
}
#endif
#endif

// The unit direction from x to the light's centre, and in `spread` the sine of the
// emitter's angular radius there (glossy_footprint.glsl: where a highlight can be).
vec3 light_direction(vec3 x, out float spread) {
#ifdef POLYGON_EMITTER
    vec3 to_light = u_light_pos - x;
    float extent2 = dot(u_emitter_u, u_emitter_u) + dot(u_emitter_v, u_emitter_v);
    spread = min(sqrt(extent2 / max(dot(to_light, to_light), 1e-12)), 1.0);
    return normalize(to_light);
#else
    float r = u_emitter_radius;
    if (u_light_type == LIGHT_SUN) {
        spread = r * inversesqrt(1.0 + r * r);
        return -u_light_dir;
    }
    vec3 to_light = u_light_pos - x;
    spread = min(r * inversesqrt(max(dot(to_light, to_light), 1e-12)), 1.0);
    return normalize(to_light);
#endif
}

// The unshadowed radiance this light sends from the surface sample s towards v (unit, to
// the viewer), as its diffuse and glossy parts (glossy: 0 without SPECULAR).
void emitter_light(SurfaceSample s, vec3 v, out vec3 diffuse, out vec3 glossy) {
    vec3 x = s.position;
    vec3 n = s.normal;
    glossy = vec3(0.0);
#ifdef POLYGON_EMITTER
    float projected;
    vec3 to_light = u_light_pos - x;
    float extent2 = max(dot(u_emitter_u, u_emitter_u), dot(u_emitter_v, u_emitter_v));
    // A disk's 16-gon matters near it; from two radii away its octagon is within 0.05% of
    // the disk's light at normal incidence (docs/light_units.md).
    if (DIFFUSE_SIDES > 8 && dot(to_light, to_light) > 4.0 * extent2)
        projected = area_light_projected(x, n, u_light_pos, u_light_dir, u_emitter_u,
                                         u_emitter_v, 8);
    else
        projected = area_light_projected(x, n, u_light_pos, u_light_dir, u_emitter_u,
                                         u_emitter_v, DIFFUSE_SIDES);
    diffuse = s.albedo / PI * u_emitter_radiance * projected
            * terminator(s, normalize(to_light));
#ifdef SPECULAR
    glossy = glossy_at(s.lobes, x, n, v);
#endif
#else
    Incidence i = incidence_at(x);
    diffuse = s.albedo / PI * irradiance_from(i, n) * terminator(s, i.l);
#ifdef SPECULAR
    glossy = glossy_from(s.lobes, i, n, v);
#endif
#endif
}
#endif
