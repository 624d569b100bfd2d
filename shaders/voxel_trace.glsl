// World-space visibility through the binary voxel grid (voxels.py): a segment is blocked
// when it crosses a set voxel (Thiedemann et al. 2011 march such a grid for one RSM bounce).
// Per voxel the grid holds a 4-bit code (voxel_codes.frag), 8 voxels along z a texel
// (x + n_x * (z >> 3), y): 0 a set voxel, 1 an empty one, c > 1 no set voxel within
// r = 2^(c-2) voxels of it (a cube). The segment then leaves the cube of radius r around
// the voxel in one step without crossing a set voxel: one lookup a step, large steps in
// empty space and voxel by voxel beside surfaces.
uniform usampler2D u_voxels;  // the codes (R32UI)
uniform vec3 u_grid_lo;       // world corner
uniform float u_voxel;        // world edge of a voxel
uniform ivec3 u_grid_counts;  // voxels along x, y, z (multiples of 8)
// llvmpipe ends loops after 65535 iterations in all, counted over every loop of one
// invocation (the gather's sample loop and every march in it): past that the sample loop
// itself stopped early. The gather hands each march its share of that budget; a segment
// that needs more steps counts as open.
uniform int u_voxel_steps;

int voxel_code(ivec3 v) {
#ifdef VOXEL_ROW_SHIFT  // large grids: the groups in rows (voxels.GridBox.row_shift)
    int group = v.z >> 3;
    ivec2 t = ivec2(v.x + u_grid_counts.x * (group & ((1 << VOXEL_ROW_SHIFT) - 1)),
                    v.y + u_grid_counts.y * (group >> VOXEL_ROW_SHIFT));
    uint word = texelFetch(u_voxels, t, 0).r;
#else
    uint word = texelFetch(u_voxels, ivec2(v.x + u_grid_counts.x * (v.z >> 3), v.y), 0).r;
#endif
    return int((word >> uint(4 * (v.z & 7))) & 15u);
}

// A segment a -> b in voxel units, t in [0, 1], clipped to the grid (only the part inside
// it can be blocked) and to `skip` voxels at either end.
struct March {
    vec3 p0, d, inv, n, ahead;  // ahead: 1 where the exit face is the upper one
    float len, t, t_end, eps;
};

// False when the segment is too short to test.
bool march_begin(vec3 a, vec3 b, float skip, out March m) {
    m.p0 = (a - u_grid_lo) / u_voxel;
    m.d = (b - a) / u_voxel;
    m.len = length(m.d);
    if (m.len <= 2.0 * skip) return false;
    vec3 safe = mix(m.d, vec3(1e-9), lessThan(abs(m.d), vec3(1e-9)));
    m.inv = 1.0 / safe;
    m.n = vec3(u_grid_counts);
    vec3 t_lo = -m.p0 * m.inv;
    vec3 t_hi = (m.n - m.p0) * m.inv;
    vec3 t_near = min(t_lo, t_hi);
    vec3 t_far = max(t_lo, t_hi);
    m.t = max(skip / m.len, max(t_near.x, max(t_near.y, t_near.z)));
    m.t_end = min(1.0 - skip / m.len, min(t_far.x, min(t_far.y, t_far.z)));
    m.ahead = step(vec3(0.0), m.d);
    m.eps = 1e-4 / m.len;
    return true;
}

vec3 march_voxel(March m) { return clamp(floor(m.p0 + m.t * m.d), vec3(0.0), m.n - 1.0); }

// Out of the empty cube of radius r around voxel v (its code's), or out of the voxel (never
// behind t: rounding, or a point just outside the grid clamped into it).
void march_past(inout March m, vec3 v, int code) {
    float r = code <= 1 ? 0.0 : float(1 << (code - 2));
    vec3 exit = (v - r + (1.0 + 2.0 * r) * m.ahead - m.p0) * m.inv;
    m.t = max(m.t, min(exit.x, min(exit.y, exit.z))) + m.eps;
}

