// One axis of the separable Gaussian over VSM moments (2D maps).
uniform sampler2D u_source;  // nearest filtering: taps land on texel centres
uniform vec2 u_step;         // one texel along the blur axis, in uv
// TAPS: taps on each side (a define: the loop unrolls)
uniform float u_sigma;       // in texels

in vec2 v_uv;
out vec2 out_moments;

void main() {
    vec2 sum = vec2(0.0);
    float total = 0.0;
    for (int i = -TAPS; i <= TAPS; ++i) {
        float w = exp(-0.5 * float(i * i) / (u_sigma * u_sigma));
        sum += w * texture(u_source, v_uv + float(i) * u_step).xy;
        total += w;
    }
    out_moments = sum / total;
}
