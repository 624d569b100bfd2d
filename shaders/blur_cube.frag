// One axis of the Gaussian over one cube face of VSM moments. Taps follow the face's
// tangent plane and cross into neighbouring faces through the cube sampler, so there is
// no seam at face edges.
#include "lights.glsl"

uniform samplerCube u_source;  // linear, seamless
uniform int u_face;
uniform int u_axis;            // 0: along s, 1: along t
uniform float u_face_size;     // texels per face edge
// TAPS: taps on each side (a define: the loop unrolls)
uniform float u_sigma;

in vec2 v_uv;
out vec2 out_moments;

void main() {
    vec2 st = v_uv * 2.0 - 1.0;
    vec3 ds = face_ds(u_face);
    vec3 dt = face_dt(u_face);
    vec3 dir = st.x * ds + st.y * dt + face_d0(u_face);
    vec3 step = (u_axis == 0 ? ds : dt) * (2.0 / u_face_size);
    vec2 sum = vec2(0.0);
    float total = 0.0;
    for (int i = -TAPS; i <= TAPS; ++i) {
        float w = exp(-0.5 * float(i * i) / (u_sigma * u_sigma));
        sum += w * texture(u_source, dir + float(i) * step).xy;
        total += w;
    }
    out_moments = sum / total;
}
