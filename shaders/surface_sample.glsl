// One surface sample of the camera's G-buffer: what gbuffer.frag packs and the direct and
// composite passes unpack. A material attribute is added here once, for every pass that
// reads the G-buffer (and every sample of a pixel). Attachments (gbuffer.py GBUFFER_LAYOUT):
//   g_position  xyz world, w planar view depth
//   g_normal    xyz world (facing the viewer), w 1 on geometry, 0 on the background
//   g_albedo    rgb the diffuse closure's weight (the base colour times what metal, coat and
//               specular leave of it), w the coat's IOR with COAT (else 1)
//   SPECULAR:   g_lobes0 (k0, roughness), g_lobes1 (q, eta), g_lobes2 (t, coat weight)
//   METAL_TINT or COAT: g_lobes3 (k3, coat roughness)            (lobes.glsl's Lobes)
#ifndef SURFACE_SAMPLE_GLSL
#define SURFACE_SAMPLE_GLSL
#if defined(METAL_TINT) || defined(COAT)
#define LOBES_EXTRA
#endif
#ifdef SPECULAR
#include "lobes.glsl"
#endif

struct SurfaceSample {
    vec3 position;
    vec3 normal;
    vec3 diffuse;  // the diffuse closure's weight
#ifdef SPECULAR
    Lobes lobes;
#endif
};

#ifdef SPECULAR
// The lobes as the G-buffer's half floats hold them.
void pack_lobes(Lobes l, out vec4 p0, out vec4 p1, out vec4 p2, out vec4 p3, out float coat_eta) {
    p0 = vec4(l.k0, l.roughness);
    p1 = vec4(l.q, l.eta);
    p2 = vec4(l.t, l.coat_weight);
    p3 = vec4(l.k3, l.coat_roughness);
    coat_eta = l.coat_eta;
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

#ifndef GBUFFER_WRITE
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

// The sample of G-buffer pixel px; false on the background.
bool read_surface_sample(ivec2 px, out SurfaceSample s) {
    vec4 n4 = texelFetch(g_normal, px, 0);
    s.normal = n4.xyz;
    s.position = texelFetch(g_position, px, 0).xyz;
    vec4 albedo = texelFetch(g_albedo, px, 0);
    s.diffuse = albedo.rgb;
#ifdef SPECULAR
    vec4 p3 = vec4(0.0, 0.0, 0.0, 0.0);
#ifdef LOBES_EXTRA
    p3 = texelFetch(g_lobes3, px, 0);
#endif
    s.lobes = unpack_lobes(texelFetch(g_lobes0, px, 0), texelFetch(g_lobes1, px, 0),
                           texelFetch(g_lobes2, px, 0), p3, albedo.w);
#endif
    return n4.w != 0.0;
}
#endif

// Unit direction from a surface point to the viewer.
uniform vec3 u_camera_pos;
uniform vec3 u_camera_forward;
uniform bool u_ortho;

vec3 view_direction(vec3 x) {
    return u_ortho ? -u_camera_forward : normalize(u_camera_pos - x);
}
#endif
