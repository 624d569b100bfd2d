// indirect.frag's global samples with LIGHT_TREE (light_tree.glsl), after local_samples.glsl.
// The global samples n_local ... u_samples - 1 (those of the pass), sample j's cluster the
// one whose CDF interval holds (j + u) / n_global, its place in the cluster R2 point j + 1.
void tree_samples(vec2 shift) {
    vec2 xi = fract(shift + 0.5 + float(n_local) * R2);
    for (int k = 0; k < PASS_FIRST; ++k) xi = fract(xi + R2);
    float u = fract(dot(shift, vec2(GOLDEN, 1.0)) + 0.5);
    float global_share = (u_global_map_size * u_global_map_size) / texels;  // per fine texel
    int c = 0;
    float cdf = tree_share[0];
    for (int i = n_local + PASS_FIRST; i < u_samples; i += PASS_STEP,
                                                        xi = r2_steps(xi, PASS_STEP - 1)) {
        COUNT_FOR_MARCH();
        xi = fract(xi + R2);
        float target = (float(i - n_local) + u) / n_global;
        while (target >= cdf && c < u_tree_count - 1) cdf += tree_share[++c];
        int per_face = u_tree_edge * u_tree_edge, r = c % per_face;
        vec2 s = (vec2(r % u_tree_edge, r / u_tree_edge) + xi) / float(u_tree_edge);
#ifdef CUBE
        int g = c / per_face;
        s = s * 2.0 - 1.0;
        vec3 d = s.x * face_ds(g) + s.y * face_dt(g) + face_d0(g);
        vec4 np = texture(rsm_global_normal, d);
        if (np.w == 0.0) continue;
        float p_local = 0.0;
        float h = dot(d, d0);
        if (n_local > 0 && h > 0.0) {
            vec3 dh = d / h;
            float rr = length(vec2(dot(dh, ds), dot(dh, dt)) - st0);
            vec3 a = abs(dh);
            float m = max(a.x, max(a.y, a.z));
            if (rr <= r_max)
                p_local = texel_width * texel_width * m * m * m
                        / (2.0 * PI * max(rr, 1e-12) * r_max);
        }
        vec4 xp = texture(rsm_global_position, d);
        vec3 light = texel_light(xp, np, texture(rsm_global_flux, d).rgb);
#else
        ivec2 t = ivec2(s * u_global_map_size);
        vec4 np = texelFetch(rsm_global_normal, t, 0);
        if (np.w == 0.0) continue;
        float rr = length(s - uv0);
        float p_local = (n_local > 0 && rr <= r_max)
            ? 1.0 / (texels * 2.0 * PI * max(rr, 1e-12) * r_max) : 0.0;
        vec4 xp = texelFetch(rsm_global_position, t, 0);
        vec3 light = texel_light(xp, np, texelFetch(rsm_global_flux, t, 0).rgb);
#endif
        add_sample(global_share * light
                   / (float(n_local) * p_local + n_global * tree_share[c] * cluster_density),
                   xp.xyz, np.xyz);
    }
}
