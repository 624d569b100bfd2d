// The reflective shadow map the gather reads, reduced from the light's map: each coarse
// texel is the cluster of fine texels whose centres fall inside it, as one emitter with
// their summed flux and area, their flux-weighted mean position and mean normal (not
// renormalised, so a cluster that folds over an edge emits less along either face's
// normal). Flux is conserved exactly, and the gather's random reads stay in cache.
uniform sampler2D u_position;  // as light_view.frag writes them
uniform sampler2D u_normal;
uniform sampler2D u_flux;
uniform int u_coarse_size;

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal;
layout(location = 2) out vec4 out_flux;

// Fine texel i has its centre in coarse texel floor((i + 0.5) m / n): the first is
// ceil(c n / m - 0.5).
int first_fine(int c, int n) {
    return int(ceil(float(c) * float(n) / float(u_coarse_size) - 0.5));
}

void main() {
    int n = textureSize(u_flux, 0).x;
    ivec2 c = ivec2(gl_FragCoord.xy);
    ivec2 lo = ivec2(first_fine(c.x, n), first_fine(c.y, n));
    ivec2 hi = min(ivec2(first_fine(c.x + 1, n), first_fine(c.y + 1, n)), ivec2(n));
    vec3 flux = vec3(0.0);
    float area = 0.0;
    // Flux-weighted sums, and plain ones for a cluster that receives no light (it emits
    // nothing then, but its position and normal still describe the surface).
    vec3 position_w = vec3(0.0), normal_w = vec3(0.0);
    vec3 position_1 = vec3(0.0), normal_1 = vec3(0.0);
    float weight = 0.0;
    float texels = 0.0;  // fine texels on geometry
    for (int y = lo.y; y < hi.y; ++y) {
        for (int x = lo.x; x < hi.x; ++x) {
            vec4 n4 = texelFetch(u_normal, ivec2(x, y), 0);
            if (n4.w == 0.0) continue;
            vec4 p4 = texelFetch(u_position, ivec2(x, y), 0);
            vec3 f = texelFetch(u_flux, ivec2(x, y), 0).rgb;
            float w = f.r + f.g + f.b;
            flux += f;
            area += p4.w;
            position_w += w * p4.xyz;
            normal_w += w * n4.xyz;
            weight += w;
            position_1 += p4.xyz;
            normal_1 += n4.xyz;
            texels += 1.0;
        }
    }
    if (texels == 0.0) {
        out_position = out_normal = out_flux = vec4(0.0);
        return;
    }
    bool lit = weight > 0.0;
    out_position = vec4(lit ? position_w / weight : position_1 / texels, area);
    out_normal = vec4(lit ? normal_w / weight : normal_1 / texels, 1.0);
    out_flux = vec4(flux, 0.0);
}
