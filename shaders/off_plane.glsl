// indirect.frag's global density with OFF_PLANE (off_plane.py): a receiver whose normal is
// the dominant plane's gets nothing from the cells with that normal (in both cosines,
// wherever they lie), so its global samples are drawn uniformly over the other lit cells
// of the global level only (global_samples.glsl), at u_off_scale times the uniform
// density, and none elsewhere. Both sets' balance heuristic reads that density
// (GLOBAL_DENSITY, local_samples.glsl); a receiver with another normal keeps p_global.
// Included before local_samples.glsl.
#ifdef OFF_PLANE
uniform vec3 u_plane_normal;
uniform float u_plane_cos;    // a receiver is on the plane above this cosine
uniform int u_off_count;      // the list's cells: lit, not on the plane
uniform float u_off_scale;    // the global level's cells / u_off_count (0: none)
uniform sampler2D u_off_mask;  // per cell, laid out as plane_cells.frag: 1 if listed
uniform sampler2D u_off_list;  // per entry (LIST_WIDTH a row): where the gather reads it
#define OFF_LIST_SHIFT 8       // log2 off_plane.LIST_WIDTH
bool on_plane = false;
float p_off = 0.0;            // the global density per fine texel of a listed cell

// 1 where a listed cell holds where (a direction for a cube map, a uv on a 2D map).
#ifdef CUBE
float off_cell(vec3 where) {
    int f = cube_face(where);
    vec2 s = vec2(dot(where, face_ds(f)), dot(where, face_dt(f))) / abs(dot(where, face_d0(f)));
    int edge = int(u_global_map_size);
    ivec2 b = clamp(ivec2((s * 0.5 + 0.5) * u_global_map_size), ivec2(0), ivec2(edge - 1));
    return texelFetch(u_off_mask, ivec2(f * edge + b.x, b.y), 0).r;
}
#else
float off_cell(vec2 where) {
    int edge = int(u_global_map_size);
    return texelFetch(u_off_mask, clamp(ivec2(where * u_global_map_size), ivec2(0),
                                        ivec2(edge - 1)), 0).r;
}
#endif
#define GLOBAL_DENSITY(where) (on_plane ? p_off * off_cell(where) : p_global)

void off_plane_setup(vec3 n, float p_global) {
    on_plane = dot(n, u_plane_normal) > u_plane_cos * length(n);
    p_off = p_global * u_off_scale;
}
#endif
