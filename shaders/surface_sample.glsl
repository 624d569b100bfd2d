// What the G-buffer holds about one surface sample, in one place. gbuffer.frag writes the
// pixel centres' full-precision G-buffer and, at the film's extra sample positions inside
// each pixel (edges.py), a packed one; every pass that shades reads both through this
// file, so an extra sample is shaded by the same code as a centre, with the same material.
// A new attribute goes into SurfaceSample, both writers and both readers below, and the
// targets' formats (gbuffer.py gbuffer_layout and film_sample_formats).
//   centres:  g_position (xyz world, w planar view depth), g_normal (xyz world facing the
//             viewer, w 0 on the background, else 1, or 1 + the smooth normal's code where
//             a normal or bump map perturbs xyz: normal_code.glsl), g_albedo (rgb the diffuse
//             closure's weight, w the coat's IOR with COAT);
//   samples:  f_geometry (view depth, packed normal; depth 0: the background), f_albedo
//             (sqrt of the diffuse weight; half floats with the coat's IOR in w with COAT);
//   both, SPECULAR: lobes0 (k0, roughness), lobes1 (q, eta), lobes2 (t, coat weight), with
//             METAL_TINT or COAT lobes3 (k3, coat roughness) (lobes.glsl's Lobes), half floats;
//   both, EMISSION: emission (with SPECULAR the world's light on the lobes folded in).
#ifndef SURFACE_SAMPLE_GLSL
#define SURFACE_SAMPLE_GLSL
#if defined(METAL_TINT) || defined(COAT)
#define LOBES_EXTRA
#endif
#ifdef SPECULAR
#include "lobes.glsl"
#endif

struct SurfaceSample {
    bool hit;       // false: the background
    vec3 position;  // world
    float depth;    // planar view depth
    vec3 normal;    // unit, facing the viewer
    vec3 surface_normal;  // the smooth normal, facing the viewer: where maps perturb `normal`
    vec3 albedo;    // the diffuse closure's weight (the base colour without SPECULAR)
    vec3 emission;
#ifdef SPECULAR
    Lobes lobes;
#endif
};

uniform vec3 u_camera_pos;
uniform vec3 u_camera_forward;
uniform bool u_camera_ortho;

// Unit direction from a surface point to the viewer.
vec3 view_direction(vec3 x) {
    return u_camera_ortho ? -u_camera_forward : normalize(u_camera_pos - x);
}

#ifdef SPECULAR
// The lobes as the G-buffer's half floats hold them (the coat's IOR goes with the albedo).
void pack_lobes(Lobes l, out vec4 p0, out vec4 p1, out vec4 p2, out vec4 p3) {
    p0 = vec4(l.k0, l.roughness);
    p1 = vec4(l.q, l.eta);
    p2 = vec4(l.t, l.coat_weight);
    p3 = vec4(l.k3, l.coat_roughness);
}

Lobes unpack_lobes(vec4 p0, vec4 p1, vec4 p2, vec4 p3, float coat_eta) {
    Lobes l;
    l.k0 = p0.rgb;
    l.roughness = p0.w;
    l.q = p1.rgb;
    l.eta = p1.w;
    l.t = p2.rgb;
    l.coat_weight = p2.w;
    l.k3 = p3.rgb;
    l.coat_roughness = p3.w;
    l.coat_eta = coat_eta;
    return l;
}
#endif

#include "normal_code.glsl"

#ifndef GBUFFER_WRITER
// -- the pixel centres -----------------------------------------------------------------------
uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform sampler2D g_albedo;
#ifdef SPECULAR
uniform sampler2D g_lobes0;
uniform sampler2D g_lobes1;
uniform sampler2D g_lobes2;
#ifdef LOBES_EXTRA
uniform sampler2D g_lobes3;
#endif
#endif
#ifdef EMISSION
uniform sampler2D g_emission;
#endif

SurfaceSample centre_sample(ivec2 px) {
    SurfaceSample s;
    vec4 n4 = texelFetch(g_normal, px, 0);
    vec4 p4 = texelFetch(g_position, px, 0);
    vec4 albedo = texelFetch(g_albedo, px, 0);
    s.hit = n4.w != 0.0;
    s.position = p4.xyz;
    s.depth = p4.w;
    s.normal = n4.xyz;
    s.surface_normal = tested_normal(n4);
    s.albedo = albedo.rgb;
#ifdef EMISSION
    s.emission = texelFetch(g_emission, px, 0).rgb;
#else
    s.emission = vec3(0.0);
#endif
#ifdef SPECULAR
    vec4 p3 = vec4(0.0);
#ifdef LOBES_EXTRA
    p3 = texelFetch(g_lobes3, px, 0);
#endif
    s.lobes = unpack_lobes(texelFetch(g_lobes0, px, 0), texelFetch(g_lobes1, px, 0),
                           texelFetch(g_lobes2, px, 0), p3, albedo.w);
#endif
    return s;
}

