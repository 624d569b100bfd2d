// The march's one lookup per step (voxel_trace.glsl): for each voxel, how many of the
// stacked levels (voxel_dilate.frag) are empty there, 4 bits a voxel, 8 voxels along z a
// texel: texel (x + n_x * (z >> 3), y), bits 4 (z & 7) ... The levels are nested (a set
// voxel is set in every wider level), so the count is the widest empty level + 1: 0 a set
// voxel, 1 an empty voxel beside a set one, c > 1 no set voxel within 2^(c-2) voxels.
uniform usampler2D u_levels;  // stacked levels, z columns of 128 slices
uniform ivec3 u_counts;
uniform int u_levels_count;

out uint out_codes;

void main() {
    ivec2 t = ivec2(gl_FragCoord.xy);
    int group = t.x / u_counts.x;  // voxels 8 group ... 8 group + 7 along z
    int x = t.x - group * u_counts.x;
#ifdef VOXEL_ROW_SHIFT
    int row = t.y / u_counts.y;
    t.y -= row * u_counts.y;
    group += row << VOXEL_ROW_SHIFT;
    if (8 * group >= u_counts.z) { out_codes = 0u; return; }  // the last row's unused end
#endif
    int z = 8 * group;
    uint codes = 0u;
    uint counts[8] = uint[8](0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u);
    for (int level = 0; level < u_levels_count; ++level) {
        uint word = texelFetch(u_levels, ivec2(x + u_counts.x * (z >> 7),
                                               t.y + level * u_counts.y), 0)[(z >> 5) & 3];
        uint byte = (word >> uint(z & 31)) & 255u;  // z ... z + 7 of this level
        for (int k = 0; k < 8; ++k)
            counts[k] += 1u - ((byte >> uint(k)) & 1u);
    }
    for (int k = 0; k < 8; ++k)
        codes |= counts[k] << uint(4 * k);
    out_codes = codes;
}
