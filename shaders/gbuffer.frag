// Camera G-buffer: world position + view depth, normal facing the viewer, the diffuse
// weight, with SPECULAR the GGX lobes set up for this view (surface_sample.glsl), emission.
#define GBUFFER_WRITE
#include "surface.glsl"
#include "surface_sample.glsl"
#ifdef SPECULAR
#include "material_table.glsl"
#endif

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;

uniform vec3 u_emission;
uniform vec3 u_world;  // the world's uniform light, which the lobes reflect (SPECULAR)

layout(location = 0) out vec4 out_position;  // xyz world, w = planar view depth
layout(location = 1) out vec4 out_normal;    // xyz world, w = 1 on geometry
layout(location = 2) out vec4 out_albedo;
#ifdef SPECULAR
layout(location = 3) out vec4 out_lobes0;
layout(location = 4) out vec4 out_lobes1;
layout(location = 5) out vec4 out_lobes2;
#ifdef LOBES_EXTRA
layout(location = 6) out vec4 out_lobes3;
#endif
#endif
// Emission only when a material emits: one target fewer to write and read. It is the last.
#ifdef EMISSION
#if defined(SPECULAR) && defined(LOBES_EXTRA)
layout(location = 7) out vec4 out_emission;
#elif defined(SPECULAR)
layout(location = 6) out vec4 out_emission;
#else
layout(location = 3) out vec4 out_emission;
#endif
#endif

void main() {
    vec3 n = surface_normal(v_normal, v_world);
    vec3 view = u_ortho ? -u_camera_forward : u_camera_pos - v_world;
    if (dot(n, view) < 0.0) n = -n;  // Blender shades both sides
    out_position = vec4(v_world, dot(v_world - u_camera_pos, u_camera_forward));
    out_normal = vec4(n, 1.0);
#ifdef SPECULAR
    // The closures depend on the view, not on the light: set up once here for every light.
    vec3 diffuse, glossy_albedo;
    Lobes lobes;
    float mu = clamp(dot(n, normalize(view)), 0.0, 1.0);
#ifdef PIXEL_CLOSURES  // Cycles' closures set up here: for inputs that vary over a surface
    Closures c = material_closures(v_uv, mu);
    diffuse = c.diffuse;
    lobes = lobes_from_closures(c);
    glossy_albedo = lobes_albedo(lobes, mu);
#else  // the material's plain values: from its rows of the material table
    material_lobes(v_uv, mu, diffuse, lobes, glossy_albedo);
#endif
    vec4 p3;
    float coat_eta;
    pack_lobes(lobes, out_lobes0, out_lobes1, out_lobes2, p3, coat_eta);
#ifdef LOBES_EXTRA
    out_lobes3 = p3;
#endif
#ifdef COAT
    out_albedo = vec4(diffuse, coat_eta);
#else
    out_albedo = vec4(diffuse, 1.0);
#endif
#ifdef EMISSION  // with the world's light on the lobes, which only Combined needs
    out_emission = vec4(u_emission + u_world * glossy_albedo, 1.0);
#endif
#else
    out_albedo = vec4(base_color(v_uv), 1.0);
#ifdef EMISSION
    out_emission = vec4(u_emission, 1.0);
#endif
#endif
}
