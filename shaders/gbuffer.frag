// Camera G-buffer: what the camera sees at each pixel centre or, with FILM_SAMPLE, at one
// of the film's sample positions inside each pixel (scene.vert's u_jitter), written as
// surface_sample.glsl lays it out.
#include "surface.glsl"
#define GBUFFER_WRITER
#include "surface_sample.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

uniform vec3 u_emission;
uniform bool u_ortho;

void main() {
    vec3 n = surface_normal(v_normal, v_world);
    vec3 view = u_ortho ? -u_camera_forward : u_camera_pos - v_world;
    if (dot(n, view) < 0.0) n = -n;  // Blender shades both sides
    SurfaceSample s;
    s.hit = true;
    s.position = v_world;
    s.depth = dot(v_world - u_camera_pos, u_camera_forward);
    s.normal = n;
    s.albedo = base_color(v_uv);
    s.emission = u_emission;
    write_sample(s);
}
