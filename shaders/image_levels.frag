// Level 1 of an 8-bit sRGB image as Cycles reads it, in linear light (geometry.py
// upload_image; the mip chain below it is the GL's box filter of this). Cycles has no mip
// levels: a pixel averages its point values, the bytes' bilinear blend decoded
// (svm_image_texture: the interpolation, then color_srgb_to_linear). Each texel here is the
// mean of those values at 4 x 4 points over its footprint: for even sizes the midpoints of
// the quarters of its 2 x 2 texels of level 0, in each of which the blend is one bilinear
// patch (tests/core/srgb_model.py is the same rule in numpy). Decoding the texels first, as
// a GL sRGB texture does, gave 0.8% more light on textured_sun's checker and 7.7% on
// blocks from 0.15 to 0.9.
#include "srgb.glsl"
uniform sampler2D u_bytes;  // level 0 as its bytes: bilinear, the image's wrap
uniform vec2 u_scale;       // level-0 texels per texel here, along x and y

out vec4 out_mean;

void main() {
    vec2 size = vec2(textureSize(u_bytes, 0));
    vec3 sum = vec3(0.0);
    for (int j = 0; j < 4; ++j) {
        for (int i = 0; i < 4; ++i) {
            vec2 p = (floor(gl_FragCoord.xy) + (vec2(i, j) + 0.5) * 0.25) * u_scale;
            sum += srgb_decode(textureLod(u_bytes, p / size, 0.0).rgb);
        }
    }
    out_mean = vec4(sum * (1.0 / 16.0), 1.0);
}
