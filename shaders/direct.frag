// Direct light of one light, added to the frame (additive blending): at every pixel
// centre of the G-buffer or, with SAMPLE_LIST, at one of the film's extra samples of each
// listed edge pixel (edges.py), both through shade() below: the unshadowed light of the
// whole emitter on the sample's diffuse closure and, with SPECULAR, its GGX lobes
// (emitter_light()), times the VSM shadow term (visibility()).
#include "lights.glsl"
#if defined(POLYGON_EMITTER) || defined(CONE_EMITTER)
#include "area_lights.glsl"
#endif
#include "surface_sample.glsl"
#ifdef MAPPED_NORMALS  // some material has a normal or bump map: Cycles' terminator term
#include "brdf.glsl"
#endif

#ifdef CUBE
uniform samplerCube u_moments;
#else
uniform sampler2D u_moments;
uniform mat4 u_light_view_proj;
#endif
uniform bool u_shadowed;
uniform float u_radius2;  // light radius squared when soft falloff is on, else 0
// Penumbrae from the light's size (percentage-closer soft shadows, Fernando 2005, with the
// blocker search done on the moments as in Yang et al. 2010, "Variance soft shadow
// mapping"): the moments are mipmapped, so a filter of any width is four trilinear
// fetches. Compiled in with SOFT only, for lights with a size.
uniform float u_light_size;  // sun: 2 tan(angle / 2); else the disc's diameter, m
uniform float u_texel;       // sun: a texel's width in m; else at unit distance
uniform float u_max_lod;     // the moments' coarsest mip level
uniform float u_blur_width;  // the penumbra width, in texels, that the blur alone gives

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

#ifdef SAMPLE_LIST
uniform sampler2D u_pixel_list;  // per slot: its pixel (x, y); x < 0: an unused slot
uniform int u_tile_row;          // this sample's tile starts at this row of the target
uniform vec2 u_sample_offset;    // the sample's position in its pixel, in pixels
#endif

// Ignoring shadows: the Shadow pass's divisor; with FILM, also the luminances of both
// apart, which the film's shadow-edge test divides (film_edges.frag); with GLOSSY (and
// UNSHADOWED), last, the glossy part of the shadowed light (Cycles' Glossy Direct).
layout(location = 0) out vec4 out_direct;      // shadowed radiance (diffuse + glossy)
#ifdef UNSHADOWED
layout(location = 1) out vec4 out_unshadowed;  // radiance ignoring shadows
#endif
#ifdef FILM
layout(location = 2) out vec2 out_luminance;   // shadowed, unshadowed
#endif
#if defined(GLOSSY) && defined(FILM)
layout(location = 3) out vec4 out_glossy;
#elif defined(GLOSSY)
layout(location = 2) out vec4 out_glossy;
#endif

#ifdef CUBE
#define MAP_COORD vec3
#else
#define MAP_COORD vec2
#endif

// Width in map texels of the penumbra a blocker at distance db from the light casts on a
// receiver at dr (metres; planar depths for the sun): the light's disc seen through the
// blocker's edge, D (dr - db) / db at the receiver, as an angle from the light.
float penumbra_texels(float dr, float db) {
    if (u_light_type == LIGHT_SUN) return u_light_size * (dr - db) / u_texel;
    return u_light_size * (1.0 / db - 1.0 / dr) / u_texel;
}


// Map coordinate c moved by `offset` texels (a cube face's texels for cubes).
MAP_COORD shifted(MAP_COORD c, vec2 offset) {
#ifdef CUBE
    int f = cube_face(c);
    vec3 d = c / abs(dot(c, face_d0(f)));  // on the face's plane, at unit distance
    return d + (offset.x * face_ds(f) + offset.y * face_dt(f)) * u_texel;
#else
    return c + offset / vec2(textureSize(u_moments, 0));
#endif
}

// The moments averaged over a box `texels` wide around c: 4 trilinear fetches at +-1/4
// of the width, of the mip level whose texels are half as wide. (One fetch at the level
// of the full width is a tent over +-width, twice the penumbra: contacts came out 3.9x
// too bright under area_mesh's sphere; docs/fidelity.md.)
vec2 moments_over(MAP_COORD c, float texels) {
    float level = clamp(log2(max(0.5 * texels, 1.0)), 0.0, u_max_lod);
    float q = 0.25 * texels;
    return 0.25 * (textureLod(u_moments, shifted(c, vec2(-q, -q)), level).xy
                   + textureLod(u_moments, shifted(c, vec2(q, -q)), level).xy
                   + textureLod(u_moments, shifted(c, vec2(-q, q)), level).xy
                   + textureLod(u_moments, shifted(c, vec2(q, q)), level).xy);
}

