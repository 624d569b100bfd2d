// The casters' depth from one point of an emitter (emitter_views.py): depth only, cut-outs
// discarded.
#include "surface.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

void main() {
    if (cut_out(v_uv)) discard;
}
