// What the G-buffer holds about one surface sample, in one place. gbuffer.frag writes the
// pixel centres' full-precision G-buffer and, at the film's extra sample positions inside
// each pixel (edges.py), a packed one; every pass that shades reads both through this
// file, so an extra sample is shaded by the same code as a centre. A new attribute goes
// into SurfaceSample, both writers and both readers below, and the targets' formats
// (gbuffer.py render_gbuffer, edges.SAMPLE_FORMATS).
struct SurfaceSample {
    bool hit;       // false: the background
    vec3 position;  // world
    float depth;    // planar view depth
    vec3 normal;    // unit, facing the viewer
    vec3 albedo;
    vec3 emission;
};

// -- the pixel centres: position + depth, normal (w 0: background), albedo, emission ----
uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform sampler2D g_albedo;
#ifdef EMISSION
uniform sampler2D g_emission;
#endif

SurfaceSample centre_sample(ivec2 px) {
    SurfaceSample s;
    vec4 n4 = texelFetch(g_normal, px, 0);
    vec4 p4 = texelFetch(g_position, px, 0);
    s.hit = n4.w != 0.0;
    s.position = p4.xyz;
    s.depth = p4.w;
    s.normal = n4.xyz;
    s.albedo = texelFetch(g_albedo, px, 0).rgb;
#ifdef EMISSION
    s.emission = texelFetch(g_emission, px, 0).rgb;
#else
    s.emission = vec3(0.0);
#endif
    return s;
}

// -- the film's samples: view depth and the octahedral normal (two 12-bit integers in one
// float, exact) in RG32F, albedo sqrt-encoded in 8 bits, emission in half floats; a
// cleared texel (depth 0) is the background ------------------------------------------------
vec2 octahedral(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    vec2 e = n.xy;
    if (n.z < 0.0) e = (1.0 - abs(e.yx)) * vec2(e.x >= 0.0 ? 1.0 : -1.0, e.y >= 0.0 ? 1.0 : -1.0);
    return e;
}

vec3 from_octahedral(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) {
        n.xy = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    }
    return normalize(n);
}

float pack_normal(vec3 n) {
    vec2 e = floor(clamp(octahedral(n) * 0.5 + 0.5, 0.0, 1.0) * 4095.0 + 0.5);
    return e.x + 4096.0 * e.y;
}

vec3 unpack_normal(float code) {
    vec2 e = vec2(mod(code, 4096.0), floor(code / 4096.0));
    return from_octahedral(e / 4095.0 * 2.0 - 1.0);
}

uniform sampler2D f_geometry;
uniform sampler2D f_albedo;
#ifdef EMISSION
uniform sampler2D f_emission;
#endif
uniform vec3 u_camera_pos;
uniform vec3 u_camera_forward;
// The camera's rays, affine in the window position w (render pixels): the point at planar
// view depth t through w is O (1, w) + t R (1, w) (perspective: O the eye, R the ray with
// unit forward component; orthographic: O on the camera's plane, R the forward axis).
uniform mat3 u_camera_origins;
uniform mat3 u_camera_rays;

vec3 camera_point(vec2 window, float depth) {
    vec3 w = vec3(1.0, window);
    return u_camera_origins * w + depth * (u_camera_rays * w);
}

// A film sample of pixel px, `offset` pixels from its centre, from its stored texels.
SurfaceSample decode_film_sample(vec2 geometry, vec4 albedo, vec4 emission, ivec2 px,
                                 vec2 offset) {
    SurfaceSample s;
    s.hit = geometry.x != 0.0;
    s.depth = geometry.x;
    s.position = s.hit ? camera_point(vec2(px) + 0.5 + offset, s.depth) : vec3(0.0);
    s.normal = unpack_normal(geometry.y);
    s.albedo = albedo.rgb * albedo.rgb;
    s.emission = emission.rgb;
    return s;
}

SurfaceSample film_sample(ivec2 px, vec2 offset) {
#ifdef EMISSION
    vec4 emission = texelFetch(f_emission, px, 0);
#else
    vec4 emission = vec4(0.0);
#endif
    return decode_film_sample(texelFetch(f_geometry, px, 0).xy, texelFetch(f_albedo, px, 0),
                              emission, px, offset);
}

// -- the writers (gbuffer.frag) -------------------------------------------------------------
#ifdef GBUFFER_WRITER
#ifdef FILM_SAMPLE
layout(location = 0) out vec2 out_geometry;
layout(location = 1) out vec4 out_albedo;  // sqrt(albedo)
#ifdef EMISSION
layout(location = 2) out vec4 out_emission;
#endif

void write_sample(SurfaceSample s) {
    out_geometry = vec2(max(s.depth, 1e-30), pack_normal(s.normal));
    out_albedo = vec4(sqrt(clamp(s.albedo, 0.0, 1.0)), 1.0);
#ifdef EMISSION
    out_emission = vec4(s.emission, 1.0);
#endif
}
#else
layout(location = 0) out vec4 out_position;  // xyz world, w = planar view depth
layout(location = 1) out vec4 out_normal;    // xyz world, w = 1 on geometry
layout(location = 2) out vec4 out_albedo;
#ifdef EMISSION  // only when a material emits: one target fewer to write and read
layout(location = 3) out vec4 out_emission;
#endif

void write_sample(SurfaceSample s) {
    out_position = vec4(s.position, s.depth);
    out_normal = vec4(s.normal, 1.0);
    out_albedo = vec4(s.albedo, 1.0);
#ifdef EMISSION
    out_emission = vec4(s.emission, 1.0);
#endif
}
#endif
#endif