// The mean distance from the light of what lies in front of depth t within `radius`
// texels of c (PCSS's blocker search), or a negative value when nothing is: BLOCKER_TAPS
// points of a golden-angle spiral, each reading the moments of a small mip region, from
// which Chebyshev's bound p gives the share of the region in front (1 - p) and its mean
// depth (mean = p t + (1 - p) z_front, as Yang et al. 2010 do over the whole region; small
// regions hold fewer depths, for which the estimate is better). The taps move with c, so
// the estimate is smooth across the frame.
const int BLOCKER_TAPS = 8;
const float TAP_REGION = 0.125;  // a tap's mip region, in search radii

float blocker_distance(MAP_COORD c, float t, float radius) {
    float level = clamp(log2(max(TAP_REGION * radius, 1.0)), 0.0, u_max_lod);
    float sum = 0.0;
    float share = 0.0;
    for (int i = 0; i < BLOCKER_TAPS; ++i) {
        float r = radius * sqrt((float(i) + 0.5) / float(BLOCKER_TAPS));
        float a = float(i) * 2.39996323;  // the golden angle
        vec2 m = textureLod(u_moments, shifted(c, r * vec2(cos(a), sin(a))), level).xy;
        if (t <= m.x) continue;
        float front = 1.0 - chebyshev_bound(m, t);
        if (front < 1e-3) continue;
        sum += m.x - (1.0 - front) * t;  // front * z_front
        share += front;
    }
    return share > 0.0 ? (sum / share + 1.0) * u_depth_range : -1.0;
}

#include "emitter_views.glsl"

float soft_visibility(MAP_COORD c, float t, vec3 x, vec3 n) {
    vec2 own = textureLod(u_moments, c, 0.0).xy;
#ifndef SOFT
    return chebyshev(own, t);
#else
    float dr = (t + 1.0) * u_depth_range;
#ifdef SOFT_VIEWS
    // The views over the emitter wherever they all see x, each finding its own blockers
    // (gating them by PCSS's search lost contacts its moments miss: Suzanne's creases).
    float seen = emitter_visibility(x, n, VIEW_SEARCH * dr);
    if (seen >= 0.0) return seen;
#endif
    // The blockers are searched for over the region that a blocker halfway to the light
    // would shade; the penumbra they cast sets the filter's width.
#ifdef SOFT_VIEWS
    float db = blocker_distance(c, t, 0.5 * penumbra_texels(dr, SEARCH_NEAR * dr));
#else
    float db = blocker_distance(c, t, 0.5 * penumbra_texels(dr, 0.5 * dr));
#endif
    if (db < 0.0) return chebyshev(own, t);
    float width = penumbra_texels(dr, clamp(db, 0.01 * dr, dr));
    // The blur is in every mip level already: only what it lacks is added.
    width = sqrt(max(width * width - u_blur_width * u_blur_width, 0.0));
    // The filtered region holds mostly the blockers and the receiver, two depths, for
    // which Chebyshev's bound is close to exact; the light-bleed cut is centred
    // (lights.glsl), so the penumbra stays centred on the shadow's edge.
    return chebyshev(moments_over(c, width), t);
#endif
}

float visibility(vec3 x, vec3 n) {
    if (!u_shadowed) return 1.0;
    float t = moment_depth(x);
#ifdef CUBE
    return soft_visibility(x - u_light_pos, t, x, n);
#else
    vec4 clip = u_light_view_proj * vec4(x, 1.0);
    vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
    if (clip.w <= 0.0 || any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))))
        return 1.0;  // outside the map: outside the cone or the fitted scene bounds
    return soft_visibility(uv, t, x, n);
#endif
}