#ifdef VOXEL_GRAZES
// A run crossed for less than VOXEL_GRAZE voxels is a graze of the grid's outward rounding
// (every set voxel reaches up to a voxel past its surface), not an occluder, unless it lies
// within VOXEL_GRAZE_FROM voxels of either end or the segment went through a crack: a wall
// turned 45 deg voxelizes as a diagonal chain whose voxels meet along edges, and a segment
// across it crosses a corner of one voxel (docs/design.md, "Grazes"). A study switch,
// VOXEL_GRAZES, off by default: measured in docs/fidelity.md "The voxels' outward rounding".
#ifndef VOXEL_GRAZE
#define VOXEL_GRAZE 0.9
#endif
#ifndef VOXEL_GRAZE_FROM
#define VOXEL_GRAZE_FROM 4.0
#endif

// A crack: the voxel at the joint of the faces the run was entered by (from voxel e) and
// left by (from voxel last into w) is set.
bool voxel_crack(vec3 e, vec3 last, vec3 w) {
    vec3 joint = clamp(e + w - last, vec3(0.0), vec3(u_grid_counts) - 1.0);
    return voxel_code(ivec3(joint)) == 0;
}

// 1 when the segment a -> b (world) crosses no occluder, else 0. An occluder is a run of
// set voxels with empty ones on both sides: the run the segment starts in (the receiver's
// surface, or a surface beside it at a crease) and a run it ends in (the texel's surface,
// or one beside it) are the ends' own, as the binary grid widens every surface by up to a
// voxel and a point within a voxel of a crease lies in both surfaces' voxels. The caller
// pushes both ends off their surfaces along the normals, so a segment leaves its own
// surface's voxels quickly; `skip` voxels at either end are not tested.
float voxel_visibility(vec3 a, vec3 b, float skip) {
    March m;
    if (!march_begin(a, b, skip, m)) return 1.0;
    bool leaving = true;  // still in the set voxels around the start
    bool in_run = false;  // in a run of set voxels that began after an empty one
    float run_t = 0.0;  // where the run began
    int i = 0;
    // The march proper stops where a run ends; the graze test runs outside it (llvmpipe
    // runs a loop's every branch for all lanes, masked), then the march goes on.
    for (int ends = 0; ends < 64; ++ends) {
        bool ended = false;
        for (; i < u_voxel_steps && m.t < m.t_end; ++i) {
            vec3 v = march_voxel(m);
            int code = voxel_code(ivec3(v));
            if (code == 0) {
                run_t = in_run ? run_t : m.t;
                in_run = !leaving;
            } else if (in_run) {
                ended = true;  // empty voxels on both sides of the run: an occluder ...
                break;
            } else {
                leaving = false;
            }
            march_past(m, v, code);
        }
        if (!ended) return 1.0;  // a run still open at the end is the end's own
        // ... but for a graze (the run's voxels are consecutive: its chord is where it
        // ended less where it began). The voxels just before the run and its last one lie
        // eps behind those points (a step may end inside the run).
        vec3 w = march_voxel(m);
        if ((m.t - run_t) * m.len >= VOXEL_GRAZE || min(run_t, 1.0 - m.t) * m.len < VOXEL_GRAZE_FROM
            || voxel_crack(floor(m.p0 + (run_t - 2.0 * m.eps) * m.d),
                           floor(m.p0 + (m.t - 2.0 * m.eps) * m.d), w)) return 0.0;
        in_run = false;
    }
    return 1.0;  // a run still open at the end is the end's own
}
#else  // the default: every run is an occluder (the comment above)
float voxel_visibility(vec3 a, vec3 b, float skip) {
    March m;
    if (!march_begin(a, b, skip, m)) return 1.0;
    bool leaving = true;  // still in the set voxels around the start
    bool in_run = false;  // in a run of set voxels that began after an empty one
    for (int i = 0; i < u_voxel_steps && m.t < m.t_end; ++i) {
        vec3 v = march_voxel(m);
        int code = voxel_code(ivec3(v));
        if (code == 0) {
            in_run = !leaving;
        } else if (in_run) {
            return 0.0;  // empty voxels on both sides of the run: an occluder
        } else {
            leaving = false;
        }
        march_past(m, v, code);
    }
    return 1.0;  // a run still open at the end is the end's own
}
#endif
