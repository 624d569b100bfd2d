// A marched segment's visibility: the voxel march (voxel_trace.glsl), and with
// SCREEN_CONTACT the part of the segment next to the receiver that the march cannot see
// tested against the G-buffer. The march starts a push off the surface, skips its first
// voxels and takes a run of set voxels around its start as the receiver's own, so an
// occluder within a voxel or two of the receiver (a crease, the gap round Suzanne's eyes)
// is open to it. The contact test projects CONTACT_TAPS points of the first u_contact_reach
// metres of the segment from x (never past its end) into the camera's G-buffer and counts
// the segment blocked where one lies under the tangent plane of the surface seen there by
// more than u_contact_bias (0: any depth under it) and behind that surface along the view
// by at most u_contact_thickness (docs/design.md "The contact test on screen"). indirect.py
// runs it at the listed pixels (edges, creases), on the grid and in a dense gather; a pixel
// runs it only where crease_near finds a surface that rises more than u_crease_bias above
// its tangent plane and so could block (most edges are convex).
#include "voxel_trace.glsl"
#ifdef SCREEN_CONTACT
#ifndef CONTACT_TAPS
#define CONTACT_TAPS 3
#endif
uniform float u_contact_reach;  // metres of the segment from x tested on screen
uniform float u_contact_bias;   // metres under the seen surface's plane that count ...
uniform float u_crease_bias;    // metres above x's tangent plane that make a crease
uniform float u_contact_thickness;  // ... up to this far (EEVEE's "thickness")
uniform bool u_camera_ortho;

float contact_visibility(vec3 x, vec3 end) {
    // Not past the segment's end (pushed off the texel's surface): beyond it lies the
    // texel's own surface.
    float len = length(end - x);
    vec3 dir = (end - x) / len;
    float reach = min(u_contact_reach, len);
    vec2 size = vec2(textureSize(g_position, 0));
    for (int k = 1; k <= CONTACT_TAPS; ++k) {
        vec3 p = x + (reach * float(k) / float(CONTACT_TAPS)) * dir;
        vec4 clip = u_camera_view_proj * vec4(p, 1.0);
        if (clip.w <= 0.0) continue;
        vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        ivec2 q = ivec2(uv * size);
        vec4 nq = texelFetch(g_normal, q, 0);
        if (nq.w <= 0.0) continue;  // background
        // p under the seen surface's plane, and behind it along the view by at most the
        // thickness; a surface seen edge-on (a silhouette's) does not count.
        vec3 view = u_camera_ortho ? u_camera_forward : normalize(p - u_camera_pos);
        if (-dot(view, nq.xyz) < 0.1) continue;
        vec3 seen = texelFetch(g_position, q, 0).xyz;
        float along = dot(p - seen, u_camera_forward);
        if (dot(seen - p, nq.xyz) > u_contact_bias && along > 0.0 && along < u_contact_thickness)
            return 0.0;
    }
    return 1.0;
}

// Whether anything can block the segments' starts on screen: a surface seen within 2 reaches
// of x that rises above x's tangent plane (a crease's other side, a socket's eyeball), looked
// for at CREASE_TAPS points of the ring of one reach round x in that plane. On a flat or
// convex surface nothing does, and the pixel's segments skip the test.
#ifndef CREASE_TAPS
#define CREASE_TAPS 8
#endif
int crease = -1;  // unknown yet, then 0 or 1 for the pixel

bool crease_near(vec3 x, vec3 n) {
    vec3 t1 = normalize(cross(n, abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0)));
    vec3 t2 = cross(n, t1);
    // Points map linearly to clip space: x's once, the ring's two axes once.
    vec4 clip_o = u_camera_view_proj * vec4(x, 1.0);
    vec4 clip_1 = u_camera_view_proj * vec4(u_contact_reach * t1, 0.0);
    vec4 clip_2 = u_camera_view_proj * vec4(u_contact_reach * t2, 0.0);
    vec2 size = vec2(textureSize(g_position, 0));
    float reach2 = 4.0 * u_contact_reach * u_contact_reach;
    for (int k = 0; k < CREASE_TAPS; ++k) {
        float a = 6.2831853 * float(k) / float(CREASE_TAPS);
        vec4 clip = clip_o + cos(a) * clip_1 + sin(a) * clip_2;
        if (clip.w <= 0.0) continue;
        vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        ivec2 q = ivec2(uv * size);
        vec3 y = texelFetch(g_position, q, 0).xyz - x;
        if (dot(y, n) > u_crease_bias && dot(y, y) < reach2
            && texelFetch(g_normal, q, 0).w > 0.0)  // not the background
            return true;
    }
    return false;
}
#endif

float segment_visibility(vec3 x, vec3 start, vec3 end, float skip) {
    float v = voxel_visibility(start, end, skip);
#ifdef SCREEN_CONTACT
    if (v > 0.0 && crease != 0) {
        if (crease < 0) crease = crease_near(x, normalize(start - x)) ? 1 : 0;
        if (crease > 0) v = contact_visibility(x, end);
    }
#endif
    return v;
}
