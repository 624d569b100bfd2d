// Geometry-aware filter over gathered irradiance. Neighbouring pixels used different
// shifts of the sample pattern (indirect.frag: 4x4 interleaved sets for a dense gather,
// a shift per pixel on the coarse grid and the listed pixels), so averaging neighbours on
// the same surface combines their sample sets. The window is (P+1)^2, P = u_period, with
// half weight on its outer rows and columns: centred (no shift along gradients) and, for
// the PxP interleave, giving each set the same weight.
//
// On the coarse grid a wider window (u_wide_period) replaces it where every one of its
// taps lies on the pixel's surface and within u_wide_share of the frame height of it: far
// from edges the grid's error is noise, which the wider window averages down, while near
// an edge, a thin object or a curved patch (a tap fails) the narrow window keeps the bias
// low. The share bounds the window in the picture, not in grid cells: at small frames a
// grid cell is a large piece of the scene and the narrow window stays.
//
// Each tap's weight also falls with its normal's angle to x's: full within TAP_COS_FULL
// (2.6 degrees), none past TAP_COS_NONE (11.5). The irradiance of a curved surface turns with
// its normal, steeply where the light comes from near its horizon (a face turned from the
// floor that lights it, a crease, a sphere's cap), and the same-surface test's 26 degrees
// let a small frame's window mix normals across much of a head: Suzanne's faces turned up
// from the floor were 1.1-1.25x Cycles' (docs/fidelity.md "The denoise's normals"); with
// 5.7 / 18.2 degrees the caps of 0.3 m spheres at 128^2 still 1.06-1.24x (with the
// interpolation's tighter test, "The small curved receivers"). On flat surfaces every tap
// keeps its weight.
//
// With VISIBILITY (voxel occlusion) the gathers also hold their marched samples' light, all
// and visible (indirect.frag); the window sums both over the same taps, and the result is
// the window's irradiance times the visible share of all its pixels' marched samples; with
// SHARE_FILTERED (all but the listed pixels) the share comes from share_filter.frag's wider
// window.
//
// Near another surface the narrow window on a small frame's grid is narrower still: where a
// tap of the wide window's ring (u_wide_period) lies on another surface (a contact, a
// silhouette) its outer rows and columns weigh u_near_outer instead of a half (a quarter on
// grids of fewer than 80 rows, indirect.near_outer: on larger ones a cell is a small piece
// of the picture, the bias small and the noise of fewer taps larger). The bounce there is peaked (a
// floor in front of a sphere's foot brightens fast towards it and along its front), and the
// 3x3 window's half-weight rows, two pixels away at 2x downscale, took 4-6% off that band
// on the spheres at 128^2 (docs/fidelity.md "The floor in front of the spheres"). The test
// (near_other_surface: a 7x7 ring, the frame's border no other surface) runs only there,
// and its weights depend on the geometry only, so the filter stays linear in the gathers.
//
// The listed pixels (PIXEL_LIST) lie on edges, creases and thin objects, where the window's
// usable taps are one-sided: their mean is the bounce at their mean offset, not at the
// pixel, and at a contact the bounce changes fast across the edge (a wall's foot by a lit
// floor is brightest at the floor). There the result is a plane fitted to the taps by
// least squares, taken at the pixel (fit_slope below): on a centred window it is the mean,
// so the interior's weights and the interleave's balance are unchanged. Its weights depend
// on the geometry only, so the filter stays linear in the gathers (sample passes average to
// the whole frame; docs/design.md "Edges' windows").
#include "same_surface.glsl"
uniform sampler2D u_source;   // irradiance; alpha > 0 where a gather ran
uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform int u_scale;          // G-buffer pixels per source pixel
uniform int u_period;
uniform int u_wide_period;    // 0: no wider window
uniform float u_wide_share;

#ifdef VISIBILITY
uniform sampler2D u_visibility;
#endif

#ifdef PIXEL_LIST
// Run over the compact list of listed pixels (indirect.frag's): the target is the list.
uniform sampler2D u_pixel_list;
#endif

out vec4 out_irradiance;

ivec2 size;
ivec2 gsize;
vec3 x;
vec3 n;
float tolerance;

vec4 marched;  // the tap's marched samples' light: all, visible per channel (march_groups)
float tap_weight;  // the tap's normal's weight (TAP_COS_*)

#ifndef TAP_COS_FULL  // scripts/bench_indirect.py sets the old 0.995 / 0.95
#define TAP_COS_FULL 0.999
#define TAP_COS_NONE 0.98
#endif

// Source pixel q's irradiance and its distance to x, if it was gathered on x's surface.
bool gathered_on_surface(ivec2 q, out vec3 value, out float distance) {
    value = vec3(0.0);
    distance = 0.0;
    marched = vec4(0.0);
    if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) return false;
    vec4 e = texelFetch(u_source, q, 0);
    if (e.a <= 0.0) return false;
    ivec2 gq = min(q * u_scale + u_scale / 2, gsize - 1);
    vec3 nq = tested_normal(texelFetch(g_normal, gq, 0));
    vec3 delta = texelFetch(g_position, gq, 0).xyz - x;
    if (!same_surface(nq, n, delta, tolerance, true)) return false;