#ifdef POLYGON_EMITTER  // its value: the sides of the diffuse's polygon, 4 for rectangles
const int DIFFUSE_SIDES = POLYGON_EMITTER;
const int GLOSSY_SIDES = POLYGON_EMITTER == 4 ? 4 : 8;  // a disk's octagon for the LTC
#endif
#if defined(SPECULAR) && defined(CONE_EMITTER)
// The disc of radius r whose centre lies at distance dist along the unit direction l,
// facing the receiver, as an octagon for the LTC.
vec3 facing_disc_glossy(Lobes lobes, vec3 n, vec3 v, vec3 l, float dist, float r) {
    vec3 u = normalize(cross(l, abs(l.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    return lobes_emitter(lobes, n, v, l * dist, u * r, cross(l, u) * r, 8);
}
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
    if (dot(to_light, u_light_dir) < 0.0)  // in front of the emitting side
        glossy = u_emitter_radiance * lobes_emitter(s.lobes, n, v, to_light, u_emitter_u,
                                                    u_emitter_v, GLOSSY_SIDES);
#endif
#else
    vec3 l;           // unit direction to the light's centre
    vec3 incident;    // what a point there gives at normal incidence, W/m^2
    vec3 irradiance;  // ... at this surface
    float dist = 1.0;
    float sin2 = 0.0;  // the emitter's cone seen from x: sin^2 of its half angle; 0: a point
    float r = u_emitter_radius;
    if (u_light_type == LIGHT_SUN) {
        l = -u_light_dir;
        incident = u_light_intensity;
        irradiance = u_light_intensity * max(-dot(n, u_light_dir), 0.0);
        sin2 = r * r / (1.0 + r * r);
    } else {
        vec3 to_x = x - u_light_pos;
        float d2 = max(dot(to_x, to_x), 1e-12);
        vec3 w = to_x * inversesqrt(d2);
        l = -w;
        dist = sqrt(d2);
#ifdef CONE_EMITTER
        vec3 intensity = u_light_type == LIGHT_SPOT
            ? u_light_intensity * spot_mask_over_disc(dot(w, u_light_dir), r * inversesqrt(d2))
            : light_intensity(w);
#else
        vec3 intensity = light_intensity(w);
#endif
        incident = intensity / (d2 + u_radius2);
        irradiance = intensity * max(-dot(n, w), 0.0) / (d2 + u_radius2);
        if (u_emitter == EMITTER_SPHERE) sin2 = d2 > r * r ? r * r / d2 : 1.0;
        else sin2 = r * r / (d2 + r * r);
    }
#ifdef CONE_EMITTER
    vec3 radiance = u_emitter_radiance;  // of the emitter's surface, in this direction
    if (u_light_type == LIGHT_SPOT) radiance *= spot_mask_over_disc(dot(-l, u_light_dir), r / dist);
    float cos_l = dot(n, l);
    // Above the horizon the cone's light is a point's (the formula above, exactly); where
    // it straddles the horizon, the part above it.
    if (cos_l * cos_l <= sin2) {
        float projected = u_emitter == EMITTER_SPHERE ? sphere_projected(n, l, dist, r)
                          : cone_projected_solid_angle(cos_l, sin2);
        irradiance = radiance * projected;
    }
#endif
    diffuse = s.albedo / PI * irradiance * terminator(s, l);
#ifdef SPECULAR
#ifdef CONE_EMITTER
    if (sin2 < 1.0) {  // the disc that subtends the cone, at the light
        float rho = u_emitter == EMITTER_SPHERE ? r * dist / sqrt(dist * dist - r * r) : r;
        glossy = radiance * facing_disc_glossy(s.lobes, n, v, l, dist, rho);
    } else {  // inside a sphere light
        glossy = incident * lobes_eval(s.lobes, n, v, l);
    }
#else
    glossy = incident * lobes_eval(s.lobes, n, v, l);
#endif
#endif
#endif
}

// The light of this light that one surface sample reflects towards the camera, shadowed;
// in `unshadowed` ignoring shadows, in `glossy` the shadowed light's glossy part.
vec3 shade(SurfaceSample s, out vec3 unshadowed, out vec3 glossy) {
    vec3 diffuse;
    emitter_light(s, view_direction(s.position), diffuse, glossy);
    vec3 radiance = diffuse + glossy;
    unshadowed = radiance;
    // Unlit (facing away, outside the cone): no shadow lookup, the soft one is not cheap.
    bool lit = any(greaterThan(radiance, vec3(0.0)));
    float shadow = lit ? visibility(s.position, s.normal) : 1.0;
    glossy *= shadow;
    return radiance * shadow;
}

void main() {
    vec3 unshadowed = vec3(0.0);
    vec3 glossy = vec3(0.0);
#ifdef SAMPLE_LIST
    ivec2 slot = ivec2(gl_FragCoord.xy) - ivec2(0, u_tile_row);
    vec2 pixel = texelFetch(u_pixel_list, slot, 0).xy;
    SurfaceSample s;
    s.hit = false;
    if (pixel.x >= 0.0) s = film_sample(ivec2(pixel), u_sample_offset);
#else
    SurfaceSample s = centre_sample(ivec2(gl_FragCoord.xy));
#endif
    vec3 direct = s.hit ? shade(s, unshadowed, glossy) : vec3(0.0);
    float covered = s.hit ? 1.0 : 0.0;
    out_direct = vec4(direct, covered);
#ifdef UNSHADOWED
    out_unshadowed = vec4(unshadowed, covered);
#endif
#ifdef FILM
    const vec3 luma = vec3(0.2126, 0.7152, 0.0722);
    out_luminance = vec2(dot(direct, luma), dot(unshadowed, luma));
#endif
#ifdef GLOSSY
    out_glossy = vec4(glossy, covered);
#endif
}
