// One-bounce irradiance from one light's reflective shadow map (Dachsbacher & Stamminger
// 2005), added to the target. Each target pixel gathers for one G-buffer pixel: on a
// coarse grid (every u_scale-th pixel), or, with PIXEL_LIST, for the pixel named in a
// compact list (the pixels the interpolation could not serve), so the pass runs densely.
//
// Each RSM texel is a small Lambertian emitter of flux F_p, normal n_p, area A_p. Its
// irradiance at x with normal n is F_p/pi * cos_p * cos / d^2, its 1/d^4 singularity
// regularised as a disc of the texel's area would be (near_field.glsl).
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

#include "screen_occlusion.glsl"

#include "march_groups.glsl"
#if !defined(VOXELS) && defined(VISIBILITY_OUTPUT)
layout(location = 1) out vec4 out_visibility;
#endif

// The sample sets, computed here rather than read from a pattern texture (one fetch more
// per sample): sample i of the local set is the golden-ratio lattice point
// ((i + 0.5) / n_local, frac(i / phi)) as (radius / r_max, turns), sample i of the global
// set Roberts' R2 point i + 1, both stepped incrementally and shifted by the interleaved
// pixel's Cranley-Patterson offset (pixel_shift below).
uniform vec2 u_set_shift[16];
const float GOLDEN = 0.6180339887;
const vec2 R2 = vec2(0.7548776662, 0.5698402910);
uniform int u_samples;
uniform int u_local_samples;  // how many of u_samples use the local set
uniform float u_radius;       // r_max as a fraction of the map (2D) or face (cube)
uniform int u_scale;          // G-buffer pixels per target pixel
// With SAMPLE_PASS, one pass of a progressive frame (Settings.sample_pass): only the samples
// i with i % u_pass_modulus == u_pass_residue, counted in each set, scaled by the modulus.
// The loops visit only those; the sequences still take every step in between (one add
// each), so a pass's samples are bit for bit the whole frame's.
#ifdef SAMPLE_PASS
uniform int u_pass_residue;
uniform int u_pass_modulus;
#define PASS_FIRST u_pass_residue
#define PASS_STEP u_pass_modulus
#else
#define PASS_FIRST 0
#define PASS_STEP 1
#endif
#ifdef PIXEL_LIST
uniform sampler2D u_pixel_list;  // G-buffer pixel per target pixel; x < 0: unused slot
#endif
// Two levels of the map, both reduced from the light's (rsm_reduce.frag): the bounce map
// for the local samples, which carry the near field, and a coarser one for the global
// samples, whose uniform reads over the whole map then stay in cache; far away a cluster
// of texels is as good as its members. Densities are per texel of the fine level, a
// coarse texel standing for (u_local_map_size / u_global_map_size)^2 of them. Both see the
// same continuous light, so the balance heuristic blends the two levels: fine near x's
// projection, coarse far from it.
uniform float u_local_map_size;   // texels per map (or face) edge, fine level
uniform float u_global_map_size;  // the same for the reduced level
uniform float u_mid_map_size;     // the mid level's, which the far local samples read
uniform int u_near_samples;       // local samples that read the bounce map itself
#ifdef CUBE
#define MAP samplerCube
#else
#define MAP sampler2D
#endif
uniform MAP rsm_local_position;
uniform MAP rsm_local_normal;
uniform MAP rsm_local_flux;
uniform MAP rsm_mid_position;
uniform MAP rsm_mid_normal;
uniform MAP rsm_mid_flux;
uniform MAP rsm_global_position;
uniform MAP rsm_global_normal;
uniform MAP rsm_global_flux;
#ifdef OTHER_LAYER  // the bounce map's other layers (light_maps.BOTH_LAYERS; 2D maps)
uniform sampler2D rsm_other_position;
uniform sampler2D rsm_other_normal;
uniform sampler2D rsm_other_flux;
#endif
#ifndef CUBE
uniform mat4 u_light_view_proj;
#endif

layout(location = 0) out vec4 out_irradiance;

