// Direct light of one light, added to the frame (additive blending): at every pixel
// centre of the G-buffer or, with SAMPLE_LIST, at one of the film's extra samples of each
// listed edge pixel (edges.py), both through shade() below.
#include "lights.glsl"
#include "surface_sample.glsl"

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

#ifdef SAMPLE_LIST
uniform sampler2D u_pixel_list;  // per slot: its pixel (x, y); x < 0: an unused slot
uniform int u_tile_row;          // this sample's tile starts at this row of the target
uniform vec2 u_sample_offset;    // the sample's position in its pixel, in pixels
#endif

// Ignoring shadows: the Shadow pass's divisor; with FILM, also the luminances of both
// apart, which the film's shadow-edge test divides (film_edges.frag).
layout(location = 0) out vec4 out_direct;      // shadowed radiance
#ifdef UNSHADOWED
layout(location = 1) out vec4 out_unshadowed;  // radiance ignoring shadows
#endif
#ifdef FILM
layout(location = 2) out vec2 out_luminance;   // shadowed, unshadowed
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

float soft_visibility(MAP_COORD c, float t) {
    vec2 own = textureLod(u_moments, c, 0.0).xy;
#ifndef SOFT
    return chebyshev(own, t);
#else
    // The blockers are searched for over the region that a blocker halfway to the light
    // would shade; the penumbra they cast sets the filter's width.
    float dr = (t + 1.0) * u_depth_range;
    float db = blocker_distance(c, t, 0.5 * penumbra_texels(dr, 0.5 * dr));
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

float visibility(vec3 x) {
    if (!u_shadowed) return 1.0;
    float t = moment_depth(x);
#ifdef CUBE
    return soft_visibility(x - u_light_pos, t);
#else
    vec4 clip = u_light_view_proj * vec4(x, 1.0);
    vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
    if (clip.w <= 0.0 || any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))))
        return 1.0;  // outside the map: outside the cone or the fitted scene bounds
    return soft_visibility(uv, t);
#endif
}

// The light of this light that one surface sample reflects towards the camera, shadowed,
// and in `unshadowed` ignoring shadows.
vec3 shade(SurfaceSample s, out vec3 unshadowed) {
    vec3 irradiance;
    if (u_light_type == LIGHT_SUN) {
        irradiance = u_light_intensity * max(-dot(s.normal, u_light_dir), 0.0);
    } else {
        vec3 to_x = s.position - u_light_pos;
        float d2 = max(dot(to_x, to_x), 1e-12);
        vec3 w = to_x * inversesqrt(d2);
        irradiance = light_intensity(w) * max(-dot(s.normal, w), 0.0) / (d2 + u_radius2);
    }
    vec3 radiance = s.albedo / PI * irradiance;
    unshadowed = radiance;
    // Unlit (facing away, outside the cone): no shadow lookup, the soft one is not cheap.
    bool lit = any(greaterThan(radiance, vec3(0.0)));
    return lit ? radiance * visibility(s.position) : radiance;
}

void main() {
    vec3 unshadowed = vec3(0.0);
#ifdef SAMPLE_LIST
    ivec2 slot = ivec2(gl_FragCoord.xy) - ivec2(0, u_tile_row);
    vec2 pixel = texelFetch(u_pixel_list, slot, 0).xy;
    SurfaceSample s;
    s.hit = false;
    if (pixel.x >= 0.0) s = film_sample(ivec2(pixel), u_sample_offset);
#else
    SurfaceSample s = centre_sample(ivec2(gl_FragCoord.xy));
#endif
    vec3 direct = s.hit ? shade(s, unshadowed) : vec3(0.0);
    float covered = s.hit ? 1.0 : 0.0;
    out_direct = vec4(direct, covered);
#ifdef UNSHADOWED
    out_unshadowed = vec4(unshadowed, covered);
#endif
#ifdef FILM
    const vec3 luma = vec3(0.2126, 0.7152, 0.0722);
    out_luminance = vec2(dot(direct, luma), dot(unshadowed, luma));
#endif
}
