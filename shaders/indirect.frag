// One-bounce irradiance from one light's reflective shadow map (Dachsbacher & Stamminger
// 2005), added to the target. Each target pixel gathers for one G-buffer pixel: on a
// coarse grid (every u_scale-th pixel), or, with PIXEL_LIST, for the pixel named in a
// compact list (the pixels the interpolation could not serve), so the pass runs densely.
//
// Each RSM texel is a small Lambertian emitter of flux F_p, normal n_p, area A_p. Its
// irradiance at x with normal n is F_p/pi * cos_p * cos / d^2. The 1/d^4 singularity is
// regularised as a disc of the texel's area would be: 1/(d^2 (d^2 + A_p/pi)), which is the
// exact on-axis disc form factor and leaves the far field unchanged to O(A_p/d^2).
//
// Two sample sets, combined with the balance heuristic so the sum is an unbiased estimate
// of the exhaustive sum over every texel of the map:
// - local: the paper's polar pattern around x's projection, r = r_max * xi1,
//   phi = 2 pi xi2, whose density per unit map area is 1 / (2 pi r r_max) (so the paper's
//   xi1^2 weights are biased; the estimator below uses the true density);
// - global: uniform over the whole map (all 6 faces for a cube), which reaches texels far
//   from the projection, such as a sunlit floor seen from the ceiling, and serves points
//   that do not project into the map at all.
// Each sample counts f / (n_local p_local + n_global p_global), with p per texel.
#include "lights.glsl"

uniform sampler2D g_position;
uniform sampler2D g_normal;

// Screen-space indirect occlusion (the RSM itself has none): a sample's light counts as
// blocked when a point of the segment to its texel lies behind the surface the camera sees
// there, by less than u_occlusion_thickness metres (EEVEE's "thickness" idea). Points off
// screen, behind the camera or over the background count as open.
#define OCCLUSION_TAPS 2
uniform bool u_occlusion;
uniform mat4 u_camera_view_proj;
uniform vec3 u_camera_pos;
uniform vec3 u_camera_forward;
uniform float u_occlusion_thickness;
uniform sampler2D u_occlusion_depth;  // view depth, downsampled (occlusion_depth.frag)

// Points of a segment map linearly to clip space and to view depth, so the ends are
// transformed once (x's once per pixel, the texel's once per sample).
float screen_visibility(vec4 clip_x, float depth_x, vec3 xp) {
    vec2 gsize = vec2(textureSize(u_occlusion_depth, 0));
    vec4 clip_p = u_camera_view_proj * vec4(xp, 1.0);
    float depth_p = dot(xp - u_camera_pos, u_camera_forward);
    for (int k = 1; k <= OCCLUSION_TAPS; ++k) {
        float t = float(k) / float(OCCLUSION_TAPS + 1);
        vec4 clip = mix(clip_x, clip_p, t);
        if (clip.w <= 0.0) continue;
        vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        float seen = texelFetch(u_occlusion_depth, ivec2(uv * gsize), 0).r;
        if (seen >= 1e29) continue;  // background in the block
        float behind = mix(depth_x, depth_p, t) - seen;
        if (behind > 0.02 * seen && behind < u_occlusion_thickness) return 0.0;
    }
    return 1.0;
}
// One row per interleaved sample set, already shifted: xy the local polar offset
// xi1 * (sin 2 pi xi2, cos 2 pi xi2) for a unit radius (Hammersley), zw the global point in
// the unit square (R2). Rows 0-15: the 4x4 sets; rows 16-19: the 2x2 sets. Float32.
uniform sampler2D u_pattern;
uniform int u_samples;
uniform int u_local_samples;  // how many of u_samples use the local set
uniform float u_radius;       // r_max as a fraction of the map (2D) or face (cube)
uniform int u_scale;          // G-buffer pixels per target pixel
#ifdef PIXEL_LIST
uniform sampler2D u_pixel_list;  // G-buffer pixel per target pixel; x < 0: unused slot
#endif
uniform float u_map_size;     // texels per map (or face) edge
#ifdef CUBE
uniform samplerCube rsm_position;
uniform samplerCube rsm_normal;
uniform samplerCube rsm_flux;
#else
uniform sampler2D rsm_position;
uniform sampler2D rsm_normal;
uniform sampler2D rsm_flux;
uniform mat4 u_light_view_proj;
#endif

out vec4 out_irradiance;

// Each pixel takes one of the interleaved sets (4x4, or 2x2 on the coarse grid, whose
// pixels are already far apart), so neighbouring pixels use different sample sets;
// denoise.frag merges them. Deterministic: frames are bit-identical.
uniform int u_period;  // 2 or 4

int pattern_row(ivec2 p) {
    if (u_period == 2) return 16 + (p.x & 1) + 2 * (p.y & 1);
    return (p.x & 3) + 4 * (p.y & 3);
}