#ifdef NORMAL_BLIND  // scripts/bench_indirect.py: the denoise before its normal weights
    tap_weight = 1.0;
#else
    tap_weight = clamp((dot(nq, n) - TAP_COS_NONE) / (TAP_COS_FULL - TAP_COS_NONE), 0.0, 1.0);
#endif
    value = e.rgb;
    distance = length(delta);
#ifdef VISIBILITY
    marched = texelFetch(u_visibility, q, 0);
#endif
    return true;
}

#if defined(PIXEL_LIST) && !defined(BOX_LIST)  // BOX_LIST: scripts/bench_indirect.py
#define FIT_PLANE
#endif
// The least-squares plane a + g.o over the taps' offsets o, at o = 0, is a weighted mean
// with weights w (1 - (o - m).k), m the taps' mean offset and k = C^-1 m, C their offsets'
// covariance (geometry only: fit_slope). The covariance gets FIT_RIDGE (pixels^2) on its
// diagonal, so a column of taps (a thin object's) fits its slope along the column and none
// across; a weight below 0 counts as 0 (the result never negative, still linear).
const float FIT_RIDGE = 0.05;
vec2 fit_slope(vec2 mo, vec3 moo, float total) {
    vec2 m = mo / total;
    float cxx = moo.x / total - m.x * m.x + FIT_RIDGE;
    float cyy = moo.y / total - m.y * m.y + FIT_RIDGE;
    float cxy = moo.z / total - m.x * m.y;
    return vec2(cyy * m.x - cxy * m.y, cxx * m.y - cxy * m.x) / (cxx * cyy - cxy * cxy);
}

// Half weight on the outer rows and columns of a (2h+1)^2 window.
float weight(int i, int j, int h) {
    return (abs(i) == h ? 0.5 : 1.0) * (abs(j) == h ? 0.5 : 1.0);
}

#ifdef FIT_PLANE
uniform float u_list_narrow;  // indirect.list_narrow: the 3x3's weight it needs; 0: never
// The plane fitted to the (2h+1)^2 window's taps on x's surface, taken at p: the weighted
// sum (scaled to the taps' plain total), the marched light and that total.
vec3 fitted_window(ivec2 p, int h, out vec4 seen, out float total) {
    vec3 sum = vec3(0.0);
    vec2 mo = vec2(0.0);  // sum w o
    vec3 moo = vec3(0.0); // sum w (o.x^2, o.y^2, o.x o.y)
    vec3 e;
    float distance;
    seen = vec4(0.0);
    total = 0.0;
    for (int j = -h; j <= h; ++j) {
        for (int i = -h; i <= h; ++i) {
            if (!gathered_on_surface(p + ivec2(i, j), e, distance)) continue;
            float w = weight(i, j, h) * tap_weight;
            sum += w * e;
            seen += w * marched;
            total += w;
            mo += w * vec2(i, j);
            moo += w * vec3(i * i, j * j, i * j);
        }
    }
    if (total <= 0.0) return sum;
    vec2 m = mo / total;
    vec2 k = fit_slope(mo, moo, total);
    vec3 fitted = vec3(0.0);
    float fit_total = 0.0;
    for (int j = -h; j <= h; ++j) {
        for (int i = -h; i <= h; ++i) {
            if (!gathered_on_surface(p + ivec2(i, j), e, distance)) continue;
            float w = weight(i, j, h) * tap_weight * max(1.0 - dot(vec2(i, j) - m, k), 0.0);
            fitted += w * e;
            fit_total += w;
        }
    }
    return fit_total > 0.0 ? fitted * (total / fit_total) : sum;
}
#endif

uniform float u_near_outer;  // indirect.near_outer: 0.5 (no change) on grids of many rows
// How many of a tap's two coordinates lie on the window's outer rows and columns: its
// weight is outer^that (weight() with outer = 0.5).
int outer_count(int i, int j, int h) {
    return (abs(i) == h ? 1 : 0) + (abs(j) == h ? 1 : 0);
}

bool outside_frame(ivec2 q) {
    return any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size));
}

// Another surface (or none: the sky) within NEAR_RING cells of x; the frame's border is not.
const int NEAR_RING = 3;
bool near_other_surface(ivec2 p) {
    for (int j = -NEAR_RING; j <= NEAR_RING; ++j) {
        for (int i = -NEAR_RING; i <= NEAR_RING; ++i) {
            ivec2 q = p + ivec2(i, j);
            if (outside_frame(q)) continue;
            ivec2 gq = min(q * u_scale + u_scale / 2, gsize - 1);
            vec4 nq = texelFetch(g_normal, gq, 0);
            if (nq.w == 0.0) return true;
            vec3 delta = texelFetch(g_position, gq, 0).xyz - x;
            if (!same_surface(tested_normal(nq), n, delta, tolerance, true)) return true;
        }
    }
    return false;
}

