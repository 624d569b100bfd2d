// The light's map with each texel's coverage (light_maps.RSM_COVERAGE): the texel keeps the
// surface its centre lands on (position, area: light_view.frag's plain draw), but its flux
// and normal come from the points of that surface inside it, the centre and the samples of
// a multisample draw of the normals, each point 1 / (SAMPLES + 1) of the texel.
// A point on another surface (its normal 87 degrees or more off the centre's: COVER_COS)
// goes to the neighbouring texels whose centres are on its surface, shared among them. So a faceted
// pole's silhouette texel emits the mean normal of the facets it covers, and the pole's
// whole cross-section, at every phase of the map against it; the centre alone gave one
// facet a row the cross-section of two (4.2x its own on shadow shapes' 236 degree facet)
// and the pole two or three whole texels a row (0.72-1.10x; docs/design.md "The pole's
// edge texels with their coverage"). A crease's two faces (90 degrees) stay apart:
// each face takes its own share.
#include "normal_spread.glsl"
uniform sampler2D u_normal;  // the plain draw's (at the texel centre)
uniform sampler2D u_flux;
uniform sampler2DMS u_ms_normal;  // the multisample draw's
#ifndef INSIDE_COS  // normals this alike are one normal (a plane's rounding)
#define INSIDE_COS 0.99999
#endif
#ifndef COVER_COS
#define COVER_COS 0.05
#endif

const ivec2 NEIGHBOURS[4] = ivec2[4](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));

layout(location = 0) out vec4 out_normal;  // (the positions stay the plain draw's)
layout(location = 1) out vec4 out_flux;

// Whether a point of normal n lies on the surface of a texel's centre of normal c: their
// normals less than 87 degrees apart (a faceted pole's are; a crease's, 90 degrees, and a
// pole's against the floor's are not).
bool same_surface(vec4 n, vec4 c) {
    return n.w > 0.0 && c.w > 0.0 && dot(n.xyz, c.xyz) > COVER_COS;
}

// How many of texel u's 4 neighbours have their centre on the surface of a point (n).
float claimants(ivec2 u, vec4 n, int size) {
    float k = 0.0;
    for (int j = 0; j < 4; ++j) {
        ivec2 v = u + NEIGHBOURS[j];
        if (all(greaterThanEqual(v, ivec2(0))) && all(lessThan(v, ivec2(size)))
            && same_surface(n, texelFetch(u_normal, v, 0))) k += 1.0;
    }
    return k;
}

void main() {
    ivec2 c = ivec2(gl_FragCoord.xy);
    int size = textureSize(u_normal, 0).x;
    vec4 n4 = texelFetch(u_normal, c, 0);
    vec4 f4 = texelFetch(u_flux, c, 0);
    out_normal = n4;
    out_flux = f4;
    if (n4.w == 0.0) {  // no surface at the centre: its points go to the neighbours'
        out_normal = out_flux = vec4(0.0);
        return;
    }
    // Inside a surface of one normal (each neighbour's centre on it too), the texel as drawn:
    // the multisample draw is read only along silhouettes, creases and curved surfaces.
    bool inside = true;
    for (int j = 0; j < 4; ++j) {
        ivec2 u = clamp(c + NEIGHBOURS[j], ivec2(0), ivec2(size - 1));
        vec4 nu = texelFetch(u_normal, u, 0);
        inside = inside && nu.w > 0.0 && dot(nu.xyz, n4.xyz) > INSIDE_COS;
    }
    if (inside) return;
    // Each point weighs the same (the sun's or a spot's texels take the same flux on any
    // surface, for the same colour): the centre's, or a claimed point's texel's, flux.
    float points = 1.0;  // the centre is one of them
    vec3 normal = n4.xyz;
    for (int s = 0; s < SAMPLES; ++s) {  // the centre's surface inside the texel
        vec4 n = texelFetch(u_ms_normal, c, s);
        if (same_surface(n, n4)) {
            normal += n.xyz;
        } else if (n.w == 0.0 || claimants(c, n, size) > 0.0) {
            continue;  // nothing there, or a neighbour's surface (it takes the point)
        } else {  // a surface no neighbour's centre is on: the point stays here
            normal += n4.xyz;
        }
        points += 1.0;
    }
    for (int j = 0; j < 4; ++j) {  // its points in the neighbours whose centres are elsewhere
        ivec2 u = c + NEIGHBOURS[j];
        if (any(lessThan(u, ivec2(0))) || any(greaterThanEqual(u, ivec2(size)))) continue;
        vec4 nu = texelFetch(u_normal, u, 0);
        for (int s = 0; s < SAMPLES; ++s) {
            vec4 n = texelFetch(u_ms_normal, u, s);
            if (same_surface(n, nu) || !same_surface(n, n4)) continue;
            float share = 1.0 / claimants(u, n, size);
            points += share;
            normal += share * n.xyz;
        }
    }
    if (points == float(SAMPLES + 1) && normal == float(SAMPLES + 1) * n4.xyz) return;
    out_flux = vec4(f4.rgb * (points / float(SAMPLES + 1)), 0.0);
    vec3 mean = normal / points;
    float L = length(mean);
    if (L >= 1.0 - 1e-5) {
        out_normal = vec4(mean / L, 1.0);
        return;
    }
    // the mean's spread, coded as rsm_reduce.frag codes a cluster's
    float a = wrap_of(L);
    float scale = 1.0 / ((1.0 + a) * (1.0 + a));
    out_normal = vec4(mean * (scale / max(L, 1e-12)), 1.0 + a * scale);
}
