// The same-surface test that the interpolation mask and the denoise share: a G-buffer
// sample at offset delta from a pixel's point x, with normal nq, lies on x's surface
// (normal n) when the normals are within about 26 degrees and the sample lies within
// `tolerance` of x's tangent plane. Both take half the spacing of their grid at x. They
// compare the smooth normals where normal or bump maps perturb the shading ones
// (tested_normal): a bumpy floor is one surface to the bounce, as it is lit as one.
#include "normal_code.glsl"
uniform float u_footprint;  // world size of one G-buffer pixel at depth 1 (perspective)
uniform bool u_ortho;       // then u_footprint is the pixel size itself

// A program may set its own before including this (interpolation_mask.frag does).
#ifndef SAME_SURFACE_COS
#define SAME_SURFACE_COS 0.9
#endif
// The interpolation's own, tighter test of the grid samples' normals: the mask's
// (interpolation_mask.frag) and the film samples' own bounce's (composite.frag), which
// must agree, or the film's samples blend what the mask lists.
#ifndef INTERPOLATION_COS  // scripts/bench_indirect.py sets the old 0.9
#define INTERPOLATION_COS 0.985
#endif

// World size of one G-buffer pixel at view depth `depth`.
float pixel_size(float depth) {
    return u_ortho ? u_footprint : u_footprint * depth;
}

// `inclusive`: a value equal to its bound passes (the denoise), else it fails (the mask).
// The two tests differ only there, and for a NaN, which the inclusive one lets pass.
bool same_surface(vec3 nq, vec3 n, vec3 delta, float tolerance, bool inclusive) {
    float cosine = dot(nq, n);
    float height = abs(dot(delta, n));
    if (inclusive) return !(cosine < SAME_SURFACE_COS || height > tolerance);
    return cosine > SAME_SURFACE_COS && height < tolerance;
}