void main() {
#ifdef PIXEL_LIST
    vec2 listed = texelFetch(u_pixel_list, ivec2(gl_FragCoord.xy), 0).xy;
    if (listed.x < 0.0) {
        out_irradiance = vec4(0.0);
        return;
    }
    ivec2 p = ivec2(listed);
#else
    ivec2 p = ivec2(gl_FragCoord.xy);
#endif
    size = textureSize(u_source, 0);
    gsize = textureSize(g_position, 0);
    vec4 centre = texelFetch(u_source, p, 0);
    if (centre.a <= 0.0) {
        out_irradiance = centre;
        return;
    }
    ivec2 gp = min(p * u_scale + u_scale / 2, gsize - 1);
    vec4 x4 = texelFetch(g_position, gp, 0);
    x = x4.xyz;
    n = tested_normal(texelFetch(g_normal, gp, 0));
    float pixel = pixel_size(x4.w);  // world size of a pixel at x
    tolerance = 0.5 * float(u_scale) * pixel;

    vec3 sum = vec3(0.0);
    vec4 seen = vec4(0.0);
    float total = 0.0;
    bool whole = true;  // every tap on x's surface
    bool near = false;  // a tap on another surface (not past the frame's border)
    // the taps' sums by outer_count (0, 1, 2): value, marched light, weight
    vec3 sums[3] = vec3[3](vec3(0.0), vec3(0.0), vec3(0.0));
    vec4 seens[3] = vec4[3](vec4(0.0), vec4(0.0), vec4(0.0));
    vec3 weights = vec3(0.0);
    vec3 e;
    float distance;
    int h = u_period / 2;
#ifndef FIT_PLANE
    for (int j = -h; j <= h; ++j) {
        for (int i = -h; i <= h; ++i) {
            if (!gathered_on_surface(p + ivec2(i, j), e, distance)) {
                whole = false;
                near = near || !outside_frame(p + ivec2(i, j));
                continue;
            }
            int c = outer_count(i, j, h);
            sums[c] += tap_weight * e;
            seens[c] += tap_weight * marched;
            weights[c] += tap_weight;
        }
    }
#else
    // the list has no wide window: its sum is the plane's over the window's taps, on a
    // small frame over the 3x3's where they weigh at least u_list_narrow
    // (NARROW_FIT: u_list_narrow > 0, a define, so that other frames do not pay the 3x3)
    total = 0.0;
#ifdef NARROW_FIT
    sum = fitted_window(p, 1, seen, total);
    if (total < u_list_narrow) sum = fitted_window(p, h, seen, total);
#else
    sum = fitted_window(p, h, seen, total);
#endif
#endif

    // WIDE_WINDOW: u_wide_period > 0 (the grid's), a define: llvmpipe runs a branch's body
    // for every pixel of a block, taken or not
#ifdef WIDE_WINDOW
    int wide = u_wide_period / 2;
    vec3 wide_sum = vec3(0.0);
    vec4 wide_seen = vec4(0.0);
    float wide_total = 0.0;
    if (whole && wide > h) {
        float reach = u_wide_share * float(gsize.y) * pixel;
        for (int j = -wide; j <= wide && whole; ++j) {
            for (int i = -wide; i <= wide; ++i) {
                if (!gathered_on_surface(p + ivec2(i, j), e, distance) || distance > reach) {
                    whole = false;
                    break;
                }
                float w = weight(i, j, wide) * tap_weight;
                wide_sum += w * e;
                wide_seen += w * marched;
                wide_total += w;
            }
        }
    }
#endif
#ifndef FIT_PLANE
#ifdef WIDE_WINDOW
    if (whole && wide > h) {
        sum = wide_sum;
        seen = wide_seen;
        total = wide_total;
    } else
#endif
    {  // the narrow window, its outer taps' weight near another surface
#ifdef NEAR_OUTER  // a study's value for every grid
        float near_weight = float(NEAR_OUTER);
#elif defined(NEAR_TEST)  // u_near_outer is not 0.5 (a define: else the test is not paid)
        float near_weight = u_near_outer;
#else
        float near_weight = 0.5;  // the same outer weight near another surface or not
#endif
#if defined(NEAR_OUTER) || defined(NEAR_TEST)
        if (u_scale > 1 && near_weight != 0.5 && !near) near = near_other_surface(p);
#endif
        float outer = near && u_scale > 1 ? near_weight : 0.5;
        vec3 k = vec3(1.0, outer, outer * outer);
        sum = k.x * sums[0] + k.y * sums[1] + k.z * sums[2];
        seen = k.x * seens[0] + k.y * seens[1] + k.z * seens[2];
        total = dot(k, weights);
    }
#endif
#ifdef SHARE_FILTERED
    seen = texelFetch(u_visibility, p, 0);  // share_filter.frag's wider window
#endif
    vec3 visible = seen.x > 0.0 ? seen.yzw / seen.x : vec3(1.0);
    out_irradiance = vec4(visible * sum / total, centre.a);
}
