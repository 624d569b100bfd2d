// A highlight narrower than what one sample stands for: the glossy light averaged over the
// sample's share of its pixel. The film's samples of a pixel share it in equal parts
// (film.py sample_cells), so a highlight a fraction of a pixel wide (a near-mirror sphere
// under a small light) is counted once, at the sample nearest it, where 8 point samples hit
// it 0 or several times (1.6x Cycles' filtered peak). The share's points lie on the sample's
// tangent plane, the shading normal moved by its change per pixel (from the neighbouring
// centres). Exact in the limit, unlike a lobe widened for the footprint
// (docs/materials.md). A highlight smaller still (SHARP) leaves the samples altogether: its
// light over the whole pixel and its centroid go to sharp_splat.frag. Needs
// emitter_light.glsl's glossy_at() and light_direction() with SPECULAR; without, the
// footprint goes unused and compiles out.

// Averaged where the reflected direction turns by more than this many lobe widths (alpha)
// across the share: a wider lobe is smooth there, and a point stands for the share better
// than its mean does (the film's window already integrates each pixel; spheres_spot's
// metal 0.3 sphere: 0.026 rRMSE with 2, 0.040 with 1).
const float FOOTPRINT_LOBES = 2.0;
const float FOOTPRINT_MIN_ALPHA = 1e-3;  // mirrors: sampled as this sharp a lobe
const float FOOTPRINT_REACH = 6.0;  // lobe widths around the light (GGX: 1% of its peak at 3)

#define CELL_POINTS 32  // film.py's CELL_POINTS
uniform vec2 u_cell_points[CELL_POINTS];  // this sample's share of the pixel (film.py
uniform int u_cell_count;                 // sample_cells), from it; 0: no film
uniform float u_cell_side;  // the share's size, pixels

struct Footprint {
    vec2 window;  // the sample's window position, render pixels
    vec3 dndx;    // the shading normal's change per pixel along x and y
    vec3 dndy;
    bool same;    // a film sample on its centre's surface (a centre: true)
};

// The shading normal's change per pixel from the centre px along `axis`, taken from the
// neighbour on either side that lies on the surface of (x, n) (the smaller change where
// both do), or 0.
vec3 normal_step(ivec2 px, ivec2 axis, vec3 x, vec3 n) {
    vec3 step = vec3(0.0);
    float best = 1e30;
    ivec2 size = textureSize(g_normal, 0);
    for (int side = -1; side <= 1; side += 2) {
        ivec2 q = px + side * axis;
        if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) continue;
        vec4 nq = texelFetch(g_normal, q, 0);
        vec3 dp = texelFetch(g_position, q, 0).xyz - x;
        if (nq.w == 0.0 || dot(nq.xyz, n) < 0.8 || abs(dot(dp, n)) > 0.25 * length(dp))
            continue;  // the background, or another surface
        vec3 d = float(side) * (nq.xyz - n);
        if (dot(d, d) < best) {
            best = dot(d, d);
            step = d;
        }
    }
    return step;
}

Footprint centre_footprint(ivec2 px, SurfaceSample s) {
    Footprint f;
    f.window = vec2(px) + 0.5;
    f.same = true;
    f.dndx = normal_step(px, ivec2(1, 0), s.position, s.normal);
    f.dndy = normal_step(px, ivec2(0, 1), s.position, s.normal);
    return f;
}

// Film sample s at `offset` in pixel px: the normal's change is its centre's where both
// lie on one surface.
Footprint sample_footprint(ivec2 px, vec2 offset, SurfaceSample s) {
    Footprint f;
    f.window = vec2(px) + 0.5 + offset;
    vec3 n = texelFetch(g_normal, px, 0).xyz;
    vec3 x = texelFetch(g_position, px, 0).xyz;
    vec3 dp = s.position - x;
    f.same = dot(n, s.normal) > 0.9 && abs(dot(dp, n)) <= 0.25 * length(dp);
    f.dndx = f.same ? normal_step(px, ivec2(1, 0), x, n) : vec3(0.0);
    f.dndy = f.same ? normal_step(px, ivec2(0, 1), x, n) : vec3(0.0);
    return f;
}

// The point of the plane through x (normal n) seen through window position w.
vec3 plane_point(vec2 w, vec3 x, vec3 n, float depth) {
    vec3 w1 = vec3(1.0, w);
    vec3 o = u_camera_origins * w1;
    vec3 r = u_camera_rays * w1;
    float rn = dot(r, n);
    float t = abs(rn) > 1e-8 ? dot(x - o, n) / rn : depth;
    return o + r * clamp(t, 0.8 * depth, 1.25 * depth);  // grazing planes: kept near x
}

