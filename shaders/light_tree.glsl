// indirect.frag's global samples with LIGHT_TREE: drawn over the clusters of light_tree.frag
// in proportion to a bound of each cluster's light at the receiver, rather than uniformly,
// so that on a floor lit only by the objects standing on it (whose own clusters send it
// nothing) the samples land on the objects. Each cluster's share is
//     P_c = (1 - u_tree_mix) W_c / sum W + u_tree_mix / (clusters)
// (the uniform part keeps every texel's density above zero, whatever the bound), the
// samples' cluster stratified over the shares' CDF, uniform over the cluster's texels
// within it. Both the global and the local samples' balance heuristic read the density
// global_density() of the texel they hit, so the sum stays unbiased.
// Included after x and n are declared, before local_samples.glsl (which reads
// GLOBAL_DENSITY); the samples themselves are light_tree_samples.glsl.
#ifndef LIGHT_TREE
#ifndef OFF_PLANE  // the uniform global set (OFF_PLANE: off_plane.glsl's)
#define GLOBAL_DENSITY(where) p_global
#endif
#else
#define TREE_NEAR 0.5  // the bound's distance: sqrt(d^2 + (TREE_NEAR R)^2)
#define MAX_CLUSTERS 96  // 8 x 8 on a 2D map, 4 x 4 on each of a cube map's faces
uniform sampler2D u_tree_position;  // light_tree.frag's outputs
uniform sampler2D u_tree_normal;
uniform sampler2D u_tree_flux;
uniform int u_tree_edge;     // C: clusters per map (or face) edge, a power of two
uniform int u_tree_log2;     // log2 C
uniform int u_tree_count;    // clusters in all: C^2, or 6 C^2
uniform float u_tree_mix;    // the uniform part of the shares
uniform float u_tree_span;   // global-level texels per cluster edge
float tree_share[MAX_CLUSTERS];
float cluster_density;  // the density of the global samples per fine texel, over P_c

// W_c: the cluster's flux times a bound-like estimate of its members' form factor at x:
// both cosines bounded over the members' sphere (radius R), slab and normal cone (zero
// for a flat cluster and a receiver in its plane), each at most the distance, which is
// sqrt(d^2 + (R/2)^2) from the cluster's mean (not the nearest member's d - R: that put
// most samples on the clusters next to x, which the local samples serve).
float cluster_bound(int c) {
    // C is a power of two: shifts and masks, not integer divisions (which llvmpipe does
    // lane by lane)
    ivec2 t = ivec2(((c >> (2 * u_tree_log2)) << u_tree_log2) + (c & (u_tree_edge - 1)),
                    (c >> u_tree_log2) & (u_tree_edge - 1));
    vec4 fs = texelFetch(u_tree_flux, t, 0);
    if (fs.x <= 0.0) return 0.0;
    vec4 pr = texelFetch(u_tree_position, t, 0);
    vec4 nc = texelFetch(u_tree_normal, t, 0);
    vec3 v = x - pr.xyz;
    float d = length(v) + 1e-30;
    float R = pr.w;
    float cos_v = dot(nc.xyz, v) / d;
    float sin_cone = sqrt(max(1.0 - nc.w * nc.w, 0.0));
    // cos(max(angle(n_c, v) - cone, 0))
    float cos_e = cos_v >= nc.w ? 1.0
                : cos_v * nc.w + sqrt(max(1.0 - cos_v * cos_v, 0.0)) * sin_cone;
    float emit = max(d * cos_e, 0.0) + fs.y + sin_cone * R + fs.z * (d + R);
    float nn = dot(n, nc.xyz);
    float receive = max(-dot(n, v) + abs(nn) * fs.y + sqrt(max(1.0 - nn * nn, 0.0)) * R, 0.0);
    float near = sqrt(d * d + TREE_NEAR * TREE_NEAR * R * R);
    float a = fs.w / PI;
    float k = min(emit, near) * min(receive, near) / (near * near * (near * near + a));
    return fs.x * k;
}

void tree_shares(float texels) {
    float total = 0.0;
    for (int c = 0; c < u_tree_count; ++c) {
        tree_share[c] = cluster_bound(c);
        total += tree_share[c];
    }
    float uniform_part = 1.0 / float(u_tree_count);
    float scale = total > 0.0 ? (1.0 - u_tree_mix) / total : 0.0;
    float floor_part = total > 0.0 ? u_tree_mix * uniform_part : uniform_part;
    for (int c = 0; c < u_tree_count; ++c) tree_share[c] = tree_share[c] * scale + floor_part;
    // P_c over its fine texels: span^2 global texels, each (texels / edge^2) fine ones
    cluster_density = 1.0 / (u_tree_span * u_tree_span * texels / (u_global_map_size * u_global_map_size));
}

#ifdef CUBE
// The cluster of direction d: its face's, the block its face coordinates fall in.
int cluster_of(vec3 d) {
    int f = cube_face(d);
    vec2 s = vec2(dot(d, face_ds(f)), dot(d, face_dt(f))) / abs(dot(d, face_d0(f)));
    ivec2 b = clamp(ivec2((s * 0.5 + 0.5) * float(u_tree_edge)), ivec2(0), ivec2(u_tree_edge - 1));
    return f * u_tree_edge * u_tree_edge + b.y * u_tree_edge + b.x;
}
#define GLOBAL_DENSITY(where) (tree_share[cluster_of(where)] * cluster_density)
#else
int cluster_of(vec2 uv) {
    ivec2 b = clamp(ivec2(uv * float(u_tree_edge)), ivec2(0), ivec2(u_tree_edge - 1));
    return b.y * u_tree_edge + b.x;
}
#define GLOBAL_DENSITY(where) (tree_share[cluster_of(where)] * cluster_density)
#endif

#endif
