// Shadows from views over the emitter (emitter_views.py): SOFT_VIEWS^2 depth maps, one from
// the centre of each stratum of the light's surface, tiles of one atlas. A receiver's
// visibility is their depth tests' mean, each weighted by the light its point sends there
// (cosines over distance squared), which is Cycles' estimate with the strata fixed. The N
// hard shadows are blended into one penumbra by filtering each over the distance that its
// shadow edge moves from one stratum to the next, (spacing)(1/db - 1/dr) at the depth db
// of that view's own blockers, read around x in its tile (not PCSS's one mean over a
// wide region: a streaky shadow under Suzanne's eyeball, lines on the sphere).
// Included unconditionally, guarded here: an #include inside a false #ifdef would skip
// the #line marker gl.py puts after it, and compile errors would name the wrong line.
#ifdef SOFT_VIEWS
const int VIEW_GRID = SOFT_VIEWS;  // strata per side
const int VIEWS = VIEW_GRID * VIEW_GRID;
uniform sampler2DShadow u_views;
uniform mat4 u_view_proj_k[VIEWS];
uniform vec3 u_view_eye[VIEWS];
uniform float u_view_texel;    // a tile's texel at unit distance, radians
uniform float u_view_spacing;  // the strata's spacing on the emitter, m
uniform int u_view_probe[12];  // the outermost strata, tested first (-1 past the last)
uniform sampler2D u_view_depths;  // the atlas without comparison: the blockers' depths
uniform vec2 u_view_depth_ab;  // a view's depth along its axis: b / (ndc depth + a)
const float MAX_VIEW_FILTER = 24.0;  // texels
const float MIN_VIEW_FILTER = 1.0;   // texels: no texel steps where a shadow is hard
const float NORMAL_OFFSET = 0.05;  // texels
const float SLOPE_OFFSET = 0.15;
const float GRAZING_LO = 0.0;  // cos(n, l): below it a view's test is ignored
const float GRAZING_HI = 0.15;  // above it, fully used
const float SEARCH_NEAR = 0.25;  // PCSS's nearest blocker (outside the views), in d_r
const float VIEW_SEARCH = 0.7;  // a view's own search: the box of a blocker this far, in
                                // receiver distances (0.5: area_mesh 0.0118, 0.85: 0.0118)

