// Shadows from views over the emitter (emitter_views.py): SOFT_VIEWS^2 depth maps, one from
// the centre of each stratum of the light's surface, tiles of one atlas. A receiver's
// visibility is their depth tests' mean, each weighted by the light its point sends there
// (cosines over distance squared), which is Cycles' estimate with the strata fixed. The N
// hard shadows are blended into one penumbra by filtering each over the distance that its
// shadow edge moves from one stratum to the next, (spacing)(1/db - 1/dr) at the blocker
// depth db that PCSS's search found.
const int VIEW_GRID = SOFT_VIEWS;  // strata per side
const int VIEWS = VIEW_GRID * VIEW_GRID;
uniform sampler2DShadow u_views;
uniform mat4 u_view_proj_k[VIEWS];
uniform vec3 u_view_eye[VIEWS];
uniform float u_view_texel;    // a tile's texel at unit distance, radians
uniform float u_view_spacing;  // the strata's spacing on the emitter, m
uniform int u_view_probe[4];   // the outermost strata, tested first
const float MAX_VIEW_FILTER = 24.0;  // texels
const float NORMAL_OFFSET = 0.15;  // texels
const float SLOPE_OFFSET = 0.6;
const float SEARCH_NEAR = 0.25;  // the blocker search's nearest blocker, in receiver distances

// The share of view k's box of `width` texels around x that is lit: 1 + 4 bilinear
// comparisons, inside its tile; negative when x is outside the view.
float view_lit(int k, vec3 x, float width) {
    vec4 clip = u_view_proj_k[k] * vec4(x, 1.0);
    if (clip.w <= 0.0) return -1.0;
    vec3 p = clip.xyz / clip.w * 0.5 + 0.5;
    if (any(lessThan(p.xy, vec2(0.0))) || any(greaterThan(p.xy, vec2(1.0)))) return -1.0;
    float tile = float(textureSize(u_views, 0).x) / float(VIEW_GRID);
    vec2 corner = vec2(float(k % VIEW_GRID), float(k / VIEW_GRID));
    vec2 lo = vec2(0.5 / tile), hi = vec2(1.0 - 0.5 / tile);
    if (width < 1.0)
        return texture(u_views, vec3((corner + clamp(p.xy, lo, hi)) / float(VIEW_GRID), p.z));
    float q = 0.25 * width / tile;
    float sum = 0.0;
    for (int i = 0; i < 4; ++i) {
        vec2 o = vec2((i & 1) == 0 ? -q : q, i < 2 ? -q : q);
        vec2 uv = (corner + clamp(p.xy + o, lo, hi)) / float(VIEW_GRID);
        sum += texture(u_views, vec3(uv, p.z));
    }
    return 0.25 * sum;
}

// Along the normal, a share of a texel's width at x growing with the slope to view k
// (normal offset): the receiver's own depth test stays lit.
vec3 view_offset(int k, vec3 x, vec3 n) {
    vec3 to_eye = u_view_eye[k] - x;
    float d = max(length(to_eye), 1e-6);
    float cos_l = dot(n, to_eye) / d;
    float sin_l = sqrt(max(1.0 - cos_l * cos_l, 0.0));
    return (cos_l >= 0.0 ? n : -n) * ((NORMAL_OFFSET + SLOPE_OFFSET * sin_l) * u_view_texel * d);
}

// The visibility of the emitter from x (normal n) with blockers at distance db from the
// light; negative where some view does not see x (outside its frustum).
float emitter_visibility(vec3 x, vec3 n, float db) {
    float dr = length(x - u_light_pos);
    float width = min(u_view_spacing * max(1.0 / db - 1.0 / dr, 0.0) / u_view_texel,
                      MAX_VIEW_FILTER);
    // The outermost strata first, one bilinear test each: where all four agree the
    // receiver is lit (or in the umbra) from the whole emitter, as a rule.
    float probes = 0.0;
    for (int i = 0; i < 4; ++i) {
        int k = u_view_probe[i];
        float v = view_lit(k, x + view_offset(k, x, n), 0.0);
        if (v < 0.0) return -1.0;
        probes += v;
    }
    if (probes >= 3.996) return 1.0;
    if (probes <= 0.004) return 0.0;
    float lit = 0.0;
    float total = 0.0;
    float plain = 0.0;
    for (int k = 0; k < VIEWS; ++k) {
        vec3 to_eye = u_view_eye[k] - x;
        float d2 = max(dot(to_eye, to_eye), 1e-12);
        vec3 l = to_eye * inversesqrt(d2);
        float v = view_lit(k, x + view_offset(k, x, n), width);
        if (v < 0.0) return -1.0;
        float w = max(dot(n, l), 0.0) / d2;
        if (u_light_type == LIGHT_AREA) w *= max(-dot(l, u_light_dir), 0.0);
        lit += w * v;
        total += w;
        plain += v;
    }
    return total > 0.0 ? lit / total : plain / float(VIEWS);
}