// -- the film's samples ----------------------------------------------------------------------
uniform sampler2D f_geometry;
uniform sampler2D f_albedo;
#ifdef SPECULAR
uniform sampler2D f_lobes0;
uniform sampler2D f_lobes1;
uniform sampler2D f_lobes2;
#ifdef LOBES_EXTRA
uniform sampler2D f_lobes3;
#endif
#endif
#ifdef EMISSION
uniform sampler2D f_emission;
#endif
// The camera's rays, affine in the window position w (render pixels): the point at planar
// view depth t through w is O (1, w) + t R (1, w) (perspective: O the eye, R the ray with
// unit forward component; orthographic: O on the camera's plane, R the forward axis).
uniform mat3 u_camera_origins;
uniform mat3 u_camera_rays;

vec3 camera_point(vec2 window, float depth) {
    vec3 w = vec3(1.0, window);
    return u_camera_origins * w + depth * (u_camera_rays * w);
}

// The film sample of pixel px, `offset` pixels from its centre, from its stored texels.
SurfaceSample film_sample(ivec2 px, vec2 offset) {
    SurfaceSample s;
    vec2 geometry = texelFetch(f_geometry, px, 0).xy;
    vec4 albedo = texelFetch(f_albedo, px, 0);
    s.hit = geometry.x != 0.0;
    s.depth = geometry.x;
    s.position = s.hit ? camera_point(vec2(px) + 0.5 + offset, s.depth) : vec3(0.0);
    s.normal = unpack_normal(geometry.y);
    s.surface_normal = s.normal;  // not kept: the terminator term is 1 at the samples
    s.albedo = albedo.rgb * albedo.rgb;
#ifdef EMISSION
    s.emission = texelFetch(f_emission, px, 0).rgb;
#else
    s.emission = vec3(0.0);
#endif
#ifdef SPECULAR
    vec4 p3 = vec4(0.0);
#ifdef LOBES_EXTRA
    p3 = texelFetch(f_lobes3, px, 0);
#endif
    s.lobes = unpack_lobes(texelFetch(f_lobes0, px, 0), texelFetch(f_lobes1, px, 0),
                           texelFetch(f_lobes2, px, 0), p3, albedo.w);
#endif
    return s;
}
#endif

// -- the writers (gbuffer.frag; FILM_SAMPLE: a film sample) ------------------------------------
#ifdef GBUFFER_WRITER
#ifdef FILM_SAMPLE
layout(location = 0) out vec2 out_geometry;
layout(location = 1) out vec4 out_albedo;  // sqrt(albedo)
#define FIRST_EXTRA 2
#else
layout(location = 0) out vec4 out_position;  // xyz world, w = planar view depth
layout(location = 1) out vec4 out_normal;    // xyz world, w = 1 on geometry
layout(location = 2) out vec4 out_albedo;
#define FIRST_EXTRA 3
#endif
// After the first two (samples) or three (centres): the lobes, then the emission. GLSL 4.1
// wants literal locations, hence the cases.
#if defined(FILM_SAMPLE) && defined(SPECULAR)
layout(location = 2) out vec4 out_lobes0;
layout(location = 3) out vec4 out_lobes1;
layout(location = 4) out vec4 out_lobes2;
#elif defined(SPECULAR)
layout(location = 3) out vec4 out_lobes0;
layout(location = 4) out vec4 out_lobes1;
layout(location = 5) out vec4 out_lobes2;
#endif
#if defined(SPECULAR) && defined(LOBES_EXTRA) && defined(FILM_SAMPLE)
layout(location = 5) out vec4 out_lobes3;
#elif defined(SPECULAR) && defined(LOBES_EXTRA)
layout(location = 6) out vec4 out_lobes3;
#endif
#ifdef EMISSION  // only when a material emits (or lobes reflect the world): the last target
#if !defined(SPECULAR)
layout(location = FIRST_EXTRA) out vec4 out_emission;
#elif defined(FILM_SAMPLE) && defined(LOBES_EXTRA)
layout(location = 6) out vec4 out_emission;
#elif defined(FILM_SAMPLE)
layout(location = 5) out vec4 out_emission;
#elif defined(LOBES_EXTRA)
layout(location = 7) out vec4 out_emission;
#else
layout(location = 6) out vec4 out_emission;
#endif
#endif

void write_sample(SurfaceSample s) {
    float coat_eta = 1.0;
#ifdef SPECULAR
    vec4 p3;
    pack_lobes(s.lobes, out_lobes0, out_lobes1, out_lobes2, p3);
#ifdef LOBES_EXTRA
    out_lobes3 = p3;
#endif
#ifdef COAT
    coat_eta = s.lobes.coat_eta;
#endif
#endif
#ifdef FILM_SAMPLE
    out_geometry = vec2(max(s.depth, 1e-30), pack_normal(s.normal));
    out_albedo = vec4(sqrt(clamp(s.albedo, 0.0, 1.0)), coat_eta);
#else
    out_position = vec4(s.position, s.depth);
    out_normal = vec4(s.normal, surface_code(s.normal, s.surface_normal));
    out_albedo = vec4(s.albedo, coat_eta);
#endif
#ifdef EMISSION
    out_emission = vec4(s.emission, 1.0);
#endif
}
#endif
#endif
