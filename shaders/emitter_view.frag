// The casters' depth from one point of an emitter (emitter_views.py), into the depth
// buffer and, to be read without comparison, a float attachment; cut-outs discarded.
#include "surface.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
layout(location = 0) out float out_depth;

void main() {
    if (cut_out(v_uv)) discard;
    out_depth = gl_FragCoord.z;
}