// Each pixel's shift of the sample sets. A dense full-resolution gather interleaves 16
// sets in 4x4 blocks, which the 5x5 window of denoise.frag weighs evenly. The coarse grid
// and the listed pixels are sparser than the window balances, and a few repeating sets
// leave errors that are smooth over many pixels (neighbours with the same set read the
// same texels): each of their pixels takes its own shift, interleaved gradient noise
// (Jimenez 2014), so that neighbours' errors are independent and average out. Its two
// components come from two independent linear forms of the pixel (x, y) and (y, x): from
// one form (shifted by a constant) pixels along lines about 11.5:1 steep had nearly the
// same shift in both, so the same sample set, and walls lit by the bounce showed vertical
// stripes (structure 0.0135 -> 0.0074 on a point-lit wall at 320x240, docs/design.md).
uniform bool u_pixel_shift;
#ifdef FILM_RECEIVER  // sample_gather.py: the receiver is the listed pixel's film sample
#include "normal_code.glsl"
uniform sampler2D f_geometry;
uniform mat3 u_camera_origins;
uniform mat3 u_camera_rays;
uniform vec2 u_sample_offset;
#endif

vec2 pixel_shift(ivec2 p) {
    if (!u_pixel_shift) return u_set_shift[(p.x & 3) + 4 * (p.y & 3)];
    const vec3 IGN = vec3(0.06711056, 0.00583715, 52.9829189);
    vec2 q = vec2(p);
#ifdef PATTERN_SEED  // study scripts: the same frame with other sample patterns
    q += vec2(37.0, 91.0) * float(PATTERN_SEED);
#endif
#ifdef ONE_FORM_SHIFT  // scripts/bench.py: the shift before issue 14, side by side
    return fract(IGN.z * fract(vec2(dot(q, IGN.xy), dot(q + 5.588238, IGN.xy))));
#else
    return fract(IGN.z * fract(vec2(dot(q, IGN.xy), dot(q.yx + 17.0, IGN.xy))));
#endif
}

// The receiving point, for the sample loops below.
vec3 x;
vec3 n;
vec4 clip_x;    // its clip-space position and view depth, for the occlusion test
float depth_x;

#include "near_field.glsl"
// One texel's irradiance at x: F_p/pi cos_p cos / d^4 (v = x - x_p) without the 1/pi,
// times the near field's factor (near_field.glsl).
// A reduced cluster's cos_p is its normals' spread, a wrapped cosine (rsm_reduce.frag):
// max(n_p.v + (w_p - 1) |v|, 0), the plain clamped cosine where w_p = 1.
vec3 texel_light(vec4 xp, vec4 np, vec3 flux, bool local) {
    vec3 v = x - xp.xyz;
    float d2 = dot(v, v);
#ifdef CLAMPED_COSINE  // scripts/bench_indirect.py: the gather without the spread's term
    float cos_p = dot(np.xyz, v);
#else
    float cos_p = dot(np.xyz, v) + (np.w - 1.0) * sqrt(d2);
#endif
    float k = near_light(max(cos_p, 0.0), v, d2, max(-dot(n, v), 0.0), np.xyz, n, xp.w,
                         local);
    // With voxel occlusion u_occlusion is false, but llvmpipe would still run the test's
    // body for every sample, masked (SCREEN_TEST_KEPT: so, a study in bench_indirect.py).
#if !defined(VOXELS) || defined(SCREEN_TEST_KEPT)
    if (k > 0.0 && u_occlusion) k *= screen_visibility(clip_x, depth_x, xp.xyz);
#endif
    return flux * k;
}

#ifdef OTHER_EACH_SAMPLE
// A texel t of the bounce map whose flux's alpha says it has another layer, each layer
// with its own flux (light_maps.OTHER_EACH_SAMPLE, a study): its light joins the sample's,
// marched as the first layer's. On llvmpipe the branch runs in every sample (masked): the
// bounce's instructions +20-37%; else the samples read only the first layer, with the
// whole flux, and near_texels.glsl adds the near difference.
vec3 other_layer_light(vec4 xp, vec4 np, vec4 flux, ivec2 t, bool local) {
    vec3 light = texel_light(xp, np, flux.rgb, local);
    if (flux.a > 0.0)
        light += texel_light(texelFetch(rsm_other_position, t, 0),
                             texelFetch(rsm_other_normal, t, 0),
                             texelFetch(rsm_other_flux, t, 0).rgb, true);
    return light;
}
#endif

