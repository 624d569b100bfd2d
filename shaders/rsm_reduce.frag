// The reflective shadow map the gather reads, reduced from the light's map: each coarse
// texel is the cluster of fine texels whose centres fall inside it, as one emitter with
// their summed flux and area, their flux-weighted mean position and the spread of their
// normals. Flux is conserved exactly, and the gather's random reads stay in cache.
//
// A cluster whose normals differ (a pole two texels wide, a fold over an edge) emits as
// the mean of its members' clamped cosines, sum_i F_i max(n_i.w, 0). Its flux-weighted
// mean normal m (length L <= 1) gives that sum's first moment exactly, but max(m.w, 0)
// emits only L of the flux: a 6 cm pole two texels wide at 512 lost 7% of its bounce.
// With NORMAL_SPREAD the cluster emits a wrapped cosine about m/L instead,
//     g(w) = max(m/L . w + a, 0) / (1 + a)^2,
// whose integral is the whole flux (pi, as the clamped cosine's) and whose first moment
// is m's (2 pi / 3 L) for the a that solves L = (1 + 3a/2 - a^3/2) / (1 + a)^2 (a = 0 at
// L = 1, a = 1 at L = 1/2; below that a stays 1). Written as normal (m/L) / (1 + a)^2 and
// w = 1 + a / (1 + a)^2, which indirect.frag reads as max(n.v + (w - 1)|v|, 0): a flat
// cluster (and the light's own map, w = 1) is the plain clamped cosine.
uniform sampler2D u_position;  // as light_view.frag writes them
uniform sampler2D u_normal;
uniform sampler2D u_flux;
uniform int u_coarse_size;
#ifndef SPREAD_AREAS
#define SPREAD_AREAS 1.0
#endif
#ifndef SPREAD_BEHIND  // light_maps.SPREAD_BEHIND
#define SPREAD_BEHIND 1.0
#endif
#ifndef SPLIT_FLOAT  // study switch (light_maps.LAYERS): the float that splits, in sizes
#define SPLIT_FLOAT 1.0
#endif

// The members of the cluster at lo (to hi): RATIO x RATIO of them where the source's edge
// is RATIO times the cluster level's (light_maps.reduce_rsm defines it), so that the loops
// over them unroll (the same members in the same order: the same sums, bit for bit), and
// their texels are read once into arrays (main), not again in every loop over them.
#ifdef RATIO
#ifdef OTHER_MEMBERS  // a source with both layers (BOTH_LAYERS): each texel two members
#define SPAN_X (2 * RATIO)
uniform sampler2D u_other_position;
uniform sampler2D u_other_normal;
uniform sampler2D u_other_flux;
#else
#define SPAN_X RATIO
#endif
#define SPAN_Y RATIO
vec4 m_normal[SPAN_X * RATIO];
vec4 m_position[SPAN_X * RATIO];
vec4 m_flux[SPAN_X * RATIO];
vec4 member_normal(ivec2 t, int dx, int dy) { return m_normal[dy * SPAN_X + dx]; }
vec4 member_position(ivec2 t, int dx, int dy) { return m_position[dy * SPAN_X + dx]; }
vec4 member_flux(ivec2 t, int dx, int dy) { return m_flux[dy * SPAN_X + dx]; }
#else
#define SPAN_X (hi.x - lo.x)
#define SPAN_Y (hi.y - lo.y)
vec4 member_normal(ivec2 t, int dx, int dy) { return texelFetch(u_normal, t, 0); }
vec4 member_position(ivec2 t, int dx, int dy) { return texelFetch(u_position, t, 0); }
vec4 member_flux(ivec2 t, int dx, int dy) { return texelFetch(u_flux, t, 0); }
#endif

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal;
layout(location = 2) out vec4 out_flux;
#ifdef BOTH_LAYERS  // light_maps.BOTH_LAYERS: the other layer of a cluster of several
layout(location = 3) out vec4 out_other_position;
layout(location = 4) out vec4 out_other_normal;
layout(location = 5) out vec4 out_other_flux;
#endif

// Fine texel i has its centre in coarse texel floor((i + 0.5) m / n): the first is
// ceil(c n / m - 0.5).
int first_fine(int c, int n) {
    return int(ceil(float(c) * float(n) / float(u_coarse_size) - 0.5));
}

#include "normal_spread.glsl"

// A source texel's mean normal: as stored where w = 1 (the light's own map, a plain
// cluster), else decoded from a reduced level's spread (|n| = 1 / (1 + a)^2).
vec3 mean_normal(vec4 n4) {
    if (n4.w == 1.0) return n4.xyz;
    float scale = length(n4.xyz);
    return n4.xyz * (mean_length(inversesqrt(scale) - 1.0) / scale);
}