#ifdef SPECULAR
float sharpest_alpha(Lobes l) {
    float r = l.roughness;
#ifdef COAT
    if (l.coat_weight > 0.0) r = min(r, l.coat_roughness);
#endif
    return max(r * r, FOOTPRINT_MIN_ALPHA);
}

// The change of the reflected direction r0 across `side` pixels along one axis (radians).
float reflection_change(SurfaceSample s, Footprint f, vec3 r0, vec2 axis, vec3 dn, float side) {
    vec3 x = plane_point(f.window + axis * side, s.position, s.surface_normal, s.depth);
    vec3 n = normalize(s.normal + dn * side);
    return length(reflect(-view_direction(x), n) - r0);
}

// Whether the lobes are sharper than `lobes` widths across a region `side` pixels wide,
// where the reflection can meet the light (a sharp sphere's rim cannot): the reflected
// direction within the emitter's radius, the turn and a few lobe widths of it.
bool lobes_are_sharp(SurfaceSample s, vec3 v, Footprint f, float side, float lobes) {
    vec3 r0 = reflect(-v, s.normal);
    float change = max(reflection_change(s, f, r0, vec2(1.0, 0.0), f.dndx, side),
                       reflection_change(s, f, r0, vec2(0.0, 1.0), f.dndy, side));
    float alpha = sharpest_alpha(s.lobes);
    if (change <= lobes * alpha) return false;
    float spread;
    vec3 l = light_direction(s.position, spread);
    float radius = asin(spread);
    float reach = radius + change + FOOTPRINT_REACH * alpha;
    return acos(clamp(dot(r0, l), -1.0, 1.0)) < reach;
}

// Whether the lobes are sharper than the share: their light is then its mean over the
// share's points (footprint_glossy), not the value at the sample.
bool footprint_is_sharp(SurfaceSample s, vec3 v, Footprint f) {
    return u_cell_count > 1 && lobes_are_sharp(s, v, f, u_cell_side, FOOTPRINT_LOBES);
}

vec3 footprint_glossy(SurfaceSample s, Footprint f) {
    vec3 sum = vec3(0.0);
    for (int i = 0; i < u_cell_count; ++i) {
        vec2 o = u_cell_points[i];
        vec3 x = plane_point(f.window + o, s.position, s.surface_normal, s.depth);
        vec3 n = normalize(s.normal + f.dndx * o.x + f.dndy * o.y);
        sum += glossy_at(s.lobes, x, n, view_direction(x));
    }
    return sum / float(u_cell_count);
}

#ifdef SHARP
// A lobe sharper than its pixel (SHARP_LOBES widths across it): its light over the pixel,
// where it lies and how far it spreads, splatted at its centroid (sharp_splat.frag), so
// that the window weighs it where it is, not at the samples that happened to hold it.
const float SHARP_LOBES = 4.0;
const int SHARP_GRID = 16;  // points per axis over the pixel

bool pixel_is_sharp(SurfaceSample s, Footprint f) {
    return lobes_are_sharp(s, view_direction(s.position), f, 1.0, SHARP_LOBES);
}

bool pixel_is_sharp(ivec2 px) {  // the film's samples ask about their centre
    SurfaceSample c = centre_sample(px);
    return c.hit && pixel_is_sharp(c, centre_footprint(px, c));
}

// The glossy light's mean over the pixel of centre sample s, unshadowed; in `mean_offset`
// where it lies (luminance-weighted, from the centre, pixels) and in `spread2` its mean
// squared distance from there.
vec3 pixel_glossy(SurfaceSample s, Footprint f, out vec2 mean_offset, out float spread2) {
    vec3 sum = vec3(0.0);
    vec2 moment = vec2(0.0);
    float second = 0.0;
    for (int j = 0; j < SHARP_GRID; ++j) {
        for (int i = 0; i < SHARP_GRID; ++i) {
            vec2 o = (vec2(i, j) + 0.5) / float(SHARP_GRID) - 0.5;
            vec3 x = plane_point(f.window + o, s.position, s.surface_normal, s.depth);
            vec3 n = normalize(s.normal + f.dndx * o.x + f.dndy * o.y);
            vec3 g = glossy_at(s.lobes, x, n, view_direction(x));
            sum += g;
            float w = dot(g, vec3(0.2126, 0.7152, 0.0722));
            moment += w * o;
            second += w * dot(o, o);
        }
    }
    float weight = dot(sum, vec3(0.2126, 0.7152, 0.0722));
    mean_offset = weight > 0.0 ? moment / weight : vec2(0.0);
    spread2 = weight > 0.0 ? max(second / weight - dot(mean_offset, mean_offset), 0.0) : 0.0;
    return sum / float(SHARP_GRID * SHARP_GRID);
}
#endif
#endif
