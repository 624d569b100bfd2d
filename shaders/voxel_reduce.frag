// One axis draw of voxelize.frag, u_super times finer than the grid across its image,
// reduced to one texel per voxel column: the OR of its u_super^2 pixels (so a thin object
// that covers no pixel centre at the grid's resolution still lands). The attachments, one
// per 128 slices, go side by side: texel (u + n_u * b, v) holds slices 128 b ... 128 b + 127
// of column (u, v).
uniform usampler2D u_draw0;
uniform usampler2D u_draw1;
uniform usampler2D u_draw2;
uniform usampler2D u_draw3;
uniform int u_columns;  // n_u, columns along the image's first axis
uniform int u_super;

out uvec4 out_bits;

uvec4 draw_texel(int b, ivec2 p) {
    if (b == 0) return texelFetch(u_draw0, p, 0);
    if (b == 1) return texelFetch(u_draw1, p, 0);
    if (b == 2) return texelFetch(u_draw2, p, 0);
    return texelFetch(u_draw3, p, 0);
}

void main() {
    ivec2 t = ivec2(gl_FragCoord.xy);
    int b = t.x / u_columns;
    ivec2 column = ivec2(t.x - b * u_columns, t.y);
    uvec4 bits = uvec4(0u);
    for (int j = 0; j < u_super; ++j)
        for (int i = 0; i < u_super; ++i)
            bits |= draw_texel(b, column * u_super + ivec2(i, j));
    out_bits = bits;
}
