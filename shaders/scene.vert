// Geometry for every raster pass (light views and camera): world position, normal and
// texture coordinates out.
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
// Per instance: object-to-world matrix columns, and the normal matrix columns.
in vec4 i_m0;
in vec4 i_m1;
in vec4 i_m2;
in vec4 i_m3;
in vec3 i_n0;
in vec3 i_n1;
in vec3 i_n2;

uniform mat4 u_view_proj;
uniform vec2 u_jitter;  // a clip-space shift of the image: the film's samples (edges.py)

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
#ifdef NORMAL_MAP  // Cycles maps normals in object space: surface.glsl's mapped_normal()
in vec4 in_tangent;  // the UV map's tangent and the bitangent's sign; (0, 0, 0, 1): none
out vec3 v_object_normal;
out vec4 v_tangent;
flat out vec3 v_n0;
flat out vec3 v_n1;
flat out vec3 v_n2;
#endif

void main() {
    mat4 model = mat4(i_m0, i_m1, i_m2, i_m3);
    vec4 world = model * vec4(in_position, 1.0);
    v_world = world.xyz;
    v_normal = mat3(i_n0, i_n1, i_n2) * in_normal;
    v_uv = in_uv;
#ifdef NORMAL_MAP
    v_object_normal = in_normal;
    v_tangent = in_tangent;
    v_n0 = i_n0;
    v_n1 = i_n1;
    v_n2 = i_n2;
#endif
    gl_Position = u_view_proj * world;
    gl_Position.xy += u_jitter * gl_Position.w;
}
