// Direct light of one light on the G-buffer, added to the frame (additive blending).
#include "lights.glsl"

uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform sampler2D g_albedo;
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
// mapping"): the moments are mipmapped, so a filter of any width is one trilinear fetch.
// Compiled in with SOFT only, for lights with a size.
uniform float u_light_size;  // sun: 2 tan(angle / 2); else the disc's diameter, m
uniform float u_texel;       // sun: a texel's width in m; else at unit distance
uniform float u_max_lod;     // the moments' coarsest mip level
uniform float u_blur_width;  // the penumbra width, in texels, that the blur alone gives

layout(location = 0) out vec4 out_direct;      // shadowed radiance
#ifdef ALL_OUTPUTS
layout(location = 1) out vec4 out_unshadowed;  // radiance ignoring shadows (Shadow pass)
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

// The moments filtered over about `texels` around c: one trilinear fetch of the mip level
// with texels of that width, which gives a disc light's profile across a straight edge
// (test_core_shadows).
vec2 moments_over(MAP_COORD c, float texels) {
    return textureLod(u_moments, c, clamp(log2(max(texels, 1.0)), 0.0, u_max_lod)).xy;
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
    // which Chebyshev's bound is close to exact. The light-bleed cut of chebyshev() would
    // push the penumbra into the lit side (by a tenth of its width at the default 0.2), so
    // half of it is cut at each end: the leaks of overlapping blockers still go, and the
    // penumbra stays centred on the shadow's edge.
    float p = chebyshev_bound(moments_over(c, width), t);
    float cut = 0.5 * u_bleed_reduction;
    return clamp((p - cut) / (1.0 - 2.0 * cut), 0.0, 1.0);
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

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 n4 = texelFetch(g_normal, px, 0);
    if (n4.w == 0.0) {
        out_direct = vec4(0.0);
#ifdef ALL_OUTPUTS
        out_unshadowed = vec4(0.0);
#endif
        return;
    }
    vec3 x = texelFetch(g_position, px, 0).xyz;
    vec3 n = n4.xyz;
    vec3 irradiance;
    if (u_light_type == LIGHT_SUN) {
        irradiance = u_light_intensity * max(-dot(n, u_light_dir), 0.0);
    } else {
        vec3 to_x = x - u_light_pos;
        float d2 = max(dot(to_x, to_x), 1e-12);
        vec3 w = to_x * inversesqrt(d2);
        irradiance = light_intensity(w) * max(-dot(n, w), 0.0) / (d2 + u_radius2);
    }
    vec3 radiance = texelFetch(g_albedo, px, 0).rgb / PI * irradiance;
    // Unlit (facing away, outside the cone): no shadow lookup, the soft one is not cheap.
    bool lit = any(greaterThan(radiance, vec3(0.0)));
    out_direct = vec4(lit ? radiance * visibility(x) : radiance, 1.0);
#ifdef ALL_OUTPUTS
    out_unshadowed = vec4(radiance, 1.0);
#endif
}
