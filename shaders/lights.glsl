// Light model shared by the light-view, direct and indirect passes. Blender units:
// point and spot power in W, radiant intensity P/(4 pi) W/sr; area lights a one-sided
// cosine emitter with on-axis intensity P/pi; sun strength is irradiance in W/m^2.
#define LIGHT_POINT 0
#define LIGHT_SUN 1
#define LIGHT_SPOT 2
#define LIGHT_AREA 3
#define PI 3.14159265358979

#ifdef LIGHT_TYPE  // the light's type known when the program is made (light_view.frag)
#define u_light_type LIGHT_TYPE
#else
uniform int u_light_type;
#endif
uniform vec3 u_light_pos;
uniform vec3 u_light_dir;        // the direction the light shines (unit)
uniform vec3 u_light_intensity;  // colour * power * the type's factor (see renderer)
uniform float u_spot_cos_half;   // cos(spot_size / 2)
uniform float u_spot_smooth;     // 1 / ((1 - cos_half) * spot_blend), 0 for a hard edge
uniform float u_depth_range;     // light-space depth that maps to moment depth 1

#ifdef FILM  // direct.frag's light for the film's edge test, as if the spot had no cone
bool g_cone_off = false;
#endif

// Blender's spot cone: smoothstep over the blend fraction of the cosine range.
float spot_mask(float cos_angle) {
#ifdef FILM
    if (g_cone_off) return 1.0;
#endif
    if (cos_angle <= u_spot_cos_half) return 0.0;
    if (u_spot_smooth <= 0.0) return 1.0;
    return smoothstep(0.0, 1.0, (cos_angle - u_spot_cos_half) * u_spot_smooth);
}

// Radiant intensity towards unit direction w (from the light), or the sun's irradiance.
vec3 light_intensity(vec3 w) {
    if (u_light_type == LIGHT_SPOT) return u_light_intensity * spot_mask(dot(w, u_light_dir));
    if (u_light_type == LIGHT_AREA) return u_light_intensity * max(dot(w, u_light_dir), 0.0);
    return u_light_intensity;
}

// The spot's cone mask averaged over the disc of the emitter seen from the receiver, as
// Cycles evaluates it per light sample (the direction from the sampled point): the
// directions spread by +-asin(r / d) across the cone's edge with a semicircle's density,
// 4 Gauss-Chebyshev nodes. soft_light's cone edge was a sharp ring against Cycles' soft
// one (0.7 of its direct error on flat pixels).
float spot_mask_over_disc(float cos_angle, float spread) {
    float theta = acos(clamp(cos_angle, -1.0, 1.0));
    float alpha = asin(clamp(spread, 0.0, 1.0));
    const vec2 NODES = vec2(0.809017, 0.309017);
    const vec2 WEIGHTS = vec2(0.138197, 0.361803);
    float m = 0.0;
    for (int i = 0; i < 2; ++i) {
        m += WEIGHTS[i] * (spot_mask(cos(theta + NODES[i] * alpha))
                           + spot_mask(cos(theta - NODES[i] * alpha)));
    }
    return m;
}

uniform float u_spot_radius;  // a spot's Radius where it shades as a disc (else 0)

// light_intensity at distance dist: a spot with a Radius has its cone averaged over the
// emitter's disc, as the direct light takes it (direct.frag), so the bounce's flux has the
// same soft cone edge.
// With LIGHT_TYPE (a program of one light's), only a spot with SPOT_DISC (u_spot_radius
// > 0) compiles the disc in: llvmpipe runs the branch's body whether or not it is taken.
vec3 light_intensity_at(vec3 w, float dist) {
#if !defined(LIGHT_TYPE) || defined(SPOT_DISC)
    if (u_light_type == LIGHT_SPOT && u_spot_radius > 0.0)
        return u_light_intensity * spot_mask_over_disc(dot(w, u_light_dir),
                                                       u_spot_radius / max(dist, 1e-12));
#endif
    return light_intensity(w);
}

// Moment depth of a world point: radial distance for local lights, planar for the sun.
float light_depth(vec3 p) {
    if (u_light_type == LIGHT_SUN) return dot(p - u_light_pos, u_light_dir) / u_depth_range;
    return length(p - u_light_pos) / u_depth_range;
}

// What the moments store: the depth shifted so a cleared (0, 0) texel reads as "nothing
// before the far end", and centred for float precision.
float moment_depth(vec3 p) { return light_depth(p) - 1.0; }

// Cube faces in GL order (+X, -X, +Y, -Y, +Z, -Z): direction = s*ds + t*dt + d0.
vec3 face_ds(int f) {
    if (f == 0) return vec3(0, 0, -1);
    if (f == 1) return vec3(0, 0, 1);
    if (f == 5) return vec3(-1, 0, 0);
    return vec3(1, 0, 0);
}
vec3 face_dt(int f) {
    if (f == 2) return vec3(0, 0, 1);
    if (f == 3) return vec3(0, 0, -1);
    return vec3(0, -1, 0);
}
vec3 face_d0(int f) {
    if (f == 0) return vec3(1, 0, 0);
    if (f == 1) return vec3(-1, 0, 0);
    if (f == 2) return vec3(0, 1, 0);
    if (f == 3) return vec3(0, -1, 0);
    if (f == 4) return vec3(0, 0, 1);
    return vec3(0, 0, -1);
}
int cube_face(vec3 d) {
    vec3 a = abs(d);
    if (a.x >= a.y && a.x >= a.z) return d.x > 0.0 ? 0 : 1;
    if (a.y >= a.z) return d.y > 0.0 ? 2 : 3;
    return d.z > 0.0 ? 4 : 5;
}

// Variance shadow map visibility: one-tailed Chebyshev bound, then the light-bleed cut.
uniform float u_min_variance;
uniform float u_bleed_reduction;

float chebyshev_bound(vec2 moments, float t) {
    if (t <= moments.x) return 1.0;
    float variance = max(moments.y - moments.x * moments.x, u_min_variance);
    float d = t - moments.x;
    return variance / (variance + d * d);
}

// The cut takes half of u_bleed_reduction off each end (linstep(a/2, 1 - a/2, p)): the
// leaks of overlapping occluders, whose bound stays low, still go, and the edge stays
// where the bound puts it at one half. Cutting only the low end moved a hard shadow's
// edge outwards (pole_sun: 1.3x Cycles' shadow; docs/fidelity.md).
float bleed_cut(float p) {
    float cut = 0.5 * u_bleed_reduction;
    return clamp((p - cut) / (1.0 - 2.0 * cut), 0.0, 1.0);
}

float chebyshev(vec2 moments, float t) {
    return bleed_cut(chebyshev_bound(moments, t));
}