#ifdef LAYERS
// A cluster of several layers (a pole's edge and the floor far behind it, a window's frame
// and the floor inside): its members on the plane of its brightest member are one layer,
// the others another. The cluster takes the shape (position, normal, area) of the layer
// with most of its flux, and the whole flux; the mean between layers floated in the air and
// lit the floor under it (a streak along a pole's shadow, the pole's own light moved off
// its base). Which layer wins flips along a silhouette with the rows' phases. (Each layer
// with the chance of its share of the flux would move no light on average, but its
// per-cluster noise broke the sun room ceiling's structure target: 0.0103, docs/design.md;
// LAYER_CHANCE is that rule per level (light_maps.LAYER_CHANCE), on for the 512 level where
// the layers lie CHANCE_APART sizes apart (below); the global level's majority rule gives a
// thin pole's whole flux to the floor behind it, "Where a rolled pole's light goes".)
vec3 ref_p, ref_n;
float ref_size;
bool layer_b = false;  // the members kept: false the brightest's layer, true the others
bool split = false;    // whether the cluster is several layers
bool by_chance = false;  // whether its layer was taken by chance (LAYER_CHANCE)

bool kept(vec3 p) {
    return !split || (abs(dot(ref_n, p - ref_p)) > LAYER_PLANE * ref_size) == layer_b;
}

vec2 floating_range(ivec2 lo, ivec2 hi, vec3 p);

#ifdef LAYER_CHANCE
#ifndef CHANCE_APART
#define CHANCE_APART 0.0
#endif
// a fixed uniform number in (0, 1) per cluster
float cluster_hash(ivec2 p) {
    uint h = uint(p.x) * 0x8da6b343u ^ uint(p.y) * 0xd8163841u;
#ifdef CHANCE_SEED  // study: another fixed pattern of coins
    h += uint(CHANCE_SEED) * 0x9e3779b9u;
#endif
    h = (h ^ (h >> 16)) * 0x7feb352du;
    h = (h ^ (h >> 15)) * 0x846ca68bu;
    return (float((h ^ (h >> 16)) >> 8) + 0.5) * (1.0 / 16777216.0);
}
#endif

void choose_layer(ivec2 lo, ivec2 hi) {
    // several layers only where the members' mean floats in front of one of them
    vec3 mean = vec3(0.0);
    float weight = 0.0, area = 0.0, texels = 0.0;
    for (int dy = 0; dy < SPAN_Y; ++dy) {
        for (int dx = 0; dx < SPAN_X; ++dx) {
            ivec2 t = lo + ivec2(dx, dy);
            vec4 n4 = member_normal(t, dx, dy);
            if (n4.w == 0.0) continue;
            vec4 p4 = member_position(t, dx, dy);
            vec3 f = member_flux(t, dx, dy).rgb;
            mean += (f.r + f.g + f.b) * p4.xyz;
            weight += f.r + f.g + f.b;
            area += p4.w;
            texels += 1.0;
        }
    }
    split = false;
    if (weight <= 0.0
        || floating_range(lo, hi, mean / weight).x <= SPLIT_FLOAT * sqrt(area / texels)) return;
    float brightest = -1.0;
    for (int dy = 0; dy < SPAN_Y; ++dy) {
        for (int dx = 0; dx < SPAN_X; ++dx) {
            ivec2 t = lo + ivec2(dx, dy);
            vec4 n4 = member_normal(t, dx, dy);
            if (n4.w == 0.0) continue;
            vec3 f = member_flux(t, dx, dy).rgb;
            if (f.r + f.g + f.b > brightest) {
                brightest = f.r + f.g + f.b;
                vec4 p4 = member_position(t, dx, dy);
                ref_p = p4.xyz;
                ref_n = normalize(mean_normal(n4));
                ref_size = sqrt(p4.w);
            }
        }
    }
    split = true;
    layer_b = false;
    float mine = 0.0, all = 0.0, apart = 0.0;
    for (int dy = 0; dy < SPAN_Y; ++dy) {
        for (int dx = 0; dx < SPAN_X; ++dx) {
            ivec2 t = lo + ivec2(dx, dy);
            vec4 n4 = member_normal(t, dx, dy);
            if (n4.w == 0.0) continue;
            vec3 f = member_flux(t, dx, dy).rgb;
            all += f.r + f.g + f.b;
            vec3 p = member_position(t, dx, dy).xyz;
            if (kept(p)) mine += f.r + f.g + f.b;
#ifdef CHANCE_APART
            else apart = max(apart, abs(dot(ref_n, p - ref_p)));
#endif
        }
    }
    // the layer with most of the flux; an even split (two texels each of a pole's edge and
    // the floor) goes either way by the cluster's parity
    ivec2 c = ivec2(gl_FragCoord.xy);
    float chance = ((c.x + c.y) & 1) == 0 ? 0.499 : 0.501;
#ifdef LAYER_CHANCE
    // By chance only where the other layer lies more than CHANCE_APART member sizes off the
    // brightest's plane (a sphere's or pole's edge and the floor far behind it): nearer (the
    // pole's foot and the floor just behind it, which light the floor beside the foot from a
    // few cm) one coin moved a visible blotch of light there (docs/design.md "The 512 level's
    // layer by chance, where its layers lie apart").
    by_chance = apart > CHANCE_APART * ref_size;
    if (by_chance) chance = cluster_hash(c);
#endif
    layer_b = mine < all * chance;
}
#endif

