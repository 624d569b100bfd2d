// A small copy of the camera's view depth for the screen-space occlusion test of the
// gather: one G-buffer pixel per block of u_scale^2, so its many random reads stay in cache.
uniform sampler2D g_position;
uniform int u_scale;

out float out_depth;

void main() {
    ivec2 p = min(ivec2(gl_FragCoord.xy) * u_scale + u_scale / 2,
                  textureSize(g_position, 0) - 1);
    out_depth = texelFetch(g_position, p, 0).w;
}
