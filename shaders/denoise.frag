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
// With VISIBILITY (voxel occlusion) the gathers also hold their marched samples' light, all
// and visible (indirect.frag); the window sums both over the same taps, and the result is
// the window's irradiance times the visible share of all its pixels' marched samples; with
// SHARE_FILTERED (all but the listed pixels) the share comes from share_filter.frag's wider
// window.
//
// The listed pixels (PIXEL_LIST) lie on edges, creases and thin objects, where the window's
// usable taps are one-sided: their mean is the bounce at their mean offset, not at the
// pixel, and at a contact the bounce changes fast across the edge (a wall's foot by a lit
// floor is brightest at the floor). There the result is a plane fitted to the taps by
// least squares, taken at the pixel (FitSums below): on a centred window it is the mean, so
// the interior's weights and the interleave's balance are unchanged; it is clamped to the
// taps' range, so it never extrapolates past what they saw (docs/design.md "Edges' windows").
// Where a line of taps leaves one direction unseen the fit takes no slope along it.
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

vec2 marched;  // the tap's marched samples' light: all, visible

// Source pixel q's irradiance and its distance to x, if it was gathered on x's surface.
bool gathered_on_surface(ivec2 q, out vec3 value, out float distance) {
    value = vec3(0.0);
    distance = 0.0;
    marched = vec2(0.0);
    if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) return false;
    vec4 e = texelFetch(u_source, q, 0);
    if (e.a <= 0.0) return false;
    ivec2 gq = min(q * u_scale + u_scale / 2, gsize - 1);
    vec3 nq = tested_normal(texelFetch(g_normal, gq, 0));
    vec3 delta = texelFetch(g_position, gq, 0).xyz - x;
    if (!same_surface(nq, n, delta, tolerance, true)) return false;
    value = e.rgb;
    distance = length(delta);
#ifdef VISIBILITY
    marched = texelFetch(u_visibility, q, 0).xy;
#endif
    return true;
}

#if defined(PIXEL_LIST) && !defined(BOX_LIST)  // BOX_LIST: scripts/bench_indirect.py
#define FIT_PLANE
#endif
// The weighted sums of a least-squares plane over the taps' offsets o: value = a + g.o.
struct FitSums {
    vec2 o;        // sum w o
    vec3 oo;       // sum w (o.x^2, o.y^2, o.x o.y)
    vec3 eo_x;     // sum w o.x e
    vec3 eo_y;     // sum w o.y e
    vec3 lo, hi;   // the taps' range
};

void add_tap(inout FitSums f, vec2 o, float w, vec3 e) {
    f.o += w * o;
    f.oo += w * vec3(o.x * o.x, o.y * o.y, o.x * o.y);
    f.eo_x += (w * o.x) * e;
    f.eo_y += (w * o.y) * e;
    f.lo = min(f.lo, e);
    f.hi = max(f.hi, e);
}

// The fitted plane at offset 0, for taps of weight total and weighted sum sum. The offsets'
// covariance gets FIT_RIDGE (in pixels^2) on its diagonal: a column of taps (a thin
// object's) then fits its slope along the column and none across.
const float FIT_RIDGE = 0.05;
vec3 plane_at_centre(FitSums f, vec3 sum, float total) {
    vec3 mean = sum / total;
    vec2 om = f.o / total;
    float cxx = f.oo.x / total - om.x * om.x + FIT_RIDGE;
    float cyy = f.oo.y / total - om.y * om.y + FIT_RIDGE;
    float cxy = f.oo.z / total - om.x * om.y;
    vec3 sx = f.eo_x / total - om.x * mean;
    vec3 sy = f.eo_y / total - om.y * mean;
    float det = cxx * cyy - cxy * cxy;
    vec3 gx = (cyy * sx - cxy * sy) / det;
    vec3 gy = (cxx * sy - cxy * sx) / det;
    return clamp(mean - gx * om.x - gy * om.y, f.lo, f.hi);
}

// Half weight on the outer rows and columns of a (2h+1)^2 window.
float weight(int i, int j, int h) {
    return (abs(i) == h ? 0.5 : 1.0) * (abs(j) == h ? 0.5 : 1.0);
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
    vec2 seen = vec2(0.0);
    float total = 0.0;
    bool whole = true;  // every tap on x's surface
#ifdef FIT_PLANE
    FitSums fit = FitSums(vec2(0.0), vec3(0.0), vec3(0.0), vec3(0.0), vec3(1e30), vec3(0.0));
#endif
    vec3 e;
    float distance;
    int h = u_period / 2;
    for (int j = -h; j <= h; ++j) {
        for (int i = -h; i <= h; ++i) {
            if (!gathered_on_surface(p + ivec2(i, j), e, distance)) {
                whole = false;
                continue;
            }
            float w = weight(i, j, h);
            sum += w * e;
            seen += w * marched;
            total += w;
#ifdef FIT_PLANE
            add_tap(fit, vec2(i, j), w, e);
#endif
        }
    }
#ifdef FIT_PLANE
    sum = plane_at_centre(fit, sum, total) * total;  // the list has no wide window
#endif

    int wide = u_wide_period / 2;
    if (whole && wide > h) {
        float reach = u_wide_share * float(gsize.y) * pixel;
        vec3 wide_sum = vec3(0.0);
        vec2 wide_seen = vec2(0.0);
        float wide_total = 0.0;
        for (int j = -wide; j <= wide && whole; ++j) {
            for (int i = -wide; i <= wide; ++i) {
                if (!gathered_on_surface(p + ivec2(i, j), e, distance) || distance > reach) {
                    whole = false;
                    break;
                }
                float w = weight(i, j, wide);
                wide_sum += w * e;
                wide_seen += w * marched;
                wide_total += w;
            }
        }
        if (whole) {
            sum = wide_sum;
            seen = wide_seen;
            total = wide_total;
        }
    }
#ifdef SHARE_FILTERED
    seen = texelFetch(u_visibility, p, 0).xy;  // share_filter.frag's wider window
#endif
    float visible = seen.x > 0.0 ? seen.y / seen.x : 1.0;
    out_irradiance = vec4(visible * sum / total, centre.a);
}
