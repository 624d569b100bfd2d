// indirect.frag's voxel occlusion: the groups of samples, each group's kept sample
// (a reservoir of one) and the marches of the kept segments after the gather.
#ifdef VOXELS
// World-space occlusion through the voxel grid (voxels.py, voxel_trace.glsl). Marching
// every sample costs several times the gather, so the gather's samples fall into groups of
// u_group consecutive ones, and in each group one sample is kept with probability
// proportional to the luminance of its contribution (a weighted reservoir of one, Chao
// 1982). After the gather the segment to each group's kept texel is marched: the group's
// visible light W v(kept) estimates its visible light without bias, and its whole light W
// is known exactly. The pixel writes both, summed over its groups, and the denoise scales
// the gathered sum by the visible share over its window (denoise.frag). Choosing by
// contribution matters: marching every K-th sample weighted by its contribution left the
// share dominated by a few near texels, and far noisier.
#include "contact_trace.glsl"
#ifndef MAX_GROUPS  // frame.SMALL_FRAME_GROUPS where a small frame marches more
#define MAX_GROUPS 32
#endif
uniform int u_group;         // gather samples per group
uniform float u_voxel_push;  // voxels the segment's ends are moved along their normals
uniform float u_voxel_skip;  // voxels at either end the march does not test
// The marched light: (all, visible per channel), luminance A and, per channel, A times the
// channel's visible share (marched_light): a scalar share put the cube's blocked red light
// from Suzanne on the floor behind it and took the cube's own green off it (textured_sun).
layout(location = 1) out vec4 out_visibility;
vec3 kept_end[MAX_GROUPS];    // each group's kept texel, pushed off its surface
float group_light[MAX_GROUPS];
vec3 group_colour[MAX_GROUPS];  // the kept sample's colour over its luminance
int groups = 0;               // groups closed
int group_left;               // samples still to come in the open group
float group_sum = 0.0;
vec3 group_end = vec3(0.0);
vec4 group_kept = vec4(0.0);  // the kept sample's colour and luminance
uint seed;

// Only groups with light are kept (a group without has nothing to march): the pixels of
// one of llvmpipe's blocks march their j-th kept segments side by side, and a block's
// marches take as many rounds as its pixel with the most kept groups, not as all groups
// that any of its pixels kept (MARCH_LOCKSTEP: every group, a study in bench_indirect.py).
void close_group() {
#ifdef MARCH_LOCKSTEP
    if (groups < MAX_GROUPS) {
#else
    if (groups < MAX_GROUPS && group_sum > 0.0) {
#endif
        kept_end[groups] = group_end;
        group_light[groups] = group_sum;
        group_colour[groups] = group_kept.rgb / max(group_kept.a, 1e-30);
        ++groups;
    }
    group_sum = 0.0;
    group_left = u_group;
}

// A sample with luminance y and texel end into the open group's reservoir: kept with
// probability y / (the group's sum so far), from the pixel's stream of numbers (an LCG).
// The kept sample's colour c over its luminance y (> 0 where kept; divided at the group's
// close, not in every sample) makes the group's visible light W v c / y an unbiased
// estimate per channel.
void keep_for_march(float y, vec3 colour, vec3 end) {
    group_sum += y;
    seed = seed * 1664525u + 1013904223u;
    bool keep = float(seed >> 8) * (1.0 / 16777216.0) * group_sum < y;
    group_end = keep ? end : group_end;
    group_kept = keep ? vec4(colour, y) : group_kept;
}

// Every sample, kept or not, counts towards its group (first in each loop's body).
#define COUNT_FOR_MARCH() if (group_left == 0) close_group(); --group_left
// The same for a loop over the samples i < stop, as runs that end where a group does:
// GROUP_RUNS(stop) for (; i < RUN_STOP(stop); ...) { COUNT_IN_RUN(); ... } GROUP_RUNS_END.
// The group is closed between runs, not tested in each sample's body: llvmpipe runs a
// branch's body for all lanes, masked, whether or not any takes it, and the close's
// stores to the groups' arrays at a pixel's own index cost every sample (bit for bit the
// same sums; MARCH_PER_SAMPLE: the test in every body, a study in bench_indirect.py).
#ifndef MARCH_PER_SAMPLE
#define GROUP_RUNS(stop) while (i < (stop)) { if (group_left == 0) close_group(); \
    int run_stop = min((stop), i + group_left * PASS_STEP);
#define RUN_STOP(stop) run_stop
#define GROUP_RUNS_END }
#define COUNT_IN_RUN() --group_left
#endif
#else
#define COUNT_FOR_MARCH()
#endif
#ifndef GROUP_RUNS  // no groups (or the study): one run, the test in each body
#define GROUP_RUNS(stop) {
#define RUN_STOP(stop) (stop)
#define GROUP_RUNS_END }
#define COUNT_IN_RUN() COUNT_FOR_MARCH()
#endif

#ifdef VOXELS
// The groups' light at x (normal n), all and visible: each group's kept segment marched.
// Returned as (A, A s): A the groups' luminance, s per channel the kept samples' visible
// light over their whole light in that channel (where the channel has none, the share of
// the luminance). Both sums come from the same kept samples, so where nothing blocks s is 1
// in every channel (a share over the exact gathered colour varied with the kept samples'
// colours: red and green blotches on a ceiling lit by both walls, in the viewport); where
// all light has one colour s is the old scalar share, Σ W v / A. (A, A s) sum over a window
// (and over lights) into the share A-weighted.
// seen_light: light counted as visible, unmarched (near_texels.glsl's block: texels a
// texel or two from x, whose segments were too short to be blocked).
vec4 marched_light(vec3 x, vec3 n, vec3 seen_light) {
    close_group();
    vec3 start = x + (u_voxel_push * u_voxel) * n;
    float all_light = dot(seen_light, vec3(0.2126, 0.7152, 0.0722)), seen = all_light;
    vec3 all_rgb = seen_light, seen_rgb = seen_light;
    for (int g = 0; g < groups; ++g) {
        float w = group_light[g];
        if (w > 0.0) {
            float v = w * segment_visibility(x, start, kept_end[g], u_voxel_skip);
            all_light += w;
            seen += v;
            all_rgb += w * group_colour[g];
            seen_rgb += v * group_colour[g];
        }
    }
    vec3 share_a = vec3(seen);  // A s
    for (int c = 0; c < 3; ++c)
        if (all_rgb[c] > 0.0) share_a[c] = all_light * seen_rgb[c] / all_rgb[c];
    return vec4(all_light, share_a);
}
#endif
