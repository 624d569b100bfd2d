// indirect.frag's near texels: the NEAR_BLOCK x NEAR_BLOCK block of the bounce map about
// x's projection (2D maps) summed exactly, each texel weighed by near_weight (1 near the
// projection, falling to 0 where the texel leaves the block, so the sum moves smoothly
// with x; 0 for a convex cluster's spread) and the samples' reads of it by 1 - that. The
// near field is then free of the samples' noise, and the block is where the near texels
// are more than points.
// A block of texels a pixel, not a test in every sample: llvmpipe runs a branch's body in
// every sample, masked (the other layer read in every sample cost the bounce 20-37% more
// instructions). What the block reads better (docs/design.md "The teeth along a block's base"):
// - OTHER_LAYER (light_maps.BOTH_LAYERS): a cluster of two layers (a wall's foot and the
//   floor) keeps its whole flux on its first layer, which the samples read as one emitter,
//   as with one layer a cluster; near the cluster that put a lit wall's light on the floor
//   at its foot or the floor's on the wall. Here each layer emits its own flux.
// - NEAR_PATCHES: a flat, whole texel near x is its patch, its cell's footprint on its
//   plane, not a point at its centre: the points' sum along a foot moved with the
//   lattice's phase. (Not the other layer, a part of its cell: with its patch too, and
//   a 4x4 block, the block cost +14% of the bounce's instructions, not +7%, for the same
//   teeth.)
// Needs near_centre, near_weight and texel_light (indirect.frag).
#ifdef NEAR_PATCHES
#include "area_lights.glsl"

// A texel's light at x per unit flux as its patch: its cell's footprint on the texel's
// plane (the map's Jacobian there), shrunk along each of the cell's axes by how far the
// texel's position (its members' mean) lies off the cell's centre, as a cell cut by an
// edge keeps the part on the texel's side; its projected solid angle (clipped to x's
// horizon) over its area. < 0 where that patch is not the texel: a spread of normals, or
// an area more than PATCH_WHOLE off the patch's (a thin pole's facets seen at a grazing
// angle, whose cell is not the facet: as patches pole_sun's bounce was .0619 off Cycles').
float texel_patch(vec4 xp, vec4 np, ivec2 t) {
    if (np.w != 1.0) return -1.0;
    mat4 m = u_light_view_proj;
    vec4 c = m * vec4(xp.xyz, 1.0);
    vec3 rw = vec3(m[0][3], m[1][3], m[2][3]);
    float h = 0.5 / c.w;
    vec2 uv = c.xy / c.w;
    vec3 ju = (vec3(m[0][0], m[1][0], m[2][0]) - uv.x * rw) * h;  // d(map uv) / dp
    vec3 jv = (vec3(m[0][1], m[1][1], m[2][1]) - uv.y * rw) * h;
    float edge = u_local_map_size;
    vec2 off = (uv * 0.5 + 0.5) * edge - (vec2(t) + 0.5);  // in half texels: twice this
    vec2 keep = max(1.0 - 2.0 * abs(off), 0.05);
    vec3 normal = normalize(np.xyz);
    vec3 a = cross(jv, normal), b = cross(normal, ju);  // along the plane: a step of u, of v
    float det = dot(ju, a) * 2.0 * edge;
    vec3 hu = a * (keep.x / det), hv = b * (keep.y / det);
    float whole = xp.w / (4.0 * length(cross(hu, hv)));  // 1: the patch is the texel
    if (!(abs(whole - 1.0) < PATCH_WHOLE)) return -1.0;
    float scale = sqrt(whole);
    return area_light_projected(x, n, xp.xyz, normal, hu * scale, hv * scale, 4) / xp.w;
}
#endif

// A texel's or layer's light at x (its patch where it is one, else its point's).
vec3 near_layer_light(vec4 xp, vec4 np, vec3 flux, ivec2 t) {
#ifdef NEAR_PATCHES
    float as_patch = texel_patch(xp, np, t);
    if (as_patch >= 0.0) return flux * as_patch;
#endif
    return texel_light(xp, np, flux, true);
}

vec3 near_texels() {
    vec3 light = vec3(0.0);
    ivec2 first = ivec2(floor(near_centre - 0.5 * float(NEAR_BLOCK) + 1.0));
    int edge = int(u_local_map_size);
    for (int k = 0; k < NEAR_BLOCK * NEAR_BLOCK; ++k) {
        ivec2 t = first + ivec2(k % NEAR_BLOCK, k / NEAR_BLOCK);
        if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, ivec2(edge)))) continue;
        vec4 np = texelFetch(rsm_local_normal, t, 0);
        vec4 flux = texelFetch(rsm_local_flux, t, 0);
        float weight = near_weight(t, np, flux.a);
        if (weight == 0.0) continue;
        vec4 xp = texelFetch(rsm_local_position, t, 0);
        vec3 own = flux.rgb;  // the first layer's own flux
        vec3 exact = vec3(0.0);
#ifdef OTHER_LAYER
        if (flux.a > 0.0) {  // another layer (lit)
            vec3 other = texelFetch(rsm_other_flux, t, 0).rgb;
            // the other's flux held in the first's (alpha 2: the first kept by chance, its
            // colour scaled to the whole flux's sum: the other's share of that sum)
            own -= flux.a > 1.5
                ? flux.rgb * (dot(other, vec3(1.0)) / max(dot(flux.rgb, vec3(1.0)), 1e-30))
                : other;
            exact = texel_light(texelFetch(rsm_other_position, t, 0),  // a part: no patch
                                texelFetch(rsm_other_normal, t, 0), other, true);
        }
#endif
        exact += near_layer_light(xp, np, own, t);
        light += weight * exact;
    }
    return light;
}
