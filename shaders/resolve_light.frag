// Supersampling resolve of Cycles' light passes (composite.frag's LIGHT_PASSES outputs):
// the box average of each output pixel's a x a subpixels, numerators and colours apart, so
// that their ratio after the readback is Cycles' (it divides the sums too).
uniform sampler2D u_diffuse_light;
uniform sampler2D u_glossy_light;
uniform sampler2D u_diffuse_color;
uniform sampler2D u_glossy_color;
uniform int u_factor;

layout(location = 0) out vec4 out_diffuse_light;
layout(location = 1) out vec4 out_glossy_light;
layout(location = 2) out vec4 out_diffuse_color;
layout(location = 3) out vec4 out_glossy_color;

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * u_factor;
    vec4 dl = vec4(0.0), gl = vec4(0.0), dc = vec4(0.0), gc = vec4(0.0);
    for (int j = 0; j < u_factor; ++j) {
        for (int i = 0; i < u_factor; ++i) {
            ivec2 p = base + ivec2(i, j);
            dl += texelFetch(u_diffuse_light, p, 0);
            gl += texelFetch(u_glossy_light, p, 0);
            dc += texelFetch(u_diffuse_color, p, 0);
            gc += texelFetch(u_glossy_color, p, 0);
        }
    }
    float n = float(u_factor * u_factor);
    out_diffuse_light = dl / n;
    out_glossy_light = gl / n;
    out_diffuse_color = dc / n;
    out_glossy_color = gc / n;
}