vec3 emitter(vec3 x, vec3 n, vec4 xp, vec3 np, vec3 flux) {
    vec3 v = x - xp.xyz;
    float d2 = dot(v, v);
    float k = max(dot(np, v), 0.0) * max(-dot(n, v), 0.0) / (d2 * (d2 + xp.w / PI) + 1e-30);
    return flux * k;
}

void main() {
#ifdef PIXEL_LIST
    vec2 listed = texelFetch(u_pixel_list, ivec2(gl_FragCoord.xy), 0).xy;
    if (listed.x < 0.0) {
        out_irradiance = vec4(0.0);
        return;
    }
    ivec2 px = ivec2(listed);
    ivec2 pattern_px = px;
#else
    ivec2 pattern_px = ivec2(gl_FragCoord.xy);
    ivec2 px = min(pattern_px * u_scale + u_scale / 2, textureSize(g_position, 0) - 1);
#endif
    vec4 n4 = texelFetch(g_normal, px, 0);
    if (n4.w == 0.0) {
        out_irradiance = vec4(0.0);
        return;
    }
    vec3 x = texelFetch(g_position, px, 0).xyz;
    vec3 n = n4.xyz;
    int row = pattern_row(pattern_px);
    vec3 sum = vec3(0.0);
    float texels = u_map_size * u_map_size;

#ifdef CUBE
    vec3 dir = x - u_light_pos;
    int f = cube_face(dir);
    vec3 ds = face_ds(f);
    vec3 dt = face_dt(f);
    vec3 d0 = face_d0(f);
    vec2 st0 = vec2(dot(dir, ds), dot(dir, dt)) / dot(dir, d0);
    float r_max = 2.0 * u_radius;  // the face spans [-1, 1]
    float texel_width = 2.0 / u_map_size;
    int n_local = u_local_samples;
    float p_global = 1.0 / (6.0 * texels);
#else
    vec4 clip = u_light_view_proj * vec4(x, 1.0);
    vec2 uv0 = clip.xy / max(clip.w, 1e-30) * 0.5 + 0.5;
    float r_max = u_radius;
    int n_local = clip.w > 0.0 ? u_local_samples : 0;
    float p_global = 1.0 / texels;
#endif
    float n_global = float(u_samples - n_local);
    vec4 clip_x = u_camera_view_proj * vec4(x, 1.0);
    float depth_x = dot(x - u_camera_pos, u_camera_forward);

    for (int i = 0; i < u_samples; ++i) {
        vec4 pattern = texelFetch(u_pattern, ivec2(i, row), 0);
        bool local = i < n_local;
        vec2 offset = r_max * pattern.xy;
        vec2 xi = pattern.zw;
#ifdef CUBE
        vec3 d;
        if (local) {
            vec2 s = st0 + offset;
            d = s.x * ds + s.y * dt + d0;
        } else {
            int g = min(int(xi.x * 6.0), 5);
            vec2 s = vec2(fract(xi.x * 6.0), xi.y) * 2.0 - 1.0;
            d = s.x * face_ds(g) + s.y * face_dt(g) + face_d0(g);
        }
        vec4 np = texture(rsm_normal, d);
        if (np.w == 0.0) continue;
        // Local density of this texel: the polar density on the home face's plane times
        // the texel's area on that plane (texel_width^2 * max|d/h|^3 off the home face).
        float p_local = 0.0;
        float h = dot(d, d0);
        if (n_local > 0 && h > 0.0) {
            vec3 dh = d / h;
            float r = length(vec2(dot(dh, ds), dot(dh, dt)) - st0);
            vec3 a = abs(dh);
            float m = max(a.x, max(a.y, a.z));
            if (r <= r_max)
                p_local = texel_width * texel_width * m * m * m / (2.0 * PI * max(r, 1e-12) * r_max);
        }
        vec4 xp = texture(rsm_position, d);
        vec3 f_x = emitter(x, n, xp, np.xyz, texture(rsm_flux, d).rgb);
#else
        vec2 uv = local ? uv0 + offset : xi;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        ivec2 t = ivec2(uv * u_map_size);
        vec4 np = texelFetch(rsm_normal, t, 0);
        if (np.w == 0.0) continue;
        float r = length(uv - uv0);
        float p_local = (n_local > 0 && r <= r_max)
            ? 1.0 / (texels * 2.0 * PI * max(r, 1e-12) * r_max) : 0.0;
        vec4 xp = texelFetch(rsm_position, t, 0);
        vec3 f_x = emitter(x, n, xp, np.xyz, texelFetch(rsm_flux, t, 0).rgb);
#endif
        if (u_occlusion && (f_x.r + f_x.g + f_x.b) > 0.0)
            f_x *= screen_visibility(clip_x, depth_x, xp.xyz);
        sum += f_x / (float(n_local) * p_local + n_global * p_global);
    }
    out_irradiance = vec4(sum / PI, 1.0);  // the emitters' 1/pi
}
