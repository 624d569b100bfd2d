// The film's filter over the pixel centres, one pass at a time: each output pixel is the
// sum of the render pixels' centre samples around it, each weighted by the window
// integrated over its pixel (film_filter.glsl), so a pixel's one sample stands for its
// whole area. Beyond the frame's edges the edge pixels stand in for what Cycles' camera
// rays would see there (no branch: on llvmpipe one halved the pass's speed). The edge
// pixels' extra samples add what they change afterwards (film_splat.frag).
#include "film_filter.glsl"

uniform sampler2D u_source;

layout(location = 0) out vec4 out_value;

void main() {
    ivec2 last = textureSize(u_source, 0) - 1;
    ivec2 first = ivec2(gl_FragCoord.xy) * u_scale + u_first;
    vec4 sum = vec4(0.0);
    for (int j = 0; j < TAPS; ++j) {
        int y = clamp(first.y + j, 0, last.y);
        for (int i = 0; i < TAPS; ++i) {
            int x = clamp(first.x + i, 0, last.x);
            sum += u_weights[i] * u_weights[j] * texelFetch(u_source, ivec2(x, y), 0);
        }
    }
    out_value = sum;
}
