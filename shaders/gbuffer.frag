// Camera G-buffer: world position + view depth, normal facing the viewer, albedo, emission.
#include "surface.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

uniform vec3 u_emission;
uniform vec3 u_camera_pos;
uniform vec3 u_camera_forward;
uniform bool u_ortho;

layout(location = 0) out vec4 out_position;  // xyz world, w = planar view depth
layout(location = 1) out vec4 out_normal;    // xyz world, w = 1 on geometry
layout(location = 2) out vec4 out_albedo;
#ifdef EMISSION  // only when a material emits: one target fewer to write and read
layout(location = 3) out vec4 out_emission;
#endif

void main() {
    vec3 n = surface_normal(v_normal, v_world);
    vec3 view = u_ortho ? -u_camera_forward : u_camera_pos - v_world;
    if (dot(n, view) < 0.0) n = -n;  // Blender shades both sides
    out_position = vec4(v_world, dot(v_world - u_camera_pos, u_camera_forward));
    out_normal = vec4(n, 1.0);
    out_albedo = vec4(base_color(v_uv), 1.0);
#ifdef EMISSION
    out_emission = vec4(u_emission, 1.0);
#endif
}
