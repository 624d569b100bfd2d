// indirect.frag's global samples with LIGHT_TREE (light_tree.glsl), after local_samples.glsl.
#ifdef LIGHT_TREE
// The global samples n_local ... u_samples - 1 (those of the pass), sample j's cluster the
// one whose CDF interval holds (j + u) / n_global, its place in the cluster R2 point j + 1.
// u must not depend on the pixel's shift: the R2 points are shift + constants, so a u
// from the shift would tie each sample's place within its cluster to the cluster drawn
// (a bias of -12% on shadow_shapes' bounce); it is a hash of the pixel instead.
float pixel_hash(ivec2 p) {
    uint h = uint(p.x) * 0x8da6b343u ^ uint(p.y) * 0xd8163841u;
    h = (h ^ (h >> 16)) * 0x7feb352du;
    h = (h ^ (h >> 15)) * 0x846ca68bu;
    return float((h ^ (h >> 16)) >> 8) * (1.0 / 16777216.0);
}

void tree_samples(vec2 shift, ivec2 pixel) {
    vec2 xi = fract(shift + 0.5 + float(n_local) * R2);
    for (int k = 0; k < PASS_FIRST; ++k) xi = fract(xi + R2);
    float u = pixel_hash(pixel);
    float inv_global = 1.0 / n_global;
#ifdef TREE_FINE
    float global_share = 1.0;
#define TREE_MAP_EDGE u_local_map_size
#define TREE_POSITION rsm_local_position
#define TREE_NORMAL rsm_local_normal
#define TREE_FLUX rsm_local_flux
#else
    float global_share = (u_global_map_size * u_global_map_size) / texels;  // per fine texel
#define TREE_MAP_EDGE u_global_map_size
#define TREE_POSITION rsm_global_position
#define TREE_NORMAL rsm_global_normal
#define TREE_FLUX rsm_global_flux
#endif
    int c = 0;
    float cdf = tree_share[0];
    for (int i = n_local + PASS_FIRST; i < u_samples; i += PASS_STEP,
                                                        xi = r2_steps(xi, PASS_STEP - 1)) {
        COUNT_FOR_MARCH();
        xi = fract(xi + R2);
        float target = (float(i - n_local) + u) * inv_global;
        while (target >= cdf && c < u_tree_count - 1) cdf += tree_share[++c];
        vec2 s = (vec2(c & (u_tree_edge - 1), (c >> u_tree_log2) & (u_tree_edge - 1)) + xi)
               / float(u_tree_edge);
#ifdef CUBE
        int g = c >> (2 * u_tree_log2);
        s = s * 2.0 - 1.0;
        vec3 d = s.x * face_ds(g) + s.y * face_dt(g) + face_d0(g);
        vec4 np = texture(TREE_NORMAL, d);
        if (np.w == 0.0) continue;
        float p_local = local_density(d);
        vec4 xp = texture(TREE_POSITION, d);
        vec3 light = texel_light(xp, np, texture(TREE_FLUX, d).rgb, false);
#else
        ivec2 t = ivec2(s * TREE_MAP_EDGE);
        vec4 np = texelFetch(TREE_NORMAL, t, 0);
        if (np.w == 0.0) continue;
        float p_local = local_density(s);
        vec4 xp = texelFetch(TREE_POSITION, t, 0);
        vec4 flux = texelFetch(TREE_FLUX, t, 0);
        vec3 light = texel_light(xp, np, flux.rgb, false);
#if defined(NEAR_BLOCK) && defined(TREE_FINE)
        light *= 1.0 - near_weight(t, np, flux.a);  // as in local_sample
#endif
#endif
        add_sample(global_share * light
                   / (float(n_local) * p_local + n_global * tree_share[c] * cluster_density),
                   xp.xyz, np.xyz);
    }
}
#endif
