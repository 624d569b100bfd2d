// The light tree's clusters (light_tree.py): the global samples' map cut into C x C blocks
// (per face for a cube map), each block one cluster that indirect.frag bounds per receiver
// to choose where its global samples go (light_tree.glsl). Per cluster, from its lit
// members (flux > 0): out_position (flux-weighted mean p_c, radius R = max |p_i - p_c|),
// out_normal (flux-weighted mean normal n_c, unit; the cosine of the widest member's
// angle to it), out_flux (summed flux (r+g+b)/3, max |n_c.(p_i - p_c)| (the slab the
// members lie in: 0 on a flat floor), the widest wrap w - 1 of a member's normal spread
// (rsm_reduce.frag), the members' mean area). An unlit block writes zeros.
#ifdef CUBE
uniform samplerCube u_position;
uniform samplerCube u_normal;
uniform samplerCube u_flux;
#include "lights.glsl"
#else
uniform sampler2D u_position;
uniform sampler2D u_normal;
uniform sampler2D u_flux;
#endif
uniform int u_clusters;  // C: clusters per map (or face) edge
uniform int u_edge;      // texels per map (or face) edge of the global level

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal;
layout(location = 2) out vec4 out_flux;

ivec2 block;  // the cluster's block on its map (or face)
int face;
int span;     // texels per block edge

// Member k (0 <= k < span^2) of the block: (position, normal, flux).
void member(int k, out vec4 p, out vec4 n, out vec3 f) {
    ivec2 t = block * span + ivec2(k % span, k / span);
#ifdef CUBE
    vec2 s = (vec2(t) + 0.5) / float(u_edge) * 2.0 - 1.0;
    vec3 d = s.x * face_ds(face) + s.y * face_dt(face) + face_d0(face);
    p = texture(u_position, d);
    n = texture(u_normal, d);
    f = texture(u_flux, d).rgb;
#else
    p = texelFetch(u_position, t, 0);
    n = texelFetch(u_normal, t, 0);
    f = texelFetch(u_flux, t, 0).rgb;
#endif
}

void main() {
    ivec2 c = ivec2(gl_FragCoord.xy);
    face = c.x / u_clusters;
    block = ivec2(c.x % u_clusters, c.y);
    span = u_edge / u_clusters;
    int members = span * span;
    float flux = 0.0, area = 0.0, lit = 0.0;
    vec3 position = vec3(0.0), normal = vec3(0.0);
    vec4 p, n;
    vec3 f;
    for (int k = 0; k < members; ++k) {
        member(k, p, n, f);
        float w = (f.r + f.g + f.b) / 3.0;
        if (n.w == 0.0 || w <= 0.0) continue;
        flux += w;
        position += w * p.xyz;
        normal += w * normalize(n.xyz);
        area += p.w;
        lit += 1.0;
    }
    if (lit == 0.0) {
        out_position = out_normal = out_flux = vec4(0.0);
        return;
    }
    position /= flux;
    normal = length(normal) > 1e-6 ? normalize(normal) : vec3(0.0, 0.0, 1.0);
    float radius = 0.0, slab = 0.0, cone = 1.0, wrap = 0.0;
    for (int k = 0; k < members; ++k) {
        member(k, p, n, f);
        if (n.w == 0.0 || f.r + f.g + f.b <= 0.0) continue;
        vec3 offset = p.xyz - position;
        // a member's own extent: half its texel's diagonal
        radius = max(radius, length(offset) + 0.71 * sqrt(p.w));
        slab = max(slab, abs(dot(normal, offset)));
        cone = min(cone, dot(normal, normalize(n.xyz)));
        wrap = max(wrap, n.w - 1.0);
    }
    out_position = vec4(position, radius);
    out_normal = vec4(normal, cone);
    out_flux = vec4(flux, slab, wrap, area / lit);
}
