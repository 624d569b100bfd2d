// Supersampling resolve: each output pixel is the box average of its a x a subpixels for
// the light passes; Depth and Normal come from one subpixel, as Cycles writes them from
// one sample.
uniform sampler2D u_combined;
uniform sampler2D u_direct;
uniform sampler2D u_indirect;
uniform sampler2D u_aux;       // depth, shadow, recomputed
uniform sampler2D g_normal;
uniform int u_factor;

layout(location = 0) out vec4 out_combined;
layout(location = 1) out vec4 out_direct;
layout(location = 2) out vec4 out_indirect;
layout(location = 3) out vec4 out_aux;
layout(location = 4) out vec4 out_normal;

void main() {
    ivec2 base = ivec2(gl_FragCoord.xy) * u_factor;
    vec4 combined = vec4(0.0), direct = vec4(0.0), indirect = vec4(0.0), aux = vec4(0.0);
    for (int j = 0; j < u_factor; ++j) {
        for (int i = 0; i < u_factor; ++i) {
            ivec2 p = base + ivec2(i, j);
            combined += texelFetch(u_combined, p, 0);
            direct += texelFetch(u_direct, p, 0);
            indirect += texelFetch(u_indirect, p, 0);
            aux += texelFetch(u_aux, p, 0);
        }
    }
    float n = float(u_factor * u_factor);
    ivec2 centre = base + ivec2(u_factor / 2);
    out_combined = combined / n;
    out_direct = direct / n;
    out_indirect = indirect / n;
    out_aux = vec4(texelFetch(u_aux, centre, 0).x, aux.y / n, aux.z / n, 0.0);
    out_normal = texelFetch(g_normal, centre, 0);
}
