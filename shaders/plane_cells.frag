// The global level's cells as off_plane.py classifies them: per cell (a texel of the
// global level; a cube map's faces side by side) the bounce map's r x r texels within it
// (r = RATIO, the levels' edges' ratio: a define, so that the loop over them unrolls),
// which the off-plane samples read. Per cell:
// out_normal (the first lit member's unit normal; the least cosine of any lit member's to
// it), out_flux (the members' summed flux (r+g+b)/3; the widest spread's wrap w - 1 of a
// lit member), out_where (column, row, face): a cell is on a plane only where all its lit
// members are (a reduced cell may take the shape of one layer of several: rsm_reduce.frag).
#ifdef CUBE
uniform samplerCube u_normal;
uniform samplerCube u_flux;
#include "lights.glsl"
#else
uniform sampler2D u_normal;
uniform sampler2D u_flux;
#ifdef OTHER_LAYER  // light_maps.BOTH_LAYERS: each texel's other layer is a member too
uniform sampler2D u_other_normal;
uniform sampler2D u_other_flux;
#endif
#endif
uniform int u_edge;   // cells per map (or face) edge: the global level's

layout(location = 0) out vec4 out_normal;
layout(location = 1) out vec4 out_flux;
layout(location = 2) out vec4 out_where;

void main() {
    ivec2 c = ivec2(gl_FragCoord.xy);
    int face = c.x / u_edge;
    ivec2 cell = ivec2(c.x - face * u_edge, c.y);
    vec3 first = vec3(0.0);
    float least = 1.0, flux = 0.0, wrap = 0.0;
#ifdef OTHER_LAYER
    for (int k = 0; k < 2 * RATIO * RATIO; ++k) {
        ivec2 t = cell * RATIO + ivec2(k % RATIO, (k / RATIO) % RATIO);
        bool other = k >= RATIO * RATIO;
#else
    for (int k = 0; k < RATIO * RATIO; ++k) {
        ivec2 t = cell * RATIO + ivec2(k % RATIO, k / RATIO);
#endif
#ifdef CUBE
        vec2 s = (vec2(t) + 0.5) / float(u_edge * RATIO) * 2.0 - 1.0;
        vec3 d = s.x * face_ds(face) + s.y * face_dt(face) + face_d0(face);
        vec4 n = texture(u_normal, d);
        vec3 f = texture(u_flux, d).rgb;
#elif defined(OTHER_LAYER)
        vec4 n = other ? texelFetch(u_other_normal, t, 0) : texelFetch(u_normal, t, 0);
        vec3 f = (other ? texelFetch(u_other_flux, t, 0) : texelFetch(u_flux, t, 0)).rgb;
#else
        vec4 n = texelFetch(u_normal, t, 0);
        vec3 f = texelFetch(u_flux, t, 0).rgb;
#endif
        float w = (f.r + f.g + f.b) / 3.0;
        if (n.w == 0.0 || w <= 0.0) continue;
        vec3 u = normalize(n.xyz);
        if (flux == 0.0) first = u;
        least = min(least, dot(u, first));
        wrap = max(wrap, n.w - 1.0);
        flux += w;
    }
    out_normal = vec4(first, least);
    out_flux = vec4(flux, wrap, 0.0, 0.0);
    out_where = vec4(cell, face, 0.0);
}