// The receiver's plane in view k's tile: d(depth)/d(uv) of the plane through x with
// normal n (receiver-plane depth bias, as in Isidoro 2006): a wide box's taps test the
// receiver's own surface at their own depth, not at x's, on slanted receivers.
vec2 plane_slope(int k, vec3 x, vec3 n, vec3 p, float step) {
    vec3 t1 = normalize(cross(n, abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    vec3 t2 = cross(n, t1);
    vec4 c1 = u_view_proj_k[k] * vec4(x + step * t1, 1.0);
    vec4 c2 = u_view_proj_k[k] * vec4(x + step * t2, 1.0);
    vec3 d1 = c1.xyz / c1.w * 0.5 + 0.5 - p;
    vec3 d2 = c2.xyz / c2.w * 0.5 + 0.5 - p;
    float det = d1.x * d2.y - d2.x * d1.y;
    if (abs(det) < 1e-12) return vec2(0.0);
    // solve [d1.xy d2.xy]^T g = (d1.z, d2.z)
    return vec2(d1.z * d2.y - d2.z * d1.y, d2.z * d1.x - d1.z * d2.x) / det;
}

// The share of view k's box around x (normal n) that is lit: 1 bilinear comparison for a
// `width` under a texel; else the view's own blockers in the box `width` texels wide
// (4 gathers of its depths) set the box's width, and 4 bilinear comparisons fill it;
// negative when x is outside the view.
float view_lit(int k, vec3 x, vec3 n, float width) {
    vec4 clip = u_view_proj_k[k] * vec4(x, 1.0);
    if (clip.w <= 0.0) return -1.0;
    vec3 p = clip.xyz / clip.w * 0.5 + 0.5;
    if (any(lessThan(p.xy, vec2(0.0))) || any(greaterThan(p.xy, vec2(1.0)))) return -1.0;
    float tile = float(textureSize(u_views, 0).x) / float(VIEW_GRID);
    vec2 corner = vec2(float(k % VIEW_GRID), float(k / VIEW_GRID));
    vec2 lo = vec2(0.5 / tile), hi = vec2(1.0 - 0.5 / tile);
    if (width < 1.0)
        return texture(u_views, vec3((corner + clamp(p.xy, lo, hi)) / float(VIEW_GRID), p.z));
    vec2 slope = plane_slope(k, x, n, p, u_view_texel * length(u_view_eye[k] - x));
    // This view's own blockers, in the search box `width` texels wide: the mean of their
    // inverse depths sets how far the shadow edge moves from this stratum to the next.
    float q = 0.25 * width / tile;
    float inv_sum = 0.0;
    float count = 0.0;
    for (int i = 0; i < 4; ++i) {
        vec2 o = vec2((i & 1) == 0 ? -q : q, i < 2 ? -q : q);
        vec2 uv = (corner + clamp(p.xy + o, lo, hi)) / float(VIEW_GRID);
        vec4 z = textureGather(u_view_depths, uv);
        float zr = p.z + dot(slope, o);
        for (int c = 0; c < 4; ++c) {
            if (z[c] < zr) {
                inv_sum += (2.0 * z[c] - 1.0 + u_view_depth_ab.x) / u_view_depth_ab.y;
                count += 1.0;
            }
        }
    }
    // None: the gathered texels are the comparisons' own, all lit.
    if (count == 0.0) return 1.0;
    float w = u_view_spacing * max(inv_sum / count - 1.0 / clip.w, 0.0) / u_view_texel;
    q = 0.25 * clamp(w, MIN_VIEW_FILTER, MAX_VIEW_FILTER) / tile;
    float sum = 0.0;
    for (int i = 0; i < 4; ++i) {
        vec2 o = vec2((i & 1) == 0 ? -q : q, i < 2 ? -q : q);
        vec2 uv = (corner + clamp(p.xy + o, lo, hi)) / float(VIEW_GRID);
        sum += texture(u_views, vec3(uv, p.z + dot(slope, o)));  // the plane's depth there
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
    float slope = sin_l;
    return (cos_l >= 0.0 ? n : -n) * ((NORMAL_OFFSET + SLOPE_OFFSET * slope) * u_view_texel * d);
}

// View k's test at x: its depth test, faded out where the view grazes the receiver's
// surface, whose own facets it would test against (curved surfaces got hard bands at
// each view's terminator; the shading's horizon already takes the light away there).
float view_test(int k, vec3 x, vec3 n, float width) {
    float v = view_lit(k, x + view_offset(k, x, n), n, width);
    if (v < 0.0) return v;
    float cos_l = abs(dot(n, normalize(u_view_eye[k] - x)));
    return mix(1.0, v, smoothstep(GRAZING_LO, GRAZING_HI, cos_l));
}

// The visibility of the emitter from x (normal n), each view searching the box that
// blockers at distance db from the light would need; negative where some view does not
// see x (outside its frustum).
float emitter_visibility(vec3 x, vec3 n, float db) {
    float dr = length(x - u_light_pos);
    float width = clamp(u_view_spacing * max(1.0 / db - 1.0 / dr, 0.0) / u_view_texel,
                        MIN_VIEW_FILTER, MAX_VIEW_FILTER);
    // The outermost strata first, one bilinear test each: where all see x, it is lit from
    // the whole emitter, as a rule. (Their agreeing on the umbra is not taken: their
    // unfiltered tests drew its edge in texel steps. The four corners alone left a step
    // in texels on the floor where a penumbra's outer part covers the edges' middles.)
    bool lit_all = true;
    for (int i = 0; i < 12 && lit_all; ++i) {  // the first in shadow decides
        int k = u_view_probe[i];
        if (k < 0) break;
        float v = view_test(k, x, n, 0.0);
        if (v < 0.0) return -1.0;
        lit_all = v >= 0.999;
    }
    if (lit_all) return 1.0;
    float lit = 0.0;
    float total = 0.0;
    float plain = 0.0;
    for (int k = 0; k < VIEWS; ++k) {
        vec3 to_eye = u_view_eye[k] - x;
        float d2 = max(dot(to_eye, to_eye), 1e-12);
        vec3 l = to_eye * inversesqrt(d2);
        float v = view_test(k, x, n, width);
        if (v < 0.0) return -1.0;
        float w = max(dot(n, l), 0.0) / d2;
        if (u_light_type == LIGHT_AREA) w *= max(-dot(l, u_light_dir), 0.0);
        lit += w * v;
        total += w;
        plain += v;
    }
    return total > 0.0 ? lit / total : plain / float(VIEWS);
}
#endif