#ifdef NEAR_BLOCK
vec2 near_centre;  // x's projection on the bounce map, in texel centres' coordinates
// A bounce map texel's share summed exactly in near_texels.glsl's block (the samples'
// reads of it count 1 - that; flux_a: its flux's alpha). Not a convex cluster with a
// spread of normals (a pole's, a sphere's edge; rsm_reduce.frag marks it -1): its wrapped
// cosine emits where its members do not face, through the pole, which the samples'
// marches stop and the block, unmarched, did not (pole_sun .0443 -> .0467; .0470 without
// it only where x lay behind its mean plane). A crease's spread is read there.
float near_weight(ivec2 t, vec4 np, float flux_a) {
    if (np.w == 0.0 || (np.w != 1.0 && flux_a < 0.0)) return 0.0;
    // 1 within NEAR_BLOCK / 2 - 1 texels of the projection along each axis
    vec2 w2 = clamp(0.5 * float(NEAR_BLOCK) - abs(vec2(t) - near_centre), 0.0, 1.0);
    return w2.x * w2.y;
}
#endif

vec3 sum = vec3(0.0);

// A sample's contribution (its light over its density) added to the sum; with VOXELS
// offered to its group's reservoir, with the texel xp (normal np).
void add_sample(vec3 contribution, vec3 xp, vec3 np) {
    sum += contribution;
#ifdef VOXELS
    keep_for_march(dot(contribution, vec3(0.2126, 0.7152, 0.0722)), contribution,
                   xp + (u_voxel_push * u_voxel) * np);
#endif
}


// The sequences' steps a pass skips (none in a whole frame: PASS_STEP is 1).
float golden_steps(float turn, int steps) {
    for (int k = 0; k < steps; ++k) turn = fract(turn + GOLDEN);
    return turn;
}

vec2 r2_steps(vec2 xi, int steps) {
    for (int k = 0; k < steps; ++k) xi = fract(xi + R2);
    return xi;
}

// The local samples' direction (sin, cos of the angle) turned by 2 pi / phi per step.
const vec2 TURN = vec2(-0.6754902940, -0.7373688783);  // (sin, cos) of 2 pi / phi

vec2 turn_steps(vec2 direction, int steps) {
    for (int k = 0; k < steps; ++k)
        direction = vec2(direction.x * TURN.y + direction.y * TURN.x,
                         direction.y * TURN.y - direction.x * TURN.x);
    return direction;
}

bool outside(vec2 uv) {
    return any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)));
}

void write_nothing() {
    out_irradiance = vec4(0.0);
#if defined(VOXELS) || defined(VISIBILITY_OUTPUT)
    out_visibility = vec4(0.0);
#endif
}

#include "off_plane.glsl"
#include "light_tree.glsl"
#include "local_samples.glsl"
#include "light_tree_samples.glsl"
#include "global_samples.glsl"
#ifdef NEAR_BLOCK
#include "near_texels.glsl"
#endif

