// Camera G-buffer: what the camera sees at each pixel centre or, with FILM_SAMPLE, at one
// of the film's sample positions inside each pixel (scene.vert's u_jitter), written as
// surface_sample.glsl lays it out: position and view depth, the normal facing the viewer,
// the diffuse weight, with SPECULAR the GGX lobes set up for this view, emission.
#ifndef FILM_SAMPLE
#define PIXEL_CENTRE  // images read as a grid over the pixel (surface.glsl image_rgb)
#endif
#include "surface.glsl"
#define GBUFFER_WRITER
#include "surface_sample.glsl"
#ifdef SPECULAR
#include "material_table.glsl"
#endif

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

uniform vec3 u_emission;  // Emission Color x Strength (with an image: unused)
#ifdef EMISSION_MAP  // images into Emission Color: some material of the scene has one
uniform bool u_emission_textured;
uniform sampler2D u_emission_texture;  // read as the base colour's (surface.glsl image_rgb)
uniform sampler2D u_emission_level0;
uniform sampler2D u_emission_coarse;
uniform bool u_emission_encoded;
uniform float u_emission_strength;

vec3 material_emission(vec2 uv) {  // a uniform branch (base_color's note)
    if (!u_emission_textured) return u_emission;
    return image_rgb(u_emission_texture, u_emission_level0, u_emission_coarse,
                     u_emission_encoded, uv) * u_emission_strength;
}
#else
vec3 material_emission(vec2 uv) { return u_emission; }
#endif
uniform vec3 u_world;  // the world's uniform light, which the lobes reflect (SPECULAR)

void main() {
    vec3 n = surface_normal(v_normal, v_world);
    vec3 view = u_camera_ortho ? -u_camera_forward : u_camera_pos - v_world;
    // Blender shades both sides: the side the smooth normal faces, the mapped one with it
    float facing = dot(n, view) < 0.0 ? -1.0 : 1.0;
    SurfaceSample s;
    s.surface_normal = facing * n;
    n = facing * mapped_normal(n, v_uv);
    n = bumped_normal(n, v_world, v_uv);
    s.hit = true;
    s.position = v_world;
    s.depth = dot(v_world - u_camera_pos, u_camera_forward);
    s.normal = n;
    s.emission = material_emission(v_uv);
#ifdef SPECULAR
    // The closures depend on the view, not on the light: set up once here for every light.
    vec3 glossy_albedo;
    float mu = clamp(dot(n, normalize(view)), 0.0, 1.0);
#ifdef PIXEL_CLOSURES  // Cycles' closures set up here: for inputs that vary over a surface
    Closures c = material_closures(v_uv, mu);
    s.albedo = c.diffuse;
    s.lobes = lobes_from_closures(c);
    glossy_albedo = lobes_albedo(s.lobes, mu);
#else  // the material's plain values: from its rows of the material table
    material_lobes(v_uv, mu, s.albedo, s.lobes, glossy_albedo);
#endif
    s.emission += u_world * glossy_albedo;  // the world's light on the lobes: Combined's
#else
    s.albedo = base_color(v_uv);
#endif
    if (cut_out(v_uv)) discard;  // last: the derivatives above are taken by every pixel
    write_sample(s);
}
