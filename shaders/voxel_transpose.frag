// The x or y draw (reduced by voxel_reduce.frag: bits along x or y) turned into z columns,
// 8 columns a fragment into 8 targets: one fetch of the draw gives 8 adjacent columns' bits
// at one z, so the 128 fetches of a z word serve 8 columns (the research's merge read them
// once per column). Target t holds the columns whose transposed coordinate is 8 c + t:
//   AXIS 0 (the x draw, image (y, z)): texel (X + n_x/8 * bz, y) of target t holds slices
//     128 bz ... of column (x = 8 X + t, y);
//   AXIS 1 (the y draw, image (z, x)): texel (x + n_x * bz, Y) of target t holds slices
//     128 bz ... of column (x, y = 8 Y + t).
// voxel_interleave.frag then ORs them into the grid.
uniform usampler2D u_draw;  // reduced, attachments side by side
uniform ivec3 u_counts;     // voxels along x, y, z

layout(location = 0) out uvec4 out_t0;
layout(location = 1) out uvec4 out_t1;
layout(location = 2) out uvec4 out_t2;
layout(location = 3) out uvec4 out_t3;
layout(location = 4) out uvec4 out_t4;
layout(location = 5) out uvec4 out_t5;
layout(location = 6) out uvec4 out_t6;
layout(location = 7) out uvec4 out_t7;

void main() {
    ivec2 t = ivec2(gl_FragCoord.xy);
#if AXIS == 0
    int per_block = u_counts.x / 8;
    int bz = t.x / per_block;
    int first = 8 * (t.x - bz * per_block);  // x of target 0's column
    int other = t.y;                          // y
    int rows = u_counts.y;                    // the draw's image: (y + n_y * bx, z)
#else
    int bz = t.x / u_counts.x;
    int other = t.x - bz * u_counts.x;        // x
    int first = 8 * t.y;                      // y of target 0's column
    int rows = u_counts.z;                    // the draw's image: (z + n_z * by, x)
#endif
    int block = first >> 7;
    int word = (first >> 5) & 3;
    uint shift = uint(first & 31);
    uvec4 o[8] = uvec4[8](uvec4(0u), uvec4(0u), uvec4(0u), uvec4(0u), uvec4(0u), uvec4(0u),
                          uvec4(0u), uvec4(0u));
    int slices = min(128, u_counts.z - 128 * bz);
    for (int k = 0; k < slices; ++k) {
        int z = 128 * bz + k;
#if AXIS == 0
        ivec2 p = ivec2(other + rows * block, z);
#else
        ivec2 p = ivec2(z + rows * block, other);
#endif
        uint byte = (texelFetch(u_draw, p, 0)[word] >> shift) & 255u;
        if (byte == 0u) continue;
        uint bit = 1u << uint(k & 31);
        int w = k >> 5;
        for (int c = 0; c < 8; ++c)
            if (((byte >> uint(c)) & 1u) != 0u) o[c][w] |= bit;
    }
    out_t0 = o[0]; out_t1 = o[1]; out_t2 = o[2]; out_t3 = o[3];
    out_t4 = o[4]; out_t5 = o[5]; out_t6 = o[6]; out_t7 = o[7];
}
