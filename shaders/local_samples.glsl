// indirect.frag's local samples: one sample of the polar pattern around x's projection,
// read from one level of the map. Included after texel_light and add_sample.
// The receiving point's frame for the local samples, set in main.
float texels;     // texels of the bounce map (or one face)
float r_max;
int n_local;
float n_global;
float p_global;
#ifdef CUBE
vec3 ds, dt, d0;
vec2 st0;
float texel_width;
#else
vec2 uv0;
#endif

// One local sample at radius (of r_max) along direction, read from one level of the map
// (edge texels an edge; share: its texels per texel of the bounce map; other: the level is
// the bounce map, whose texels may hold a second layer and whose near texels
// near_texels.glsl sums).
void local_sample(float radius, vec2 direction, MAP position_map, MAP normal_map,
                  MAP flux_map, float edge, float share, bool other) {
    vec2 offset = (r_max * radius) * direction;
#ifdef CUBE
    vec2 s = st0 + offset;
    vec3 d = s.x * ds + s.y * dt + d0;
    vec4 np = texture(normal_map, d);
    if (np.w == 0.0) return;
    // The texel's area on the home face's plane: texel_width^2 * max|d|^3 (|d0.d| = 1).
    float m = max(max(abs(s.x), abs(s.y)), 1.0);
    float p_local = texel_width * texel_width * m * m * m / (2.0 * PI * radius * r_max * r_max);
    vec4 xp = texture(position_map, d);
    vec3 light = texel_light(xp, np, texture(flux_map, d).rgb, true);
#define LOCAL_WHERE d
#else
    vec2 uv = uv0 + offset;
    if (outside(uv)) return;
    ivec2 t = ivec2(uv * edge);
    vec4 np = texelFetch(normal_map, t, 0);
    if (np.w == 0.0) return;
    float p_local = 1.0 / (texels * 2.0 * PI * radius * r_max * r_max);
    vec4 xp = texelFetch(position_map, t, 0);
    vec4 flux = texelFetch(flux_map, t, 0);
#ifdef OTHER_EACH_SAMPLE
    vec3 light = other ? other_layer_light(xp, np, flux, t, true)
                       : texel_light(xp, np, flux.rgb, true);
#else
    vec3 light = texel_light(xp, np, flux.rgb, true);
#endif
#ifdef NEAR_BLOCK
    if (other) light *= 1.0 - near_weight(t, np, flux.a);  // near_texels.glsl sums the rest
#endif
#define LOCAL_WHERE uv
#endif
    add_sample(share * light
               / (float(n_local) * p_local + n_global * GLOBAL_DENSITY(LOCAL_WHERE)),
               xp.xyz, np.xyz);
}

// The local pattern's density at a point the global samples drew (per texel of the bounce
// map), should the pattern reach it: 0 beyond r_max or without local samples.
#ifdef CUBE
// The polar density on the home face's plane times the texel's area there
// (texel_width^2 max|d/h|^3).
float local_density(vec3 d) {
    float h = dot(d, d0);
    if (n_local == 0 || h <= 0.0) return 0.0;
    vec3 dh = d / h;
    float r = length(vec2(dot(dh, ds), dot(dh, dt)) - st0);
    if (r > r_max) return 0.0;
    vec3 a = abs(dh);
    float m = max(a.x, max(a.y, a.z));
    return texel_width * texel_width * m * m * m / (2.0 * PI * max(r, 1e-12) * r_max);
}
#else
float local_density(vec2 uv) {
    float r = length(uv - uv0);
    return (n_local > 0 && r <= r_max) ? 1.0 / (texels * 2.0 * PI * max(r, 1e-12) * r_max)
                                       : 0.0;
}
#endif
