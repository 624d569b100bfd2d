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

#ifdef CUBE
uniform samplerCube u_moments;
#else
uniform sampler2D u_moments;
uniform mat4 u_light_view_proj;
#endif
uniform float u_radius2;  // light radius squared when soft falloff is on, else 0
// Penumbrae from the light's size (percentage-closer soft shadows, Fernando 2005, with the
// blocker search done on the moments as in Yang et al. 2010, "Variance soft shadow
// mapping"): the moments are mipmapped, so a filter of any width is four trilinear
// fetches. Compiled in with SOFT only, for lights with a size.
uniform float u_light_size;  // sun: 2 tan(angle / 2); else the disc's diameter, m
uniform float u_texel;       // sun: a texel's width in m; else at unit distance
uniform float u_max_lod;     // the moments' coarsest mip level
uniform float u_blur_width;  // the penumbra width, in texels, that the blur alone gives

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
layout(location = 2) out vec2 out_luminance;   // shadowed; unshadowed and without the cone
#endif
#if defined(GLOSSY) && defined(FILM)
layout(location = 3) out vec4 out_glossy;
#elif defined(GLOSSY)
layout(location = 2) out vec4 out_glossy;
#endif
// With SHARP (the film and glossy lobes), at the centres: the glossy light of a lobe
// sharper than the pixel (glossy_footprint.glsl), left out of the outputs above and
// splatted at its centroid by sharp_splat.frag: (rgb, luminance), luminance x (centroid,
// spread about it).
#if defined(SHARP) && !defined(SAMPLE_LIST) && defined(GLOSSY)
layout(location = 4) out vec4 out_sharp;
layout(location = 5) out vec4 out_sharp_centroid;
#elif defined(SHARP) && !defined(SAMPLE_LIST)
layout(location = 3) out vec4 out_sharp;
layout(location = 4) out vec4 out_sharp_centroid;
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
#ifdef SHADOWLESS  // a light that casts no shadow: a define, so its lookup is not paid
    return 1.0;
#else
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
#endif
}

#include "emitter_light.glsl"
#include "glossy_footprint.glsl"

// The light of this light that one surface sample reflects towards the camera, shadowed;
// in `unshadowed` ignoring shadows, in `glossy` the shadowed light's glossy part.
// With `sharp`, the glossy part is left out and returned shadowed in `sharp_glossy`.
vec3 shade(SurfaceSample s, Footprint f, bool sharp, out vec3 unshadowed, out vec3 glossy,
           out float shadow) {
    vec3 diffuse;
    vec3 v = view_direction(s.position);
    emitter_light(s, v, diffuse, glossy);
    bool lit = any(greaterThan(diffuse + glossy, vec3(0.0)));
#ifdef SPECULAR
    if (sharp) glossy = vec3(0.0);
    else if (footprint_is_sharp(s, v, f)) glossy = footprint_glossy(s, f);
#endif
    vec3 radiance = diffuse + glossy;
    unshadowed = radiance;
    // Unlit (facing away, outside the cone): no shadow lookup, the soft one is not cheap.
    shadow = lit ? visibility(s.position, s.normal) : 1.0;
    glossy *= shadow;
    return radiance * shadow;
}

#ifdef FILM
// The spot's cone mask at x as emitter_light() applies it; 1 for the other lights.
float cone_mask(vec3 x) {
    if (u_light_type != LIGHT_SPOT) return 1.0;
    vec3 to_x = x - u_light_pos;
    float dist = max(length(to_x), 1e-6);
#ifdef CONE_EMITTER
    return spot_mask_over_disc(dot(to_x, u_light_dir) / dist, u_emitter_radius / dist);
#else
    return spot_mask(dot(to_x, u_light_dir) / dist);
#endif
}

// The luminance of the light ignoring shadows and the spot's cone, whose edge the film's
// test then sees as a shadow's (film_edges.frag): the unshadowed light over the mask
// (linear in it), or outside the cone that light again with the cone off.
float uncone_luminance(SurfaceSample s, vec3 unshadowed) {
    const vec3 luma = vec3(0.2126, 0.7152, 0.0722);
    float m = s.hit ? cone_mask(s.position) : 1.0;
    if (m > 0.0) return dot(unshadowed, luma) / m;
    vec3 diffuse, glossy;
    g_cone_off = true;
    emitter_light(s, view_direction(s.position), diffuse, glossy);
    g_cone_off = false;
    return dot(diffuse + glossy, luma);
}
#endif

void main() {
    vec3 unshadowed = vec3(0.0);
    vec3 glossy = vec3(0.0);
#ifdef SAMPLE_LIST
    ivec2 slot = ivec2(gl_FragCoord.xy) - ivec2(0, u_tile_row);
    vec2 pixel = texelFetch(u_pixel_list, slot, 0).xy;
    SurfaceSample s;
    s.hit = false;
    Footprint f;
    bool sharp = false;
    if (pixel.x >= 0.0) {
        s = film_sample(ivec2(pixel), u_sample_offset);
        f = sample_footprint(ivec2(pixel), u_sample_offset, s);
#ifdef SHARP  // the centre's sharp highlight stands for this sample, on its surface
        sharp = f.same && pixel_is_sharp(ivec2(pixel));
#endif
    }
#else
    SurfaceSample s = centre_sample(ivec2(gl_FragCoord.xy));
    Footprint f = centre_footprint(ivec2(gl_FragCoord.xy), s);
#ifdef SHARP
    bool sharp = s.hit && pixel_is_sharp(s, f);
#else
    bool sharp = false;
#endif
#endif
    float shadow = 1.0;
    vec3 direct = s.hit ? shade(s, f, sharp, unshadowed, glossy, shadow) : vec3(0.0);
    float covered = s.hit ? 1.0 : 0.0;
    out_direct = vec4(direct, covered);
#ifdef UNSHADOWED
    out_unshadowed = vec4(unshadowed, covered);
#endif
#ifdef FILM
    const vec3 luma = vec3(0.2126, 0.7152, 0.0722);
    out_luminance = vec2(dot(direct, luma), uncone_luminance(s, unshadowed));
#endif
#ifdef GLOSSY
    out_glossy = vec4(glossy, covered);
#endif
#if defined(SHARP) && !defined(SAMPLE_LIST)
    vec2 offset = vec2(0.0);
    float spread2 = 0.0;
    vec3 energy = sharp ? pixel_glossy(s, f, offset, spread2) * shadow : vec3(0.0);
    float weight = dot(energy, luma);
    out_sharp = vec4(energy, weight);
    out_sharp_centroid = vec4(weight * offset, weight * spread2, 0.0);
#endif
}
