// indirect.frag's global samples (but the light tree's, light_tree_samples.glsl): R2 points
// n_local + 1 ... over the global level, uniformly, or with OFF_PLANE for a receiver on
// the dominant plane over the listed cells off it (off_plane.glsl). Included after
// local_samples.glsl.
void uniform_samples(vec2 shift) {
    // Global samples, uniform over the map: R2 points n_local + 1 ...
    vec2 xi = fract(shift + 0.5 + float(n_local) * R2);
    for (int k = 0; k < PASS_FIRST; ++k) xi = fract(xi + R2);
    float global_share = (u_global_map_size * u_global_map_size) / texels;  // per fine texel
    int i = n_local + PASS_FIRST;
    GROUP_RUNS(u_samples)
    for (; i < RUN_STOP(u_samples); i += PASS_STEP, xi = r2_steps(xi, PASS_STEP - 1)) {
        COUNT_IN_RUN();
        xi = fract(xi + R2);
#ifdef CUBE
        int g = min(int(xi.x * 6.0), 5);
        vec2 s = vec2(fract(xi.x * 6.0), xi.y) * 2.0 - 1.0;
        vec3 d = s.x * face_ds(g) + s.y * face_dt(g) + face_d0(g);
        vec4 np = texture(rsm_global_normal, d);
        if (np.w == 0.0) continue;
        float p_local = local_density(d);
        vec4 xp = texture(rsm_global_position, d);
        vec3 light = texel_light(xp, np, texture(rsm_global_flux, d).rgb, false);
#else
        ivec2 t = ivec2(xi * u_global_map_size);
        vec4 np = texelFetch(rsm_global_normal, t, 0);
        if (np.w == 0.0) continue;
        float p_local = local_density(xi);
        vec4 xp = texelFetch(rsm_global_position, t, 0);
        vec3 light = texel_light(xp, np, texelFetch(rsm_global_flux, t, 0).rgb, false);
#endif
        add_sample(global_share * light / (float(n_local) * p_local + n_global * p_global),
                   xp.xyz, np.xyz);
    }
    GROUP_RUNS_END
}

#ifdef OFF_PLANE
// The same R2 points for a receiver on the plane: point xi's first coordinate picks entry
// floor(xi.x u_off_count) of the list of lit cells off the plane, its fraction and xi.y the
// place within the cell, read from the bounce map (as the local samples' near stratum
// is, with their near field, as the light tree's samples read it: the sum a floor receives
// is mostly a small object's near field). Per texel of the bounce map the
// density is p_off (the cell's r^2 fine texels, r = the levels' edges' ratio). A pass's
// samples are still those i of the frame's with i % modulus == residue.
#ifdef OFF_PLANE_COARSE  // off_plane.FINE off: the global level, its on-axis near field
#define OFF_NORMAL rsm_global_normal
#define OFF_POSITION rsm_global_position
#define OFF_FLUX rsm_global_flux
#define OFF_EDGE u_global_map_size
#define OFF_NEAR false
#define OFF_SHARE ((u_global_map_size * u_global_map_size) / texels)  // per fine texel
#else
#define OFF_NORMAL rsm_local_normal
#define OFF_POSITION rsm_local_position
#define OFF_FLUX rsm_local_flux
#define OFF_EDGE u_local_map_size
#define OFF_NEAR true
#define OFF_SHARE 1.0
#endif
void off_plane_samples(vec2 shift) {
    if (u_off_count == 0) return;  // nothing off the plane is lit: the sum is the local one
    vec2 xi = fract(shift + 0.5 + float(n_local) * R2);
    for (int k = 0; k < PASS_FIRST; ++k) xi = fract(xi + R2);
    float count = float(u_off_count);
    for (int i = n_local + PASS_FIRST; i < u_samples; i += PASS_STEP,
                                                        xi = r2_steps(xi, PASS_STEP - 1)) {
#ifdef OFF_PLANE_MARCH_STRIDE  // groups OFF_PLANE_MARCH_STRIDE times as long: fewer marches
        if ((i & (OFF_PLANE_MARCH_STRIDE - 1)) == 0) { COUNT_FOR_MARCH(); }  // a power of two
#else
        COUNT_FOR_MARCH();
#endif
        xi = fract(xi + R2);
        float pick = xi.x * count;
        int k = min(int(pick), u_off_count - 1);
        vec4 entry = texelFetch(u_off_list, ivec2(k & ((1 << OFF_LIST_SHIFT) - 1),
                                                  k >> OFF_LIST_SHIFT), 0);
        vec2 cell = (entry.xy + vec2(fract(pick), xi.y)) / u_global_map_size;
#ifdef CUBE
        int g = int(entry.z);
        vec2 s = cell * 2.0 - 1.0;
        vec3 d = s.x * face_ds(g) + s.y * face_dt(g) + face_d0(g);
        vec4 np = texture(OFF_NORMAL, d);
        if (np.w == 0.0) continue;
        float p_local = local_density(d);
        vec4 xp = texture(OFF_POSITION, d);
        vec3 light = texel_light(xp, np, texture(OFF_FLUX, d).rgb, OFF_NEAR);
#else
        ivec2 t = ivec2(cell * OFF_EDGE);
        vec4 np = texelFetch(OFF_NORMAL, t, 0);
        if (np.w == 0.0) continue;
        float p_local = local_density(cell);
        vec4 xp = texelFetch(OFF_POSITION, t, 0);
        vec4 flux = texelFetch(OFF_FLUX, t, 0);
#if defined(OTHER_EACH_SAMPLE) && !defined(OFF_PLANE_COARSE)
        vec3 light = other_layer_light(xp, np, flux, t, OFF_NEAR);
#else
        vec3 light = texel_light(xp, np, flux.rgb, OFF_NEAR);
#endif
#if defined(NEAR_BLOCK) && !defined(OFF_PLANE_COARSE)
        light *= 1.0 - near_weight(t, np, flux.a);  // as in local_sample
#endif
#endif
        add_sample(OFF_SHARE * light / (float(n_local) * p_local + n_global * p_off), xp.xyz,
                   np.xyz);
    }
}
#endif
