// A small copy of the camera's view depth for the screen-space occlusion test of the
// gather, so its many random reads stay in cache: the farthest depth of each block of
// u_scale^2 G-buffer pixels, so that a slope or an edge inside the block never makes a
// point look hidden that is not (the test may miss occluders instead; it never invents one).
uniform sampler2D g_position;
uniform int u_scale;

out float out_depth;

const float OPEN = 1e30;  // background: nothing to hide behind

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * u_scale;
    ivec2 last = textureSize(g_position, 0) - 1;
    float farthest = 0.0;
    for (int j = 0; j < u_scale; ++j) {
        for (int i = 0; i < u_scale; ++i) {
            float w = texelFetch(g_position, min(base + ivec2(i, j), last), 0).w;
            farthest = max(farthest, w > 0.0 ? w : OPEN);
        }
    }
    out_depth = farthest;
}