void main() {
#ifdef PIXEL_LIST
    vec2 listed = texelFetch(u_pixel_list, ivec2(gl_FragCoord.xy), 0).xy;
    if (listed.x < 0.0) {
        write_nothing();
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
        write_nothing();
        return;
    }
#ifdef FILM_RECEIVER
    vec2 fg = texelFetch(f_geometry, px, 0).xy;
    if (fg.x == 0.0) {
        write_nothing();
        return;
    }
    vec3 w3 = vec3(1.0, vec2(px) + 0.5 + u_sample_offset);
    x = u_camera_origins * w3 + fg.x * (u_camera_rays * w3);
    n = unpack_normal(fg.y);
#else
    x = texelFetch(g_position, px, 0).xyz;
    n = n4.xyz;
#endif
    clip_x = u_camera_view_proj * vec4(x, 1.0);
    depth_x = dot(x - u_camera_pos, u_camera_forward);
    vec2 shift = pixel_shift(pattern_px);
#ifdef VOXELS
    seed = uint(px.x) * 1973u + uint(px.y) * 9277u + 26699u;
#ifdef MARCH_SEED  // scripts/study_march_noise.py: the same frame with other marches
    seed += uint(MARCH_SEED) * 104729u;
#endif
    group_left = u_group;
#endif
    texels = u_local_map_size * u_local_map_size;

#ifdef CUBE
    vec3 dir = x - u_light_pos;
    int f = cube_face(dir);
    ds = face_ds(f);
    dt = face_dt(f);
    d0 = face_d0(f);
    st0 = vec2(dot(dir, ds), dot(dir, dt)) / dot(dir, d0);
    r_max = 2.0 * u_radius;  // the face spans [-1, 1]
    texel_width = 2.0 / u_local_map_size;
    n_local = u_local_samples;
    p_global = 1.0 / (6.0 * texels);
#else
    vec4 clip = u_light_view_proj * vec4(x, 1.0);
    uv0 = clip.xy / max(clip.w, 1e-30) * 0.5 + 0.5;
    r_max = u_radius;
    n_local = clip.w > 0.0 ? u_local_samples : 0;
#ifdef NEAR_BLOCK
    near_centre = uv0 * u_local_map_size - 0.5;
#endif
    p_global = 1.0 / texels;
#endif
    n_global = float(u_samples - n_local);
#ifdef LIGHT_TREE
    tree_shares(texels);
#endif
#ifdef OFF_PLANE
    off_plane_setup(n, p_global);
#endif
    // Each sample counts f / (n_local p_local + n_global p_global); p_local per texel is
    // the polar density 1 / (2 pi r r_max) times the texel's area.

    // Local samples: r = r_max * radius, so the polar density needs no square root. The
    // angle steps by 2 pi / phi each sample: its sine and cosine are turned by that step
    // rather than computed anew (on llvmpipe sin and cos were a fifth of the gather).
    // Two strata of the radius with the same density: the first n_near samples within
    // near = n_near / n_local of r_max read the bounce map, the others the mid level.
    float inv_local = 1.0 / float(max(u_local_samples, 1));
#ifdef LEGACY_TRIG  // scripts/bench.py: the gather before issue 14, side by side
    float turn = shift.y;
    for (int k = 0; k < PASS_FIRST; ++k) turn = fract(turn + GOLDEN);
    for (int i = PASS_FIRST; i < n_local; i += PASS_STEP, turn = golden_steps(turn, PASS_STEP)) {
        float angle = 2.0 * PI * turn;
        COUNT_FOR_MARCH();
        local_sample(max(fract((float(i) + 0.5) * inv_local + shift.x), 1e-6),
                     vec2(sin(angle), cos(angle)), rsm_local_position, rsm_local_normal,
                     rsm_local_flux, u_local_map_size, 1.0, true);
    }
#else
    int n_near = min(u_near_samples, n_local);
    float inv_near = n_near == u_local_samples ? inv_local : 1.0 / float(max(n_near, 1));
    float near = n_near == u_local_samples ? 1.0 : float(n_near) * inv_local;
    vec2 direction = turn_steps(vec2(sin(2.0 * PI * shift.y), cos(2.0 * PI * shift.y)),
                                PASS_FIRST);
    int i = PASS_FIRST;
    GROUP_RUNS(n_near)
    for (; i < RUN_STOP(n_near); i += PASS_STEP, direction = turn_steps(direction, PASS_STEP)) {
        COUNT_IN_RUN();
        local_sample(max(near * fract((float(i) + 0.5) * inv_near + shift.x), 1e-6),
                     direction, rsm_local_position, rsm_local_normal, rsm_local_flux,
                     u_local_map_size, 1.0, true);
    }
    GROUP_RUNS_END
    float inv_far = 1.0 / float(max(n_local - n_near, 1));
    float mid_share = (u_mid_map_size * u_mid_map_size) / texels;  // per fine texel
    GROUP_RUNS(n_local)
    for (; i < RUN_STOP(n_local); i += PASS_STEP, direction = turn_steps(direction, PASS_STEP)) {
        COUNT_IN_RUN();
        local_sample(near + (1.0 - near) * fract((float(i - n_near) + 0.5) * inv_far + shift.x),
                     direction, rsm_mid_position, rsm_mid_normal, rsm_mid_flux,
                     u_mid_map_size, mid_share, false);
    }
    GROUP_RUNS_END
#endif

#ifdef LIGHT_TREE
    tree_samples(shift, pattern_px);
#else
#ifdef OFF_PLANE
    if (on_plane) off_plane_samples(shift); else
#endif
    uniform_samples(shift);
#endif
#ifdef SAMPLE_PASS
    sum *= float(u_pass_modulus);  // each pass an estimate of the whole
#endif
    vec3 near_light = vec3(0.0);
#ifdef NEAR_BLOCK
    if (n_local > 0) near_light = near_texels();
    sum += near_light;
#endif
    out_irradiance = vec4(sum / PI, 1.0);  // the emitters' 1/pi
#ifdef VOXELS
    out_visibility = marched_light(x, n, near_light) / PI;
#elif defined(VISIBILITY_OUTPUT)
    out_visibility = vec4(0.0);
#endif
}
