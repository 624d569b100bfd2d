// The material's base colour: its image at the surface's UVs where it has one (TEXTURES:
// some material of the scene has one).
uniform vec3 u_albedo;
#ifdef TEXTURES
uniform bool u_textured;
uniform sampler2D u_base_texture;

vec3 base_color(vec2 uv) {
    return u_textured ? texture(u_base_texture, uv).rgb : u_albedo;
}
#else
vec3 base_color(vec2 uv) {
    return u_albedo;
}
#endif

// The shading normal, or the triangle's own where the mesh's is zero or not a number.
// The derivatives are taken unconditionally: they are undefined in divergent branches.
vec3 surface_normal(vec3 n, vec3 world) {
    vec3 face = cross(dFdx(world), dFdy(world));
    float len = length(n);
    if (len > 1e-20 && !isnan(len) && !isinf(len)) return n / len;
    float face_len = length(face);
    return face_len > 0.0 ? face / face_len : vec3(0.0, 0.0, 1.0);
}