// How far the cluster's mean position p lies in front of its lit members' surfaces at
// most, max n_i . (p - p_i) (0 or less on a convex surface, about half a texel in a crease),
// and behind them at most, max n_i . (p_i - p) (0 or less in a crease).
vec2 floating_range(ivec2 lo, ivec2 hi, vec3 p) {
    float height = 0.0, depth = 0.0;
    for (int dy = 0; dy < SPAN_Y; ++dy) {
        for (int dx = 0; dx < SPAN_X; ++dx) {
            ivec2 t = lo + ivec2(dx, dy);
            vec4 n4 = member_normal(t, dx, dy);
            vec3 f = member_flux(t, dx, dy).rgb;
            if (n4.w == 0.0 || f.r + f.g + f.b <= 0.0) continue;
#ifdef LAYERS
            if (!kept(member_position(t, dx, dy).xyz)) continue;
#endif
            float front = dot(mean_normal(n4), p - member_position(t, dx, dy).xyz);
            height = max(height, front);
            depth = max(depth, -front);
        }
    }
    return vec2(height, depth);
}

void main() {
    int n = textureSize(u_flux, 0).x;
    ivec2 c = ivec2(gl_FragCoord.xy);
    ivec2 lo = ivec2(first_fine(c.x, n), first_fine(c.y, n));
    ivec2 hi = min(ivec2(first_fine(c.x + 1, n), first_fine(c.y + 1, n)), ivec2(n));
#ifdef RATIO
    for (int dy = 0; dy < RATIO; ++dy) {
        for (int dx = 0; dx < RATIO; ++dx) {
            ivec2 t = lo + ivec2(dx, dy);
            m_normal[dy * SPAN_X + dx] = texelFetch(u_normal, t, 0);
            m_position[dy * SPAN_X + dx] = texelFetch(u_position, t, 0);
            m_flux[dy * SPAN_X + dx] = texelFetch(u_flux, t, 0);
#ifdef OTHER_MEMBERS
            m_normal[dy * SPAN_X + RATIO + dx] = texelFetch(u_other_normal, t, 0);
            m_position[dy * SPAN_X + RATIO + dx] = texelFetch(u_other_position, t, 0);
            m_flux[dy * SPAN_X + RATIO + dx] = texelFetch(u_other_flux, t, 0);
#endif
        }
    }
#endif
#ifdef LAYERS
    choose_layer(lo, hi);
#endif
    vec3 flux = vec3(0.0), kept_flux = vec3(0.0);
    float area = 0.0;
    // Flux-weighted sums, and plain ones for a cluster that receives no light (it emits
    // nothing then, but its position and normal still describe the surface).
    vec3 position_w = vec3(0.0), normal_w = vec3(0.0);
    vec3 position_1 = vec3(0.0), normal_1 = vec3(0.0);
    float weight = 0.0;
    float texels = 0.0;  // fine texels on geometry
#ifdef BOTH_LAYERS
    // the other layer's sums: flux, area, flux-weighted position and normal, its weight
    vec3 other_flux = vec3(0.0), other_position = vec3(0.0), other_normal = vec3(0.0);
    float other_area = 0.0, other_weight = 0.0;
#endif
    for (int dy = 0; dy < SPAN_Y; ++dy) {
        for (int dx = 0; dx < SPAN_X; ++dx) {
            ivec2 t = lo + ivec2(dx, dy);
            vec4 n4 = member_normal(t, dx, dy);
            if (n4.w == 0.0) continue;
            vec4 p4 = member_position(t, dx, dy);
            vec3 f = member_flux(t, dx, dy).rgb;
            flux += f;
#ifdef LAYERS
            if (!kept(p4.xyz)) {
#ifdef BOTH_LAYERS
                float wo = f.r + f.g + f.b;
                other_flux += f;
                other_area += p4.w;
                other_position += wo * p4.xyz;
                other_normal += wo * mean_normal(n4);
                other_weight += wo;
#endif
                continue;
            }
            kept_flux += f;
#endif
            float w = f.r + f.g + f.b;
            area += p4.w;
            position_w += w * p4.xyz;
            vec3 normal = mean_normal(n4);
            normal_w += w * normal;
            weight += w;
            position_1 += p4.xyz;
            normal_1 += normal;
            texels += 1.0;
        }
    }
#ifdef BOTH_LAYERS
    // Each layer emits its own flux from its own place; the other as a plain emitter (its
    // members' mean normal, no spread), none where the cluster is one layer or it is unlit
    // (the first layer's flux alpha says which, so the gather reads the other only there).
    bool other = other_weight > 0.0;
    out_other_position = other ? vec4(other_position / other_weight, other_area) : vec4(0.0);
    out_other_normal = other ? vec4(other_normal / other_weight, 1.0) : vec4(0.0);
    out_other_flux = vec4(other_flux, 0.0);
#ifndef FIRST_WHOLE  // else the first layer keeps the whole flux, as with one layer
    flux = kept_flux;
#endif
#endif
    if (texels == 0.0) {
        out_position = out_normal = out_flux = vec4(0.0);
        return;
    }
    bool lit = weight > 0.0;
    bool behind = false;  // the mean behind a member's surface: convex (a pole's edge)
    out_position = vec4(lit ? position_w / weight : position_1 / texels, area);
    vec3 mean = lit ? normal_w / weight : normal_1 / texels;
#ifdef NORMAL_SPREAD
    float L = length(mean);
    float a = L >= 1.0 - 1e-5 ? 0.0 : wrap_of(L);
#ifdef WRAP_MAX
    a = min(a, WRAP_MAX);
#endif
    float scale = 1.0 / ((1.0 + a) * (1.0 + a));
    vec4 spread = vec4(mean * (scale / max(L, 1e-12)), 1.0 + a * scale);
    // Only a cluster on one surface has a spread of normals: where its mean position
    // floats in front of a member's surface (a pole's edge texels and the floor far behind
    // them), the members are several surfaces and the mean between them is in the air; a
    // wrapped cosine there lit the floor under it (a streak along the pole's shadow, seen
    // at 4x). Such a cluster keeps the plain mean normal.
    // A mean in front of one member's surface and behind another's is two surfaces apart,
    // not a crease (in front of both) nor a curve (behind all): a pole's lowest edge texels
    // and the floor a few cm behind them, whose mean floats 1-2 cm over the floor beside
    // the pole's foot, and whose wrapped cosine lit that floor from there (shadow shapes'
    // (33, 60) 0.07 against Cycles' 0.011; docs/design.md "Two surfaces apart in one
    // cluster"). Its spread fades SPREAD_BEHIND times as soon.
    vec2 floating = lit ? floating_range(lo, hi, out_position.xyz) : vec2(0.0);
    behind = floating.y > 0.05 * sqrt(area / texels);
    float member = sqrt(area / texels) * (floating.y > 0.0 ? SPREAD_BEHIND : 1.0);
    out_normal = mix(vec4(mean, 1.0), spread,
                     clamp(2.0 - floating.x / max(SPREAD_AREAS * member, 1e-30), 0.0, 1.0));
#else
    out_normal = vec4(mean, 1.0);
#endif
#if defined(LAYERS) && defined(LAYER_CHANCE) && !defined(CHANCE_WHOLE)
    // A layer taken by chance keeps its own colour, scaled to the whole flux's sum: on average
    // each layer then emits its own flux from its own place, colour and all (the whole rgb
    // flux put the grey floor's light on the orange sphere's edge: pale blotches beside it)
    float kept_sum = kept_flux.r + kept_flux.g + kept_flux.b;
    if (by_chance && kept_sum > 0.0)
        flux = kept_flux * ((flux.r + flux.g + flux.b) / kept_sum);
#endif
#if defined(BOTH_LAYERS) && defined(FIRST_WHOLE)
    // alpha: the other layer is there to read (2: the first was kept by chance, its colour
    // scaled to the whole sum; near_texels.glsl takes the other's share off it); -1: one
    // layer, convex (near_texels.glsl's block leaves its spread to the samples)
    out_flux = vec4(flux, other ? (by_chance ? 2.0 : 1.0) : (behind ? -1.0 : 0.0));
#elif defined(BOTH_LAYERS)
    out_flux = vec4(flux, other ? 1.0 : 0.0);  // alpha: the other layer is there to read
#else
    out_flux = vec4(flux, 0.0);
#endif
}
