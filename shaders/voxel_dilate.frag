// One step of the grid's dilated levels (voxels.py): the set voxels grown by u_radius along
// x and y (PLANE: the OR of the columns at -r, 0 and +r on both axes, 9 columns), or along z
// (the OR of the column shifted by -r, 0 and +r slices). Applied to a set already grown by
// r, three taps grow it by 2 r in all: any offset in [-2r, 2r] is one of {-r, 0, r} plus one
// in [-r, r]. Both read and write the z-column layout (texel (x + n_x * b, y) holds slices
// 128 b ... 128 b + 127); with STACKED the source is one level of the stacked texture,
// rows u_source_row ... (voxels.py keeps every level there).
uniform usampler2D u_source;
uniform ivec3 u_counts;    // voxels along x, y, z
uniform int u_radius;      // r, 1 ... 32
uniform int u_source_row;  // first row of the source level
uniform int u_target_row;  // first row of the level written (the stack's viewport)

out uvec4 out_bits;

uvec4 column(ivec2 c, int b) {
    if (any(lessThan(c, ivec2(0))) || any(greaterThanEqual(c, u_counts.xy))) return uvec4(0u);
    return texelFetch(u_source, ivec2(c.x + u_counts.x * b, c.y + u_source_row), 0);
}

// Word w (slices 32 w ...) of column c across its blocks; 0 outside the grid.
uint word_at(ivec2 c, int w) {
    int blocks = (u_counts.z + 127) / 128;
    if (w < 0 || w >= 4 * blocks) return 0u;
    return column(c, w >> 2)[w & 3];
}

void main() {
    ivec2 t = ivec2(gl_FragCoord.xy) - ivec2(0, u_target_row);
    int b = t.x / u_counts.x;
    ivec2 c = ivec2(t.x - b * u_counts.x, t.y);
#ifdef PLANE
    uvec4 bits = uvec4(0u);
    for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i)
            bits |= column(c + u_radius * ivec2(i, j), b);
    out_bits = bits;
#else
    // Shifts by r = 32 q + s slices: word w of (x << r) is x[w - q] << s | x[w - q - 1] >> (32 - s).
    int q = u_radius >> 5;
    uint s = uint(u_radius & 31);
    uvec4 bits;
    for (int k = 0; k < 4; ++k) {
        int w = 4 * b + k;
        uint up = word_at(c, w - q) << s;      // slice z - r moved up to z
        uint down = word_at(c, w + q) >> s;    // slice z + r moved down to z
        if (s != 0u) {
            up |= word_at(c, w - q - 1) >> (32u - s);
            down |= word_at(c, w + q + 1) << (32u - s);
        }
        bits[k] = word_at(c, w) | up | down;
    }
    // Slices past the last one stay empty.
    int top = u_counts.z - 128 * b;
    for (int k = 0; k < 4; ++k) {
        int first = 32 * k;
        if (top <= first) bits[k] = 0u;
        else if (top < first + 32) bits[k] &= (1u << uint(top - first)) - 1u;
    }
    out_bits = bits;
#endif
}
