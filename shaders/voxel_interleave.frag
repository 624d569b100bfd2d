// The 8 targets of voxel_transpose.frag back into the grid's z-column layout (texel
// (x + n_x * bz, y)); drawn with glLogicOp(GL_OR) over the z draw already there.
uniform usampler2D u_part0;
uniform usampler2D u_part1;
uniform usampler2D u_part2;
uniform usampler2D u_part3;
uniform usampler2D u_part4;
uniform usampler2D u_part5;
uniform usampler2D u_part6;
uniform usampler2D u_part7;
uniform ivec3 u_counts;

out uvec4 out_bits;

uvec4 part(int c, ivec2 p) {
    if (c < 4) {
        if (c == 0) return texelFetch(u_part0, p, 0);
        if (c == 1) return texelFetch(u_part1, p, 0);
        if (c == 2) return texelFetch(u_part2, p, 0);
        return texelFetch(u_part3, p, 0);
    }
    if (c == 4) return texelFetch(u_part4, p, 0);
    if (c == 5) return texelFetch(u_part5, p, 0);
    if (c == 6) return texelFetch(u_part6, p, 0);
    return texelFetch(u_part7, p, 0);
}

void main() {
    ivec2 t = ivec2(gl_FragCoord.xy);
    int bz = t.x / u_counts.x;
    int x = t.x - bz * u_counts.x;
#if AXIS == 0
    out_bits = part(x & 7, ivec2((x >> 3) + (u_counts.x / 8) * bz, t.y));
#else
    out_bits = part(t.y & 7, ivec2(t.x, t.y >> 3));
#endif
}
